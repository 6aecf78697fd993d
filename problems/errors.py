"""The two ways a task file fails: it is wrong (``TaskFileError``) or its grasp does not close
(``InfeasibleTaskError``). They are siblings, not parent and child, so that a caller (the CLI:
exit code 1 for the first, 2 for the second) can tell them apart in either order."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path


class TaskFileError(ValueError):
    """A task file that cannot be read or does not follow the schema.

    The message has one line per problem, each ``<file>: <key path> = <value>: expected …``
    (or ``<file>: <key path>: missing; expected …``).

    Attributes
    ----------
    path
        The task file.
    lines
        The problems, one per line, as in the message.
    """

    def __init__(self, path: str | Path, lines: Sequence[str]) -> None:
        self.path = Path(path)
        self.lines = tuple(lines)
        super().__init__("\n".join(self.lines))


class InfeasibleTaskError(ValueError):
    """A well-formed task whose initial grasp does not close the chain (eq. 35).

    Attributes
    ----------
    path
        The task file.
    offsets
        Per finger that is off: (translation (m), rotation (rad)) of
        ``log(T_ei^{-1} T_PO)``, the mismatch between the object pose of the file and the
        object pose seen through finger i (T_ei = T_PFi T_FiO, eq. 30).
    """

    def __init__(
        self, path: str | Path, offsets: Mapping[str, tuple[float, float]], lines: Sequence[str]
    ) -> None:
        self.path = Path(path)
        self.offsets = dict(offsets)
        super().__init__("\n".join(lines))
