"""The hyperjump command line (thin: the logic lives in the packages)."""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``hyperjump`` command; returns the exit code."""
    from hyperjump.planner.cli_app import run

    return run(sys.argv[1:] if argv is None else argv)


if __name__ == "__main__":
    sys.exit(main())
