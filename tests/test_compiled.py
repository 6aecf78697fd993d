"""Generated C for the hot paths: same numbers as CasADi, cached by source hash."""

import casadi as ca
import numpy as np
import pytest

from hyperjump.models import compiled


def _function():
    x = ca.SX.sym("x", 3)
    y = ca.vertcat(ca.sin(x[0]) * x[1], x[2] ** 2, 0)
    return ca.Function("demo", [x], [y, ca.jacobian(y, x)])


def test_compiled_equals_casadi_and_is_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("HYPERJUMP_CACHE", str(tmp_path))
    f = _function()
    fast = compiled.compile_function(f)
    assert fast.is_compiled
    libraries = list(tmp_path.glob("*.so"))
    assert len(libraries) == 1
    x = np.array([0.3, -0.4, 0.5])
    y, J = fast(x)
    np.testing.assert_allclose(y, np.asarray(f(x)[0]).ravel(), rtol=1e-15)
    np.testing.assert_allclose(J, np.asarray(f(x)[1]), rtol=1e-15)
    assert J.shape == (3, 3)
    assert y.shape == (3,)
    y[0] = 99.0  # results are copies: the next call is unaffected
    assert fast(x)[0][0] != 99.0
    compiled.compile_function(f)
    assert list(tmp_path.glob("*.so")) == libraries  # reused, not rebuilt


def test_fallback_without_a_compiler_gives_the_same_numbers(tmp_path, monkeypatch):
    monkeypatch.setenv("HYPERJUMP_CACHE", str(tmp_path))
    monkeypatch.setattr(compiled, "_compiler", lambda: None)
    fast = compiled.compile_function(_function())
    assert not fast.is_compiled
    y, J = fast(np.array([0.3, -0.4, 0.5]))
    assert y.shape == (3,)
    assert J.shape == (3, 3)
    assert y[1] == pytest.approx(0.25)


def test_wrong_input_size_is_a_value_error(tmp_path, monkeypatch):
    monkeypatch.setenv("HYPERJUMP_CACHE", str(tmp_path))
    fast = compiled.compile_function(_function())
    with pytest.raises(ValueError, match=r"expected an input of shape \(3,\)"):
        fast(np.zeros(4))
