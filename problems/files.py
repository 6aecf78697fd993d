"""Reading input files with a size limit: a task, a sweep, a mesh, a plan's CSV.

A path given by a user may name a FIFO (opening it for reading blocks until a writer comes),
a device (``/dev/zero`` never ends), a directory or a huge file. ``read_limited`` opens
without blocking, refuses anything but a regular file and reads at most a bound.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path


class InputFileError(ValueError):
    """A file that is not a regular file, or larger than the bound."""


def read_limited(path: str | Path, limit: int) -> bytes:
    """The bytes of the regular file ``path``, at most ``limit`` of them.

    Raises
    ------
    OSError
        The file cannot be opened or read (missing, no permission).
    InputFileError
        It is not a regular file (a directory, a FIFO, a device, a socket) or it holds more
        than ``limit`` bytes (the message says which).
    """
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    fd = os.open(path, flags)
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise InputFileError(f"not a regular file ({_kind(info.st_mode)})")
        if info.st_size > limit:
            raise InputFileError(f"larger than {limit} bytes ({info.st_size} bytes)")
        chunks, size = [], 0
        while size <= limit:  # the size may have changed since fstat
            chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        if size > limit:
            raise InputFileError(f"larger than {limit} bytes")
        return b"".join(chunks)
    finally:
        os.close(fd)


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a file"


def same_file(a: str | Path, b: str | Path) -> bool:
    """Whether two paths name one file (through symbolic and hard links); False when either
    does not exist."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)
