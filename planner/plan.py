"""What a plan is: an ordered list of segments (velocity control or hyperspace jump).

Every segment holds time samples of the *whole* system in the layout of
``GraspedSystem`` (q = [θ_1; φ_1; …; θ_m; φ_m]): during a jump the released finger's θ moves
along its transit and its φ holds the last contact values (the CSV's "last values held while
free"). Times are absolute (s) and continue from one segment to the next; every segment's
first and last instants are samples, so the configurations a, b, c, … of the baton are rows.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from hyperjump.models.limits import LimitId


class SegmentKind(enum.Enum):
    """How a segment moves through configuration space (§3.3, §3.4)."""

    VELOCITY = "velocity"
    JUMP = "jump"


class PlanStatus(enum.Enum):
    """The outcome of planning (expected outcomes are values, errors are exceptions)."""

    PLANNED = "planned"
    INFEASIBLE = "infeasible"


@dataclass(frozen=True)
class Segment:
    """One velocity segment or hyperspace jump, sampled in time.

    Attributes
    ----------
    kind
        Velocity control or a jump.
    t : (k,)
        Absolute times (s), increasing.
    q : (k, n_q)
        Configurations of every finger (layout of ``GraspedSystem``).
    theta_dot : (k, n_θ)
        Joint rates (m/s or rad/s).
    T_PO : (k, 4, 4)
        The object pose in the palm.
    in_contact : (m,) bool
        Which fingers touch the object during the segment (a jump's released finger does not).
    closure_residual : (k,)
        Largest entry of the closure residual of the fingers in contact (m or rad).
    rolling_residual : (k,)
        Largest entry of the eq. 45 physical-constraint residual Q~ ṽ_c (m/s or rad/s).
    min_margin : (k,)
        The smallest generalized-joint-limit margin at each sample (in its limit's unit).
    min_margin_where : tuple of str, length k
        Which limit each ``min_margin`` belongs to ("kind:where").
    released
        The finger a jump releases (its name), or None.
    event
        What ended a velocity segment ("fingertip_patch:f3", "goal", "waypoint", …), or ""
        for a jump.
    event_limit
        The limit that ended a velocity segment (None at the goal, a waypoint, or for a jump).
    progress : (k,), optional
        The goal's progress at each sample (radian-equivalents, ``models.motion``); constant
        in a jump. None when unknown (a plan read from a CSV).
    slowdown
        The smallest fraction of the goal's nominal speed the segment moved at (1: never held
        back by a joint velocity limit).
    """

    kind: SegmentKind
    t: np.ndarray
    q: np.ndarray
    theta_dot: np.ndarray
    T_PO: np.ndarray
    in_contact: np.ndarray
    closure_residual: np.ndarray
    rolling_residual: np.ndarray
    min_margin: np.ndarray
    min_margin_where: tuple[str, ...]
    released: str | None = None
    event: str = ""
    event_limit: LimitId | None = None
    progress: np.ndarray | None = None
    slowdown: float = 1.0

    @property
    def duration(self) -> float:
        """t_end - t_start (s)."""
        return float(self.t[-1] - self.t[0])


@dataclass(frozen=True)
class Plan:
    """A sequence of segments and how it was found.

    Attributes
    ----------
    status
        Planned or infeasible.
    reason
        Why planning stopped short (empty when planned).
    finger_names, joint_names
        The fingers in system order, and per finger its joints' names (CSV columns).
    segments
        The segments in time order.
    seed
        The seed the planner ran with.
    planning_time_s
        Wall time of planning and smoothing (s), without interpreter start-up.
    object_angle
        The object rotation achieved about the goal axis (rad), when the goal is a rotation.
    progress, goal_length
        The goal's progress achieved and the whole of it (radian-equivalents).
    goal_error
        How far the object's last pose is from the goal's (m, rad); None when not measured.
    timings
        Wall time (s) per stage of the planner (``planner.stopwatch``); reports only.
    """

    status: PlanStatus
    reason: str
    finger_names: tuple[str, ...]
    joint_names: tuple[tuple[str, ...], ...]
    segments: tuple[Segment, ...] = field(default_factory=tuple)
    seed: int = 0
    planning_time_s: float = 0.0
    object_angle: float = 0.0
    progress: float = 0.0
    goal_length: float = 0.0
    goal_error: tuple[float, float] | None = None
    timings: Mapping[str, float] = field(default_factory=dict)

    @property
    def n_jumps(self) -> int:
        """Number of hyperspace jumps."""
        return sum(s.kind is SegmentKind.JUMP for s in self.segments)

    @property
    def n_velocity_segments(self) -> int:
        """Number of velocity-control segments."""
        return sum(s.kind is SegmentKind.VELOCITY for s in self.segments)

    @property
    def max_closure_residual(self) -> float:
        """Largest closure residual over every sample (m or rad); 0 for an empty plan."""
        return max((float(s.closure_residual.max()) for s in self.segments), default=0.0)

    @property
    def max_rolling_residual(self) -> float:
        """Largest eq. 45 residual over every sample (m/s or rad/s); 0 for an empty plan."""
        return max((float(s.rolling_residual.max()) for s in self.segments), default=0.0)

    def min_margin(self) -> tuple[float, str]:
        """The smallest limit margin over the plan and the limit it belongs to."""
        best, where = np.inf, ""
        for s in self.segments:
            k = int(np.argmin(s.min_margin))
            if s.min_margin[k] < best:
                best, where = float(s.min_margin[k]), s.min_margin_where[k]
        return best, where
