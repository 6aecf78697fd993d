"""A plan's progress as a person reads it: a bar on a terminal, lines elsewhere.

Planners report progress through a callback ``progress(message: str)``; a
``planner.progress.ProgressMessage`` also says how far the plan is, which the bar shows.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable, Iterator
from typing import Any

from hyperjump.planner.progress import ProgressMessage


@contextlib.contextmanager
def progress_reporter(label: str, quiet: bool = False) -> Iterator[Callable[[str], None]]:
    """A progress callback for the command line.

    On a terminal (stderr), a tqdm bar: the percentage of the goal's path done, segments,
    jumps and the elapsed time; log records are printed above it (``logging_redirect_tqdm``).
    Elsewhere one line per message, ``hyperjump: <message>``. Nothing with ``quiet``.
    """
    if quiet:
        yield lambda message: None
        return
    if not sys.stderr.isatty():

        def line(message: str) -> None:
            print(f"hyperjump: {message}", file=sys.stderr, flush=True)

        yield line
        return
    from tqdm import tqdm
    from tqdm.contrib.logging import logging_redirect_tqdm

    bar: Any = tqdm(
        total=100,
        desc=label,
        unit="%",
        file=sys.stderr,
        dynamic_ncols=True,
        bar_format="{desc}: {percentage:3.0f}%|{bar}| {postfix} [{elapsed}]",
        postfix="segments 0, jumps 0",
    )

    def update(message: str) -> None:
        if isinstance(message, ProgressMessage):
            bar.n = round(100 * message.fraction, 1)
            bar.set_postfix_str(f"segments {message.segments}, jumps {message.jumps}")
        else:  # a stage without a position on the path (smoothing, a back-off): its line
            bar.write(f"hyperjump: {message}", file=sys.stderr)
        bar.refresh()

    try:
        with logging_redirect_tqdm():
            yield update
    finally:
        bar.close()
