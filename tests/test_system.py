"""The closed system (§3.1, §3.3): eqs. 30-39 and 45-50, the baton at (a), Examples 3 and 4."""

import math

import numpy as np
import pytest

from hyperjump.models import se3
from hyperjump.models.contact import contact_equations, contact_jacobian
from hyperjump.models.contact_types import ContactType, virtual_joint_basis
from hyperjump.models.examples import (
    BATON_DEFAULT,
    BATON_SECOND,
    PI,
    baton_configuration_a,
    baton_system,
)
from hyperjump.models.surface import Ellipsoid, Sphere, Torus
from tests.systems import EQ41_J_F, example3_system, helicoid, random_closed_system

#: Central-difference step along q(t) = q + t q̇ and the tolerance it supports (relative).
FD_STEP = 1e-7
FD_RTOL = 1e-6
#: Agreement of two exact routes to one matrix (rounding only), relative to its scale.
EXACT_RTOL = 1e-12


@pytest.fixture(scope="module")
def random_system():
    rng = np.random.default_rng(2026)
    tips = [Sphere(0.02, name="s"), Ellipsoid(0.03, 0.02, 0.012, name="e"), helicoid()]
    return random_closed_system(rng, Torus(0.1, 0.03), tips)


def _body_velocity_fd(T_of, q, q_dot):
    Tp, Tm = T_of(q + FD_STEP * q_dot), T_of(q - FD_STEP * q_dot)
    return se3.gamma1(se3.inverse(T_of(q)) @ (Tp - Tm) / (2 * FD_STEP))


def test_state_layout_is_theta_phi_per_finger(random_system):
    system, q = random_system
    assert system.n_q == 3 * (6 + 5)
    assert system.theta_slice(1) == slice(11, 17)
    assert system.phi_slice(1) == slice(17, 22)
    thetas = [q[system.theta_slice(i)] for i in range(3)]
    phis = [q[system.phi_slice(i)] for i in range(3)]
    np.testing.assert_array_equal(system.join(thetas, phis), q)


def test_random_system_is_closed(random_system):
    system, q = random_system
    assert np.abs(system.closure_residual(q)).max() < 1e-13
    assert np.abs(system.closure_error(q)).max() < 1e-13


@pytest.mark.parametrize("i", [0, 1, 2])
def test_eq31_32_extended_jacobian_against_finite_differences(random_system, i):
    system, q = random_system
    rng = np.random.default_rng(i)
    q_dot = rng.normal(size=system.n_q) * 0.01
    expected = system.extended_jacobian(q, i) @ q_dot[system.finger_slice(i)]
    measured = _body_velocity_fd(lambda x: system.extended_transform(x, i), q, q_dot)
    np.testing.assert_allclose(measured, expected, atol=FD_RTOL * np.abs(expected).max())


def test_eq33_34_contact_velocity_basis(random_system):
    """J~_ei [θ̇_i; ṽ_ci] = J_ei [θ̇_i; φ̇_i] when ṽ_ci = J~_i φ̇_i (eqs. 27, 33)."""
    system, q = random_system
    rng = np.random.default_rng(1)
    for i, finger in enumerate(system.fingers):
        theta_dot, phi_dot = rng.normal(size=finger.n_joints), rng.normal(size=5)
        v_tilde = (
            contact_jacobian(system.object_surface, finger.tip, q[system.phi_slice(i)]) @ phi_dot
        )
        left = system.extended_jacobian_tilde(q, i) @ np.r_[theta_dot, v_tilde]
        right = system.extended_jacobian(q, i) @ np.r_[theta_dot, phi_dot]
        np.testing.assert_allclose(left, right, atol=EXACT_RTOL * np.abs(right).max())


def test_closure_jacobian_against_finite_differences_off_the_manifold(random_system):
    system, q = random_system
    rng = np.random.default_rng(3)
    q_off = q + rng.normal(size=system.n_q) * 0.05
    q_dot = rng.normal(size=system.n_q)
    r = system.closure_residual
    measured = (r(q_off + FD_STEP * q_dot) - r(q_off - FD_STEP * q_dot)) / (2 * FD_STEP)
    expected = system.closure_jacobian(q_off) @ q_dot
    np.testing.assert_allclose(measured, expected, atol=FD_RTOL * np.abs(expected).max())


def test_eq36_equals_the_closure_jacobian_on_the_manifold(random_system):
    system, q = random_system
    A, B = system.closure_velocity_jacobian(q), system.closure_jacobian(q)
    np.testing.assert_allclose(A, B, atol=EXACT_RTOL * np.abs(B).max())


def test_eq39_against_eq37_on_a_random_closed_three_finger_system(random_system):
    """Row block i-1 of J~_c ṽ_c - J_f θ̇ is γ2(T_ci^{-1}) (J~_e1 x_1 - J~_ei x_i) (eqs. 37-39)."""
    system, q = random_system
    rng = np.random.default_rng(4)
    J_c, J_f = system.contact_closure_matrices(q)
    assert J_c.shape == (12, 18)
    assert J_f.shape == (12, 18)
    for _ in range(3):
        theta_dot = rng.normal(size=18)
        v_c = rng.normal(size=18)
        eq38 = J_c @ v_c - J_f @ theta_dot
        x = [np.r_[theta_dot[6 * i : 6 * i + 6], v_c[6 * i : 6 * i + 6]] for i in range(3)]
        for i in (1, 2):
            T_c = system.fingers[i].chain.forward(q[system.theta_slice(i)])
            T_c = se3.inverse(T_c) @ system.object_pose(q)  # T_ci = T_FiO at closure
            eq37 = (
                system.extended_jacobian_tilde(q, 0) @ x[0]
                - system.extended_jacobian_tilde(q, i) @ x[i]
            )
            np.testing.assert_allclose(
                eq38[6 * (i - 1) : 6 * i],
                se3.gamma2(se3.inverse(T_c)) @ eq37,
                atol=EXACT_RTOL * 100 * np.abs(eq37).max(),
            )


def test_eq39_negative_control_printed_diagonal_blocks_fail(random_system):
    """correction 4: -γ2(T_cio T_ci^{-1}) as printed breaks eq. 38."""
    system, q = random_system
    J_c, _ = system.contact_closure_matrices(q)
    kin = system._finger_kinematics(q, 1)
    T_FO, T_co = np.asarray(kin[2]), np.asarray(kin[3])
    printed = -se3.gamma2(T_co @ se3.inverse(T_FO))
    assert np.abs(printed - J_c[0:6, 6:12]).max() > 0.1


@pytest.mark.slow
def test_rank_test_for_the_random_system(random_system):
    system, q = random_system
    result = system.kinematic_determination(q)
    assert (result.rank, result.n_contact_velocities, result.determined) == (18, 18, True)
    assert result.rank_closure == 12


@pytest.mark.slow
def test_compiled_closure_equals_casadi(random_system):
    system, q = random_system
    compiled = system.closure_compiled
    assert compiled.is_compiled
    rng = np.random.default_rng(5)
    for _ in range(3):
        x = q + rng.normal(size=system.n_q) * 0.1
        r, J = compiled(x)
        np.testing.assert_allclose(r, system.closure_residual(x), rtol=1e-13, atol=1e-16)
        np.testing.assert_allclose(J, system.closure_jacobian(x), rtol=1e-13, atol=1e-15)


# ---------------------------------------------------------------- the baton, §3.5


@pytest.fixture(params=[BATON_DEFAULT, BATON_SECOND], ids=["paper", "second"])
def baton(request):
    r_o, r_f, h, omega = request.param
    system = baton_system(r_o, r_f, h)
    return system, baton_configuration_a(system, r_o, r_f), (r_o, r_f, h, omega)


def test_baton_configuration_a_closes_the_chain(baton):
    """Eqs. 53-56 with θ(a) of correction 9 satisfy the Fundamental Theorem (eq. 35)."""
    system, q, (r_o, _, _, _) = baton
    assert np.abs(system.closure_residual(q)).max() < 1e-15
    T_PO = system.object_pose(q)
    np.testing.assert_allclose(T_PO[:3, :3], [[0, 0, 1], [0, 1, 0], [-1, 0, 0]], atol=1e-15)
    np.testing.assert_allclose(T_PO[:3, 3], 0, atol=1e-15)
    r_f = baton[2][1]
    points = [(-PI * r_f / 6, 0, r_o), (PI * r_f / 2, 0, -r_o), (-PI * r_f / 6, 0, -r_o)]
    for i, expected in enumerate(points):  # finger 1 under the baton, fingers 2 and 3 above
        np.testing.assert_allclose(system.contact_frame(q, i)[:3, 3], expected, atol=1e-15)


def test_baton_eq56_psi_negative_control(baton):
    """Flipping ψ_1 of eq. 56 opens the chain: the ψ values are forced by closure."""
    system, q, _ = baton
    q = q.copy()
    q[system.phi_slice(0).stop - 1] = PI / 2
    assert np.abs(system.closure_residual(q)).max() > 1e-3


def test_baton_eq58_contact_jacobians(baton):
    system, q, (r_o, r_f, _, _) = baton
    J1 = np.array(
        [
            [-1, 0, 0, 1, 0],
            [0, -1, 1, 0, 0],
            [0, 0, 0, 0, 0],
            [0, 1 / r_o, 0, 0, 0],
            [0, 0, 0, -1 / r_f, 0],
            [0, 0, 0, 0, 1],
        ]
    )
    J23 = np.array(
        [
            [-1, 0, 0, -1, 0],
            [0, -1, -1, 0, 0],
            [0, 0, 0, 0, 0],
            [0, 1 / r_o, 0, 0, 0],
            [0, 0, 0, 1 / r_f, 0],
            [0, 0, 0, 0, 1],
        ]
    )
    for i, expected in enumerate([J1, J23, J23]):
        J = contact_jacobian(system.object_surface, system.fingers[i].tip, q[system.phi_slice(i)])
        np.testing.assert_allclose(J, expected, rtol=1e-14, atol=1e-14 / r_f)


def _baton_contact_velocities(system, q, omega):
    """ṽ_i when the object turns at -ω0 about palm y and the Cartesian fingertips only translate,
    with rolling contacts: [0, 0, 0, R_Pcoi^T (-ω0 y)]."""
    w = np.array([0.0, -omega, 0.0])
    return [np.r_[np.zeros(3), system.contact_frame(q, i)[:3, :3].T @ w] for i in range(3)]


def test_baton_eq57_contact_velocities_and_eq59_phi_dot(baton):
    system, q, (_, r_f, _, omega) = baton
    v = _baton_contact_velocities(system, q, omega)
    np.testing.assert_allclose(v[0], [0, 0, 0, 0, -omega, 0], atol=1e-15)
    np.testing.assert_allclose(v[1], [0, 0, 0, 0, omega, 0], atol=1e-15)
    np.testing.assert_allclose(v[2], [0, 0, 0, 0, omega, 0], atol=1e-15)
    expected = [
        [r_f * omega, 0, 0, r_f * omega, 0],
        [-r_f * omega, 0, 0, r_f * omega, 0],
        [-r_f * omega, 0, 0, r_f * omega, 0],
    ]
    for i in range(3):
        phi_dot = contact_equations(
            system.object_surface, system.fingers[i].tip, q[system.phi_slice(i)], v[i]
        )
        np.testing.assert_allclose(phi_dot, expected[i], rtol=1e-13, atol=1e-15 * omega)


def test_baton_eq38_and_eq50_hold_with_the_joint_velocities_of_eqs66_68(baton):
    """At t = 0 of phase a->b, eqs. 66-68 and eq. 57 satisfy eq. 38 and eq. 50."""
    system, q, (r_o, r_f, _, omega) = baton
    theta_dot = np.array(
        [
            -r_o * omega,
            0,
            -omega * PI * r_f / 6,  # eq. 66 at t = 0
            r_o * omega,
            0,
            omega * PI * r_f / 2,  # eq. 67
            r_o * omega,
            0,
            -omega * PI * r_f / 6,  # eq. 68
        ]
    )
    v = _baton_contact_velocities(system, q, omega)
    J_c, J_f = system.contact_closure_matrices(q)
    np.testing.assert_allclose(J_c @ np.concatenate(v), J_f @ theta_dot, atol=1e-15 * omega)
    T_PO = system.object_pose(q)
    v_object = np.r_[np.zeros(3), T_PO[:3, :3].T @ [0, -omega, 0]]  # body velocity, object frame
    for i in range(3):
        basis = virtual_joint_basis(system.contact_types[i])
        x = np.r_[theta_dot[3 * i : 3 * i + 3], basis.T @ v[i]]
        np.testing.assert_allclose(
            system.reduced_extended_jacobian(q, i) @ x, v_object, atol=1e-15 * omega
        )


def test_baton_three_point_contacts_are_kinematically_determined(baton):
    system, q, _ = baton
    assert system.kinematic_determination(q).determined
    assert system.kinematic_determination(q).rank == 18


# ---------------------------------------------------------------- Examples 3 and 4


def test_example3_J_f_eq41():
    system, q = example3_system(PI / 6, -2 * PI / 3)
    assert np.abs(system.closure_residual(q)).max() < 1e-13
    _, J_f = system.contact_closure_matrices(q)
    np.testing.assert_allclose(J_f, EQ41_J_F, atol=1e-14)


@pytest.mark.parametrize(
    ("theta1", "theta2", "l1", "l2"),
    [(0.35, -PI / 2 - 0.35, 5.0, 2.0), (0.1, -PI / 2 - 0.1, 4.0, 1.5)],
)
def test_example3_J_f_second_parameter_sets_against_finite_differences(theta1, theta2, l1, l2):
    """J_f θ̇ is the velocity of the chain C_bf1 -> C_bp -> C_bf2 (§3.3.1), in C_bf2."""
    system, q = example3_system(theta1, theta2, l1, l2)
    _, J_f = system.contact_closure_matrices(q)
    f1, f2 = system.fingers
    theta_dot = np.random.default_rng(0).normal(size=4)

    def T(x):
        return se3.inverse(f1.chain.forward(x[:2])) @ f2.chain.forward(x[2:])

    x0 = np.r_[q[system.theta_slice(0)], q[system.theta_slice(1)]]
    np.testing.assert_allclose(
        J_f @ theta_dot, _body_velocity_fd(T, x0, theta_dot), atol=FD_RTOL * 10
    )


@pytest.mark.parametrize(("theta1", "theta2"), [(PI / 6, -2 * PI / 3), (0.35, -PI / 2 - 0.35)])
def test_example4_rank_with_and_without_contact_maintenance_rows(theta1, theta2):
    """correction 6: two soft fingers give rank 12 only with the v_z rows, 11 without."""
    system, q = example3_system(theta1, theta2, contact_type=ContactType.SOFT_FINGER)
    with_vz = system.kinematic_determination(q, maintain_contact=True)
    without = system.kinematic_determination(q, maintain_contact=False)
    assert (with_vz.rank, with_vz.determined) == (12, True)
    assert (without.rank, without.deficiency) == (11, 1)


def test_bad_system_input():
    system, q = example3_system(PI / 6, -2 * PI / 3)
    with pytest.raises(ValueError, match=r"q: expected shape \(14,\)"):
        system.closure_residual(q[:-1])
    with pytest.raises(ValueError, match="expected 2 ContactType values"):
        type(system)(system.fingers, system.object_surface, [ContactType.SOFT_FINGER])
    with pytest.raises(ValueError, match="unique names"):
        type(system)([system.fingers[0]] * 2, system.object_surface)
    assert math.isfinite(system.closure_residual(q)[0])


def test_eq45_physical_residual_is_zero_for_rolling_and_not_for_sliding(baton):
    """The baton's phase a->b rolls (eq. 59): Q~ J~ φ̇ = 0; a sliding φ̇ violates it."""
    system, q, (_, r_f, _, omega) = baton
    rolling = np.zeros(system.n_q)
    for i, phi_dot in enumerate(
        [
            [r_f * omega, 0, 0, r_f * omega, 0],
            [-r_f * omega, 0, 0, r_f * omega, 0],
            [-r_f * omega, 0, 0, r_f * omega, 0],
        ]
    ):
        rolling[system.phi_slice(i)] = phi_dot
    assert np.abs(system.physical_residual(q, rolling)).max() < 1e-15 * omega
    sliding = rolling.copy()
    sliding[system.phi_slice(0).start] += 1e-3  # u_o1 slides: v_x = -1e-3 m/s
    residual = system.physical_residual(q, sliding)
    assert np.abs(residual).max() == pytest.approx(1e-3, rel=1e-12)
    np.testing.assert_allclose(system.physical_compiled(q, sliding)[0], residual, atol=1e-18)


def test_closure_residual_has_no_root_at_a_half_turn():
    """A baton turned by π about its own axis touches the fingertips again (the cylinder is
    symmetric) but is not the same pose: the residual must not vanish there."""
    r_o, r_f, h, _ = BATON_DEFAULT
    system = baton_system(r_o, r_f, h)
    q = baton_configuration_a(system, r_o, r_f)
    T_PO = system.object_pose(q)
    near = T_PO @ se3.transform(se3.rotation_about([0, 0, 1], PI - 1e-3), np.zeros(3))
    assert np.abs(system.pose_residual(q, near)).max() == pytest.approx(2.0, abs=1e-5)
    assert np.abs(system.pose_residual(q, T_PO)).max() < 1e-15
    # exactly at the half turn the quaternion residual is 0/0 (floored to ~0): the log-map
    # error, which validity checks use, sees the whole half turn
    flipped = T_PO @ se3.transform(se3.rotation_about([0, 0, 1], PI), np.zeros(3))
    assert np.abs(se3.log(se3.inverse(flipped) @ T_PO)[3:]).max() == pytest.approx(PI)


def test_theta_and_phi_index_pick_the_layout(random_system):
    system, q = random_system
    np.testing.assert_array_equal(
        q[system.theta_index], np.concatenate([q[system.theta_slice(i)] for i in range(3)])
    )
    np.testing.assert_array_equal(
        q[system.phi_index], np.concatenate([q[system.phi_slice(i)] for i in range(3)])
    )
    assert sorted([*system.theta_index, *system.phi_index]) == list(range(system.n_q))


def test_structure_keys_follow_what_the_kernels_are_built_from():
    from hyperjump.models.examples import baton_system

    one, two = baton_system(0.01, 0.005, 0.1), baton_system(0.01, 0.005, 0.1)
    assert one.structure_key == two.structure_key  # two builds, one key (and one library)
    assert baton_system(0.013, 0.005, 0.1).structure_key != one.structure_key
    assert baton_system(0.01, 0.004, 0.1).structure_key != one.structure_key
    soft = baton_system(0.01, 0.005, 0.1, ContactType.SOFT_FINGER)
    assert soft.structure_key != one.structure_key
    np.testing.assert_array_equal(
        one.closure_compiled(np.zeros(one.n_q))[0], two.closure_compiled(np.zeros(two.n_q))[0]
    )
