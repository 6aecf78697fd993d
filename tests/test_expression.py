"""The safe expression evaluator: the grammar it accepts and everything it refuses."""

import math

import casadi as ca
import pytest

from hyperjump.models.expression import ExpressionError, evaluate


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("-pi*r_f/6", -math.pi * 0.008 / 6),
        ("sqrt(3)*(r_o + r_f)", math.sqrt(3) * 0.018),
        ("2**3 - 1", 7.0),
        ("atan2(1, 1)", math.pi / 4),
        ("cos(pi) + sin(0) + +1", 0.0),
        ("1e-3", 1e-3),
    ],
)
def test_arithmetic(text, expected):
    assert evaluate(text, {"r_o": 0.01, "r_f": 0.008}) == pytest.approx(
        expected, rel=1e-15, abs=1e-18
    )


def test_symbols_give_casadi_expressions():
    u = ca.SX.sym("u")
    value = evaluate("u*cos(u)", {"u": u})
    assert isinstance(value, ca.SX)
    assert float(ca.Function("f", [u], [value])(0.5)) == pytest.approx(0.5 * math.cos(0.5))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("__import__('os').system('true')", "only these functions may be called"),
        ("().__class__", "Attribute is not allowed"),
        ("lambda: 1", "Lambda is not allowed"),
        ("[1, 2]", "List is not allowed"),
        ("'a'", "expected a number"),
        ("True", "expected a number"),
        ("x + 1", "unknown name 'x'"),
        ("1 +", "invalid expression"),
        ("1/0", "division by zero"),
        ("sqrt(-1)", "expected a finite number"),
        ("10**1000", "exponent"),
        ("sin(x=1)", "keyword arguments"),
        ("1 if 1 else 2", "IfExp is not allowed"),
    ],
)
def test_refused(text, message):
    with pytest.raises(ExpressionError, match=message):
        evaluate(text)


def test_reserved_names_and_length():
    with pytest.raises(ExpressionError, match="reserved"):
        evaluate("pi", {"pi": 3.0})
    with pytest.raises(ExpressionError, match="longer than"):
        evaluate("1+" * 600 + "1")
