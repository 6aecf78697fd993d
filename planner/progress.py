"""A plan's progress as the planners report it.

Planners report progress through a callback ``progress(message: str)``. A message may be a
``ProgressMessage``: a ``str`` (the line printed where there is no terminal) that also says
how far the plan is (the fraction of the goal's path done, segments and jumps so far).
Callbacks that only print strings keep working; ``planner.app.progress_bar`` draws the bar.
"""

from __future__ import annotations


class ProgressMessage(str):
    """A progress line with the plan's state.

    Attributes
    ----------
    fraction
        Of the goal's path done, in [0, 1].
    segments, jumps
        Segments of the plan so far, and how many of them are jumps.
    """

    fraction: float
    segments: int
    jumps: int

    def __new__(cls, text: str, fraction: float, segments: int, jumps: int) -> ProgressMessage:
        self = super().__new__(cls, text)
        self.fraction = min(max(float(fraction), 0.0), 1.0)
        self.segments, self.jumps = int(segments), int(jumps)
        return self
