"""Contact kinematics (§2.3): Theorems 1 and 2 (eq. 28) and eq. 29 against finite differences."""

import math

import numpy as np
import pytest

from hyperjump.models import se3
from hyperjump.models.contact import (
    T_psi,
    contact_body_jacobian,
    contact_equations,
    contact_jacobian,
    contact_transform,
    solve_contact_coordinates,
)
from hyperjump.models.contact_types import ContactType, constraint_rows, virtual_joint_basis
from hyperjump.models.surface import Cylinder, Ellipsoid, Plane, Sphere, Torus
from hyperjump.models.tolerances import POSE_SOLVE_ACCEPT
from tests.systems import helicoid

#: Central-difference step along φ(t) = φ + t φ̇ (s) and the relative tolerance it supports.
FD_STEP = 1e-7
FD_RTOL = 1e-6

PAIRS = {
    "sphere/sphere": (Sphere(0.05), Sphere(0.02)),
    "cylinder/cylinder": (Cylinder(0.01, 0.1), Cylinder(0.008, 0.016)),
    "torus/ellipsoid": (Torus(0.1, 0.03), Ellipsoid(0.03, 0.02, 0.012)),
    "helicoid/torus": (helicoid(), Torus(0.05, 0.02)),
    "sphere/helicoid": (Sphere(0.04), helicoid(0.03)),
    "ellipsoid/plane": (Ellipsoid(0.06, 0.04, 0.025), Plane((-0.05, 0.05), (-0.05, 0.05))),
}


def _random_phi(rng, obj, tip):
    def inside(s):
        (u0, u1), (v0, v1) = s.u_range, s.v_range
        return [
            rng.uniform(u0 + 0.15 * (u1 - u0), u1 - 0.15 * (u1 - u0)),
            rng.uniform(v0 + 0.15 * (v1 - v0), v1 - 0.15 * (v1 - v0)),
        ]

    return np.array([*inside(obj), *inside(tip), rng.uniform(-math.pi, math.pi)])


def _velocity_fd(obj, tip, phi, phi_dot):
    """v = γ1(T^{-1} dT/dt) by central differences of the contact chain T(φ(t))."""
    Tp = contact_transform(obj, tip, phi + FD_STEP * phi_dot)
    Tm = contact_transform(obj, tip, phi - FD_STEP * phi_dot)
    return se3.gamma1(se3.inverse(contact_transform(obj, tip, phi)) @ (Tp - Tm) / (2 * FD_STEP))


@pytest.mark.parametrize("pair", PAIRS, ids=list(PAIRS))
def test_theorem2_against_finite_differences(pair):
    """ṽ = γ1(ad(T1) T^{-1} dT/dt) = γ2(T1) v equals J~ φ̇ (eqs. 25, 27, 28)."""
    obj, tip = PAIRS[pair]
    rng = np.random.default_rng(list(PAIRS).index(pair))
    for _ in range(5):
        phi, phi_dot = _random_phi(rng, obj, tip), rng.normal(size=5)
        phi_dot[:4] *= 0.01  # coordinates in metres or radians of small surfaces
        v = _velocity_fd(obj, tip, phi, phi_dot)
        v_tilde = se3.gamma2(obj.gauss_frame(phi[:2])) @ v
        expected = contact_jacobian(obj, tip, phi) @ phi_dot
        scale = np.abs(expected).max()
        np.testing.assert_allclose(v_tilde, expected, atol=FD_RTOL * scale)
        assert abs(v_tilde[2]) < FD_RTOL * scale  # contact is kept: v_z = 0


def test_theorem2_negative_control_wrong_ordering_fails():
    """With phi = [u_f; u_o; psi] (the ordering printed in §3.1) the formula does not hold."""
    obj, tip = PAIRS["torus/ellipsoid"]
    rng = np.random.default_rng(3)
    phi, phi_dot = _random_phi(rng, obj, tip), rng.normal(size=5) * 0.01
    v_tilde = se3.gamma2(obj.gauss_frame(phi[:2])) @ _velocity_fd(obj, tip, phi, phi_dot)
    swapped = contact_jacobian(tip, obj, np.r_[phi[2:4], phi[:2], phi[4]])
    wrong = swapped @ np.r_[phi_dot[2:4], phi_dot[:2], phi_dot[4]]
    assert np.abs(wrong - v_tilde).max() > 1e-3 * np.abs(v_tilde).max()


@pytest.mark.parametrize("pair", ["sphere/sphere", "helicoid/torus"])
def test_eq29_body_jacobian_against_finite_differences(pair):
    obj, tip = PAIRS[pair]
    rng = np.random.default_rng(5)
    phi, phi_dot = _random_phi(rng, obj, tip), rng.normal(size=5) * 0.01
    expected = contact_body_jacobian(obj, tip, phi) @ phi_dot
    np.testing.assert_allclose(
        _velocity_fd(obj, tip, phi, phi_dot), expected, atol=FD_RTOL * np.abs(expected).max()
    )


def test_theorem1_contact_points_and_normals_coincide():
    """At any φ the two contact points coincide and the outward normals are opposite."""
    obj, tip = PAIRS["torus/ellipsoid"]
    rng = np.random.default_rng(9)
    for _ in range(5):
        phi = _random_phi(rng, obj, tip)
        T_FO = contact_transform(obj, tip, phi)
        T_o, T_f = obj.gauss_frame(phi[:2]), tip.gauss_frame(phi[2:4])
        in_tip = T_FO @ T_o  # the object contact frame, in the fingertip frame
        np.testing.assert_allclose(in_tip[:3, 3], T_f[:3, 3], atol=1e-15)
        np.testing.assert_allclose(in_tip[:3, 2], -T_f[:3, 2], atol=1e-15)
        np.testing.assert_allclose(T_f @ T_psi(phi[4]), in_tip, atol=1e-15)


@pytest.mark.parametrize("pair", ["sphere/sphere", "torus/ellipsoid", "helicoid/torus"])
def test_contact_equations_invert_theorem2(pair):
    obj, tip = PAIRS[pair]
    rng = np.random.default_rng(13)
    phi, phi_dot = _random_phi(rng, obj, tip), rng.normal(size=5)
    v_tilde = contact_jacobian(obj, tip, phi) @ phi_dot
    np.testing.assert_allclose(
        contact_equations(obj, tip, phi, v_tilde), phi_dot, rtol=1e-10, atol=1e-12
    )


def test_solve_contact_coordinates_round_trip():
    obj, tip = PAIRS["torus/ellipsoid"]
    rng = np.random.default_rng(17)
    phi = _random_phi(rng, obj, tip)
    guess = phi + rng.normal(size=5) * 0.02
    found, error = solve_contact_coordinates(obj, tip, contact_transform(obj, tip, phi), guess)
    np.testing.assert_allclose(found, phi, atol=1e-12)
    assert error <= POSE_SOLVE_ACCEPT
    # 1 cm apart along the normal: the surfaces do not touch there, and the error says so
    separated = contact_transform(obj, tip, phi) @ se3.transform(np.eye(3), [0, 0, 0.01])
    _, error = solve_contact_coordinates(obj, tip, separated, phi)
    assert error > 1e-3


def test_contact_type_rows_eq43():
    """§3.3.2: the constrained components of each type, and the virtual joints (eq. 46)."""
    rows = {
        c: constraint_rows(c, maintain_contact=False).argmax(axis=1).tolist() for c in ContactType
    }
    assert rows[ContactType.POINT_WITH_FRICTION] == [0, 1]
    assert rows[ContactType.SOFT_FINGER] == [0, 1, 5]
    assert rows[ContactType.RIGID_CONFORMING] == [0, 1, 3, 4, 5]
    assert rows[ContactType.ADHESIVE] == [0, 1, 2, 3, 4, 5]
    assert rows[ContactType.FREE] == []
    assert constraint_rows(ContactType.SOFT_FINGER).argmax(axis=1).tolist() == [0, 1, 2, 5]
    np.testing.assert_array_equal(
        virtual_joint_basis(ContactType.SOFT_FINGER), np.eye(6)[:, [3, 4]]
    )
    np.testing.assert_array_equal(
        virtual_joint_basis(ContactType.POINT_WITH_FRICTION), np.eye(6)[:, 3:]
    )
    for c in ContactType:  # the basis satisfies eq. 43 and keeps contact
        assert not np.any(constraint_rows(c) @ virtual_joint_basis(c))


def test_bad_phi_is_a_value_error():
    obj, tip = PAIRS["sphere/sphere"]
    with pytest.raises(ValueError, match=r"phi: expected shape \(5,\)"):
        contact_transform(obj, tip, [0.0, 0.0, 0.0])
