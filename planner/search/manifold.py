"""OMPL on the closed-chain configuration space (paper §3.2): constraint, spaces, sampling;
and the one RRTConnect set-up of every OMPL search (``rrt_connect``: jumps' transits, the
object's path around obstacles, the within-mode search).

The closure of the chain (eq. 35) is an ``ompl.base.Constraint`` whose function and analytic
Jacobian come from a compiled kinematics kernel (``models.compiled``: generated C, a few µs a
call); no numerical differentiation. The constrained space is OMPL's Projected, Atlas or
TangentBundle space, chosen by name. Validity is any Python predicate, typically the
generalized joint limits (``models.limits.LimitEvaluator``).

OMPL's Python bindings have sharp edges: callbacks must return a Python ``bool``; OMPL objects
stay local to the functions here and hold no back-references (or nanobind reports leaks at
exit); the random seed is global, and reset at the start of every plan (``seed_ompl``).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from hyperjump.models.compiled import CompiledFunction
from hyperjump.models.tolerances import OMPL_SAMPLE_PROJECTION_ITERATIONS, PROJECTION_TOL

log = logging.getLogger(__name__)

#: What ``rrt_connect``'s caller reads from an OMPL state, and what it places into one.
V = TypeVar("V")
T = TypeVar("T")

#: The constrained state spaces that may be chosen by name.
SPACES = ("projected", "atlas", "tangent_bundle")

#: OMPL's seed generator takes seeds in [1, 2**32 - 1]; a seed of 0 would be ignored.
_SEED_RANGE = 2**32 - 1


def ompl_seed(seed: int) -> int:
    """The OMPL seed of a plan seed (any integer >= 0): ``seed + 1`` folded into
    [1, 2**32 - 1]."""
    return int(seed) % _SEED_RANGE + 1


def seed_ompl(seed: int) -> None:
    """Restart OMPL's random numbers for one plan: every OMPL object created afterwards draws
    its seed from the same sequence, so a plan that creates the same objects in the same order
    gets the same random numbers, in a fresh process or after other plans (measured on OMPL
    2.0.1: two RRTConnect solves after ``RNG.setSeed(7)`` each give the same path). OMPL logs
    an error when it is reseeded; its log is silenced here.
    """
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(ompl_seed(seed))


def plan_generator() -> np.random.Generator:
    """A numpy generator seeded from OMPL's random numbers, which restart with every plan
    (``seed_ompl``): the same plan draws the same numbers, in a fresh process or after other
    plans."""
    return np.random.default_rng(ou.RNG().uniformInt(0, 2**31 - 1))


class KernelConstraint(ob.Constraint):
    """An OMPL constraint F(x) = 0 evaluated by a compiled kernel x -> (F (k,), dF/dx (k, n)).

    Parameters
    ----------
    kernel
        The compiled function; called with the ambient state and ``extra`` inputs.
    n_ambient, n_equations
        Sizes of x and F.
    extra
        Further (fixed) inputs of the kernel after x, e.g. a flattened object pose.
    """

    def __init__(
        self,
        kernel: CompiledFunction,
        n_ambient: int,
        n_equations: int,
        extra: Sequence[np.ndarray] = (),
    ) -> None:
        super().__init__(n_ambient, n_equations)
        self._kernel = kernel
        self._extra = tuple(np.asarray(e, dtype=float) for e in extra)
        self._last_key: bytes | None = None
        self._last: tuple[np.ndarray, ...] = ()

    def _evaluate(self, x) -> tuple[np.ndarray, ...]:
        """The kernel at x, computed once for a function and a Jacobian call at the same x
        (the same bits: comparing the bytes costs a fifth of ``np.array_equal``)."""
        x = np.asarray(x, dtype=float)
        key = x.tobytes()
        if key != self._last_key:
            self._last = self._kernel(x, *self._extra)
            self._last_key = key
        return self._last

    def function(self, x, out) -> None:
        out[:] = self._evaluate(x)[0]

    def jacobian(self, x, out) -> None:
        out[:, :] = self._evaluate(x)[1]


@dataclass(frozen=True)
class ManifoldSamples:
    """What ``sample_manifold`` found.

    Attributes
    ----------
    states : shape (k, n_ambient)
        Valid states on the manifold.
    attempts
        Samples drawn (valid or not).
    max_residual
        Largest constraint residual over ``states`` (the constraint's unit).
    """

    states: np.ndarray
    attempts: int
    max_residual: float


def box_space(lower: np.ndarray, upper: np.ndarray) -> ob.RealVectorStateSpace:
    """OMPL's real vector space on the box [lower, upper] (shape (n,) each, finite)."""
    n = len(lower)
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for i in range(n):
        bounds.setLow(i, float(lower[i]))
        bounds.setHigh(i, float(upper[i]))
    space.setBounds(bounds)
    return space


def rrt_connect(
    space: ob.StateSpace,
    read: Callable[[ob.State], V],
    valid: Callable[[V], bool],
    place: Callable[[ob.State, T], None],
    start: T,
    goal: T,
    budget: float | Callable[[], bool],
    info: ob.SpaceInformation | None = None,
    motion: Callable[[V, V], bool] | None = None,
    resolution: float | None = None,
    simplify: bool = False,
) -> list[V] | None:
    """A path from ``start`` to ``goal`` by OMPL's RRTConnect (``og.SimpleSetup``), every
    OMPL object made and dropped here; None when none is found within the budget.

    OMPL's random numbers are the plan's (``seed_ompl`` at its start): the same calls in
    the same order give the same path.

    Parameters
    ----------
    space
        The state space.
    read
        An OMPL state -> the caller's value (e.g. a joint vector (n,), a pose (4, 4)).
    valid
        Validity of a read state.
    place
        Writes the caller's value into an OMPL state (for ``start`` and ``goal``).
    start, goal
        The path's ends, as ``place`` takes them.
    budget
        Seconds, or a predicate that is true when the search must stop (a count of checks).
    info
        The space information to plan in (a constrained space's); default the setup's own.
    motion
        Validity of the straight motion between two read states (OMPL's default motion
        validator, discrete at ``resolution``, when None).
    resolution
        The validity-checking resolution of the default motion validator (a fraction of the
        space's extent); OMPL's default when None.
    simplify
        Simplify the solution (``SimpleSetup.simplifySolution``) before it is read.

    Returns
    -------
    The path's states, read, from start to goal.
    """
    setup = og.SimpleSetup(space if info is None else info)
    setup.setStateValidityChecker(lambda state: bool(valid(read(state))))
    info = setup.getSpaceInformation() if info is None else info
    if resolution is not None:
        info.setStateValidityCheckingResolution(resolution)
    if motion is not None:
        info.setMotionValidator(_PredicateMotion(info, read, motion))
    start_state, goal_state = space.allocState(), space.allocState()
    place(start_state, start)
    place(goal_state, goal)
    setup.setStartAndGoalStates(start_state, goal_state)
    setup.setPlanner(og.RRTConnect(info))
    condition = ob.PlannerTerminationCondition(budget) if callable(budget) else budget
    if not setup.solve(condition) or not setup.haveExactSolutionPath():
        return None
    if simplify:
        setup.simplifySolution()
    return [read(state) for state in setup.getSolutionPath().getStates()]


class _PredicateMotion(ob.MotionValidator):
    """OMPL's motion validator of a predicate on the two read ends of a motion
    (``rrt_connect``'s ``motion``)."""

    def __init__(self, info: ob.SpaceInformation, read: Callable, motion: Callable) -> None:
        super().__init__(info)
        self._read, self._motion = read, motion

    def checkMotion(self, s1, s2, *last) -> bool:
        return bool(self._motion(self._read(s1), self._read(s2)))


class BatchKernel:
    """A compiled kernel of ``batch`` configurations at once (``pose_batch_compiled``) as
    X (k, n) -> (F (k, c), dF/dx (k, c, n)), in chunks of its batch size.

    Parameters
    ----------
    kernel
        (X (n, batch) column-major, *extra) -> (F (c, batch), dF/dx (c, n batch)).
    n_ambient, n_equations
        n and c.
    extra
        The kernel's further, shared inputs (e.g. a flattened object pose).
    """

    def __init__(
        self,
        kernel: CompiledFunction,
        n_ambient: int,
        n_equations: int,
        extra: Sequence[np.ndarray] = (),
    ) -> None:
        self._kernel = kernel
        self.n, self.c = int(n_ambient), int(n_equations)
        self._extra = tuple(np.asarray(e, dtype=float).ravel(order="F") for e in extra)
        self.batch = kernel.input_sizes[0] // self.n

    def __call__(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        k, n, c, b = len(X), self.n, self.c, self.batch
        F, J = np.empty((k, c)), np.empty((k, c, n))
        for start in range(0, k, b):
            chunk = X[start : start + b]
            padded = np.zeros((b, n))
            padded[: len(chunk)] = chunk
            r, dr = self._kernel(padded.ravel(), *self._extra)
            used = len(chunk)
            F[start : start + used] = r.T[:used]
            J[start : start + used] = dr.reshape(c, b, n).transpose(1, 0, 2)[:used]
        return F, J


def _min_norm_steps(J: np.ndarray, F: np.ndarray) -> np.ndarray:
    """J^+ F for each of a stack of J (k, c, n), F (k, c) with c <= n: from the QR
    factorisation J^T = Q R, x = Q R^-T F (the minimum-norm solution when J has full row
    rank; 3x faster than the SVDs and as accurate: the normal equations' J J^T would square
    the condition number); the pseudo-inverse's where a J is rank-deficient."""
    Q, R = np.linalg.qr(J.transpose(0, 2, 1))
    try:
        y = np.linalg.solve(R.transpose(0, 2, 1), F[..., None])[..., 0]
        steps = np.einsum("kic,kc->ki", Q, y)
        if np.all(np.isfinite(steps)):
            return steps
    except np.linalg.LinAlgError:  # a singular R in the stack
        pass
    return np.einsum("kij,kj->ki", np.linalg.pinv(J), F)


def project_batch(
    kernel: BatchKernel, X: np.ndarray, tolerance: float, iterations: int
) -> tuple[np.ndarray, np.ndarray]:
    """Newton projection of every row of X onto F(x) = 0, as OMPL's ``Constraint::project``
    does one state: while |F(x)| > tolerance and at most ``iterations`` times, x -= J(x)^+ F(x)
    (minimum-norm steps). Rows that leave the finite numbers stop there.

    Returns
    -------
    X : (k, n)
        The projected rows.
    residual : (k,)
        |F|_inf at each (inf for a row that left the finite numbers).
    """
    X = np.array(X, dtype=float)
    F, J = kernel(X)
    alive = np.all(np.isfinite(F), axis=1) & np.all(np.isfinite(J), axis=(1, 2))
    for _ in range(iterations):
        active = alive & (np.einsum("ij,ij->i", F, F) > tolerance * tolerance)
        if not active.any():
            break
        rows = np.flatnonzero(active)
        X[rows] -= _min_norm_steps(J[rows], F[rows])
        F[rows], J[rows] = kernel(X[rows])
        finite = np.all(np.isfinite(X[rows]), axis=1) & np.all(np.isfinite(F[rows]), axis=1)
        alive[rows] = finite & np.all(np.isfinite(J[rows]), axis=(1, 2))
    residual = np.where(alive, np.abs(F).max(axis=1, initial=0.0), np.inf)
    return X, residual


def sample_projected(
    kernel: BatchKernel,
    lower: np.ndarray,
    upper: np.ndarray,
    is_valid: Callable[[np.ndarray], bool],
    n_samples: int,
    rng: np.random.Generator,
    max_attempts: int | None = None,
) -> ManifoldSamples:
    """Valid states of the manifold strictly inside a box, drawn as OMPL's projected space
    draws them (uniform in the box, Newton projection, ``project_batch``), a batch at a time.

    The draws come from ``rng`` (the plan's own generator), so the samples do not depend on
    OMPL's global random numbers. A projection that ends outside the box or on its boundary is
    left out (OMPL would clamp it onto the boundary: its artefact, not the manifold's), as is
    one whose residual exceeds 1e3 ``PROJECTION_TOL`` or that ``is_valid`` refuses; states are
    taken in the order drawn.

    Parameters and return value as ``sample_manifold``.
    """
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    n = lower.size
    limit = max_attempts if max_attempts is not None else 50 * n_samples
    out: list[np.ndarray] = []
    attempts, worst = 0, 0.0
    while len(out) < n_samples and attempts < limit:
        size = min(kernel.batch, limit - attempts)
        X = lower + (upper - lower) * rng.random((kernel.batch, n))
        X, residual = project_batch(
            kernel, X[:size], PROJECTION_TOL, OMPL_SAMPLE_PROJECTION_ITERATIONS
        )
        inside = np.all(lower < X, axis=1) & np.all(upper > X, axis=1)
        for x, error, ok in zip(X, residual, inside, strict=True):
            attempts += 1
            if ok and error <= PROJECTION_TOL * 1e3 and is_valid(x):
                worst = max(worst, float(error))
                out.append(x)
                if len(out) == n_samples:
                    break
    log.debug("sampled %d valid states in %d attempts (batched projection)", len(out), attempts)
    states = np.array(out) if out else np.zeros((0, n))
    return ManifoldSamples(states, attempts, worst)


def _constrained_space(kind: str, ambient: ob.StateSpace, constraint: ob.Constraint):
    if kind == "projected":
        space = ob.ProjectedStateSpace(ambient, constraint)
        return space, ob.ConstrainedSpaceInformation(space)
    if kind == "atlas":
        space = ob.AtlasStateSpace(ambient, constraint)
        return space, ob.ConstrainedSpaceInformation(space)
    if kind == "tangent_bundle":
        space = ob.TangentBundleStateSpace(ambient, constraint)
        return space, ob.TangentBundleSpaceInformation(space)
    raise ValueError(f"space: expected one of {', '.join(SPACES)}, got {kind!r}")


def sample_manifold(
    constraint: KernelConstraint,
    lower: np.ndarray,
    upper: np.ndarray,
    is_valid: Callable[[np.ndarray], bool],
    n_samples: int,
    anchors: Sequence[np.ndarray] = (),
    space: str = "projected",
    max_attempts: int | None = None,
    interior: bool = False,
) -> ManifoldSamples:
    """Sample valid states of the constraint manifold inside a box, with OMPL.

    Parameters
    ----------
    constraint
        The manifold F(x) = 0 (e.g. ``KernelConstraint`` on ``GraspedSystem.pose_compiled``).
    lower, upper : shape (n_ambient,)
        The ambient box (joint limits, patch boxes); finite.
    is_valid
        Predicate on a state (numpy (n_ambient,)); e.g. every generalized joint limit holds.
    n_samples
        How many valid states to return (at most).
    anchors
        States on the manifold; Atlas and TangentBundle spaces need at least one to chart
        from, and sample near them.
    space
        One of ``SPACES``.
    max_attempts
        Stop after this many draws (default 50 n_samples).
    interior
        Keep only states strictly inside the box: OMPL's projected sampler clamps a projected
        state onto the box, and a state left exactly on the box's boundary is its artefact.

    Returns
    -------
    ManifoldSamples
    """
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    n = lower.size
    if upper.shape != (n,) or not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
        raise ValueError(f"bounds: expected two finite arrays of shape ({n},)")
    if np.any(lower >= upper):
        raise ValueError("bounds: expected lower < upper in every coordinate")
    if space in ("atlas", "tangent_bundle") and not anchors:
        raise ValueError(f"space {space!r}: expected at least one anchor state on the manifold")
    ambient = box_space(lower, upper)
    constraint.setTolerance(PROJECTION_TOL)
    constraint.setMaxIterations(OMPL_SAMPLE_PROJECTION_ITERATIONS)
    css, csi = _constrained_space(space, ambient, constraint)

    def checker(state) -> bool:
        x = np.array([state[i] for i in range(n)])
        return bool(np.all(x >= lower) and np.all(x <= upper) and is_valid(x))

    csi.setStateValidityChecker(checker)
    csi.setup()
    state = css.allocState()
    for anchor in anchors:
        state.copy([float(v) for v in anchor])
        if space != "projected":
            css.anchorChart(state)
    sampler = css.allocStateSampler()
    out: list[np.ndarray] = []
    attempts = 0
    limit = max_attempts if max_attempts is not None else 50 * n_samples
    residual = np.zeros(constraint.getCoDimension())
    worst = 0.0
    while len(out) < n_samples and attempts < limit:
        attempts += 1
        sampler.sampleUniform(state)
        x = np.array([state[i] for i in range(n)])
        if interior and (np.any(x <= lower) or np.any(x >= upper)):
            continue
        constraint.function(x, residual)
        error = float(np.abs(residual).max())
        if error > PROJECTION_TOL * 1e3 or not checker(state):
            continue
        worst = max(worst, error)
        out.append(x)
    log.debug("sampled %d valid states in %d attempts (%s)", len(out), attempts, space)
    states = np.array(out) if out else np.zeros((0, n))
    return ManifoldSamples(states, attempts, worst)
