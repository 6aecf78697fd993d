"""The command line's logic: argument parsing and exit codes (``cli.main`` calls ``run``).

Commands: ``selfcheck``, ``check TASK.yaml``, ``plan TASK.yaml``, ``plot PLAN.csv``,
``view PLAN.csv --task TASK.yaml --html PLAN.html``.

Exit codes: 0 success (planned, or every check holds), 1 bad input (a missing or unreadable
file, the schema, a value, ``--set`` syntax, a CSV that is not a plan), 2 infeasible (the
initial grasp does not close, a limit or test fails at the start, or no plan was found; the
reason is printed), 3 internal error, 130 interrupted (Ctrl-C). Errors go to stderr as one
clear message; ``--debug`` shows tracebacks. Outputs are written only after success, each
atomically: a failed or interrupted run leaves existing files as they were.
"""

from __future__ import annotations

import argparse
import logging
import math
import os
import re
import sys
import time
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import Any

EXIT_OK, EXIT_BAD_INPUT, EXIT_INFEASIBLE, EXIT_INTERNAL = 0, 1, 2, 3
#: Exit code of a run stopped by Ctrl-C (128 + SIGINT, the shell's convention).
EXIT_INTERRUPTED = 130

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*$")


class BadInput(Exception):
    """Input the user must fix (exit 1); the message says what and where."""


class Infeasible(Exception):
    """A well-formed task that cannot be planned from or that fails a check (exit 2)."""


# ---------------------------------------------------------------- parsing


def _parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument(
        "--debug",
        action="store_true",
        default=argparse.SUPPRESS,
        help="show tracebacks and debug logs",
    )
    parser = argparse.ArgumentParser(
        prog="hyperjump",
        description="Planner for multi-fingered in-hand manipulation (Montana's kinematics).",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks and debug logs")
    commands = parser.add_subparsers(dest="command", required=True)
    commands.add_parser(
        "selfcheck",
        parents=[common],
        help="build the baton of §3.5 at configuration (a), compile the kernels, report",
    )
    overrides = argparse.ArgumentParser(add_help=False)
    overrides.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="replace a task parameter (an expression, as in the file; repeatable)",
    )

    check = commands.add_parser(
        "check",
        parents=[common, overrides],
        help="validate a task without planning: schema, closure, limits, eq. 45 rank, closure",
    )
    check.add_argument("task", metavar="TASK.yaml")

    plan = commands.add_parser(
        "plan", parents=[common, overrides], help="plan a task and write the trajectory"
    )
    plan.add_argument("task", metavar="TASK.yaml")
    plan.add_argument("--out", metavar="PLAN.csv", help="write the trajectory as CSV")
    plan.add_argument("--seed", type=int, help="planner seed (default: the task's)")
    plan.add_argument("--time-limit", type=_positive, metavar="S", help="planning time limit in s")
    plan.add_argument("--plot", metavar="FIG.png", help="write the figures as PNG")
    plan.add_argument("--json", metavar="SUMMARY.json", help="write the summary as JSON")
    plan.add_argument("--html", metavar="PLAN.html", help="write the interactive 3-D view")
    plan.add_argument("--quiet", action="store_true", help="no progress on stderr")
    plan.add_argument(
        "--smooth",
        action="store_true",
        help="smooth every velocity segment with CasADi (same ends and durations)",
    )

    plot = commands.add_parser(
        "plot", parents=[common, overrides], help="draw the figures of a written plan"
    )
    plot.add_argument("plan_csv", metavar="PLAN.csv")
    plot.add_argument("--out", metavar="FIG.png", help="default: PLAN.png beside the CSV")
    plot.add_argument("--task", metavar="TASK.yaml", help="the task, for shapes and units")

    view = commands.add_parser(
        "view",
        parents=[common, overrides],
        help="write a written plan's interactive 3-D view: one HTML file that plays offline",
    )
    view.add_argument("plan_csv", metavar="PLAN.csv")
    view.add_argument("--task", metavar="TASK.yaml", required=True, help="the plan's task")
    view.add_argument("--html", metavar="PLAN.html", help="default: PLAN.html beside the CSV")
    return parser


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a positive time in s, got {text!r}")
    return value


def parse_overrides(items: Sequence[str]) -> dict[str, str]:
    """``NAME=VALUE`` strings -> {name: expression}; the expressions are evaluated by the
    loader in the task file's scope (``models.expression``), like the file's own numbers."""
    from hyperjump.models.expression import ExpressionError, evaluate

    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        name, value = name.strip(), value.strip()
        if not sep or not _NAME.match(name) or not value:
            raise BadInput(f"--set {item!r}: expected NAME=VALUE, e.g. --set r_o=0.013")
        try:  # the syntax now; the names are checked by the loader, which knows them
            evaluate(value, {})
        except ExpressionError as error:
            if "unknown name" not in str(error):
                raise BadInput(f"--set {item!r}: {error}") from None
        if name in out:
            raise BadInput(f"--set {item!r}: {name} is set twice")
        out[name] = value
    return out


# ---------------------------------------------------------------- running


def run(argv: list[str]) -> int:
    """Parse ``argv``, run the command, return the exit code (never raises for bad input)."""
    try:
        args = _parser().parse_args(argv)
    except SystemExit as stop:  # argparse has printed its message
        return EXIT_OK if stop.code == 0 else EXIT_BAD_INPUT
    debug = bool(getattr(args, "debug", False))
    logging.basicConfig(
        level=logging.DEBUG if debug else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    from hyperjump.problems import InfeasibleTaskError, TaskFileError

    commands = {
        "selfcheck": _selfcheck,
        "check": _check,
        "plan": _plan,
        "plot": _plot,
        "view": _view,
    }
    try:
        return commands[args.command](args)
    except (BadInput, TaskFileError) as error:
        if debug:  # the traceback too, and still the exit code of the outcome
            traceback.print_exc()
        print(f"hyperjump: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (Infeasible, InfeasibleTaskError) as error:
        if debug:
            traceback.print_exc()
        print(f"hyperjump: infeasible: {error}", file=sys.stderr)
        return EXIT_INFEASIBLE
    except BrokenPipeError:  # stdout closed early (e.g. piped into head): not an error
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 -- silence the flush at exit
        return EXIT_OK
    except KeyboardInterrupt:
        print("hyperjump: interrupted; nothing was written", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as error:  # the last line of defence: no traceback unless --debug
        if debug:
            traceback.print_exc()
        print(f"hyperjump: internal error: {type(error).__name__}: {error}", file=sys.stderr)
        return EXIT_INTERNAL


def _load(task: str, overrides: Sequence[str]):
    from hyperjump.problems import load

    return load(task, parse_overrides(overrides))


def _output(path: str | None, what: str) -> Path | None:
    """An output path, checked before any work: its directory must exist."""
    if path is None:
        return None
    out = Path(path)
    if not out.parent.is_dir():
        raise BadInput(f"{what} {path}: the directory {out.parent} does not exist")
    if out.is_dir():
        raise BadInput(f"{what} {path}: is a directory")
    return out


# ---------------------------------------------------------------- selfcheck


def _selfcheck(args: argparse.Namespace) -> int:
    from hyperjump.planner.selfcheck import run_selfcheck

    result = run_selfcheck()
    print("baton (§3.5) at configuration (a), r_o = 0.01 m, r_f = 0.008 m, h = 0.1 m")
    print(f"  closure residual (eq. 35)      {result.closure_residual:.2e} m|rad")
    print(f"  rank [J~_c; Q~] (eq. 45)       {result.rank} of {result.n_contact_velocities}")
    kind = "generated C" if result.compiled else "CasADi (no C compiler)"
    print(f"  closure + Jacobian kernel      {result.call_us:.2f} µs per call ({kind})")
    print("  ok" if result.ok else "  FAILED")
    return EXIT_OK if result.ok else EXIT_INTERNAL


# ---------------------------------------------------------------- check


def _check(args: argparse.Namespace) -> int:
    import numpy as np

    from hyperjump.models.tolerances import CLOSURE_TOL, FORCE_CLOSURE_TOL, START_MARGIN_TOL
    from hyperjump.planner.trajectory import problem_margins

    problem = _load(args.task, args.overrides)
    system, q0 = problem.system, problem.q0
    failures: list[str] = []

    def line(label: str, value: str, ok: bool) -> None:
        print(f"  {label:<34} {value:<34} {'ok' if ok else 'FAILED'}")

    print(f"{problem.name} ({problem.path}): the initial grasp, {system.m} fingers")
    residual = float(np.abs(np.asarray(system.closure_residual(q0))).max(initial=0.0))
    ok = residual <= CLOSURE_TOL
    line("closure residual (eq. 35)", f"{residual:.2e} m|rad (tol {CLOSURE_TOL:g})", ok)
    if not ok:
        failures.append(f"closure residual {residual:.3g} above {CLOSURE_TOL:g}")
    rank = system.kinematic_determination(q0)
    determined = "determined" if rank.determined else f"deficient by {rank.deficiency}"
    line(
        "rank [J~_c; Q~] (eq. 45)",
        f"{rank.rank} of {rank.n_contact_velocities}: {determined}",
        rank.determined,
    )
    if not rank.determined:
        failures.append(
            f"the contact velocities are not kinematically determined (eq. 45 rank "
            f"{rank.rank} of {rank.n_contact_velocities}, deficiency {rank.deficiency})"
        )
    report = problem_margins(problem)(q0)
    closure = [m for m in report.margins if m.kind == "form_closure"]
    for m in closure:
        ok = m.value > FORCE_CLOSURE_TOL
        line(f"form closure ({m.where})", f"margin {m.value:.3g} N/N", ok)
        if not ok:
            failures.append(f"no frictional form closure of {m.where} (margin {m.value:.3g})")
    print("  generalized joint limits (signed margins, > 0 inside):")
    for m in report.margins:
        if m.kind == "form_closure":
            continue
        ok = m.value >= -START_MARGIN_TOL
        unit = "m" if m.unit == "m" else m.unit
        line(f"  {m.kind} {m.where}", f"{m.value:.4g} {unit}", ok)
        if not ok:
            failures.append(f"{m.kind}:{m.where} is crossed (margin {m.value:.3g} {unit})")
    tightest = report.tightest
    print(f"  tightest: {tightest.kind}:{tightest.where} = {tightest.value:.3g} {tightest.unit}")
    if failures:
        raise Infeasible("; ".join(failures))
    print("  ok")
    return EXIT_OK


# ---------------------------------------------------------------- plan


def _plan(args: argparse.Namespace) -> int:
    from hyperjump.planner import trajectory

    out = _output(args.out, "--out")
    figure = _output(args.plot, "--plot")
    summary_path = _output(args.json, "--json")
    page = _output(args.html, "--html")
    problem = _load(args.task, args.overrides)
    try:
        from hyperjump.planner.search import plan as search_plan
    except ImportError as error:
        raise RuntimeError(f"the planner (planner.search) is not available: {error}") from None

    def progress(message: str) -> None:
        if not args.quiet:
            print(f"hyperjump: {message}", file=sys.stderr, flush=True)

    start = time.perf_counter()
    result = search_plan(problem, seed=args.seed, time_limit=args.time_limit, progress=progress)
    if args.smooth and result.segments:
        from hyperjump.planner.search import smooth_plan

        result = smooth_plan(problem, result, progress)
    elapsed = time.perf_counter() - start
    info = trajectory.summary(result)
    _print_summary(problem, info, elapsed)
    from hyperjump.planner.plan import PlanStatus

    if result.status is not PlanStatus.PLANNED:
        raise Infeasible(f"{result.reason or 'no plan found'} (no output written)")
    # Everything is rendered in memory first: a failure here writes nothing.
    texts: list[tuple[Path, Any, bool]] = []
    if out is not None:
        texts.append((out, trajectory.csv_text(result), False))
    if summary_path is not None:
        texts.append((summary_path, trajectory.json_text(info), False))
    if figure is not None:
        from hyperjump.planner.plot import render_png

        texts.append((figure, render_png(result, problem), True))
    if page is not None:
        from hyperjump.planner.view import render_html

        texts.append((page, render_html(result, problem), False))
    for path, data, binary in texts:
        trajectory.atomic_write(path, lambda stream, data=data: stream.write(data), binary)
    if texts:
        print(f"  written           {', '.join(str(p) for p, _, _ in texts)}")
    return EXIT_OK


def _print_summary(problem: Any, info: dict[str, Any], elapsed: float) -> None:
    released = [r for r in info["released"] if r]
    print(f"{problem.name}: {info['outcome']}" + (f" ({info['reason']})" if info["reason"] else ""))
    jumps = f"{info['jumps']} jumps" + (f" ({', '.join(released)})" if released else "")
    print(f"  segments          {info['segments']}: {info['velocity_segments']} velocity, {jumps}")
    angle = info["object_angle_rad"]
    print(
        f"  object motion     {angle:+.6g} rad ({math.degrees(angle):+.2f}°) about the goal "
        f"axis; rotated {info['object_rotation_rad']:.6g} rad, moved "
        f"{info['object_translation_m']:.3g} m"
    )
    print(f"  closure residual  {info['max_closure_residual']:.3g} m|rad (eq. 35, largest)")
    print(f"  eq. 45 residual   {info['max_rolling_residual']:.3g} m/s|rad/s (largest)")
    if info["min_margin"] is None:
        print("  smallest margin   (no samples)")
    else:
        print(f"  smallest margin   {info['min_margin']:.3g} at {info['min_margin_where']}")
    print(
        f"  time              {elapsed:.2f} s (planning {info['planning_time_s']:.2f} s, "
        f"seed {info['seed']})"
    )


# ---------------------------------------------------------------- plot


def _plot(args: argparse.Namespace) -> int:
    from hyperjump.planner.plot import plot_plan
    from hyperjump.planner.trajectory import read_csv

    source = Path(args.plan_csv)
    out = _output(args.out, "--out") or source.with_suffix(".png")
    if not source.is_file():
        raise BadInput(f"{source}: no such plan file")
    if args.overrides and args.task is None:
        raise BadInput("--set needs --task")
    problem = None if args.task is None else _load(args.task, args.overrides)
    joint_names = None
    if problem is not None:
        joint_names = [[j.name for j in f.chain.joints] for f in problem.system.fingers]
    try:
        plan = read_csv(source, joint_names=joint_names)
    except (ValueError, UnicodeDecodeError) as error:
        raise BadInput(str(error)) from None
    if not plan.segments:
        raise BadInput(f"{source}: the plan has no samples to plot")
    if problem is not None:
        names = tuple(f.name for f in problem.system.fingers)
        if names != plan.finger_names:
            raise BadInput(
                f"{args.task}: its fingers {', '.join(names)} do not match the plan's "
                f"{', '.join(plan.finger_names)}"
            )
    plot_plan(plan, problem, out)
    print(f"hyperjump: wrote {out}")
    return EXIT_OK


# ---------------------------------------------------------------- view


def _read_plan(source: Path, problem: Any, task: str) -> Any:
    """The plan in ``source`` (a CSV) with the joint names of ``problem``; BadInput for a file
    that is not a plan or whose fingers are not the task's."""
    from hyperjump.planner.trajectory import read_csv

    joint_names = [[j.name for j in f.chain.joints] for f in problem.system.fingers]
    try:
        plan = read_csv(source, joint_names=joint_names)
    except (ValueError, UnicodeDecodeError) as error:
        raise BadInput(str(error)) from None
    if not plan.segments:
        raise BadInput(f"{source}: the plan has no samples")
    names = tuple(f.name for f in problem.system.fingers)
    if names != plan.finger_names:
        raise BadInput(
            f"{task}: its fingers {', '.join(names)} do not match the plan's "
            f"{', '.join(plan.finger_names)}"
        )
    return plan


def _view(args: argparse.Namespace) -> int:
    from hyperjump.planner.trajectory import atomic_write
    from hyperjump.planner.view import render_html

    source = Path(args.plan_csv)
    out = _output(args.html, "--html") or source.with_suffix(".html")
    if not source.is_file():
        raise BadInput(f"{source}: no such plan file")
    problem = _load(args.task, args.overrides)
    plan = _read_plan(source, problem, args.task)
    try:
        page = render_html(plan, problem)
    except ValueError as error:  # the plan and the task do not fit together
        raise BadInput(f"{source} with {args.task}: {error}") from None
    atomic_write(out, lambda stream: stream.write(page))
    print(f"hyperjump: wrote {out} ({len(page.encode()) / 1e6:.2f} MB)")
    return EXIT_OK
