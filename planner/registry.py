"""The planners by name, and ``plan``: choose one, run it, check what it returns.

A planner is an object with a ``name``, a one-line ``description``, ``applies(problem)``
(None when it can plan the task, else the reason it cannot) and
``plan(problem, *, seed, time_limit, progress) -> Plan`` (an infeasible task is a plan with
``PlanStatus.INFEASIBLE`` and a reason, never an exception): the ``Planner`` protocol.
``plan`` and ``choose`` take a planner by its name or as such an object (one of the
``PLANNERS`` or not). ``PLANNERS`` lists them in the order ``plan`` tries them when the task
does not name one:

* ``within_mode``: a parallel mechanism (every contact adhesive or rigid): OMPL on its closure
  manifold (``planner.search.within_mode``);
* ``gaiting``: rolling contacts and finger gaiting (``planner.search.gaiting``).

A new planner goes in a module of its own and one line here.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from typing import Protocol

from hyperjump.planner.plan import Plan, PlanStatus
from hyperjump.planner.search.gaiting import GaitingPlanner
from hyperjump.planner.search.within_mode import WithinModePlanner
from hyperjump.problems import Problem
from hyperjump.problems.schema import MAX_TIME_LIMIT


class Planner(Protocol):
    """What ``plan`` needs of a planner (see the module docstring)."""

    name: str
    description: str

    def applies(self, problem: Problem) -> str | None: ...

    def plan(
        self,
        problem: Problem,
        *,
        seed: int,
        time_limit: float,
        progress: Callable[[str], None] | None = None,
    ) -> Plan: ...


#: The planners, in the order they are tried.
PLANNERS: dict[str, Planner] = {p.name: p for p in (WithinModePlanner(), GaitingPlanner())}


class UnknownPlanner(ValueError):
    """A planner name that is not in ``PLANNERS``."""


def choose(problem: Problem, planner: str | Planner | None = None) -> tuple[Planner | None, str]:
    """The planner for a task: ``planner`` (a name of ``PLANNERS`` or a ``Planner``; default
    the task's ``planner.name``) if given, else the first of ``PLANNERS`` that applies.
    Returns (the planner, "") or (None, why none can).

    Raises
    ------
    UnknownPlanner
        When the name is not a planner's.
    """
    planner = planner if planner is not None else problem.settings.name
    if isinstance(planner, str):
        if planner not in PLANNERS:
            raise UnknownPlanner(f"planner {planner!r}: expected one of {', '.join(PLANNERS)}")
        planner = PLANNERS[planner]
    if planner is not None:
        reason = planner.applies(problem)
        return (None, f"planner {planner.name}: {reason}") if reason else (planner, "")
    reasons = []
    for planner in PLANNERS.values():
        reason = planner.applies(problem)
        if reason is None:
            return planner, ""
        reasons.append(f"{planner.name}: {reason}")
    return None, "no planner applies: " + "; ".join(reasons)


def plan(
    problem: Problem,
    *,
    planner: str | Planner | None = None,
    seed: int | None = None,
    time_limit: float | None = None,
    progress: Callable[[str], None] | None = None,
    smooth: bool | None = None,
    smooth_fallback: bool = False,
) -> Plan:
    """Plan a task, smooth it and check the plan (``planner.verify``): a plan whose samples
    or trajectory break a limit of the task or miss its goal is returned infeasible, with
    what it breaks.

    A planned plan is smoothed (``planner.timing.smooth.smooth_plan``: every velocity segment at
    rest at both ends, the joint velocity and acceleration limits on its whole trajectory)
    unless ``smooth`` (default the task's ``planner.timing.smooth``) is false; an infeasible one is
    returned as the planner left it. ``Plan.timings`` has the smoothing's wall time
    (``smoothing``) besides the planner's stages; ``Plan.planning_time_s`` is the planner's.

    Parameters
    ----------
    problem
        The task (``problems.load``).
    planner
        A planner's name (``PLANNERS``) or a ``Planner`` object; default the task's, else the
        first that applies.
    seed
        The random seed (default the task's).
    time_limit
        A safety net (s), default the task's: planning stops there, infeasible.
    progress
        Called with a one-line message after every segment.
    smooth
        Smooth the plan; None: the task's setting.
    smooth_fallback
        Keep a velocity segment that cannot be smoothed as planned (said in
        ``Plan.smoothing``) instead of returning the plan infeasible.
    """
    from hyperjump.planner.verify import verify

    started = time.perf_counter()
    seed = problem.seed if seed is None else int(seed)
    limit = problem.time_limit if time_limit is None else float(time_limit)
    if not (math.isfinite(limit) and 0 < limit <= MAX_TIME_LIMIT):  # OMPL ends at once beyond
        raise ValueError(f"time_limit: expected a time in (0, {MAX_TIME_LIMIT:g}] s, got {limit!r}")
    chosen, reason = choose(problem, planner)
    if chosen is None:
        system = problem.system
        return Plan(
            PlanStatus.INFEASIBLE,
            reason,
            tuple(f.name for f in system.fingers),
            tuple(tuple(j.name for j in f.chain.joints) for f in system.fingers),
            seed=seed,
            planning_time_s=time.perf_counter() - started,
        )
    result = chosen.plan(problem, seed=seed, time_limit=limit, progress=progress)
    timings = dict(result.timings)
    smooth = problem.settings.smooth if smooth is None else bool(smooth)
    if smooth and result.status is PlanStatus.PLANNED and result.segments:
        from hyperjump.planner.timing.smooth import smooth_plan

        smoothing_from = time.perf_counter()
        result = smooth_plan(problem, result, progress, fallback=smooth_fallback)
        timings["smoothing"] = time.perf_counter() - smoothing_from
    checked_from = time.perf_counter()
    checked = verify(problem, result)
    timings["verify"] = time.perf_counter() - checked_from
    return dataclasses.replace(checked, timings=timings)
