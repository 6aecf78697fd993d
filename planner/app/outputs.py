"""A run's output files: checked before any work, written together at the end.

``check_output`` refuses, before planning, an output path that cannot be written: a missing
or unwritable directory, a directory, a FIFO, a device or a socket (only a regular file or a
new name is replaced), or a path that is one of the run's inputs (the task file, a mesh, the
CSV given to ``plot``), through symbolic or hard links. ``check_distinct`` refuses two
outputs on one file. A symbolic link given as an output is followed: its target is written.

``commit`` writes every output of a run as a temporary file beside its target first; only
when all of them are complete are they renamed over their targets, one after the other, with
Ctrl-C and SIGTERM held (``models.signals.deferred_signals``) so that the renames are not cut
in the middle. A failure before the renames (a full disk, an interrupt) removes the
temporary files and leaves every target as it was. It is the one writer of files:
``atomic_write`` is ``commit`` of one file (the CSV, JSON, plots, pages, batch files).
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from hyperjump.models.display import printable
from hyperjump.models.signals import deferred_signals
from hyperjump.problems.files import same_file


class OutputError(ValueError):
    """An output path that cannot be written, or that is an input (one line, with the flag)."""


@dataclass(frozen=True)
class Output:
    """An output of a run: ``flag`` (``--out``) as the user gave it (``given``), and the file
    that will be written (``path``, a symbolic link resolved)."""

    flag: str
    given: str
    path: Path


def check_output(flag: str, given: str, inputs: Iterable[str | Path] = ()) -> Output:
    """An output path, checked (see the module docstring); ``OutputError`` if it cannot be
    one. ``inputs`` are the run's input files known so far."""
    shown = f"{flag} {printable(given)}"
    path = Path(os.path.realpath(given)) if Path(given).is_symlink() else Path(given)
    directory = path.parent if str(path.parent) else Path(".")
    if not directory.is_dir():
        raise OutputError(f"{shown}: the directory {printable(str(directory))} does not exist")
    try:
        info = os.stat(path)
    except FileNotFoundError:
        info = None
    except OSError as error:
        raise OutputError(f"{shown}: cannot be written: {error.strerror or error}") from None
    if info is not None:
        if stat.S_ISDIR(info.st_mode):
            raise OutputError(f"{shown}: is a directory")
        if not stat.S_ISREG(info.st_mode):
            raise OutputError(
                f"{shown}: is not a regular file (a FIFO, a device or a socket); expected a file "
                "to replace or a new name"
            )
        if not os.access(path, os.W_OK):
            raise OutputError(f"{shown}: the file is not writable")
    _probe(directory, shown)
    for source in inputs:
        check_not_input(Output(flag, given, path), source)
    return Output(flag, given, path)


def _probe(directory: Path, shown: str) -> None:
    """Create and remove a temporary file in ``directory`` (catches a read-only file system
    and missing permissions, which ``os.access`` does not for root)."""
    try:
        fd, name = tempfile.mkstemp(dir=directory, prefix=".hyperjump-probe-", suffix=".tmp")
    except OSError as error:
        raise OutputError(
            f"{shown}: cannot write in {printable(str(directory))}: {error.strerror or error}"
        ) from None
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(name)


def check_not_input(output: Output, source: str | Path) -> None:
    """``OutputError`` when ``output`` would replace the input file ``source``."""
    if same_file(output.path, source) or same_file(output.given, source):
        raise OutputError(
            f"{output.flag} {printable(output.given)}: is an input of this run "
            f"({printable(str(source))}); expected another file"
        )


def check_distinct(outputs: Sequence[Output]) -> None:
    """``OutputError`` when two outputs would write one file."""
    for k, a in enumerate(outputs):
        for b in outputs[:k]:
            if same_file(a.path, b.path):
                raise OutputError(
                    f"{a.flag} {printable(a.given)} and {b.flag} {printable(b.given)}: the same "
                    "file; expected a file of its own for each output"
                )


def commit(files: Sequence[tuple[Path, str | bytes]]) -> None:
    """Write ``files`` (each a path and its text or bytes) together (the module docstring).

    Raises
    ------
    OSError
        A temporary file could not be written (nothing was replaced), or a rename failed
        (the outputs renamed before it are written, the others are as they were).
    """
    temporaries: list[tuple[str, Path]] = []
    try:
        for path, data in files:
            temporaries.append((_temporary(path, data), path))
        with deferred_signals():
            while temporaries:
                tmp, path = temporaries[0]
                os.replace(tmp, path)
                temporaries.pop(0)
    finally:
        for tmp, _ in temporaries:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


def atomic_write(path: str | Path, data: str | bytes) -> None:
    """Write one file (text as UTF-8, or bytes) atomically: ``commit`` of it alone. On any
    error (including KeyboardInterrupt) no temporary file is left and an existing ``path``
    stays byte for byte as it was; the error propagates."""
    commit([(Path(path), data)])


def _temporary(path: Path, data: str | bytes) -> str:
    """A complete, synced temporary copy of ``data`` beside ``path``, with ``path``'s mode (or
    the default one for a new file); its name is returned."""
    directory = path.parent if str(path.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{path.name}.", suffix=".tmp")
    complete = False
    try:
        with os.fdopen(fd, "wb") as stream:
            stream.write(data.encode("utf-8") if isinstance(data, str) else data)
            stream.flush()
            os.fsync(stream.fileno())
        mode = path.stat().st_mode & 0o777 if path.exists() else _default_mode()
        os.chmod(tmp, mode)
        complete = True
    finally:
        if not complete:  # an error or an interrupt: no temporary file is left
            with contextlib.suppress(OSError):
                os.unlink(tmp)
    return tmp


def _default_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask
