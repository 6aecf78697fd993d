"""The look-ahead of a jump: velocity control along the goal's path from a candidate configuration,
finger by finger, to the progress where each finger meets one of its limits (its room)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from hyperjump.models.limits import LimitId, joint_margins, patch_margins
from hyperjump.models.motion import ObjectPath
from hyperjump.models.tolerances import (
    CROSSING_TOL,
    LOOKAHEAD_ATOL,
    LOOKAHEAD_RTOL,
)
from hyperjump.planner.control.events import Limit, Status, margin_limits
from hyperjump.planner.control.follow import follow
from hyperjump.problems import Problem


@dataclass(frozen=True)
class Motion:
    """The object motion a jump prepares for: the goal's path from progress ``s`` on.

    Attributes
    ----------
    path
        The goal's path (``models.motion.ObjectPath``).
    s
        The progress where the jump happens.
    """

    path: ObjectPath
    s: float

    @property
    def twist(self) -> np.ndarray:
        """The body twist per unit of progress at the jump, (6,)."""
        return self.path.body_twist(self.s)

    def twist_ahead(self, s: float, q: np.ndarray) -> np.ndarray:
        """The body twist per unit of progress ``s`` after the jump, (6,) (past the path's end:
        its last twist, as if the motion went on)."""
        return self.path.body_twist(min(self.s + s, self.path.length))


@dataclass(frozen=True)
class _Run:
    """Velocity control of some fingers run ahead along the motion (``_run``).

    Attributes
    ----------
    fingers
        The fingers (indices in the whole system) of the run.
    s : (k,)
        Progress at the samples.
    x : (k, n)
        The fingers' [θ; φ] at the samples (their subsystem's layout).
    rooms, limiting
        Per finger of the run: the progress before one of its limits is crossed (the run's
        end when none is), and that limit (None).
    end
        Where the run ends (the horizon, or a singularity).
    singular
        True when it ended because velocity control turned singular.
    """

    fingers: tuple[int, ...]
    s: np.ndarray
    x: np.ndarray
    rooms: tuple[float, ...]
    limiting: tuple[LimitId | None, ...]
    end: float
    singular: bool

    def at(self, s: float) -> np.ndarray:
        """The fingers' [θ; φ] at the last sample at or before progress s."""
        k = max(int(np.searchsorted(self.s, s, side="right")) - 1, 0)
        return self.x[k]


def _grid(problem: Problem, horizon: float) -> np.ndarray:
    """The look-ahead's samples of progress, the same for every run (so that runs of different
    fingers can be put together sample by sample), ``lookahead_samples`` of them."""
    return np.linspace(0.0, horizon, problem.settings.lookahead_samples)


def _run(
    problem: Problem, fingers: tuple[int, ...], x0: np.ndarray, motion: Motion, horizon: float
) -> _Run | None:
    """Run velocity control of the subsystem of ``fingers`` from x0 for ``horizon`` without
    stopping at limits, and find where each finger's limits (joints, contact patches) are
    crossed. Each finger's motion under object-velocity control depends only on the object's
    twist and its own contact (eq. 50, finger by finger), so the fingers can be run in groups.
    None when the motion cannot be followed from x0."""
    sub = problem.system.subsystem(fingers)
    traj = follow(
        sub,
        x0,
        motion.twist_ahead,
        horizon,
        samples=_grid(problem, horizon),
        rtol=LOOKAHEAD_RTOL,
        atol=LOOKAHEAD_ATOL,
    )
    end = float(traj.s[-1])
    if traj.status in (Status.SOLVER_FAILED, Status.LIMIT_AT_START) or end <= 0:
        return None
    rooms = dict.fromkeys(fingers, end)
    limiting: dict[int, LimitId | None] = dict.fromkeys(fingers)
    previous = None
    for k, (s, xk) in enumerate(zip(traj.s, traj.q, strict=True)):
        margins = joint_margins(sub, xk, fingers)
        margins += patch_margins(sub, xk, problem.fingertip_patches, problem.object_patch, fingers)
        if previous is not None:
            for m, before in zip(margins, previous, strict=True):
                if m.value < -CROSSING_TOL and before >= -CROSSING_TOL:
                    s0 = traj.s[k - 1]
                    crossing = s0 + (s - s0) * before / (before - m.value)
                    finger = m.limit.finger
                    if crossing < rooms[finger]:
                        rooms[finger], limiting[finger] = crossing, m.limit
        previous = [m.value for m in margins]
    return _Run(
        fingers,
        traj.s,
        traj.q,
        tuple(rooms[i] for i in fingers),
        tuple(limiting[i] for i in fingers),
        end,
        traj.status is Status.NOT_ACHIEVABLE,
    )


def finger_limits(problem: Problem, finger: int) -> list[Limit]:
    """One finger's own limits (joints with a finite range, contact patches) as margins of its
    single-finger subsystem's [θ; φ], named by their ``LimitId`` in the whole system."""
    sub = problem.system.subsystem((finger,))
    index = (finger,)
    patches, object_patch = problem.fingertip_patches, problem.object_patch
    return margin_limits(
        sub,
        lambda x: [
            *joint_margins(sub, x, index),
            *patch_margins(sub, x, patches, object_patch, index),
        ],
    )


def run_to_limit(
    problem: Problem,
    finger: int,
    x0: np.ndarray,
    motion: Motion,
    horizon: float,
    limits: Sequence[Limit],
) -> _Run | None:
    """Velocity control of one finger from x0 (its [θ; φ]) until the first of its ``limits``
    (``finger_limits``), located exactly by an event, or the horizon: its room. None when the
    motion cannot be followed from x0."""
    sub = problem.system.subsystem((finger,))
    traj = follow(
        sub,
        x0,
        motion.twist_ahead,
        horizon,
        limits=limits,
        samples=_grid(problem, horizon),
        rtol=LOOKAHEAD_RTOL,
        atol=LOOKAHEAD_ATOL,
    )
    if traj.status in (Status.SOLVER_FAILED, Status.LIMIT_AT_START):
        return None
    end = float(traj.s[-1])
    stopped = traj.status is Status.LIMIT
    return _Run(
        (finger,),
        traj.s,
        traj.q,
        (end,),
        (traj.event_limit if stopped else None,),
        horizon if stopped else end,
        traj.status is Status.NOT_ACHIEVABLE,
    )


@dataclass(frozen=True)
class Lookahead:
    """Velocity control run ahead from a candidate configuration.

    Attributes
    ----------
    rooms : tuple of float
        Per finger, the progress before one of its limits (joints, contact patches) is
        crossed, capped at the horizon (and at a singularity of any finger).
    q_end : (n_q,)
        The configuration when the first finger's room runs out (the next segment's end).
    limiting
        Per finger, what ends its room (a ``LimitId``, or None at the end of the look-ahead).
    """

    rooms: tuple[float, ...]
    q_end: np.ndarray
    limiting: tuple[LimitId | None, ...] = ()


def lookahead(
    problem: Problem,
    q: np.ndarray,
    motion: Motion,
    horizon: float,
    runs: Sequence[_Run | None] | None = None,
    coupled: Callable[[np.ndarray, float], float] | None = None,
) -> Lookahead | None:
    """Run velocity control from q along the motion for ``horizon`` (progress) without stopping
    at limits, and find where each finger's limits are crossed. None when the motion cannot be
    followed from q, or velocity control turns singular before the first limit (a singularity
    after it only ends the look-ahead: a revolute finger's elbow straightens long after its
    limits).

    ``runs``: the look-ahead in groups of fingers (``_run``), when some are known already (a
    jump's holding fingers are the same for every candidate); default one run of every finger.
    ``coupled``: a margin of the whole grasp ((q, above) -> m or N/N, exact where at most
    ``above``, else a bound above it; form closure, solidity) checked at the samples up to the
    first finger's room: where it is crossed, every room ends there.
    A ranking estimate: looser ODE tolerances (``LOOKAHEAD_RTOL``) than a planned segment."""
    system = problem.system
    if runs is None:
        every = tuple(range(system.m))
        runs = [_run(problem, every, np.asarray(q, dtype=float), motion, horizon)]
    if any(run is None for run in runs):
        return None
    end = min(run.end for run in runs)
    rooms = [end] * system.m
    limiting: list[LimitId | None] = [None] * system.m
    for run in runs:
        for i, room, limit in zip(run.fingers, run.rooms, run.limiting, strict=True):
            if room < rooms[i]:
                rooms[i], limiting[i] = room, limit
    first = min(rooms)
    if any(run.singular and run.end <= end for run in runs) and first >= end:
        return None  # velocity control turns singular before any limit ends the next segment

    def assembled(s: float) -> np.ndarray:
        out = np.array(q, dtype=float)
        for run in runs:
            x, start = run.at(s), 0
            for i in run.fingers:
                width = system.finger_slice(i).stop - system.finger_slice(i).start
                out[system.finger_slice(i)] = x[start : start + width]
                start += width
        return out

    if coupled is not None:  # limits of the whole grasp (form closure, solidity) on the way
        s_before: float | None = None
        for s in _grid(problem, horizon):
            if s > first:
                break
            value = coupled(assembled(s), -CROSSING_TOL)  # exact only where it is crossed
            if value < -CROSSING_TOL and s_before is not None:
                before = coupled(assembled(s_before), math.inf)
                crossing = s_before + (s - s_before) * before / (before - value)
                rooms = [min(r, crossing) for r in rooms]
                first = crossing
                break
            s_before = s
    return Lookahead(tuple(rooms), assembled(first), tuple(limiting))
