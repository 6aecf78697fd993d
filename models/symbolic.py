"""One formula for symbols and numbers: helpers that let every kinematic formula be written once.

Every formula in ``models`` is written with CasADi operations. Called with CasADi symbols
(``SX``/``MX``) it returns a symbolic expression for the optimiser and for code generation;
called with numbers (floats, numpy arrays, ``DM``) it returns numpy arrays. Vectors come back
as 1-D arrays of shape (n,), matrices as 2-D arrays.
"""

from __future__ import annotations

import functools
import threading
from collections.abc import Callable
from typing import Any, TypeVar

import casadi as ca
import numpy as np

F = TypeVar("F", bound=Callable[..., Any])


def is_symbolic(*values: Any) -> bool:
    """True when any argument (or any item of a list/tuple argument) is an SX or MX."""
    for value in values:
        if isinstance(value, ca.SX | ca.MX):
            return True
        if isinstance(value, list | tuple) and is_symbolic(*value):
            return True
    return False


def to_numpy(value: Any, matrix: bool = False) -> Any:
    """Turn a ``DM`` (or a tuple of them) into numpy: column vectors become 1-D, 1x1 a float,
    unless ``matrix`` (results that are matrices whatever their shape, e.g. a 6x1 Jacobian)."""
    if isinstance(value, tuple):
        return tuple(to_numpy(v, matrix) for v in value)
    if isinstance(value, list):
        return [to_numpy(v, matrix) for v in value]
    if isinstance(value, ca.DM):
        array = np.array(value.full(), dtype=float)
        if matrix:
            return array
        if array.ndim == 2 and array.shape[1] == 1 and array.shape[0] != 1:
            return array.ravel()
        if array.shape == (1, 1):
            return float(array[0, 0])
        return array
    return value


_nesting = threading.local()


def numeric_or_symbolic(func: F | None = None, *, matrix: bool = False) -> Any:
    """Decorate a CasADi formula so that numeric input gives numpy output.

    The formula itself is written once, with CasADi operations; numeric arguments are
    evaluated through ``DM``. Only the outermost decorated call converts its result to
    numpy: formulas that call each other exchange CasADi values (``DM`` or symbols). With
    ``matrix=True`` (``@numeric_or_symbolic(matrix=True)``) the result stays 2-D even when
    it has one column.
    """
    if func is None:
        return functools.partial(numeric_or_symbolic, matrix=matrix)

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        depth = getattr(_nesting, "depth", 0)
        _nesting.depth = depth + 1
        try:
            result = func(*args, **kwargs)
        finally:
            _nesting.depth = depth
        if depth > 0 or is_symbolic(*args, *kwargs.values()):
            return result
        return to_numpy(result, matrix)

    return wrapper  # type: ignore[return-value]


def as_column(value: Any, size: int, name: str) -> Any:
    """A length-``size`` vector as a CasADi column (symbols) or a ``DM`` column (numbers).

    Raises
    ------
    ValueError
        If a numeric input does not hold exactly ``size`` finite numbers.
    """
    if isinstance(value, ca.SX | ca.MX):
        if value.numel() != size:
            raise ValueError(f"{name}: expected {size} entries, got shape {value.shape}")
        return ca.reshape(value, size, 1)
    array = np.asarray(value.full() if isinstance(value, ca.DM) else value, dtype=float)
    if array.size != size or (array.ndim == 2 and 1 not in array.shape) or array.ndim > 2:
        raise ValueError(f"{name}: expected shape ({size},), got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: expected finite numbers, got {array.ravel().tolist()}")
    return ca.DM(array.reshape(size))


def as_matrix(value: Any, shape: tuple[int, int], name: str) -> Any:
    """A matrix of the given shape as SX/MX (symbols) or ``DM`` (numbers).

    Raises
    ------
    ValueError
        If the shape is wrong or a numeric input holds a non-finite number.
    """
    if isinstance(value, ca.SX | ca.MX):
        if value.shape != shape:
            raise ValueError(f"{name}: expected shape {shape}, got {value.shape}")
        return value
    array = np.asarray(value.full() if isinstance(value, ca.DM) else value, dtype=float)
    if array.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: expected finite numbers")
    return ca.DM(array)
