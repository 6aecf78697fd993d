"""Where every segment of a plan is built, with its per-sample diagnostics.

A segment's samples carry, besides the motion, what a reader (and ``planner.verify``) needs
to trust it: the closure residual of the fingers in contact (eq. 35), the eq. 45 residual of
the motion (velocity segments), and the smallest margin of every generalized joint limit that
applies (§3.2) with the limit it belongs to. The limits that apply depend on the kind:

* a **velocity segment**: every limit of the whole grasp with its contact types, and
  solidity (every body of the task, each fingertip allowed to touch the object);
* a **jump**: the holding fingers' limits with their holding contact types (the object and
  the holding fingers do not move, so these are evaluated once), the free finger's joint
  limits and solidity at every sample, its fingertip kept clear of the object from the end
  of the lift-off to the start of the approach; at the last sample (re-engaged) the whole
  new grasp is evaluated.

``SegmentBuilder`` is made once per plan (it owns the limit evaluators); every planner builds
its segments through it. Solidity is ``Problem.solidity`` (compiled distances of round shapes,
FCL for the others).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from hyperjump.models.limits import LimitEvaluator, LimitId, Margin, joint_margins
from hyperjump.planner.plan import Event, Segment, SegmentKind, SegmentPath
from hyperjump.planner.stopwatch import measured
from hyperjump.planner.timing.interpolant import knot_accelerations
from hyperjump.problems import Problem

if TYPE_CHECKING:
    from hyperjump.planner.timing.timelaw import TimeLaw


class SegmentBuilder:
    """Builds the segments of one plan of ``problem`` (keeps its evaluators)."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        self.evaluator = problem.limit_evaluator()
        self._holding: dict[int, LimitEvaluator] = {}

    # ---------------------------------------------------------------- pieces
    def object_poses(self, q: np.ndarray) -> np.ndarray:
        """T_PO through finger 1 at every sample, (k, 4, 4)."""
        extended = self.problem.system.extended_compiled
        return np.array([extended(qk)[0][:, :4] for qk in q])

    def margins(self, q: np.ndarray, T_PO: np.ndarray) -> Margin:
        """The tightest limit of the whole grasp at q (n_q,) with the object at T_PO, solidity
        included."""
        return self.problem.tightest_limit(self.evaluator, q, T_PO)

    def holding_evaluator(self, release: int) -> LimitEvaluator:
        """The limits of the fingers that hold while ``release`` jumps (built once)."""
        found = self._holding.get(release)
        if found is None:
            keep = [i for i in range(self.problem.system.m) if i != release]
            found = self._holding[release] = self.problem.limit_evaluator(keep)
        return found

    # ---------------------------------------------------------------- velocity segments
    @measured("diagnostics")
    def velocity(
        self,
        *,
        t: np.ndarray,
        q: np.ndarray,
        q_dot: np.ndarray,
        theta_dot: np.ndarray,
        event: Event | None = None,
        progress: np.ndarray | None = None,
        slowdown: float = 1.0,
        T_PO: np.ndarray | None = None,
        theta_ddot: np.ndarray | None = None,
        rest_to_rest: bool = False,
        path: SegmentPath | None = None,
        time_law: TimeLaw | None = None,
        same_as: tuple[Segment, np.ndarray] | None = None,
    ) -> Segment:
        """A segment with every finger in contact.

        Parameters
        ----------
        t : (k,)
            Absolute times (s).
        q, q_dot : (k, n_q)
            Configurations and their time derivatives (m, rad; per s).
        theta_dot : (k, Σ n_i)
            Joint rates (m/s or rad/s).
        event
            What ended it (a limit, the goal, a waypoint, a back-off).
        progress : (k,), optional
            The goal's progress at the samples.
        slowdown
            The smallest fraction of the nominal speed used.
        T_PO : (k, 4, 4), optional
            The object poses (default: through finger 1).
        theta_ddot : (k, Σ n_i), optional
            Joint accelerations at the samples (default: the interpolant's,
            ``planner.timing.interpolant.knot_accelerations``).
        rest_to_rest
            At rest at both ends, within the acceleration limits (a smoothed segment).
        path, time_law
            The geometric path between the samples, and how a smoothed segment follows it
            (``Segment``).
        same_as
            (another segment, index (k,)): where index[j] >= 0, sample j has that segment's
            sample index[j]'s configuration, and its object pose, closure residual and
            limit margins (which depend on the configuration only) are taken from there
            (a smoothed segment keeps velocity control's samples).
        """
        system = self.problem.system
        q = np.asarray(q, dtype=float)
        t = np.asarray(t, dtype=float)
        q_dot = np.asarray(q_dot, dtype=float)
        theta_dot = np.asarray(theta_dot, dtype=float)
        if theta_ddot is None:
            theta_ddot = knot_accelerations(t, q[:, system.theta_index], theta_dot)
        source, index = same_as if same_as is not None else (None, np.full(len(q), -1))
        index = np.asarray(index, dtype=int)
        if source is not None and not all(
            np.array_equal(q[j], source.q[i]) for j, i in enumerate(index) if i >= 0
        ):
            raise ValueError("same_as: a sample's configuration is not its source's")
        new = [j for j in range(len(q)) if index[j] < 0]
        if T_PO is None:
            T_PO = np.empty((len(q), 4, 4))
            if new:
                T_PO[new] = self.object_poses(q[new])
            old = index >= 0
            if np.any(old):
                T_PO[old] = source.T_PO[index[old]]
        T_PO = np.asarray(T_PO, dtype=float)
        closure = np.empty(len(q))
        value = np.empty(len(q))
        where: list[LimitId] = []
        for j, qk in enumerate(q):
            if index[j] >= 0:
                i = int(index[j])
                closure[j], value[j] = source.closure_residual[i], source.min_margin[i]
                where.append(source.min_margin_where[i])
                continue
            closure[j] = np.abs(system.closure_compiled(qk)[0]).max(initial=0.0)
            tight = self.margins(qk, T_PO[j])
            value[j] = tight.value
            where.append(tight.limit)
        rolling = np.array(
            [
                np.abs(system.physical_compiled(qk, qd)[0]).max(initial=0.0)
                for qk, qd in zip(q, q_dot, strict=True)
            ]
        )
        return Segment(
            kind=SegmentKind.VELOCITY,
            t=t,
            q=q,
            theta_dot=theta_dot,
            T_PO=T_PO,
            in_contact=np.ones(system.m, dtype=bool),
            closure_residual=closure,
            rolling_residual=rolling,
            min_margin=value,
            min_margin_where=tuple(where),
            released=None,
            event=event,
            progress=None if progress is None else np.asarray(progress, dtype=float),
            slowdown=float(slowdown),
            q_dot=q_dot,
            theta_ddot=np.asarray(theta_ddot, dtype=float),
            rest_to_rest=bool(rest_to_rest),
            path=path,
            time_law=time_law,
        )

    # ---------------------------------------------------------------- jumps
    @measured("diagnostics")
    def jump(
        self,
        *,
        t: np.ndarray,
        q: np.ndarray,
        theta_dot: np.ndarray,
        release: int,
        T_PO: np.ndarray,
        transit: tuple[int, int],
        progress: float | None = None,
        theta_ddot: np.ndarray | None = None,
        reengaged: bool = True,
    ) -> Segment:
        """A hyperspace jump of finger ``release`` with the object held at T_PO (4, 4).

        ``q`` (k, n_q): the released finger's joints move along its transit, its contact
        coordinates hold their last values but at the last sample (the new contact); every
        other coordinate stays. ``transit`` (i, j): from sample i to sample j the fingertip
        keeps the clearance from the object; before i it lifts off, after j it approaches
        (it may touch, not penetrate). ``theta_ddot`` (k, Σ n_i): the joint accelerations
        (``planner.timing.rest_to_rest.TimedPath.theta_ddot``; default the interpolant's). A jump
        starts and ends at rest (``rest_to_rest``). ``reengaged``: the last sample is the re-engaged
        grasp (False for a jump resampled at instants that do not include its end).
        """
        problem, system = self.problem, self.problem.system
        q = np.asarray(q, dtype=float)
        t = np.asarray(t, dtype=float)
        theta_dot = np.asarray(theta_dot, dtype=float)
        k = len(q)
        if theta_ddot is None:
            theta_ddot = knot_accelerations(t, q[:, system.theta_index], theta_dot)
        q_dot = np.zeros_like(q)
        q_dot[:, system.theta_index] = theta_dot
        keep = [i for i in range(system.m) if i != release]
        held = problem.holding_subsystem(keep)
        T_vec = np.asarray(T_PO, dtype=float).ravel(order="F")
        closure = np.array(
            [np.abs(held.pose_compiled(system.restrict(qk, keep), T_vec)[0]).max() for qk in q]
        )
        if reengaged:  # the whole chain closes again
            closure[-1] = np.abs(system.pose_compiled(q[-1], T_vec)[0]).max()
        # the held part does not move: its limits are the same at every sample
        holding = self.holding_evaluator(release)(system.restrict(q[0], keep)).tightest
        tight: list[Margin] = []
        for j, qk in enumerate(q):
            if j == k - 1 and reengaged:
                tight.append(self.margins(qk, T_PO))
                continue
            free = [m for m in joint_margins(system, qk) if m.limit.finger == release]
            in_transit = transit[0] <= j <= transit[1]
            solidity = problem.solidity(qk, T_PO, release if in_transit else None)
            tight.append(min([holding, solidity, *free], key=lambda m: m.value))
        in_contact = np.ones(system.m, dtype=bool)
        in_contact[release] = False
        return Segment(
            kind=SegmentKind.JUMP,
            t=t,
            q=q,
            theta_dot=theta_dot,
            T_PO=np.repeat(np.asarray(T_PO, dtype=float)[None], k, axis=0),
            in_contact=in_contact,
            closure_residual=closure,
            rolling_residual=np.zeros(k),
            min_margin=np.array([m.value for m in tight]),
            min_margin_where=tuple(m.limit for m in tight),
            released=release,
            progress=None if progress is None else np.full(k, float(progress)),
            q_dot=q_dot,
            theta_ddot=np.asarray(theta_ddot, dtype=float),
            rest_to_rest=True,
            transit=(float(t[min(transit[0], k - 1)]), float(t[min(transit[1], k - 1)])),
        )
