"""The command line's logic: argument parsing and exit codes (``cli.main`` calls ``run``).

Exit codes: 0 success, 1 bad input, 2 infeasible, 3 internal error.
"""

from __future__ import annotations

import argparse
import logging
import sys

EXIT_OK, EXIT_BAD_INPUT, EXIT_INFEASIBLE, EXIT_INTERNAL = 0, 1, 2, 3


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hyperjump",
        description="Planner for multi-fingered in-hand manipulation (Montana's kinematics).",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks and debug logs")
    commands = parser.add_subparsers(dest="command", required=True)
    commands.add_parser(
        "selfcheck",
        help="build the baton of §3.5 at configuration (a), compile the kernels, report",
    )
    return parser


def run(argv: list[str]) -> int:
    """Parse ``argv``, run the command, return the exit code (never raises for bad input)."""
    try:
        args = _parser().parse_args(argv)
    except SystemExit as stop:  # argparse has printed its message
        return EXIT_OK if stop.code == 0 else EXIT_BAD_INPUT
    logging.basicConfig(
        level=logging.DEBUG if args.debug else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        if args.command == "selfcheck":
            return _selfcheck()
    except Exception as error:  # the last line of defence: no traceback unless --debug
        if args.debug:
            raise
        print(f"hyperjump: internal error: {type(error).__name__}: {error}", file=sys.stderr)
        return EXIT_INTERNAL
    return EXIT_BAD_INPUT


def _selfcheck() -> int:
    from planner.selfcheck import run_selfcheck

    result = run_selfcheck()
    print("baton (§3.5) at configuration (a), r_o = 0.01 m, r_f = 0.008 m, h = 0.1 m")
    print(f"  closure residual (eq. 35)      {result.closure_residual:.2e} m|rad")
    print(f"  rank [J~_c; Q~] (eq. 45)       {result.rank} of {result.n_contact_velocities}")
    kind = "generated C" if result.compiled else "CasADi (no C compiler)"
    print(f"  closure + Jacobian kernel      {result.call_us:.2f} µs per call ({kind})")
    print("  ok" if result.ok else "  FAILED")
    return EXIT_OK if result.ok else EXIT_INTERNAL
