"""Velocity control along a path (paper §3.3.3), integrated to its first limit event.

``integrate`` and ``follow`` move the system along an object motion: q̇ = [θ̇_1; φ̇_1; …] from
object-velocity control (eqs. 49-50, ``planner.control.rates``; inside the integrator the
one-call kernel of ``planner.control.kinematics`` wherever every J~_eri is well conditioned,
numpy's SVD elsewhere), ``scipy.integrate.solve_ivp`` (DOP853), terminal events where a signed
limit margin reaches zero (``planner.control.events``: e.g. a contact patch's edge,
``models.limits.patch_margins``), an optional goal (total rotation angle, time), and a closure
check (and Gauss-Newton projection) of the samples. The segment's path between its samples is
a ``planner.control.dense_path.DensePath``.

Conventions: SI units, radians. Twists are ``[v; ω]``. The object velocity is the body
velocity of T_PO in the object frame, ``v = γ1(T_PO^{-1} dT_PO/dt)`` (what eqs. 49-50 give).
Contact velocities ``ṽ_ci = [v_x, v_y, v_z, ω_x, ω_y, ω_z]`` are the object's velocity
relative to fingertip i in the object contact frame C_coi (correction B). The configuration
is ``q = [θ_1; φ_1; …; θ_m; φ_m]`` with ``φ_i = [u_oi; u_fi; ψ_i]``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.integrate

from hyperjump.models.limits import LimitId
from hyperjump.models.system import GraspedSystem
from hyperjump.models.tolerances import (
    DRIFT_TOL,
    EVENT_SLACK,
    INTEGRATION_ATOL,
    INTEGRATION_RTOL,
    START_DESCENT_RTOL,
    START_MARGIN_TOL,
)
from hyperjump.planner.control.dense_path import DensePath
from hyperjump.planner.control.events import Limit, Status
from hyperjump.planner.control.kinematics import (
    VelocityKinematics,
    as_vector,
    project_to_closure,
    velocity_kinematics,
)
from hyperjump.planner.control.rates import (
    CertifiedRates,
    ObjectVelocityResult,
    integrator_rates,
)

# ---------------------------------------------------------------- settings (tolerances are
# in models/tolerances.py)

#: The ODE method: an explicit 8th-order Runge-Kutta with 7th-order dense output.
INTEGRATION_METHOD = "DOP853"

# After a run, samples whose closure residual exceeds ``DRIFT_TOL`` are projected back onto
# the closure manifold. A limit event fires where its margin reaches -``EVENT_SLACK``, not
# zero; a limit the motion does cross from the start is found by the probe below.

#: The power of the smooth minimum that time-scales a motion to the joint velocity limits:
#: where two limits bind at once the motion is at most 2^(1/p) - 1 = 2.2 % slower than the
#: sharp minimum would allow (dimensionless).
TIME_SCALING_POWER = 32

#: The largest ratio |θ̇_j| / limit_j at the nominal speed whose ``TIME_SCALING_POWER``-th power
#: the smooth minimum sums as it is: 1e9^32 = 1e288 leaves room below the largest float
#: (1.8e308) for a sum over any hand's joints. Above it (a fast goal rate over a slow joint)
#: the ratios are divided by the largest first, for the same value without an overflow.
SCALING_RATIO_MAX = 1e9

#: A limit on its boundary at the start is probed this far (the largest entry of q, m or rad)
#: along the motion to see whether the motion crosses it at once.
START_PROBE = 1e-7
#: ... and it is crossed when its margin falls by more than this over the probe (its unit):
#: ``START_DESCENT_RTOL`` of the probe, far above rounding (a contact that does not move).
START_DESCENT = START_DESCENT_RTOL * START_PROBE


# ---------------------------------------------------------------- results


@dataclass(frozen=True)
class Trajectory:
    """One velocity segment: samples of the motion and how it ended.

    Attributes
    ----------
    t : (N,)
        Sample times (s), from 0 to the end time.
    s : (N,)
        Progress at the samples, from 0 (``follow``; equal to ``t`` for ``integrate``).
    speed : (N,)
        ds/dt at the samples: the nominal speed, or less where a joint velocity limit holds
        the motion back (time scaling).
    q : (N, n_q)
        Configurations (after projection, when it was needed).
    theta_dot : (N, Σ n_i)
        Joint rates at the samples.
    q_dot : (N, n_q)
        [θ̇; φ̇] at the samples.
    T_PO : (N, 4, 4)
        Object poses in the palm.
    rotation_angle : (N,)
        Accumulated object rotation ∫|ω| dt (rad).
    closure_before, closure_after : (N,)
        Largest entry of the closure residual (m or rad) before and after projection.
    projected : bool
        Whether any sample was projected (its drift exceeded ``DRIFT_TOL``).
    status
        How it ended.
    limit
        The limit that ended it (``Status.LIMIT``, ``Status.LIMIT_AT_START``), or None.
    n_steps, nfev
        Accepted solver steps and right-hand-side evaluations.
    max_twist_residual : float
        Largest eq. 50 residual seen at the samples (m/s or rad/s).
    message : str
        The solver's message or the reason it did not start.
    path : DensePath, optional
        The geometric path between the samples (``follow``, when the integration ran).
    """

    t: np.ndarray
    s: np.ndarray
    speed: np.ndarray
    q: np.ndarray
    theta_dot: np.ndarray
    q_dot: np.ndarray
    T_PO: np.ndarray
    rotation_angle: np.ndarray
    closure_before: np.ndarray
    closure_after: np.ndarray
    projected: bool
    status: Status
    limit: Limit | None
    n_steps: int
    nfev: int
    max_twist_residual: float
    message: str = ""
    path: DensePath | None = None

    @property
    def event(self) -> str | None:
        """The name of the limit that ended it, for reports; None when no limit did."""
        return None if self.limit is None else self.limit.name

    @property
    def event_limit(self) -> LimitId | None:
        """The ``LimitId`` of the limit that ended it, when it has one."""
        return None if self.limit is None else self.limit.id

    @property
    def t_end(self) -> float:
        """End time (s)."""
        return float(self.t[-1])

    @property
    def q_end(self) -> np.ndarray:
        """The final configuration (n_q,)."""
        return self.q[-1]


# ---------------------------------------------------------------- the compiled kinematics


# ---------------------------------------------------------------- eqs. 49-50


# ---------------------------------------------------------------- eq. 38


# ---------------------------------------------------------------- limits and twists


# ---------------------------------------------------------------- integration


@dataclass(frozen=True)
class SampleDensity:
    """Uniform samples of a motion: ``per_unit`` per unit of progress over its length (at
    least ``at_least``, both ends included)."""

    per_unit: float
    at_least: int = 2


TwistSource = np.ndarray | Sequence[float] | Callable[[float, np.ndarray], np.ndarray]


def integrate(
    system: GraspedSystem,
    q0: np.ndarray,
    twist: TwistSource,
    t_max: float,
    limits: Sequence[Limit] = (),
    goal_angle: float | None = None,
    samples: int | SampleDensity | Sequence[float] | None = None,
    project: str = "auto",
    rtol: float = INTEGRATION_RTOL,
    atol: float = INTEGRATION_ATOL,
    max_step: float = math.inf,
) -> Trajectory:
    """Move the object with a body twist under object-velocity control until an event.

    ``follow`` with time as the progress (ds/dt = 1) and no joint velocity limits.

    Parameters
    ----------
    q0 : (n_q,)
        A closed start configuration.
    twist
        The object body twist [v; ω] (6,) (constant), or ``twist(t, q) -> (6,)``.
    t_max
        Stop at this time at the latest (s).
    limits, goal_angle, samples, project, rtol, atol, max_step
        As ``follow`` (``samples`` in s).
    """
    if not (math.isfinite(t_max) and t_max > 0):
        raise ValueError(f"t_max: expected a positive finite time, got {t_max}")
    return follow(
        system,
        q0,
        twist,
        t_max,
        limits=limits,
        goal_angle=goal_angle,
        samples=samples,
        project=project,
        rtol=rtol,
        atol=atol,
        max_step=max_step,
    )


def follow(
    system: GraspedSystem,
    q0: np.ndarray,
    twist: TwistSource,
    s_end: float,
    limits: Sequence[Limit] = (),
    speed: float = 1.0,
    joint_velocity_limits: np.ndarray | None = None,
    goal_angle: float | None = None,
    samples: int | SampleDensity | Sequence[float] | None = None,
    project: str = "auto",
    rtol: float = INTEGRATION_RTOL,
    atol: float = INTEGRATION_ATOL,
    max_step: float = math.inf,
) -> Trajectory:
    """Follow an object motion given per unit of progress s, under object-velocity control
    (eqs. 49-50), until the end of the progress asked for or an event.

    The geometry is integrated in s: dq/ds = ``object_velocity_control(system, q, twist).q_dot``
    with the twist per unit of progress (joints and contact coordinates evolve together; plus
    the accumulated rotation angle ∫|ω| ds). Time follows from the speed ds/dt, which is
    ``speed`` where every joint allows it and less where a joint velocity limit holds the
    motion back (time scaling: ds/dt is a smooth minimum of the speed and every
    limit_j / |dθ_j/ds|, ``(speed^-p + Σ_j (|dθ_j/ds| / limit_j)^p)^(-1/p)`` with p =
    ``TIME_SCALING_POWER``, never above any of them, so that |θ̇_j| ≤ limit_j at every instant
    and the integrand stays smooth; the path is the same at any speed). The time is
    ``s / speed + τ`` with τ' = 1/(ds/dt) - 1/speed integrated beside q: exactly ``s / speed``
    when no joint comes near its limit.

    Parameters
    ----------
    q0 : (n_q,)
        A closed start configuration.
    twist
        The object body twist per unit of progress [v; ω] (6,) (constant), or
        ``twist(s, q) -> (6,)``.
    s_end
        Stop at this progress at the latest (> 0).
    limits
        Signed margins (``Limit``); the motion stops exactly where one reaches zero from
        inside (a terminal event, located by root finding on the dense output).
    speed
        The nominal ds/dt (> 0).
    joint_velocity_limits : (Σ n_i,), optional
        |θ̇_j| bounds (m/s or rad/s), > 0; None: no time scaling.
    goal_angle
        Stop when the object has turned by this total angle (rad), if given.
    samples
        None: the solver's steps; an int: that many uniform values of s over the motion; a
        ``SampleDensity``: uniform values, as many as it asks for over the motion's length; a
        sequence: those values of s (those before the end), always with the end.
    project
        ``"auto"``: project samples whose closure residual exceeds ``DRIFT_TOL`` back onto
        the manifold (Gauss-Newton, minimum-norm steps); ``"always"``; ``"never"``.
    rtol, atol
        ODE tolerances (``INTEGRATION_RTOL``, ``INTEGRATION_ATOL``).
    max_step
        Largest solver step in s. Events are detected by a sign change between steps: a
        limit that is crossed and re-entered within one step is missed, so bound the step
        when margins are not monotonic along the motion (the baton phase takes 6 steps).

    Returns
    -------
    Trajectory
        Ends with ``Status.LIMIT`` (``limit`` is the limit), ``GOAL_ANGLE``, ``TIME`` (the
        end of the progress), ``NOT_ACHIEVABLE`` (at the start, or when the eq. 50 residual
        leaves the tolerance), ``LIMIT_AT_START`` or ``SOLVER_FAILED``.
    """
    kin = velocity_kinematics(system)
    n_q = system.n_q
    q0 = as_vector(q0, n_q, "q0")
    if not (math.isfinite(s_end) and s_end > 0):
        raise ValueError(f"s_end: expected a positive finite progress, got {s_end}")
    if not (math.isfinite(speed) and speed > 0):
        raise ValueError(f"speed: expected a positive finite ds/dt, got {speed}")
    if project not in ("auto", "always", "never"):
        raise ValueError(f"project: expected 'auto', 'always' or 'never', got {project!r}")
    if goal_angle is not None and not (math.isfinite(goal_angle) and goal_angle > 0):
        raise ValueError(f"goal_angle: expected a positive angle (rad), got {goal_angle}")
    bounds = None
    if joint_velocity_limits is not None:
        bounds = as_vector(joint_velocity_limits, kin.theta_index.size, "joint_velocity_limits")
        if not np.all(bounds > 0):
            raise ValueError("joint_velocity_limits: expected positive numbers")
    field = _ControlField(kin, _twist_function(twist), speed, bounds)
    run = _Finisher(kin, field, project)
    y0 = np.r_[q0, 0.0, 0.0]
    stopped = _stopped_at_start(field, q0, limits)
    if stopped is not None:
        status, limit, message = stopped
        return run.finish(status, limit, message, np.zeros(1), y0[None])
    events, enders = _events(field, limits, goal_angle, n_q)
    sol = scipy.integrate.solve_ivp(
        field.rhs,
        (0.0, float(s_end)),
        y0,
        method=INTEGRATION_METHOD,
        rtol=rtol,
        atol=atol,
        events=events,
        dense_output=True,
        max_step=max_step,
    )
    n_steps, nfev = len(sol.t) - 1, int(sol.nfev)
    if sol.status == -1:
        return run.finish(Status.SOLVER_FAILED, None, sol.message, sol.t, sol.y.T, n_steps, nfev)
    status, limit = Status.TIME, None
    if sol.status == 1:
        fired = [k for k, te in enumerate(sol.t_events) if te.size]
        ender = enders[min(fired, key=lambda j: sol.t_events[j][0])]
        status, limit = (Status.LIMIT, ender) if isinstance(ender, Limit) else (ender, None)
    s_samples, Y = _samples(sol, samples, y0)
    return run.finish(status, limit, sol.message, s_samples, Y, n_steps, nfev, sol.sol)


def _twist_function(twist: TwistSource) -> Callable[[float, np.ndarray], np.ndarray]:
    """``twist(s, q) -> (6,)``: the given function, or the constant twist (6,) checked."""
    if callable(twist):
        return twist
    constant = as_vector(twist, 6, "twist")

    def twist_fn(s: float, q: np.ndarray) -> np.ndarray:
        return constant

    return twist_fn


class _ControlField:
    """The integrand of ``follow``: object-velocity control (eqs. 49-50) of the twist per unit
    of progress, the speed ds/dt with its time scaling, and y' = [dq/ds, |ω|, τ'] for the state
    y = [q (n_q), the accumulated rotation angle (rad), the delay τ (s)].

    The last control result is kept (``control``): the solver, the events and the samples ask
    for the same (s, q) several times.
    """

    def __init__(
        self,
        kin: VelocityKinematics,
        twist_fn: Callable[[float, np.ndarray], np.ndarray],
        speed: float,
        bounds: np.ndarray | None,
    ) -> None:
        self.kin = kin
        self.twist_fn = twist_fn
        self.speed = speed
        self.bounds = bounds
        self.n_q = kin.system.n_q
        self._key: tuple[float, bytes] | None = None
        self._result: CertifiedRates | ObjectVelocityResult | None = None

    def control(self, s: float, q: np.ndarray) -> CertifiedRates | ObjectVelocityResult:
        """Object-velocity control of the twist at (s, q) (n_q,) (``rates.integrator_rates``)."""
        key = (s, q.tobytes())
        if self._key != key:
            v = as_vector(self.twist_fn(s, q), 6, "twist(s, q)")
            self._key, self._result = key, integrator_rates(self.kin, q, v)
        return self._result  # type: ignore[return-value]

    def rate(self, result: CertifiedRates | ObjectVelocityResult) -> float:
        """ds/dt at a configuration: the nominal speed unless a joint holds it back, as a
        smooth minimum (``TIME_SCALING_POWER``)."""
        speed = self.speed
        if self.bounds is None:
            return speed
        # 1/ds/dt = (1/speed^p + Σ_j (|θ'_j| / limit_j)^p)^(1/p) >= every term: smooth in q
        # (a kinked min would spoil the integrator's accuracy) and exactly the nominal speed
        # when every joint is far from its limit (the terms vanish against 1/speed^p)
        ratios = np.abs(result.theta_dot) * (speed / self.bounds)  # |θ̇_j| / limit_j at speed
        p = TIME_SCALING_POWER
        top = float(np.max(ratios, initial=0.0))
        if top <= SCALING_RATIO_MAX:
            return speed / float(np.sum(ratios**p) + 1.0) ** (1.0 / p)
        # (Σ_j r_j^p + 1)^(1/p) = top (Σ_j (r_j / top)^p + top^-p)^(1/p): no power overflows
        return speed / top / float(np.sum((ratios / top) ** p) + top**-p) ** (1.0 / p)

    def rhs(self, s: float, y: np.ndarray) -> np.ndarray:
        """y' = [dq/ds, |ω|, 1/(ds/dt) - 1/speed] at (s, y)."""
        result = self.control(s, y[: self.n_q])
        out = np.empty(self.n_q + 2)
        out[: self.n_q] = result.q_dot
        out[self.n_q] = np.linalg.norm(result.v_object[3:])
        out[self.n_q + 1] = 1.0 / self.rate(result) - 1.0 / self.speed
        return out

    def achievable_margin(self, s: float, y: np.ndarray) -> float:
        """1 - (eq. 50 residual) / tolerance where the control is least squares, else 1."""
        result = self.control(s, y[: self.n_q])
        return 1.0 - result.residual / result.tolerance if not result.full_rank else 1.0


@dataclass(frozen=True)
class _Finisher:
    """What ``follow`` needs to turn samples into a ``Trajectory`` (``finish``)."""

    kin: VelocityKinematics
    field: _ControlField
    project: str

    def finish(
        self,
        status: Status,
        limit: Limit | None,
        message: str,
        s: np.ndarray,
        Y: np.ndarray,
        n_steps: int = 0,
        nfev: int = 0,
        solution: Callable[[np.ndarray], np.ndarray] | None = None,
    ) -> Trajectory:
        """The trajectory of the states Y (k, n_q + 2) at the progress values s (k,), with its
        dense path when the solver's dense output ``solution`` is given."""
        field = self.field
        trajectory = _trajectory(
            self.kin,
            status,
            limit,
            message,
            s,
            Y,
            n_steps,
            nfev,
            field.control,
            self.project,
            field.speed,
            field.rate,
        )
        if solution is None or len(s) < 2:
            return trajectory
        path = DensePath(
            knots=np.asarray(s, dtype=float),
            speed=field.speed,
            samples=trajectory.q,
            system=self.kin.system,
            solution=solution,
            field=lambda sk, qk: field.control(sk, qk).q_dot,
            project=self.project,
        )
        return dataclasses.replace(trajectory, path=path)


def _stopped_at_start(
    field: _ControlField, q0: np.ndarray, limits: Sequence[Limit]
) -> tuple[Status, Limit | None, str] | None:
    """(status, limit, message) when the motion cannot start at q0: the twist is not
    achievable (eq. 50), a limit is crossed, or a limit on its boundary is crossed at once
    (probed ``START_PROBE`` along the motion); None when it can."""
    start = field.control(0.0, q0)
    if not start.achievable:
        message = f"eq. 50 residual {start.residual:.3g} > {start.tolerance:.3g} at the start"
        return Status.NOT_ACHIEVABLE, None, message
    probe = q0 + START_PROBE * start.q_dot / max(float(np.abs(start.q_dot).max()), 1e-300)
    for limit in limits:
        value = float(limit.margin(q0))
        if value < -START_MARGIN_TOL:
            message = f"{limit.name} is crossed at the start (margin {value:.3g})"
            return Status.LIMIT_AT_START, limit, message
        # On its boundary (to rounding) and about to be crossed: no sign change for the
        # event to see, so it ends the motion here (the caller may jump first).
        if value <= START_MARGIN_TOL and float(limit.margin(probe)) < value - START_DESCENT:
            message = f"{limit.name} is on its boundary and the motion crosses it"
            return Status.LIMIT, limit, message
    return None


def _events(
    field: _ControlField, limits: Sequence[Limit], goal_angle: float | None, n_q: int
) -> tuple[list[Callable[[float, np.ndarray], float]], list[Limit | Status]]:
    """The solver's terminal events and what each one ends the motion with: every limit's
    margin (plus ``EVENT_SLACK``; the limit), the goal angle (``Status.GOAL_ANGLE``), and the
    achievability of the twist (``Status.NOT_ACHIEVABLE``)."""
    events: list[Callable[[float, np.ndarray], float]] = []
    enders: list[Limit | Status] = []
    for limit in limits:
        events.append(_terminal(lambda s, y, f=limit.margin: float(f(y[:n_q])) + EVENT_SLACK))
        enders.append(limit)
    if goal_angle is not None:
        events.append(_terminal(lambda s, y: goal_angle - y[n_q]))
        enders.append(Status.GOAL_ANGLE)
    events.append(_terminal(lambda s, y: field.achievable_margin(s, y)))
    enders.append(Status.NOT_ACHIEVABLE)
    return events, enders


def _samples(
    sol: scipy.optimize.OptimizeResult,
    samples: int | SampleDensity | Sequence[float] | None,
    y0: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The progress values (k,) and states (k, n_q + 2) asked for by ``samples`` (as
    ``follow``) from ``solve_ivp``'s result ``sol`` (with its dense output), the start as
    given and the end as the solver left it."""
    s_last = float(sol.t[-1])
    if samples is None:
        return sol.t, sol.y.T
    if isinstance(samples, SampleDensity):
        count = max(samples.at_least, math.ceil(samples.per_unit * s_last) + 1)
        s_samples = np.linspace(0.0, s_last, count)
    elif isinstance(samples, int | np.integer):
        if samples < 2:
            raise ValueError(f"samples: expected at least 2, got {samples}")
        s_samples = np.linspace(0.0, s_last, int(samples))
    else:
        s_samples = np.asarray(samples, dtype=float).ravel()
        s_samples = np.r_[s_samples[(s_samples >= 0) & (s_samples < s_last)], s_last]
    Y = sol.sol(s_samples).T
    Y[0] = y0  # the start exactly as given
    Y[-1] = sol.y[:, -1]  # the end state exactly as the solver (and the event) left it
    return s_samples, Y


def _terminal(fn: Callable[[float, np.ndarray], float]) -> Callable[[float, np.ndarray], float]:
    fn.terminal = True  # type: ignore[attr-defined]
    fn.direction = -1  # type: ignore[attr-defined]
    return fn


def _trajectory(kin, status, limit, message, s, Y, n_steps, nfev, control, project, speed, rate):
    system = kin.system
    n_q = system.n_q
    Q = np.array(Y[:, :n_q])
    closure = system.closure_compiled
    before = np.array([np.abs(closure(q)[0]).max(initial=0.0) for q in Q])
    projected = False
    after = before.copy()
    for k, q in enumerate(Q):
        if project == "always" or (project == "auto" and before[k] > DRIFT_TOL):
            Q[k], after[k], _ = project_to_closure(system, q)
            projected = True
    s = np.asarray(s, dtype=float)
    results = [control(float(sk), q) for sk, q in zip(s, Q, strict=True)]
    speeds = np.array([rate(r) for r in results])
    return Trajectory(
        t=s / speed + np.asarray(Y[:, n_q + 1], dtype=float),
        s=s,
        speed=speeds,
        q=Q,
        theta_dot=np.array([r.theta_dot for r in results]) * speeds[:, None],
        q_dot=np.array([r.q_dot for r in results]) * speeds[:, None],
        T_PO=np.array([kin.object_pose(q)[0] for q in Q]),
        rotation_angle=np.asarray(Y[:, n_q], dtype=float),
        closure_before=before,
        closure_after=after,
        projected=projected,
        status=status,
        limit=limit,
        n_steps=n_steps,
        nfev=nfev,
        max_twist_residual=max(r.residual for r in results),
        message=str(message),
    )
