"""CasADi smoothing of one velocity segment (``planner.timing.smooth``) on the baton of §3.5.

The exact phase a→b is built from the paper alone: at local time t the object has turned by
-ω0 t about palm y, the contact coordinates are eqs. 60-62 with ψ constant (eq. 56), and θ
follows from closure (``configuration_from_paper`` of ``tests/paper.py``); the
joint velocities are eqs. 66-68 (with ω0 t as the angle). The phase lasts π/(3 ω0).
"""

import numpy as np
import pytest

from hyperjump.models import se3
from hyperjump.models.examples import (
    BATON_DEFAULT,
    BATON_SECOND,
    PI,
    baton_configuration_a,
    baton_system,
)
from hyperjump.planner.timing.smooth import (
    EndMode,
    SegmentLimits,
    SmoothStatus,
    acceleration_cost,
    hermite,
    smoother_for,
)
from tests.paper import configuration_b, configuration_from_paper

#: Nodes of the smoothed segments in these tests.
N_NODES = 20


def exact_configuration(system, q_a, r_o, r_f, w0, t):
    """q(t) on the constant-rate phase a→b: eqs. 60-62, ψ of eq. 56, θ from closure."""
    s = t * r_f * w0
    contacts = [
        ((-PI * r_f / 6 + s, r_o * PI), (0, -PI * r_f / 6 + s)),  # eq. 60
        ((PI * r_f / 2 - s, 0), (0, -PI * r_f / 2 + s)),  # eq. 61
        ((-PI * r_f / 6 - s, 0), (0, PI * r_f / 6 + s)),  # eq. 62
    ]
    return configuration_from_paper(system, q_a, -w0 * t, contacts, (-PI / 2, PI / 2, PI / 2))


def exact_theta_dot(r_o, r_f, w0, t):
    """θ̇(t) of eqs. 66-68, in the order of θ in q (fingers 1-3, joints x, y, z)."""
    c, s = np.cos(w0 * t), np.sin(w0 * t)
    a1, a2, a3 = (
        PI * r_f / 6 - t * r_f * w0,
        -PI * r_f / 2 + t * r_f * w0,
        PI * r_f / 6 + t * r_f * w0,
    )
    return np.array(
        [
            -r_o * w0 * c + w0 * a1 * s, 0, -r_o * w0 * s - w0 * a1 * c,  # eq. 66
            r_o * w0 * c + w0 * a2 * s, 0, r_o * w0 * s - w0 * a2 * c,  # eq. 67
            r_o * w0 * c + w0 * a3 * s, 0, r_o * w0 * s - w0 * a3 * c,  # eq. 68
        ]
    )  # fmt: skip


def exact_phi_dot(system, r_o, r_f, w0):
    """φ̇ of eq. 59 for every finger, as a (n_q,) vector with zeros at the θ entries."""
    qdot = np.zeros(system.n_q)
    v = r_f * w0
    for i, phi_dot in enumerate([(v, 0, 0, v, 0), (-v, 0, 0, v, 0), (-v, 0, 0, v, 0)]):
        qdot[system.phi_slice(i)] = phi_dot
    return qdot


class Phase:
    """The baton and its exact phase a→b sampled at ``N_NODES`` times."""

    def __init__(self, params):
        self.r_o, self.r_f, self.h, self.w0 = params
        self.system = baton_system(self.r_o, self.r_f, self.h)
        self.q_a = baton_configuration_a(self.system, self.r_o, self.r_f)
        self.q_b = configuration_b(self.system, self.q_a, self.r_o, self.r_f)
        self.T = PI / (3 * self.w0)
        self.times = np.linspace(0.0, self.T, N_NODES)
        self.q = np.array([self.at(t) for t in self.times])
        self.theta_index = np.r_[0:3, 8:11, 16:19]
        qdot = np.tile(exact_phi_dot(self.system, self.r_o, self.r_f, self.w0), (N_NODES, 1))
        qdot[:, self.theta_index] = [self.theta_dot(t) for t in self.times]
        self.qdot = qdot
        half = PI * self.r_f / 2
        # the legal half-cylinders of the fingertips (correction 9): |v| <= π r_f / 2
        self.limits = SegmentLimits(
            fingertip_patches={
                f.name: ((-self.r_f, self.r_f), (-half, half)) for f in self.system.fingers
            }
        )

    def at(self, t):
        return exact_configuration(self.system, self.q_a, self.r_o, self.r_f, self.w0, t)

    def theta_dot(self, t):
        return exact_theta_dot(self.r_o, self.r_f, self.w0, t)

    def object_motion(self, t):
        """(T_PO, body twist [v; ω]) of the constant-rate rotation -ω0 about palm y."""
        T_Pa = self.system.object_pose(self.q_a)
        T = se3.transform(se3.rotation_about([0, 1, 0], -self.w0 * t), np.zeros(3)) @ T_Pa
        W = se3.hodge(np.array([0.0, -self.w0, 0.0]))  # spatial angular velocity, palm frame
        T_dot = np.zeros((4, 4))
        T_dot[:3, :3], T_dot[:3, 3] = W @ T[:3, :3], W @ T[:3, 3]
        return T, se3.gamma1(se3.inverse(T) @ T_dot)


@pytest.fixture(scope="module", params=[BATON_DEFAULT, BATON_SECOND], ids=["paper", "second"])
def phase(request):
    return Phase(request.param)


def test_the_exact_phase_closes_and_matches_eqs_66_to_68(phase):
    """The reference itself: closure along eqs. 60-62 and θ̇ of eqs. 66-68 against central
    differences of θ(t) (step 1e-6 s, tolerance 1e-9 m/s)."""
    assert np.abs(phase.q[-1] - phase.q_b).max() < 1e-15
    for t in (0.1 * phase.T, 0.6 * phase.T):
        assert np.abs(phase.system.closure_residual(phase.at(t))).max() < 1e-15
        fd = (phase.at(t + 1e-6) - phase.at(t - 1e-6)) / 2e-6
        np.testing.assert_allclose(fd[phase.theta_index], phase.theta_dot(t), atol=1e-9)


def test_hermite_cost_is_the_integral_of_the_squared_acceleration():
    rng = np.random.default_rng(7)
    q0, d0, q1, d1 = rng.normal(size=(4, 3))
    h = 0.37
    s = np.linspace(0, 1, 20001)
    value, rate = hermite(q0, d0, q1, d1, h, s)
    acc = np.gradient(rate, s * h, axis=0)
    integral = np.trapezoid(np.sum(acc**2, axis=1), s * h)
    cost = acceleration_cost(np.array([0.0, h]), np.array([q0, q1]), np.array([d0, d1]))
    assert cost == pytest.approx(integral, rel=1e-6)
    np.testing.assert_allclose(value[[0, -1]], [q0, q1], atol=1e-15)


@pytest.mark.slow
def test_with_the_rate_fixed_the_smoothed_segment_is_the_exact_one(phase):
    """Object pose and twist prescribed at every node (constant rate): nothing is left free,
    and from a perturbed guess the nodes come out as eqs. 60-68 within 1e-8."""
    rng = np.random.default_rng(11)
    guess = phase.q.copy()
    guess[1:] += rng.normal(scale=1e-3, size=guess[1:].shape)
    smoother = smoother_for(phase.system, N_NODES, end=EndMode.FREE, object_path=True)
    result = smoother.solve(
        phase.times, guess, limits=phase.limits, object_path=phase.object_motion
    )
    assert result.success, result.message
    np.testing.assert_allclose(result.q, phase.q, atol=1e-8)
    np.testing.assert_allclose(result.qdot, phase.qdot, atol=1e-8)
    np.testing.assert_allclose(
        result.theta_dot, [phase.theta_dot(t) for t in phase.times], atol=1e-8
    )
    assert result.node_closure_residual < 1e-10
    assert result.max_closure_residual < 1e-9
    assert result.max_eq45_residual < 1e-9


@pytest.mark.slow
def test_with_the_rate_free_the_segment_is_smoother_and_reaches_b(phase):
    """Start (a), end (b), duration π/(3 ω0): a lower ∫‖θ̈‖² than the constant rate."""
    smoother = smoother_for(phase.system, N_NODES, end=EndMode.CONFIGURATION)
    result = smoother.solve(phase.times, phase.q, limits=phase.limits)
    assert result.success, result.message
    constant_rate = acceleration_cost(
        phase.times, phase.q[:, phase.theta_index], phase.qdot[:, phase.theta_index]
    )
    print(
        f"\n∫‖θ̈‖² dt: constant rate {constant_rate:.6e}, smoothed {result.cost:.6e} "
        f"(m²/s³); {result.iterations} iterations, {result.solve_time:.3f} s; fine grid: "
        f"closure {result.max_closure_residual:.2e}, eq. 45 {result.max_eq45_residual:.2e}, "
        f"min margin {result.min_margin:.2e} ({result.tightest.where})"
    )
    assert result.cost < constant_rate * (1 - 1e-3)
    np.testing.assert_allclose(result.q[-1], phase.q_b, atol=1e-15)
    np.testing.assert_allclose(result.q[0], phase.q_a, atol=1e-15)
    assert result.node_closure_residual < 1e-9
    assert result.node_eq45_residual < 1e-9
    assert result.max_closure_residual < 1e-7
    assert result.max_eq45_residual < 1e-9
    assert result.min_margin > -1e-9


def test_a_perturbed_guess_converges_back(phase):
    """Seeded noise on the joint values of the guess (interior nodes): a closed, rolling
    segment again, with the same optimum as from the exact guess."""
    rng = np.random.default_rng(3)
    guess = phase.q.copy()
    guess[1:-1, phase.theta_index] += rng.normal(scale=0.2 * phase.r_o, size=(N_NODES - 2, 9))
    smoother = smoother_for(phase.system, N_NODES, end=EndMode.CONFIGURATION)
    reference = smoother.solve(phase.times, phase.q, limits=phase.limits)
    result = smoother.solve(phase.times, guess, limits=phase.limits)
    assert result.success, result.message
    assert result.node_closure_residual < 1e-9
    assert result.node_eq45_residual < 1e-9
    assert result.cost == pytest.approx(reference.cost, rel=1e-6)
    np.testing.assert_allclose(result.q, reference.q, atol=1e-6)


@pytest.mark.slow
def test_an_end_beyond_the_fingertip_patch_is_infeasible(phase):
    """Turning by π/3 + 0.2 would take fingertip 3 past its patch edge v = π r_f / 2
    (eq. 62): with the patch bounded, IPOPT reports the problem infeasible."""
    t_end = (PI / 3 + 0.2) / phase.w0
    times = np.linspace(0, t_end, N_NODES)
    guess = np.array([phase.at(t) for t in times])
    smoother = smoother_for(phase.system, N_NODES, end=EndMode.OBJECT_POSE)
    result = smoother.solve(times, guess, limits=phase.limits)
    assert result.status is SmoothStatus.INFEASIBLE, (result.ipopt_status, result.message)
    assert not result.success
    assert result.ipopt_status in {"Infeasible_Problem_Detected", "Restoration_Failed"}
    # the same end without the patch bound is reachable
    free = smoother.solve(times, guess, limits=SegmentLimits())
    assert free.success, free.message


def test_an_end_configuration_across_a_limit_is_reported_without_solving(phase):
    t_end = (PI / 3 + 0.2) / phase.w0
    times = np.linspace(0, t_end, N_NODES)
    guess = np.array([phase.at(t) for t in times])
    smoother = smoother_for(phase.system, N_NODES, end=EndMode.CONFIGURATION)
    result = smoother.solve(times, guess, limits=phase.limits)
    assert result.status is SmoothStatus.INFEASIBLE
    assert result.ipopt_status is None
    assert "crosses" in result.message


def test_a_start_that_does_not_close_is_an_input_error(phase):
    guess = phase.q.copy()
    guess[0, 0] += 1e-3
    smoother = smoother_for(phase.system, N_NODES, end=EndMode.CONFIGURATION)
    with pytest.raises(ValueError, match="does not close"):
        smoother.solve(phase.times, guess)


@pytest.mark.slow
def test_a_free_duration_stays_in_its_bounds_and_trades_time_for_smoothness(phase):
    """Free T in [T/2, 2T]: without a time cost the optimum is T_max (∫‖θ̈‖² ∝ T^-3, so the
    cost is 1/8 of the fixed-T optimum); a time cost shortens it."""
    fixed = smoother_for(phase.system, N_NODES, end=EndMode.CONFIGURATION)
    reference = fixed.solve(phase.times, phase.q, limits=phase.limits)
    smoother = smoother_for(phase.system, N_NODES, end=EndMode.CONFIGURATION, free_duration=True)
    bounds = (0.5 * phase.T, 2 * phase.T)
    slow = smoother.solve(phase.times, phase.q, limits=phase.limits, duration_bounds=bounds)
    assert slow.success, slow.message
    assert slow.duration == pytest.approx(2 * phase.T, rel=1e-8)
    assert slow.cost == pytest.approx(reference.cost / 8, rel=1e-5)
    weight = 10 * reference.cost / phase.T
    quick = smoother.solve(
        phase.times, phase.q, limits=phase.limits, duration_bounds=bounds, time_weight=weight
    )
    assert quick.success, quick.message
    assert bounds[0] - 1e-9 <= quick.duration < slow.duration
    assert quick.node_closure_residual < 1e-9
    with pytest.raises(ValueError, match="duration_bounds"):
        smoother.solve(phase.times, phase.q)


@pytest.mark.slow
def test_the_nlp_is_built_once_and_a_warm_start_converges_at_once(phase):
    a = smoother_for(phase.system, N_NODES, end=EndMode.CONFIGURATION)
    assert smoother_for(phase.system, N_NODES, end="configuration") is a
    first = a.solve(phase.times, phase.q, limits=phase.limits)
    again = a.solve(phase.times, phase.q, limits=phase.limits, warm_start=first)
    assert again.success, again.message
    assert again.iterations < first.iterations
    np.testing.assert_allclose(again.q, first.q, atol=1e-9)


@pytest.mark.slow
def test_joint_velocity_and_acceleration_limits_hold_on_the_whole_interpolant(phase):
    """Bounds below the constant-rate peaks (eqs. 66-68), the ends at rest, the duration free:
    the limits hold on the fine grid of the interpolant, not only on the nodes (Bernstein
    coefficients of the rate, the ends of the linear acceleration), and bind."""
    peak = np.abs(phase.qdot[:, phase.theta_index]).max()
    limits = SegmentLimits(
        fingertip_patches=phase.limits.fingertip_patches,
        joint_velocity=0.97 * peak,
        joint_acceleration=5 * peak / phase.T,
    )
    smoother = smoother_for(
        phase.system,
        N_NODES,
        end=EndMode.CONFIGURATION,
        free_duration=True,
        start_at_rest=True,
        end_at_rest=True,
    )
    result = smoother.solve(
        phase.times, phase.q, limits=limits, duration_bounds=(phase.T, 3 * phase.T), time_weight=1e3
    )
    assert result.success, result.message
    assert np.all(result.qdot[[0, -1]] == 0)
    assert np.abs(result.theta_dot).max() <= 0.97 * peak * (1 + 1e-9)
    assert result.min_margin >= -1e-12, result.tightest
    assert result.min_margin < 1e-3 * peak  # a limit binds somewhere
    assert np.abs(result.theta_ddot).max() <= 5 * peak / phase.T * (1 + 1e-9)


@pytest.mark.slow
def test_a_solver_failure_is_reported_with_the_last_iterate_not_the_guess(phase):
    rng = np.random.default_rng(5)
    guess = phase.q.copy()
    guess[1:-1, phase.theta_index] += rng.normal(scale=0.2 * phase.r_o, size=(N_NODES - 2, 9))
    smoother = smoother_for(phase.system, N_NODES, end=EndMode.CONFIGURATION, max_iter=1)
    result = smoother.solve(phase.times, guess, limits=phase.limits)
    assert result.status is SmoothStatus.FAILED
    assert result.ipopt_status == "Maximum_Iterations_Exceeded"
    assert result.iterations == 1
    assert not np.allclose(result.q, guess)
    assert result.node_closure_residual > 1e-9  # what IPOPT returned, re-checked
