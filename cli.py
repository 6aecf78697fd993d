"""The hyperjump command line (thin: the logic lives in the packages).

Nothing heavy is imported at module level: ``main`` imports the command line's logic inside
its own handler, so that Ctrl-C during start-up ends the run with exit 130 and one line, not
a traceback (and the libraries are imported with Ctrl-C held: ``planner.app.commands.run``).
"""

from __future__ import annotations

import sys

#: Exit status of a run stopped by Ctrl-C (128 + SIGINT).
_INTERRUPTED = 130


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``hyperjump`` command: the exit code.

    With ``argv`` (tests, a caller in Python) it runs the command and returns its code; the
    signal handlers are as they were afterwards. Without it (the console script,
    ``python -m hyperjump``) it is the program: it reads ``sys.argv`` and ends the process
    itself with the code, so that a signal at any moment, during start-up or the interpreter's
    exit included, ends it with 128 + the signal and no traceback.
    """
    if argv is not None:
        from hyperjump.planner.app.commands import run

        return run(list(argv))
    code = _INTERRUPTED
    try:
        from hyperjump.models.signals import install_handlers

        install_handlers()  # SIGTERM and SIGHUP raise too, until the process ends
        from hyperjump.planner.app.commands import run

        code = run(sys.argv[1:])
    except KeyboardInterrupt as stop:  # before run's own handlers were in place
        code = 128 + int(getattr(stop, "signum", 2))
        print("hyperjump: interrupted; nothing was written", file=sys.stderr)
    while True:  # a signal that comes while leaving only changes the code
        try:
            _leave(code)
        except KeyboardInterrupt as stop:
            code = 128 + int(getattr(stop, "signum", 2))


def _leave(code: int) -> None:
    """End the process with ``code``: from the first line on, a signal ends it at once with
    128 + its number; then the output is flushed, the ``atexit`` functions run, and the
    process exits without the interpreter's shutdown (which puts the default handlers back,
    so that a Ctrl-C then would kill it by the signal)."""
    import atexit
    import contextlib
    import os
    import signal

    def leave(signum: int, frame: object) -> None:
        os._exit(128 + signum)

    for name in ("SIGINT", "SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), leave)
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):  # a closed pipe: nothing more to say
            stream.flush()
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):
            stream.flush()
    os._exit(code)


if __name__ == "__main__":
    main()
