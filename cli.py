"""The hyperjump command line (thin: the logic lives in the packages).

Nothing heavy is imported at module level: ``main`` imports the command line's logic inside
its own handler, so that Ctrl-C during start-up ends the run with exit 130 and one line, not
a traceback (and the libraries are imported with Ctrl-C held: ``planner.cli_app.run``).
"""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``hyperjump`` command; returns the exit code.

    Called without ``argv`` (as the program: the console script, ``python -m hyperjump``) it
    reads ``sys.argv`` and, once the run is over, makes Ctrl-C, SIGTERM and SIGHUP end the
    process at once with 128 + the signal (the outputs are written by then), so that no
    signal during the interpreter's exit prints a traceback. Called with ``argv`` (tests, a
    caller in Python) the signal handlers are left as they were.
    """
    try:
        from hyperjump.planner.cli_app import run

        code = run(sys.argv[1:] if argv is None else list(argv))
    except KeyboardInterrupt as stop:  # before run's own handlers were in place
        code = 128 + int(getattr(stop, "signum", 2))
        print("hyperjump: interrupted; nothing was written", file=sys.stderr)
    if argv is None:
        _exit_on_signal()
    return code


def _exit_on_signal() -> None:
    """From now on a signal ends the process with 128 + its number, output flushed."""
    import contextlib
    import os
    import signal
    import threading

    def leave(signum: int, frame: object) -> None:
        os._exit(128 + signum)

    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):  # a closed pipe: nothing more to say
            stream.flush()
    if threading.current_thread() is not threading.main_thread():
        return
    for name in ("SIGINT", "SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), leave)


if __name__ == "__main__":
    sys.exit(main())
