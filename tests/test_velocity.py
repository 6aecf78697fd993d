"""Kinematics-based velocity control (§3.3.3): eqs. 49-50, eq. 38, and the baton phases of §3.5.

The baton phases a->b, c->d and e->f are integrated from configurations a, c and e (built from
the paper's contact coordinates and closure alone, like ``tests/paper.py``) with a
constant body twist (rotation about palm y at -ω0, the centre at the palm origin, correction
9) and the legal fingertip patches |v_f| <= π r_f/2 as terminal events. Nothing stops a
phase but the event. Both parameter sets of correction 10 run.
"""

import math

import numpy as np
import pytest

from hyperjump.models import se3
from hyperjump.models.chain import Chain
from hyperjump.models.contact import contact_kinematics, contact_transform
from hyperjump.models.contact_types import ContactType
from hyperjump.models.examples import (
    BATON_DEFAULT,
    BATON_SECOND,
    PI,
    baton_configuration_a,
    baton_finger,
    baton_system,
)
from hyperjump.models.motion import rotation_twist
from hyperjump.models.surface import Ellipsoid, Sphere, Torus
from hyperjump.models.system import Finger, GraspedSystem
from hyperjump.models.tolerances import (
    DRIFT_TOL,
    EVENT_SLACK,
    INTEGRATION_ATOL,
    PROJECTION_TOL,
    RATES_CONDITION_MAX,
)
from hyperjump.planner.control import kinematics, rates
from hyperjump.planner.control.events import Limit, Status, patch_limits
from hyperjump.planner.control.follow import integrate
from hyperjump.planner.control.kinematics import project_to_closure
from hyperjump.planner.control.rates import contact_velocity_control, object_velocity_control
from tests.systems import helicoid, random_closed_system

#: Central differences: step along q(s) = q + s d with d = q̇/|q̇|_inf (units of q: m or rad)
#: and the relative tolerance that step supports (truncation ~1e-14, rounding ~1e-9).
FD_STEP = 1e-7
FD_RTOL = 1e-6
#: The paper's closed forms against the integration (relative): contact coordinates and end
#: time, joint velocities.
COORD_RTOL = 1e-9
JOINT_RTOL = 1e-8
#: Closure residual along every phase (m or rad), as asked of the integrator without projection.
PHASE_CLOSURE_TOL = 1e-9

# ---------------------------------------------------------------- the baton's printed numbers
# A contact (u_o, u_f) as (a, b, c): u_o = (a π r_f, b π r_o), u_f = (0, c π r_f).
EQ53, EQ54, EQ55 = (-1 / 6, 1, -1 / 6), (1 / 2, 0, -1 / 2), (-1 / 6, 0, 1 / 6)
EQ69, EQ70, EQ71 = (1 / 6, 1, 1 / 6), (1 / 6, 0, -1 / 6), (-1 / 2, 0, 1 / 2)
EQ72 = (-1 / 2, 1, -1 / 2)
EQ76, EQ77, EQ78 = (1 / 2, 1, 1 / 2), (-1 / 6, 0, 1 / 6), (-1 / 6, 1, -1 / 6)
EQ79 = (1 / 2, 0, -1 / 2)
EQ83, EQ84, EQ85 = (1 / 6, 0, -1 / 6), (-1 / 2, 0, 1 / 2), (1 / 6, 1, 1 / 6)
# ψ: eq. 56 at a; correction 11: +π/2 on object side v = 0, -π/2 on side v = π r_o.
PSI_A = (-PI / 2, PI / 2, PI / 2)
PSI_C = (-PI / 2, PI / 2, -PI / 2)
PSI_E = (PI / 2, PI / 2, -PI / 2)
# Joint velocities as (s, c, k): θ̇ = [s r_o ω cos τ + ω w sin τ, 0, s r_o ω sin τ - ω w cos τ]
# with w = c π r_f + k t r_f ω: eqs. 66-68, 73-75 and 80-82 (corrections 14-15).
EQ66_68 = ((-1, 1 / 6, -1), (1, -1 / 2, 1), (1, 1 / 6, 1))
EQ73_75 = ((-1, -1 / 6, -1), (1, -1 / 6, 1), (-1, 1 / 2, -1))
EQ80_82 = ((1, -1 / 2, 1), (1, 1 / 6, 1), (-1, 1 / 6, -1))

#: Phase: (start angle of the object about palm y, start contacts, ψ, end contacts, joint
#: velocities, the finger whose fingertip-patch edge ends the phase).
PHASES = {
    "a->b": (0.0, (EQ53, EQ54, EQ55), PSI_A, (EQ69, EQ70, EQ71), EQ66_68, "f3"),
    "c->d": (-PI / 3, (EQ69, EQ70, EQ72), PSI_C, (EQ76, EQ77, EQ78), EQ73_75, "f1"),
    "e->f": (-2 * PI / 3, (EQ79, EQ77, EQ78), PSI_E, (EQ83, EQ84, EQ85), EQ80_82, "f2"),
}


def _phi(contact, psi, r_o, r_f):
    a, b, c = contact
    return np.array([a * PI * r_f, b * PI * r_o, 0.0, c * PI * r_f, psi])


def baton_configuration(system, q_a, angle, contacts, psis, r_o, r_f):
    """q with the object turned by ``angle`` about palm y from (a), the given contacts and ψ,
    θ from closure (the Cartesian fingertips cannot rotate: the chain closes only if the
    contact coordinates are right)."""
    T_PO = se3.transform(se3.rotation_about([0, 1, 0], angle), np.zeros(3)) @ system.object_pose(
        q_a
    )
    thetas, phis = [], []
    for i, (contact, psi) in enumerate(zip(contacts, psis, strict=True)):
        phi = _phi(contact, psi, r_o, r_f)
        finger = system.fingers[i]
        T_PF = T_PO @ se3.inverse(contact_transform(system.object_surface, finger.tip, phi))
        np.testing.assert_allclose(T_PF[:3, :3], finger.chain.end[:3, :3], atol=1e-14)
        thetas.append(T_PF[:3, 3])
        phis.append(phi)
    return system.join(thetas, phis)


def expected_theta_dot(table, t, offset, r_o, r_f, omega):
    tau = omega * t + offset  # correction 14: ω0 t + π/3, not ω0 (t + π/3)
    rows = []
    for s, c, k in table:
        w = c * PI * r_f + k * t * r_f * omega
        rows += [
            s * r_o * omega * math.cos(tau) + omega * w * math.sin(tau),
            0.0,
            s * r_o * omega * math.sin(tau) - omega * w * math.cos(tau),
        ]
    return np.array(rows)


def eqs_60_62(t, r_o, r_f, omega):
    """Contact coordinates (u_o, u_f) per finger along a->b (eqs. 60-62)."""
    d = t * r_f * omega
    return [
        ((-PI * r_f / 6 + d, r_o * PI), (0.0, -PI * r_f / 6 + d)),
        ((PI * r_f / 2 - d, 0.0), (0.0, -PI * r_f / 2 + d)),
        ((-PI * r_f / 6 - d, 0.0), (0.0, PI * r_f / 6 + d)),
    ]


class Baton:
    def __init__(self, params):
        self.r_o, self.r_f, self.h, self.omega = params
        self.system = baton_system(self.r_o, self.r_f, self.h)
        self.q_a = baton_configuration_a(self.system, self.r_o, self.r_f)
        self.twist = rotation_twist(self.system.object_pose(self.q_a), [0, 1, 0], -self.omega)
        r_f = self.r_f
        tips = {f.name: (f.tip.u_range, (-PI * r_f / 2, PI * r_f / 2)) for f in self.system.fingers}
        obj = ((-self.h / 2, self.h / 2), (-math.inf, math.inf))  # v is periodic on the baton
        self.limits = patch_limits(self.system, tips, obj)

    def configuration(self, angle, contacts, psis):
        return baton_configuration(self.system, self.q_a, angle, contacts, psis, self.r_o, self.r_f)

    @property
    def duration(self):
        return PI / (3 * self.omega)


@pytest.fixture(scope="module", params=[BATON_DEFAULT, BATON_SECOND], ids=["paper", "second"])
def baton(request):
    return Baton(request.param)


#: Sample fractions of the phase duration for the intermediate checks.
FRACTIONS = (0.0, 0.13, 0.37, 0.5, 0.71, 0.94)


@pytest.fixture(scope="module")
def phases(baton):
    runs = {}
    for name, (angle, start, psis, _, _, _) in PHASES.items():
        q0 = baton.configuration(angle, start, psis)
        times = [f * baton.duration for f in FRACTIONS]
        runs[name] = (
            q0,
            integrate(
                baton.system, q0, baton.twist, 10 * baton.duration, baton.limits, samples=times
            ),
        )
    return runs


# ---------------------------------------------------------------- the phases


@pytest.mark.parametrize("phase", list(PHASES))
def test_phase_ends_by_the_patch_event_at_rotation_pi_3(baton, phases, phase):
    """Only the patch event stops the motion: at t = π/(3ω0), rotation π/3, on the fingertip
    patch edge of the finger that jumps next (3, 1, 2: correction 9)."""
    _, traj = phases[phase]
    finger = PHASES[phase][5]
    assert traj.status is Status.LIMIT
    assert traj.event == f"fingertip_patch:{finger}"
    assert traj.t_end == pytest.approx(baton.duration, rel=COORD_RTOL)
    assert traj.rotation_angle[-1] == pytest.approx(PI / 3, rel=COORD_RTOL)
    i = int(finger[1]) - 1
    assert traj.q_end[baton.system.phi_slice(i)][3] == pytest.approx(
        PI * baton.r_f / 2, rel=COORD_RTOL
    )


@pytest.mark.parametrize("phase", list(PHASES))
def test_phase_end_contacts_are_the_printed_ones(baton, phases, phase):
    """End of a->b: eqs. 69-71; c->d: eqs. 76-78; e->f: eqs. 83-85 (ψ unchanged, eq. 59)."""
    _, traj = phases[phase]
    _, _, psis, end, _, _ = PHASES[phase]
    for i in range(3):
        np.testing.assert_allclose(
            traj.q_end[baton.system.phi_slice(i)],
            _phi(end[i], psis[i], baton.r_o, baton.r_f),
            rtol=COORD_RTOL,
            atol=COORD_RTOL * PI * baton.r_f,
        )


@pytest.mark.parametrize("phase", list(PHASES))
def test_phase_end_is_the_closed_configuration_of_the_printed_contacts(baton, phases, phase):
    """The joints at the end agree with b, d, f built from the printed contacts by closure."""
    _, traj = phases[phase]
    angle, _, psis, end, _, _ = PHASES[phase]
    q_end = baton.configuration(angle - PI / 3, end, psis)
    np.testing.assert_allclose(traj.q_end, q_end, rtol=COORD_RTOL, atol=COORD_RTOL * baton.r_o)


def test_a_to_b_contacts_follow_eqs_60_62(baton, phases):
    _, traj = phases["a->b"]
    np.testing.assert_allclose(traj.t[:-1], np.array(FRACTIONS) * baton.duration)
    for t, q in zip(traj.t, traj.q, strict=True):
        for i, (u_o, u_f) in enumerate(eqs_60_62(t, baton.r_o, baton.r_f, baton.omega)):
            np.testing.assert_allclose(
                q[baton.system.phi_slice(i)],
                np.r_[u_o, u_f, PSI_A[i]],
                rtol=COORD_RTOL,
                atol=COORD_RTOL * PI * baton.r_f,
            )


@pytest.mark.parametrize("phase", ["c->d", "e->f"])
def test_later_phase_contacts_move_linearly(baton, phases, phase):
    """Eq. 59's rates are constant: the contacts move linearly from start to end (derived)."""
    q0, traj = phases[phase]
    q1 = traj.q_end
    for t, q in zip(traj.t, traj.q, strict=True):
        expected = q0 + (q1 - q0) * t / baton.duration
        for i in range(3):
            s = baton.system.phi_slice(i)
            np.testing.assert_allclose(
                q[s], expected[s], rtol=COORD_RTOL, atol=COORD_RTOL * PI * baton.r_f
            )


@pytest.mark.parametrize("phase", list(PHASES))
def test_joint_velocities_follow_the_printed_equations(baton, phases, phase):
    """Eqs. 66-68, 73-75, 80-82 (corrected argument ω0 t + kπ/3, corrections 14-15)."""
    _, traj = phases[phase]
    offset = -PHASES[phase][0]
    table = PHASES[phase][4]
    for t, theta_dot in zip(traj.t, traj.theta_dot, strict=True):
        expected = expected_theta_dot(table, t, offset, baton.r_o, baton.r_f, baton.omega)
        np.testing.assert_allclose(
            theta_dot, expected, rtol=JOINT_RTOL, atol=JOINT_RTOL * baton.r_o * baton.omega
        )


def test_printed_argument_of_eqs_73_75_is_wrong_for_omega_not_1():
    """correction 14, negative control: ω0 (t + π/3) as printed fails when ω0 = 2.3."""
    b = Baton(BATON_SECOND)
    angle, start, psis, _, _, _ = PHASES["c->d"]
    t = 0.5 * b.duration
    traj = integrate(b.system, b.configuration(angle, start, psis), b.twist, t)
    printed_offset = b.omega * PI / 3  # ω0 (t + π/3) = ω0 t + ω0 π/3
    printed = expected_theta_dot(EQ73_75, t, printed_offset, b.r_o, b.r_f, b.omega)
    corrected = expected_theta_dot(EQ73_75, t, PI / 3, b.r_o, b.r_f, b.omega)
    scale = b.r_o * b.omega
    assert np.abs(traj.theta_dot[-1] - corrected).max() < JOINT_RTOL * scale
    assert np.abs(traj.theta_dot[-1] - printed).max() > 0.1 * scale


@pytest.mark.parametrize("phase", list(PHASES))
def test_object_turns_about_palm_y_with_its_centre_fixed(baton, phases, phase):
    q0, traj = phases[phase]
    T0 = baton.system.object_pose(q0)
    for t, T in zip(traj.t, traj.T_PO, strict=True):
        R = se3.rotation_about([0, 1, 0], -baton.omega * t)
        np.testing.assert_allclose(T[:3, :3], R @ T0[:3, :3], atol=COORD_RTOL)
        np.testing.assert_allclose(T[:3, 3], 0, atol=COORD_RTOL * baton.r_o)


@pytest.mark.parametrize("phase", list(PHASES))
def test_closure_residual_stays_below_tolerance_without_projection(phases, phase):
    _, traj = phases[phase]
    assert traj.closure_before.max() < PHASE_CLOSURE_TOL
    assert not traj.projected
    assert traj.max_twist_residual < 1e-12


def test_phase_on_the_solver_steps_reports_steps_and_residuals(baton):
    traj = integrate(baton.system, baton.q_a, baton.twist, 10 * baton.duration, baton.limits)
    assert traj.status is Status.LIMIT
    assert traj.n_steps == traj.t.size - 1 >= 1
    assert traj.nfev > traj.n_steps
    assert traj.closure_before.max() < PHASE_CLOSURE_TOL


# ---------------------------------------------------------------- eqs. 49-50 at configuration a


def test_object_velocity_control_at_a_gives_eq57_and_eq59(baton):
    r_f, w = baton.r_f, baton.omega
    result = object_velocity_control(baton.system, baton.q_a, baton.twist)
    assert result.ranks == (6, 6, 6)
    assert result.columns == (6, 6, 6)
    assert result.full_rank
    assert result.achievable
    assert result.least_squares == (False, False, False)
    assert result.residual < 1e-15 * w
    expected_v = [[0, 0, 0, 0, -w, 0], [0, 0, 0, 0, w, 0], [0, 0, 0, 0, w, 0]]  # eq. 57
    np.testing.assert_allclose(result.contact_velocities, expected_v, atol=1e-14 * w)
    expected_phi = [  # eq. 59
        [r_f * w, 0, 0, r_f * w, 0],
        [-r_f * w, 0, 0, r_f * w, 0],
        [-r_f * w, 0, 0, r_f * w, 0],
    ]
    np.testing.assert_allclose(result.phi_dot, expected_phi, rtol=1e-12, atol=1e-14 * w)
    np.testing.assert_allclose(  # eqs. 66-68 at t = 0
        result.theta_dot,
        expected_theta_dot(EQ66_68, 0.0, 0.0, baton.r_o, r_f, w),
        rtol=1e-12,
        atol=1e-12 * baton.r_o * w,
    )
    np.testing.assert_allclose(  # ṽ_cr are ṽ's ω components (point contacts, correction 16)
        np.array(result.virtual_joint_rates), np.array(expected_v)[:, 3:], atol=1e-14 * w
    )


# ---------------------------------------------------------------- eq. 38


def test_contact_velocity_round_trip_gives_eqs_66_68(baton):
    """ṽ_c of eq. 57 with the object's twist choosing the redundant rates gives eqs. 66-68."""
    w = baton.omega
    v57 = np.array([[0, 0, 0, 0, -w, 0], [0, 0, 0, 0, w, 0], [0, 0, 0, 0, w, 0]], dtype=float)
    result = contact_velocity_control(baton.system, baton.q_a, v57, v_object=baton.twist)
    expected = expected_theta_dot(EQ66_68, 0.0, 0.0, baton.r_o, baton.r_f, w)
    assert result.rank == 6  # J_f is 12 x 9: three directions move all fingertips together
    assert result.redundancy == 3
    assert result.achievable
    assert result.physical_residual == 0
    np.testing.assert_allclose(result.theta_dot, expected, rtol=1e-12, atol=1e-12 * baton.r_o * w)
    np.testing.assert_allclose(result.v_object, baton.twist, atol=1e-14 * w)
    np.testing.assert_allclose(  # eq. 59 once more, through the contact equations
        result.phi_dot,
        object_velocity_control(baton.system, baton.q_a, baton.twist).phi_dot,
        atol=1e-14 * w,
    )


def test_contact_velocity_minimum_norm_differs_by_a_common_translation(baton):
    """Eq. 38 alone fixes θ̇ only up to J_f's null space: the minimum-norm θ̇ equals eqs. 66-68
    minus one translation shared by the three fingertips, and the object then translates."""
    w = baton.omega
    v57 = np.array([[0, 0, 0, 0, -w, 0], [0, 0, 0, 0, w, 0], [0, 0, 0, 0, w, 0]], dtype=float)
    result = contact_velocity_control(baton.system, baton.q_a, v57)
    assert result.achievable
    expected = expected_theta_dot(EQ66_68, 0.0, 0.0, baton.r_o, baton.r_f, w)
    shift = (result.theta_dot - expected).reshape(3, 3)
    np.testing.assert_allclose(shift, np.tile(shift[0], (3, 1)), atol=1e-14 * baton.r_o * w)
    np.testing.assert_allclose(shift[0], -expected.reshape(3, 3).mean(axis=0), atol=1e-14 * w)
    np.testing.assert_allclose(result.v_object[3:], baton.twist[3:], atol=1e-14 * w)
    T_PO = baton.system.object_pose(baton.q_a)
    np.testing.assert_allclose(result.v_object[:3], T_PO[:3, :3].T @ shift[0], atol=1e-14 * w)


# ---------------------------------------------------------------- rank-deficient fingers


def _pinv_residual(J, v):
    """Distance from v to the column space of J, by an independent route (SVD projector)."""
    U, s, _ = np.linalg.svd(J)
    r = int(np.sum(s > 1e-9 * s[0]))
    return v - U[:, :r] @ (U[:, :r].T @ v)


def test_soft_fingers_cannot_spin_the_baton_about_the_contact_normals(baton):
    """With soft contacts (no spin about the normal, eq. 43) and fingertips that only
    translate, rank(J~_eri) = 5. At a every contact normal is along palm ±z: a rotation about
    palm z would spin each contact about its normal, which nothing can produce. The task's
    rotation about palm y spins no contact and stays achievable (least squares, exact)."""
    system = baton_system(baton.r_o, baton.r_f, baton.h, ContactType.SOFT_FINGER)
    q = baton_configuration_a(system, baton.r_o, baton.r_f)
    T_PO = system.object_pose(q)
    spin = rotation_twist(T_PO, [0, 0, 1], baton.omega)
    result = object_velocity_control(system, q, spin)
    assert result.ranks == (5, 5, 5)
    assert result.least_squares == (True, True, True)
    assert not result.achievable
    J_er = [system.reduced_extended_jacobian(q, i) for i in range(3)]
    for i in range(3):
        np.testing.assert_allclose(
            result.residuals[i], -_pinv_residual(J_er[i], spin), atol=1e-12 * baton.omega
        )
        x = np.r_[result.theta_dot[3 * i : 3 * i + 3], result.virtual_joint_rates[i]]
        np.testing.assert_allclose(x, np.linalg.pinv(J_er[i]) @ spin, atol=1e-12 * baton.omega)
    assert result.residual > 0.1 * baton.omega
    task = object_velocity_control(system, q, baton.twist)
    assert task.ranks == (5, 5, 5)
    assert task.achievable
    assert task.residual < 1e-14 * baton.omega
    traj = integrate(system, q, spin, 1.0)
    assert traj.status is Status.NOT_ACHIEVABLE
    assert traj.t.size == 1


def test_a_finger_without_its_y_joint_cannot_follow_a_translation_along_palm_y(baton):
    """Finger 2 with joints along palm x and z only: J~_er2 is 6 x 5 of rank 5. The baton
    task (no y motion) is still achievable; translating the object along palm y is not."""
    r_o, r_f = baton.r_o, baton.r_f
    full = baton_finger(1, r_f)
    joints = [j for j in full.chain.joints if not j.name.endswith("_y")]
    planar = Finger("f2", Chain(joints, end=full.chain.end), full.tip)
    fingers = [baton_finger(0, r_f), planar, baton_finger(2, r_f)]
    system = GraspedSystem(fingers, baton.system.object_surface)
    q_full = baton.q_a
    theta = [q_full[baton.system.theta_slice(i)] for i in range(3)]
    theta[1] = theta[1][[0, 2]]
    q = system.join(theta, [q_full[baton.system.phi_slice(i)] for i in range(3)])
    assert np.abs(system.closure_residual(q)).max() < 1e-15
    task = object_velocity_control(system, q, baton.twist)
    assert task.ranks == (6, 5, 6)
    assert task.least_squares == (False, True, False)
    assert task.achievable
    np.testing.assert_allclose(
        task.theta_dot[[0, 1, 2, 3, 4, 5, 6, 7]],
        np.delete(expected_theta_dot(EQ66_68, 0, 0, r_o, r_f, baton.omega), 4),
        atol=1e-12 * r_o * baton.omega,
    )
    T_PO = system.object_pose(q)
    lift = np.r_[T_PO[:3, :3].T @ [0, 0.01, 0], 0, 0, 0]  # 1 cm/s along palm y
    result = object_velocity_control(system, q, lift)
    assert not result.achievable
    assert result.residual > 1e-3 * 0.01
    np.testing.assert_allclose(result.residuals[[0, 2]], 0, atol=1e-16)


# ---------------------------------------------------------------- the integrator's two routes


def _routes(system, q, v):
    """Object-velocity control at q by the one-call kernel's route (``integrator_rates``) and by
    the SVD route (``object_velocity_control``)."""
    certified = rates.integrator_rates(kinematics.velocity_kinematics(system), q, v)
    return certified, object_velocity_control(system, q, v)


@pytest.mark.parametrize("phase", list(PHASES))
def test_the_one_call_route_is_the_svd_route_on_the_baton(baton, phase):
    """J~_eri square (6 x 6): the kernel's QR solution is the unique one, as gelsd's."""
    angle, start, psis, _, _, _ = PHASES[phase]
    q = baton.configuration(angle, start, psis)
    certified, exact = _routes(baton.system, q, baton.twist)
    assert isinstance(certified, rates.CertifiedRates)
    assert exact.ranks == (6, 6, 6)
    assert exact.columns == (6, 6, 6)
    scale = np.abs(exact.q_dot).max()
    np.testing.assert_allclose(certified.q_dot, exact.q_dot, rtol=0, atol=1e-13 * scale)
    np.testing.assert_array_equal(certified.theta_dot, certified.q_dot[baton.system.theta_index])
    assert certified.residual <= 1e-14 * baton.omega < certified.tolerance
    assert certified.full_rank
    assert certified.achievable


@pytest.mark.slow
def test_the_one_call_route_is_the_minimum_norm_solution_for_wide_jacobians(random_system):
    """6R fingers: J~_eri is 6 x 9; the kernel's Q R^-T v is the minimum-norm solution."""
    system, q = random_system
    rng = np.random.default_rng(8)
    for _ in range(5):
        v = rng.normal(size=6) * np.r_[0.05, 0.05, 0.05, 0.5, 0.5, 0.5]
        certified, exact = _routes(system, q, v)
        assert isinstance(certified, rates.CertifiedRates)
        scale = np.abs(exact.q_dot).max()
        np.testing.assert_allclose(certified.q_dot, exact.q_dot, rtol=0, atol=1e-13 * scale)
        assert certified.residual <= 1e-13 * np.abs(v).max()


def test_the_svd_route_decides_where_a_jacobian_is_not_rank_6(baton):
    """Soft contacts that only translate: rank(J~_eri) = 5, the condition bound is huge or NaN
    and the SVD route answers (ranks, least squares), as object_velocity_control does. A finger
    with 5 columns (no y joint) never takes the kernel's route."""
    system = baton_system(baton.r_o, baton.r_f, baton.h, ContactType.SOFT_FINGER)
    q = baton_configuration_a(system, baton.r_o, baton.r_f)
    _, _, bounds = kinematics.velocity_kinematics(system).rates(q, baton.twist)
    assert not np.any(bounds <= RATES_CONDITION_MAX)
    routed, exact = _routes(system, q, baton.twist)
    assert isinstance(routed, rates.ObjectVelocityResult)
    assert routed.ranks == exact.ranks == (5, 5, 5)
    np.testing.assert_array_equal(routed.q_dot, exact.q_dot)
    full = baton_finger(1, baton.r_f)
    joints = [j for j in full.chain.joints if not j.name.endswith("_y")]
    planar = Finger("f2", Chain(joints, end=full.chain.end), full.tip)
    narrow = GraspedSystem([baton_finger(0, baton.r_f), planar], baton.system.object_surface)
    x = narrow.join(
        [baton.q_a[baton.system.theta_slice(0)], baton.q_a[baton.system.theta_slice(1)][[0, 2]]],
        [baton.q_a[baton.system.phi_slice(i)] for i in range(2)],
    )
    _, _, bounds = kinematics.velocity_kinematics(narrow).rates(x, baton.twist)
    assert bounds[0] <= RATES_CONDITION_MAX
    assert bounds[1] == math.inf
    assert isinstance(_routes(narrow, x, baton.twist)[0], rates.ObjectVelocityResult)


# ---------------------------------------------------------------- finite differences


def _fd_velocity(T_of, q, q_dot):
    """Body velocity γ1(T^{-1} dT/dt) along q̇ by central differences, step FD_STEP along
    q̇/|q̇|_inf."""
    scale = np.abs(q_dot).max()
    d = q_dot / scale
    dT = (T_of(q + FD_STEP * d) - T_of(q - FD_STEP * d)) / (2 * FD_STEP)
    return se3.gamma1(se3.inverse(T_of(q)) @ dT) * scale


def _fd_closure_rate(system, q, q_dot):
    scale = np.abs(q_dot).max()
    d = q_dot / scale
    r = system.closure_residual
    return (r(q + FD_STEP * d) - r(q - FD_STEP * d)) / (2 * FD_STEP) * scale


def _fd_contact_velocity(system, q, q_dot, i):
    """ṽ_i = γ2(T_co) γ1(T_FO^{-1} dT_FO/dt) along φ̇_i (eqs. 25, 29)."""
    tip, s = system.fingers[i].tip, system.phi_slice(i)
    _, T_co, _ = contact_kinematics(system.object_surface, tip, q[s])
    v = _fd_velocity(lambda p: contact_transform(system.object_surface, tip, p), q[s], q_dot[s])
    return se3.gamma2(T_co) @ v


@pytest.fixture(scope="module")
def random_system():
    rng = np.random.default_rng(2026)
    tips = [Sphere(0.02, name="s"), Ellipsoid(0.03, 0.02, 0.012, name="e"), helicoid()]
    return random_closed_system(rng, Torus(0.1, 0.03), tips)


def _check_object_velocity_by_fd(system, q, v):
    result = object_velocity_control(system, q, v)
    assert result.achievable
    scale = np.abs(v).max()
    for i in range(system.m):
        measured = _fd_velocity(lambda x, i=i: system.extended_transform(x, i), q, result.q_dot)
        np.testing.assert_allclose(measured, v, atol=FD_RTOL * scale)
        np.testing.assert_allclose(
            _fd_contact_velocity(system, q, result.q_dot, i),
            result.contact_velocities[i],
            atol=FD_RTOL * np.abs(result.contact_velocities).max(),
        )
    np.testing.assert_allclose(_fd_closure_rate(system, q, result.q_dot), 0, atol=FD_RTOL * scale)
    return result


def test_object_velocity_q_dot_against_finite_differences_random_system(random_system):
    """6R fingers: J~_eri is 6 x 9 (least squares, minimum norm), rank 6, every twist works."""
    system, q = random_system
    rng = np.random.default_rng(7)
    v = rng.normal(size=6) * np.r_[0.05, 0.05, 0.05, 0.5, 0.5, 0.5]
    result = _check_object_velocity_by_fd(system, q, v)
    assert result.ranks == (6, 6, 6)
    assert result.columns == (9, 9, 9)
    assert result.least_squares == (True, True, True)
    J = system.reduced_extended_jacobian(q, 1)
    x = np.r_[result.theta_dot[6:12], result.virtual_joint_rates[1]]
    np.testing.assert_allclose(x, np.linalg.pinv(J) @ v, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("phase", list(PHASES))
def test_object_velocity_q_dot_against_finite_differences_baton(baton, phase):
    angle, start, psis, _, _, _ = PHASES[phase]
    q = baton.configuration(angle, start, psis)
    _check_object_velocity_by_fd(baton.system, q, baton.twist)


@pytest.mark.slow
def test_contact_velocity_q_dot_against_finite_differences_random_system(random_system):
    system, q = random_system
    rng = np.random.default_rng(8)
    v_c = np.zeros((3, 6))
    v_c[:, 3:] = rng.normal(size=(3, 3)) * 0.5  # point contacts roll and spin (correction 16)
    result = contact_velocity_control(system, q, v_c)
    assert result.rank == 12
    assert result.achievable
    assert result.residual < 1e-12
    for i in range(3):
        np.testing.assert_allclose(
            _fd_contact_velocity(system, q, result.q_dot, i), v_c[i], atol=FD_RTOL * 0.5 * 3
        )
    np.testing.assert_allclose(_fd_closure_rate(system, q, result.q_dot), 0, atol=FD_RTOL)
    for i in range(3):  # the object velocity of eq. 34, seen through every finger
        measured = _fd_velocity(lambda x, i=i: system.extended_transform(x, i), q, result.q_dot)
        np.testing.assert_allclose(
            measured, result.v_object, atol=FD_RTOL * np.abs(result.v_object).max()
        )


# ---------------------------------------------------------------- goals, drift, bad input


def test_goal_angle_and_time_end_the_motion(baton):
    traj = integrate(baton.system, baton.q_a, baton.twist, 1.0, goal_angle=PI / 6)
    assert traj.status is Status.GOAL_ANGLE
    assert traj.limit is None
    assert traj.t_end == pytest.approx(PI / (6 * baton.omega), rel=COORD_RTOL)
    short = 0.25 * baton.duration
    traj = integrate(baton.system, baton.q_a, baton.twist, short, baton.limits, samples=5)
    assert traj.status is Status.TIME
    assert traj.event is None
    assert traj.t.size == 5
    assert traj.t_end == short


@pytest.mark.slow
def test_a_time_varying_twist(baton):
    """twist(t, q): the rate doubles halfway; the rotation angle integrates it."""
    T0 = baton.system.object_pose(baton.q_a)

    def twist(t, q):
        rate = baton.omega if t < 0.5 * baton.duration else 2 * baton.omega
        return rotation_twist(T0, [0, 1, 0], -rate)

    traj = integrate(baton.system, baton.q_a, twist, 10.0, baton.limits)
    assert traj.status is Status.LIMIT
    assert traj.t_end == pytest.approx(0.75 * baton.duration, rel=1e-6)


def test_drift_is_projected_back_and_reported(baton):
    """Loose ODE tolerances let the closure drift; the samples are projected (Gauss-Newton,
    minimum-norm steps) and the residual reported before and after."""
    traj = integrate(
        baton.system, baton.q_a, baton.twist, 10.0, baton.limits, samples=7, rtol=1e-3, atol=1e-4
    )
    drifted = traj.closure_before > DRIFT_TOL
    assert drifted.sum() >= 3
    assert traj.projected
    assert traj.closure_after[drifted].max() < PROJECTION_TOL
    assert traj.closure_after.max() <= DRIFT_TOL
    np.testing.assert_array_equal(traj.closure_after[~drifted], traj.closure_before[~drifted])
    again = integrate(baton.system, baton.q_a, baton.twist, 10.0, baton.limits, project="never")
    assert not again.projected
    np.testing.assert_array_equal(again.closure_after, again.closure_before)


def test_project_to_closure(baton):
    rng = np.random.default_rng(11)
    q = baton.q_a + rng.normal(size=baton.system.n_q) * 1e-5
    assert np.abs(baton.system.closure_residual(q)).max() > 1e-7
    projected, residual, iterations = project_to_closure(baton.system, q)
    assert residual < 1e-12
    assert 1 <= iterations < 10
    assert np.abs(projected - q).max() < 1e-4


def test_limit_crossed_at_the_start(baton):
    crossed = Limit("always_out", lambda q: -1.0)
    traj = integrate(baton.system, baton.q_a, baton.twist, 1.0, [crossed])
    assert traj.status is Status.LIMIT_AT_START
    assert traj.limit is crossed
    assert traj.event == "always_out"
    assert traj.event_limit is None  # an ad-hoc limit has no LimitId


def test_a_custom_signed_limit_stops_the_motion(baton):
    """A caller's limit: joint θ_1x may not go below its start value - 1 mm (θ̇_1x < 0). The
    event fires where the margin reaches -EVENT_SLACK."""
    k = baton.system.theta_slice(0).start
    x0 = baton.q_a[k]
    limit = Limit("theta_1x", lambda q: q[k] - (x0 - 1e-3))
    traj = integrate(baton.system, baton.q_a, baton.twist, 10.0, [limit, *baton.limits])
    assert traj.status is Status.LIMIT
    assert traj.limit is limit
    assert traj.event == "theta_1x"
    expected = x0 - 1e-3 - EVENT_SLACK
    assert traj.q_end[k] == pytest.approx(expected, abs=10 * INTEGRATION_ATOL)


def test_bad_input(baton):
    with pytest.raises(ValueError, match=r"v_object: expected shape \(6,\)"):
        object_velocity_control(baton.system, baton.q_a, np.zeros(5))
    with pytest.raises(ValueError, match=r"q: expected shape \(24,\)"):
        object_velocity_control(baton.system, baton.q_a[:-1], np.zeros(6))
    with pytest.raises(ValueError, match="t_max"):
        integrate(baton.system, baton.q_a, baton.twist, -1.0)
    with pytest.raises(ValueError, match="project"):
        integrate(baton.system, baton.q_a, baton.twist, 1.0, project="sometimes")
    with pytest.raises(ValueError, match="v_contacts"):
        contact_velocity_control(baton.system, baton.q_a, np.zeros(17))
    with pytest.raises(ValueError, match="unit vector"):
        rotation_twist(np.eye(4), [0, 2, 0], 1.0)
