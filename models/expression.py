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

from hyperjump.models.display import shown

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

#: How many arguments each function takes.
ARITY: dict[str, int] = {name: 2 if name == "atan2" else 1 for name in FUNCTIONS}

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

#: Deepest nesting of an expression's syntax tree (levels; ``-(-(1))`` has 5: the unary
#: minus, the number, and so on); deeper text is refused before it is evaluated.
MAX_DEPTH = 50


class ExpressionError(ValueError):
    """An expression that is not in the grammar, names an unknown symbol, or cannot be evaluated."""


class UnknownNameError(ExpressionError):
    """An expression that uses a name it was not given (``name``)."""

    def __init__(self, message: str, name: str) -> None:
        super().__init__(message)
        self.name = name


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
    quoted = shown(text)
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as error:
        raise ExpressionError(f"invalid expression {quoted}: {error.msg}") from None
    except (ValueError, RecursionError, MemoryError):  # null bytes; nesting the parser refuses
        raise ExpressionError(f"invalid expression {quoted}: not parseable") from None
    _check_depth(tree.body, quoted)
    scope = dict(CONSTANTS)
    for key, value in (names or {}).items():
        if key in FUNCTIONS or key in CONSTANTS:
            raise ExpressionError(f"the name {shown(key)} is reserved")
        scope[key] = value
    try:
        value = _evaluate(tree.body, scope, quoted)
    except ZeroDivisionError:
        raise ExpressionError(f"division by zero in {quoted}") from None
    except OverflowError:
        raise ExpressionError(f"overflow in {quoted}") from None
    if isinstance(value, complex):
        raise ExpressionError(f"{quoted} evaluates to a complex number")
    return _finite(value, quoted)


def _check_depth(root: ast.AST, quoted: str) -> None:
    """Refuse a syntax tree deeper than ``MAX_DEPTH`` (walked without recursion)."""
    stack = [(root, 1)]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise ExpressionError(f"{quoted}: nested deeper than {MAX_DEPTH} levels")
        stack.extend((child, depth + 1) for child in ast.iter_child_nodes(node))


def _finite(value: Any, quoted: str) -> Any:
    """``value``, refused when it is a number that is not finite (an overflow, a NaN)."""
    if isinstance(value, float) and not math.isfinite(value):
        raise ExpressionError(
            f"{quoted} (or a part) evaluates to {value}; expected a finite number"
        )
    return value


def _evaluate(node: ast.AST, scope: Mapping[str, Any], text: str) -> Any:
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, int | float):
            raise ExpressionError(f"in {text}: expected a number, got {shown(node.value)}")
        return _finite(float(node.value), text)
    if isinstance(node, ast.Name):
        if node.id not in scope:
            known = ", ".join(sorted(scope)) or "none"
            raise UnknownNameError(
                f"in {text}: unknown name {shown(node.id)} (known: {known})", node.id
            )
        return scope[node.id]
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        left = _evaluate(node.left, scope, text)
        right = _evaluate(node.right, scope, text)
        if isinstance(node.op, ast.Pow) and isinstance(right, float) and abs(right) > 64:
            raise ExpressionError(f"in {text}: exponent {right:g} too large (at most 64)")
        return _finite(_BINARY[type(node.op)](left, right), text)
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        return _UNARY[type(node.op)](_evaluate(node.operand, scope, text))
    if isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
            allowed = ", ".join(sorted(FUNCTIONS))
            raise ExpressionError(f"in {text}: only these functions may be called: {allowed}")
        name = node.func.id
        if node.keywords or any(isinstance(arg, ast.Starred) for arg in node.args):
            raise ExpressionError(f"in {text}: {name}: keyword arguments and * are not allowed")
        if len(node.args) != ARITY[name]:
            expected = "1 argument" if ARITY[name] == 1 else f"{ARITY[name]} arguments"
            raise ExpressionError(f"in {text}: {name} takes {expected}, got {len(node.args)}")
        args = [_evaluate(arg, scope, text) for arg in node.args]
        try:
            value = FUNCTIONS[name](*args)
        except (TypeError, NotImplementedError, RuntimeError):  # CasADi's overload lists
            raise ExpressionError(f"in {text}: {name}: arguments it cannot take") from None
        if value is NotImplemented:
            raise ExpressionError(f"in {text}: {name}: arguments it cannot take")
        return _finite(value, text)
    raise ExpressionError(f"in {text}: {type(node).__name__} is not allowed in an expression")
