"""Rigid motion (§2.1): the conventions of docs/design.md and eqs. 1-5, 10."""

import numpy as np
import pytest

from hyperjump.models import se3
from tests.systems import random_transform

#: Central finite-difference step (dimensionless time) and the tolerance it supports.
FD_STEP = 1e-6
FD_TOL = 1e-8


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


def test_hodge_is_cross_product_and_vee_inverts_it(rng):
    for _ in range(10):
        w, x = rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(se3.hodge(w) @ x, np.cross(w, x), atol=1e-15)
        np.testing.assert_allclose(se3.vee(se3.hodge(w)), w, atol=1e-15)


def test_gamma1_orders_translation_first(rng):
    v = rng.normal(size=6)
    V = se3.twist_matrix(v)
    np.testing.assert_allclose(V[:3, 3], v[:3])
    np.testing.assert_allclose(se3.gamma1(V), v)


def test_gamma2_eq5_and_antihomomorphism(rng):
    for _ in range(10):
        A, B = random_transform(rng, 1.0), random_transform(rng, 1.0)
        V = se3.twist_matrix(rng.normal(size=6))
        np.testing.assert_allclose(
            se3.gamma2(A) @ se3.gamma1(V), se3.gamma1(se3.ad(A, V)), atol=1e-13
        )
        np.testing.assert_allclose(se3.gamma2(A @ B), se3.gamma2(B) @ se3.gamma2(A), atol=1e-13)


def test_composition_convention_T_ab_T_bc(rng):
    """T_ab maps coordinates in b to coordinates in a: p_a = T_ab p_b, so T_ab T_bc = T_ac."""
    T_ab, T_bc = random_transform(rng, 1.0), random_transform(rng, 1.0)
    p_c = np.append(rng.normal(size=3), 1.0)
    np.testing.assert_allclose((T_ab @ T_bc) @ p_c, T_ab @ (T_bc @ p_c), atol=1e-14)
    np.testing.assert_allclose(se3.inverse(T_ab) @ T_ab, np.eye(4), atol=1e-14)


def test_eq2_spatial_velocity_by_finite_differences(rng):
    """V' = ad(T^{-1}) V = dT/dt T^{-1} for V = T^{-1} dT/dt (eq. 2)."""
    T0 = random_transform(rng, 1.0)
    xi = rng.normal(size=6)

    def T(t):
        return T0 @ se3.exp(t * xi)

    Tdot = (T(FD_STEP) - T(-FD_STEP)) / (2 * FD_STEP)
    V = se3.inverse(T0) @ Tdot
    np.testing.assert_allclose(se3.gamma1(V), xi, atol=FD_TOL)
    np.testing.assert_allclose(se3.ad(se3.inverse(T0), V), Tdot @ se3.inverse(T0), atol=FD_TOL)


def test_exp_log_round_trip(rng):
    for scale in (1e-7, 1e-3, 0.5, 2.0, 3.0):
        xi = rng.normal(size=6)
        xi[3:] *= scale / np.linalg.norm(xi[3:])
        np.testing.assert_allclose(se3.log(se3.exp(xi)), xi, atol=1e-12)
    np.testing.assert_allclose(se3.log(np.eye(4)), np.zeros(6), atol=0)


def test_bad_shapes_are_value_errors():
    with pytest.raises(ValueError, match=r"expected shape \(4, 4\), got \(3, 4\)"):
        se3.gamma2(np.zeros((3, 4)))
    with pytest.raises(ValueError, match=r"expected shape \(3,\)"):
        se3.hodge([1.0, 2.0])
    with pytest.raises(ValueError, match="finite"):
        se3.hodge([1.0, np.nan, 0.0])


@pytest.mark.slow
def test_a_rotation_through_its_quaternion_comes_back_within_the_round_trip_bound():
    """``QUATERNION_ROUND_TRIP_TOL`` holds for 20 000 random rotations and for turns about
    the axes (the baton's): what the plan CSV's and the view's round trips rely on."""
    from scipy.spatial.transform import Rotation

    from hyperjump.models.tolerances import QUATERNION_ROUND_TRIP_TOL

    turns = [se3.rotation_about(axis, a) for axis in np.eye(3) for a in np.linspace(0, 7, 700)]
    worst = 0.0
    for R in [*Rotation.random(20_000, random_state=1).as_matrix(), *turns]:
        back = se3.quaternion_rotation(se3.quaternion_from_rotation(R))
        worst = max(worst, float(np.abs(np.asarray(back) - R).max()))
    assert worst <= QUATERNION_ROUND_TRIP_TOL
    assert worst > QUATERNION_ROUND_TRIP_TOL / 4  # the bound is not loose by more than 4x


def test_quaternion_rotations_are_quaternion_rotation_row_by_row_to_the_bit(rng):
    """Two routes to one result: the batched numpy route (what ``read_csv`` uses) and the
    CasADi one, on 200 random unit quaternions, are the same doubles."""
    Q = rng.normal(size=(200, 4))
    Q /= np.linalg.norm(Q, axis=1, keepdims=True)
    batched = se3.quaternion_rotations(Q)
    assert batched.shape == (200, 3, 3)
    for q, R in zip(Q, batched, strict=True):
        assert np.array_equal(R, np.asarray(se3.quaternion_rotation(q)))
    with pytest.raises(ValueError, match=r"expected shape \(k, 4\), got \(4,\)"):
        se3.quaternion_rotations(Q[0])


def test_quaternion_rotation_is_w_first_and_a_rotation(rng):
    np.testing.assert_allclose(se3.quaternion_rotation([1, 0, 0, 0]), np.eye(3))
    half = np.sqrt(0.5)
    np.testing.assert_allclose(  # 90 deg about z: (cos 45°, 0, 0, sin 45°)
        se3.quaternion_rotation([half, 0, 0, half]),
        se3.rotation_about([0, 0, 1], np.pi / 2),
        atol=1e-15,
    )
    q = rng.normal(size=4)
    R = se3.quaternion_rotation(q / np.linalg.norm(q))
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-15)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-15)
