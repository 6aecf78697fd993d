"""Signals that must not be lost: holding Ctrl-C (and SIGTERM, SIGHUP) over code that would
swallow them.

trimesh catches ``BaseException`` around its optional imports and in several methods (trimesh
4-5: 52 modules), so a KeyboardInterrupt raised inside it is caught, turned into an object
that fails later, or dropped, and the run goes on (measured: a plan interrupted while trimesh
imported scipy wrote its output and exited 0). ``deferred_signals`` runs such code with
Python handlers that only record the signal; when the block ends the old handlers are back
and a recorded signal is raised again, so it acts as if it had arrived just then.

The command line ends on Ctrl-C, SIGTERM and SIGHUP alike: ``install_handlers`` makes the
last two raise ``Terminated``, a KeyboardInterrupt, and ``exit_status`` gives the shell's
code (128 + the signal). Native code may still swallow the exception raised in a Python
callback it calls (CasADi's IPOPT interface turns it into a failed solve and a warning,
measured with CasADi 3.7): the handlers also record the signal, and ``raise_if_received``,
called where a phase ends (after planning, before writing), raises it again.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

#: The signals held: interrupt, terminate, hang-up.
HELD = tuple(
    getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name)
)


@contextlib.contextmanager
def deferred_signals() -> Iterator[None]:
    """Hold ``HELD`` for the block; re-raise the first one that came when it ends.

    Only the main thread can set handlers: elsewhere the block runs as it is (Python runs
    signal handlers in the main thread anyway).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []

    def record(signum: int, frame: object) -> None:
        caught.append(signum)

    previous = {}
    try:
        for held in HELD:
            previous[held] = signal.signal(held, record)
        yield
    finally:
        for held, handler in previous.items():
            signal.signal(held, signal.SIG_DFL if handler is None else handler)
        if caught:
            signal.raise_signal(caught[0])


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP (``signum``), raised like Ctrl-C's KeyboardInterrupt so that every
    ``except KeyboardInterrupt`` (and ``finally``) treats the three alike."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def exit_status(stop: KeyboardInterrupt) -> int:
    """The shell's exit status of a run ended by ``stop``: 128 + the signal (130 for Ctrl-C,
    143 for SIGTERM, 129 for SIGHUP)."""
    return 128 + int(getattr(stop, "signum", signal.SIGINT))


#: The signals the handlers of ``install_handlers`` received (the first one counts).
_received: list[int] = []


def _stop(signum: int) -> KeyboardInterrupt:
    return KeyboardInterrupt() if signum == signal.SIGINT else Terminated(signum)


def _handler(signum: int, frame: object) -> None:
    _received.append(signum)
    raise _stop(signum)


def raise_if_received() -> None:
    """Raise the signal a handler received, even if the exception it raised then was
    swallowed by native code (see the module docstring)."""
    if _received:
        raise _stop(_received[0])


def install_handlers() -> dict[int, object] | None:
    """Ctrl-C raises KeyboardInterrupt, SIGTERM and SIGHUP raise ``Terminated``, each
    recorded for ``raise_if_received`` (cleared now); returns the handlers they replace
    (None off the main thread, where nothing is changed)."""
    if threading.current_thread() is not threading.main_thread():
        return None
    _received.clear()
    return {held: signal.signal(held, _handler) for held in HELD}


def restore_handlers(previous: dict[int, object] | None) -> None:
    """Put back what ``install_handlers`` replaced."""
    for held, handler in (previous or {}).items():
        signal.signal(held, signal.SIG_DFL if handler is None else handler)  # type: ignore[arg-type]
