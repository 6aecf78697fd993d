"""hyperjump: planning in-hand manipulation with multi-fingered hands (rolling contacts and
finger gaiting), after D. Montana, *The Kinematics of Multi-Fingered Manipulation*.

The public interface, for scripts and notebooks::

    import hyperjump as hj

    problem = hj.load("problems/baton.yaml", overrides={"half_turns": 2})
    plan = hj.plan(problem, seed=0)          # a Plan: status, segments, summary numbers
                                             # (smoothed from rest to rest; smooth=False: raw)
    if plan.status is hj.PlanStatus.PLANNED:
        hj.write_csv(plan, "baton.csv")       # the trajectory (hj.read_csv reads it back)
        hj.plot(plan, problem, "baton.png")   # joint, contact and object figures
        hj.view(plan, problem, "baton.html")  # the interactive 3-D view
    print(hj.summary(plan))                  # the numbers the CLI prints, as a dict

The names load their modules on first use, so ``import hyperjump`` stays cheap. The folders
are the subpackages, each layer importing only the ones before it: ``hyperjump.models`` (the
paper's kinematics), ``hyperjump.problems`` (task files), ``hyperjump.planner`` (the
algorithms) and ``hyperjump.cli`` (the command line).
"""

from __future__ import annotations

import importlib
from importlib import metadata
from typing import Any

try:
    __version__: str = metadata.version("hyperjump")
except metadata.PackageNotFoundError:  # run from a source tree that is not installed
    __version__ = "0+unknown"

#: Public name -> (module, attribute): what ``hyperjump.<name>`` is.
_PUBLIC: dict[str, tuple[str, str]] = {
    "load": ("hyperjump.problems.load", "load"),
    "Problem": ("hyperjump.problems.problem", "Problem"),
    "TaskFileError": ("hyperjump.problems.errors", "TaskFileError"),
    "check": ("hyperjump.planner.app.task_check", "check"),
    "plan": ("hyperjump.planner.registry", "plan"),
    "PLANNERS": ("hyperjump.planner.registry", "PLANNERS"),
    "Planner": ("hyperjump.planner.registry", "Planner"),
    "smooth": ("hyperjump.planner.timing.smooth", "smooth_plan"),
    "Plan": ("hyperjump.planner.plan", "Plan"),
    "Segment": ("hyperjump.planner.plan", "Segment"),
    "PlanStatus": ("hyperjump.planner.plan", "PlanStatus"),
    "SegmentKind": ("hyperjump.planner.plan", "SegmentKind"),
    "SegmentEnd": ("hyperjump.planner.plan", "SegmentEnd"),
    "BackOff": ("hyperjump.planner.plan", "BackOff"),
    "LimitId": ("hyperjump.models.limits", "LimitId"),
    "Goal": ("hyperjump.problems.goals", "Goal"),
    "write_csv": ("hyperjump.planner.app.plan_files", "write_csv"),
    "read_csv": ("hyperjump.planner.app.plan_files", "read_csv"),
    "summary": ("hyperjump.planner.app.plan_files", "summary"),
    "plot": ("hyperjump.planner.app.plot", "plot_plan"),
    "view": ("hyperjump.planner.app.view", "write_html"),
}

__all__ = ["__version__", *_PUBLIC]


def __getattr__(name: str) -> Any:
    """Import a public name's module on first use (PEP 562) and keep the value."""
    if name not in _PUBLIC:
        raise AttributeError(f"module 'hyperjump' has no attribute {name!r}")
    module, attribute = _PUBLIC[name]
    value = getattr(importlib.import_module(module), attribute)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_PUBLIC))
