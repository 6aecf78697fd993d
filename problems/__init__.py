"""Task files: schema, safe expressions, building models from YAML; the bundled tasks."""

from hyperjump.problems.errors import InfeasibleTaskError, TaskFileError
from hyperjump.problems.load import load
from hyperjump.problems.problem import PoseGoal, Problem, RotateGoal

__all__ = ["InfeasibleTaskError", "PoseGoal", "Problem", "RotateGoal", "TaskFileError", "load"]
