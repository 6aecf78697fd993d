"""The planner's one exception for a task that cannot be planned."""

from __future__ import annotations


class Infeasible(Exception):
    """A well-formed task that cannot be planned from, or whose plan fails a check: the
    search cannot go on (the message is the reason), and the command line exits 2."""
