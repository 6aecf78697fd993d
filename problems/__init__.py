"""Task files: schema, safe expressions, building models from YAML; the bundled tasks."""

from problems.errors import InfeasibleTaskError, TaskFileError
from problems.load import load
from problems.problem import PoseGoal, Problem, RotateGoal

__all__ = ["InfeasibleTaskError", "PoseGoal", "Problem", "RotateGoal", "TaskFileError", "load"]
