"""Task files: schema, safe expressions, building models from YAML; the bundled tasks."""

from hyperjump.problems.errors import InfeasibleTaskError, TaskFileError
from hyperjump.problems.goals import Goal, OrientGoal, PoseGoal, RotateGoal, WaypointsGoal
from hyperjump.problems.load import load
from hyperjump.problems.problem import PlannerSettings, Problem

__all__ = [
    "Goal",
    "InfeasibleTaskError",
    "OrientGoal",
    "PlannerSettings",
    "PoseGoal",
    "Problem",
    "RotateGoal",
    "TaskFileError",
    "WaypointsGoal",
    "load",
]
