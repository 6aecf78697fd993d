"""Safe arithmetic expressions: parsed with ``ast`` and evaluated node by node, never ``eval``.

The grammar is numbers, names, ``+ - * / **``, unary ``+ -``, parentheses and calls of a
fixed set of functions. Names resolve to numbers or CasADi symbols, so the same expression
serves a task-file value (``-pi*r_f/6``) and a user surface (``u*cos(v)``).
"""

from __future__ import annotations

import ast
import math
import operator
from collections.abc import Callable, Mapping
from typing import Any

import casadi as ca

#: Functions an expression may call; each works on floats and on CasADi symbols.
FUNCTIONS: dict[str, Callable[..., Any]] = {
    "sin": ca.sin,
    "cos": ca.cos,
    "tan": ca.tan,
    "asin": ca.asin,
    "acos": ca.acos,
    "atan": ca.atan,
    "atan2": ca.atan2,
    "sinh": ca.sinh,
    "cosh": ca.cosh,
    "tanh": ca.tanh,
    "exp": ca.exp,
    "log": ca.log,
    "sqrt": ca.sqrt,
    "abs": ca.fabs,
}

#: Names every expression knows.
CONSTANTS: dict[str, float] = {"pi": math.pi, "e": math.e}

_BINARY: dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}
_UNARY: dict[type, Callable[[Any], Any]] = {ast.UAdd: operator.pos, ast.USub: operator.neg}

#: Longest accepted expression (characters); longer text is refused before parsing.
MAX_LENGTH = 1000


class ExpressionError(ValueError):
    """An expression that is not in the grammar, names an unknown symbol, or cannot be evaluated."""


def evaluate(text: str, names: Mapping[str, Any] | None = None) -> Any:
    """Evaluate ``text`` with the given names (numbers or CasADi symbols) and the constants.

    Parameters
    ----------
    text
        The expression, e.g. ``"-pi*r_f/6"``.
    names
        Values of the names it may use; they shadow nothing in ``CONSTANTS`` or ``FUNCTIONS``.

    Returns
    -------
    float or casadi.SX / casadi.MX

    Raises
    ------
    ExpressionError
        With what is wrong: the syntax, the unknown name (and the known ones), a construct
        outside the grammar, or a non-finite numeric result.
    """
    if not isinstance(text, str):
        raise ExpressionError(f"expected an expression string, got {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"expression longer than {MAX_LENGTH} characters")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as error:
        raise ExpressionError(f"invalid expression {text!r}: {error.msg}") from None
    scope = dict(CONSTANTS)
    for key, value in (names or {}).items():
        if key in FUNCTIONS or key in CONSTANTS:
            raise ExpressionError(f"the name {key!r} is reserved")
        scope[key] = value
    try:
        value = _evaluate(tree.body, scope, text)
    except ZeroDivisionError:
        raise ExpressionError(f"division by zero in {text!r}") from None
    except OverflowError:
        raise ExpressionError(f"overflow in {text!r}") from None
    if isinstance(value, int | float) and not math.isfinite(value):
        raise ExpressionError(f"{text!r} evaluates to {value}, expected a finite number")
    if isinstance(value, complex):
        raise ExpressionError(f"{text!r} evaluates to a complex number")
    return value


def _evaluate(node: ast.AST, scope: Mapping[str, Any], text: str) -> Any:
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, int | float):
            raise ExpressionError(f"in {text!r}: expected a number, got {node.value!r}")
        return float(node.value)
    if isinstance(node, ast.Name):
        if node.id not in scope:
            known = ", ".join(sorted(scope)) or "none"
            raise ExpressionError(f"in {text!r}: unknown name {node.id!r} (known: {known})")
        return scope[node.id]
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        left = _evaluate(node.left, scope, text)
        right = _evaluate(node.right, scope, text)
        if isinstance(node.op, ast.Pow) and isinstance(right, float) and abs(right) > 64:
            raise ExpressionError(f"in {text!r}: exponent {right} too large (at most 64)")
        return _BINARY[type(node.op)](left, right)
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        return _UNARY[type(node.op)](_evaluate(node.operand, scope, text))
    if isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
            allowed = ", ".join(sorted(FUNCTIONS))
            raise ExpressionError(f"in {text!r}: only these functions may be called: {allowed}")
        if node.keywords:
            raise ExpressionError(f"in {text!r}: keyword arguments are not allowed")
        args = [_evaluate(arg, scope, text) for arg in node.args]
        try:
            return FUNCTIONS[node.func.id](*args)
        except (TypeError, NotImplementedError) as error:
            raise ExpressionError(f"in {text!r}: {node.func.id}: {error}") from None
    raise ExpressionError(f"in {text!r}: {type(node).__name__} is not allowed in an expression")
