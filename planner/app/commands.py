"""The command line's logic: argument parsing and exit codes (``cli.main`` calls ``run``).

Commands: ``selfcheck``, ``check TASK.yaml``, ``plan TASK.yaml``, ``plot PLAN.csv``,
``view PLAN.csv --task TASK.yaml --html PLAN.html``,
``batch SWEEP.yaml --out RESULTS_DIR`` (and ``batch --summary RESULTS_DIR``).

Exit codes: 0 success (planned, or every check holds), 1 bad input (a missing or unreadable
file, the schema, a value, ``--set`` syntax, a CSV that is not a plan, an output that cannot
be written or that is an input), 2 infeasible (the initial grasp does not close, a limit or
test fails at the start, or no plan was found; the reason is printed), 3 internal error (a
bug), 130 interrupted (Ctrl-C), 143 terminated (SIGTERM), 129 hung up (SIGHUP). Errors go to
stderr as one clear line per problem, escaped (no control characters) and cut; ``--debug``
shows tracebacks and the libraries' warnings, which are otherwise silenced. Output paths
are checked before any work (``planner.app.outputs``); outputs are written only after success,
all together: a failed or interrupted run leaves existing files as they were. With
``--partial PATH`` an infeasible plan writes what it found to PATH (and its JSON summary).
"""

from __future__ import annotations

import argparse
import logging
import math
import os
import re
import signal
import sys
import time
import traceback
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hyperjump.models.display import printable_lines, shown
from hyperjump.models.signals import (
    deferred_signals,
    exit_status,
    install_handlers,
    raise_if_received,
    restore_handlers,
)
from hyperjump.planner.errors import Infeasible

EXIT_OK, EXIT_BAD_INPUT, EXIT_INFEASIBLE, EXIT_INTERNAL = 0, 1, 2, 3
#: Exit code of a run stopped by Ctrl-C (128 + SIGINT, the shell's convention).
EXIT_INTERRUPTED = 130

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*$")

#: Most lines of one error message printed (one per problem); the rest are counted.
MAX_MESSAGE_LINES = 40

#: The outputs this run has written (for the message when it is interrupted afterwards).
_written: list[str] = []


class BadInput(Exception):
    """Input the user must fix (exit 1); the message says what and where."""


# ---------------------------------------------------------------- parsing


class _Parser(argparse.ArgumentParser):
    """argparse, with its messages (which quote the command line) printed safely."""

    def _print_message(self, message: str, file: Any = None) -> None:
        if message:
            super()._print_message(printable_lines(message), file)


def _version() -> str:
    """The installed distribution's version (``hyperjump.__version__``)."""
    from hyperjump import __version__

    return __version__


def _parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument(
        "--debug",
        action="store_true",
        default=argparse.SUPPRESS,
        help="show tracebacks and debug logs",
    )
    parser = _Parser(
        prog="hyperjump",
        description="Planner for multi-fingered in-hand manipulation (Montana's kinematics).",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks and debug logs")
    parser.add_argument("--version", action="version", version=f"hyperjump {_version()}")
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
        help="validate a task without planning: schema, closure, limits, eq. 45 rank, closure, "
        "the goal",
    )
    check.add_argument("task", metavar="TASK.yaml")
    check.add_argument("--planner", metavar="NAME", help="check against this planner")

    plan = commands.add_parser(
        "plan", parents=[common, overrides], help="plan a task and write the trajectory"
    )
    plan.add_argument("task", metavar="TASK.yaml")
    plan.add_argument("--out", metavar="PLAN.csv", help="write the trajectory as CSV")
    plan.add_argument("--seed", type=_seed, help="planner seed (default: the task's)")
    plan.add_argument(
        "--time-limit", type=_time_limit, metavar="S", help="planning time limit in s"
    )
    plan.add_argument("--plot", metavar="FIG.png", help="write the figures as PNG")
    plan.add_argument("--json", metavar="SUMMARY.json", help="write the summary as JSON")
    plan.add_argument("--html", metavar="PLAN.html", help="write the interactive 3-D view")
    plan.add_argument(
        "--partial",
        metavar="PARTIAL.csv",
        help="when no plan is found, write the segments found so far here (and --json, marked "
        "infeasible); never --out",
    )
    plan.add_argument("--quiet", action="store_true", help="no progress on stderr")
    plan.add_argument(
        "--planner",
        metavar="NAME",
        help="the planner by name (within_mode, gaiting); default: the task's, else the first "
        "that applies",
    )
    plan.add_argument(
        "--smooth",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="smooth every velocity segment: at rest at both ends, the joint velocity and "
        "acceleration limits on the whole trajectory (default: the task's planner.smooth, "
        "true unless it says otherwise); --no-smooth: the raw velocity-control plan",
    )
    plan.add_argument(
        "--smooth-fallback",
        action="store_true",
        help="keep a segment that cannot be smoothed as planned (the summary says so) "
        "instead of failing",
    )
    plan.add_argument(
        "--sample-rate",
        type=_rate,
        metavar="HZ",
        help="write --out at this uniform rate (the trajectory's own values between the "
        "samples; needs --out)",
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
    _batch_parser(commands, common)
    return parser


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a number of seconds, got {shown(text)}"
        ) from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a positive time in s, got {shown(text)}")
    return value


def _time_limit(text: str) -> float:
    from hyperjump.problems.schema import MAX_TIME_LIMIT

    value = _positive(text)
    if value > MAX_TIME_LIMIT:
        raise argparse.ArgumentTypeError(
            f"expected a time in s of at most {MAX_TIME_LIMIT:g}, got {shown(text)}"
        )
    return value


def _seed(text: str) -> int:
    from hyperjump.problems.schema import MAX_SEED

    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {shown(text)}") from None
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"expected a seed in [0, 2**63 - 1], got {shown(text)}")
    return value


def _rate(text: str) -> float:
    from hyperjump.models.bounds import MAX_SAMPLE_RATE

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected samples per second, got {shown(text)}"
        ) from None
    if not (math.isfinite(value) and 0 < value <= MAX_SAMPLE_RATE):
        raise argparse.ArgumentTypeError(
            f"expected a positive rate in Hz of at most {MAX_SAMPLE_RATE:g}, got {shown(text)}"
        )
    return value


def parse_overrides(items: Sequence[str]) -> dict[str, str]:
    """``NAME=VALUE`` strings -> {name: expression}; the expressions are evaluated by the
    loader in the task file's scope (``models.expression``), like the file's own numbers."""
    from hyperjump.models.expression import ExpressionError, UnknownNameError, evaluate

    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        name, value = name.strip(), value.strip()
        if not sep or not _NAME.match(name) or not value:
            raise BadInput(f"--set {shown(item)}: expected NAME=VALUE, e.g. --set r_o=0.013")
        try:  # the syntax now; the names are checked by the loader, which knows them
            evaluate(value, {})
        except UnknownNameError:
            pass
        except ExpressionError as error:
            raise BadInput(f"--set {shown(item)}: {error}") from None
        if name in out:
            raise BadInput(f"--set {shown(item)}: {shown(name)} is set twice")
        out[name] = value
    return out


# ---------------------------------------------------------------- running


def run(argv: list[str]) -> int:
    """Parse ``argv``, run the command, return the exit code (never raises for bad input,
    nor for Ctrl-C, SIGTERM or SIGHUP: 130, 143, 129)."""
    previous = install_handlers()
    _written.clear()
    try:
        return _run(argv)
    except KeyboardInterrupt as stop:  # here too: a signal between the handlers of _run
        return _interrupted(stop)
    finally:
        restore_handlers(previous)


def _run(argv: list[str]) -> int:
    try:
        args = _parser().parse_args(argv)
    except SystemExit as stop:  # argparse has printed its message
        return EXIT_OK if stop.code == 0 else EXIT_BAD_INPUT
    debug = bool(getattr(args, "debug", False))
    logging.basicConfig(
        level=logging.DEBUG if debug else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    commands = {
        "selfcheck": _selfcheck,
        "check": _check,
        "plan": _plan,
        "plot": _plot,
        "view": _view,
        "batch": _batch,
    }
    try:
        with warnings.catch_warnings():
            if not debug:  # numpy's and the libraries' warnings are not for the user
                warnings.simplefilter("ignore")
            with deferred_signals():  # trimesh, imported here, swallows Ctrl-C
                preload()
            from hyperjump.planner.app.outputs import OutputError
            from hyperjump.problems import InfeasibleTaskError, TaskFileError

            try:
                code = commands[args.command](args)
                raise_if_received()  # a signal that native code swallowed still counts
                return code
            except (BadInput, TaskFileError, OutputError) as error:
                if debug:  # the traceback too, and still the exit code of the outcome
                    traceback.print_exc()
                _say(f"hyperjump: {error}")
                return EXIT_BAD_INPUT
            except (Infeasible, InfeasibleTaskError) as error:
                if debug:
                    traceback.print_exc()
                _say(f"hyperjump: infeasible: {error}")
                return EXIT_INFEASIBLE
    except BrokenPipeError:  # stdout closed early (e.g. piped into head): not an error
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 -- silence the flush at exit
        return EXIT_OK
    except KeyboardInterrupt as stop:
        return _interrupted(stop)
    except Exception as error:  # the last line of defence: no traceback unless --debug
        if debug:
            traceback.print_exc()
        _say(f"hyperjump: internal error: {type(error).__name__}: {error}")
        return EXIT_INTERNAL


def preload() -> None:
    """Import the libraries the commands use (numpy, scipy, CasADi, trimesh, FCL, pydantic,
    OMPL), so that a caller can hold Ctrl-C over it (``models.signals.deferred_signals``)."""
    import hyperjump.planner.registry
    import hyperjump.problems  # noqa: F401 -- numpy, scipy, trimesh, FCL, pydantic, yaml


def _interrupted(stop: KeyboardInterrupt) -> int:
    what = {130: "interrupted", 143: "terminated", 129: "hung up"}.get(exit_status(stop), "ended")
    done = f"after writing {', '.join(_written)}" if _written else "nothing was written"
    _say(f"hyperjump: {what}; {done}")
    return exit_status(stop)


def _say(message: str) -> None:
    """Print a message on stderr: each line escaped and cut, at most ``MAX_MESSAGE_LINES``."""
    lines = printable_lines(str(message)).split("\n")
    if len(lines) > MAX_MESSAGE_LINES:
        more = len(lines) - MAX_MESSAGE_LINES + 1
        lines = [*lines[: MAX_MESSAGE_LINES - 1], f"  ... and {more} more lines"]
    print("\n".join(lines), file=sys.stderr, flush=True)


def _load(task: str, overrides: Sequence[str]):
    from hyperjump.problems import load

    return load(task, parse_overrides(overrides))


def _output(path: str | None, what: str, inputs: Sequence[str | Path] = ()) -> Path | None:
    """An output path, checked before any work (``planner.app.outputs.check_output``): the file
    that will be written."""
    if path is None:
        return None
    from hyperjump.planner.app.outputs import check_output

    return check_output(what, path, inputs).path


def _outputs(given: dict[str, str | None], inputs: Sequence[str | Path]) -> dict[str, Any]:
    """The outputs asked for (flag -> ``planner.app.outputs.Output``), each checked against the
    inputs known so far, and no two on one file."""
    from hyperjump.planner.app.outputs import check_distinct, check_output

    outputs = {
        flag: check_output(flag, path, inputs) for flag, path in given.items() if path is not None
    }
    check_distinct(list(outputs.values()))
    return outputs


def _check_inputs(outputs: dict[str, Any], inputs: Sequence[Path]) -> None:
    """No output may be one of the task's files (its meshes, once it is loaded)."""
    from hyperjump.planner.app.outputs import check_not_input

    for output in outputs.values():
        for source in inputs:
            check_not_input(output, source)


def _commit(files: list[tuple[Path, Any]]) -> None:
    """Write a run's outputs together (``planner.app.outputs.commit``); an OS error (a full disk,
    a directory gone) is the user's to fix: BadInput."""
    from hyperjump.planner.app.outputs import commit

    raise_if_received()  # no output after a signal, even one native code swallowed
    try:
        commit(files)
    except OSError as error:
        raise BadInput(f"cannot write the outputs: {error}") from None
    _written.extend(str(path) for path, _ in files)


#: Largest plan CSV read by ``plot`` and ``view`` (bytes).
MAX_PLAN_BYTES = 200_000_000


def _plan_source(path: str) -> Path:
    """The plan CSV of ``plot`` or ``view``: an existing regular file, not too large."""
    source = Path(path)
    if not source.exists():
        raise BadInput(f"{path}: no such plan file")
    if not source.is_file():
        raise BadInput(f"{path}: not a regular file; expected a plan CSV")
    if source.stat().st_size > MAX_PLAN_BYTES:
        raise BadInput(f"{path}: larger than {MAX_PLAN_BYTES} bytes; expected a plan CSV")
    return source


# ---------------------------------------------------------------- selfcheck


def _selfcheck(args: argparse.Namespace) -> int:
    from hyperjump.planner.app.selfcheck import run_selfcheck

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
    from hyperjump.planner.app.task_check import check

    problem = _load(args.task, args.overrides)
    report = check(problem, _planner_name(args, problem))

    def line(label: str, value: str, ok: bool) -> None:
        print(f"  {label:<34} {value:<34} {'ok' if ok else 'FAILED'}")

    print(f"{problem.name} ({problem.path}): the initial grasp, {problem.system.m} fingers")
    for item in report.grasp:
        line(item.label, item.value, item.ok)
    print("  generalized joint limits (signed margins, > 0 inside):")
    for item in report.limits:
        line(f"  {item.label}", item.value, item.ok)
    print(f"  tightest: {report.tightest}")
    print("  the goal:")
    for item in report.goal:
        line(f"  {item.label}", item.value, item.ok)
    if not report.ok:
        raise Infeasible("; ".join(report.failures))
    print("  ok")
    return EXIT_OK


def _planner_name(args: argparse.Namespace, problem: Any) -> str | None:
    """The planner asked for (``--planner`` or the task's), checked against the registry."""
    from hyperjump.planner.registry import PLANNERS

    name = getattr(args, "planner", None)
    if name is not None and name not in PLANNERS:
        raise BadInput(f"--planner {name!r}: expected one of {', '.join(PLANNERS)}")
    task_name = problem.settings.name
    if name is None and task_name is not None and task_name not in PLANNERS:
        raise BadInput(
            f"{problem.path}: planner.name = {task_name!r}: expected one of {', '.join(PLANNERS)}"
        )
    return name


# ---------------------------------------------------------------- plan


def _plan(args: argparse.Namespace) -> int:
    from hyperjump.planner.app import plan_files as trajectory

    flags = {"--out": args.out, "--plot": args.plot, "--json": args.json, "--html": args.html}
    if args.sample_rate is not None and args.out is None:
        raise BadInput(
            f"--sample-rate {args.sample_rate:g}: the rate of the CSV's rows; expected --out "
            "PLAN.csv with it"
        )
    outputs = _outputs({**flags, "--partial": args.partial}, [args.task])
    out, figure, summary_path, page = (
        outputs[flag].path if flag in outputs else None for flag in flags
    )
    problem = _load(args.task, args.overrides)
    _check_inputs(outputs, problem.input_files)
    planner = _planner_name(args, problem)
    from hyperjump.planner.app.progress_bar import progress_reporter
    from hyperjump.planner.registry import plan as run_plan

    start = time.perf_counter()
    with progress_reporter(problem.name, quiet=args.quiet) as progress:
        result = run_plan(
            problem,
            planner=planner,
            seed=args.seed,
            time_limit=args.time_limit,
            progress=progress,
            smooth=args.smooth,
            smooth_fallback=args.smooth_fallback,
        )
    elapsed = time.perf_counter() - start
    info = trajectory.summary(result)
    _print_summary(problem, info, elapsed)
    from hyperjump.planner.plan import PlanStatus

    if result.status is not PlanStatus.PLANNED:
        note = "no output written"
        partial = outputs.get("--partial")
        if partial is not None:  # what was found, for inspection; never --out
            files = [(partial.path, trajectory.csv_text(result))]
            if summary_path is not None:
                marked = {**info, "partial_csv": partial.given}  # outcome: infeasible
                files.append((summary_path, trajectory.json_text(marked)))
            _commit(files)
            n = len(result.segments)
            found = f"the {n} segment{'' if n == 1 else 's'} found"
            note = f"{found} {'is' if n == 1 else 'are'} in {partial.given}" + (
                f", the summary in {args.json}" if summary_path is not None else ""
            )
        raise Infeasible(f"{result.reason or 'no plan found'} ({note})")
    written = result
    if args.sample_rate is not None and out is not None:
        from hyperjump.planner.timing.resample import ResampleError, resample

        try:
            written = resample(problem, result, args.sample_rate)
        except ResampleError as error:
            raise BadInput(f"--sample-rate {args.sample_rate:g}: {error}") from None
        info["sample_rate_hz"] = args.sample_rate
        info["samples_written"] = int(sum(s.t.shape[0] for s in written.segments))
        print(f"  written at        {args.sample_rate:g} Hz ({info['samples_written']} rows)")
    # Everything is rendered in memory first: a failure here writes nothing.
    texts: list[tuple[Path, Any]] = []
    if out is not None:
        texts.append((out, trajectory.csv_text(written)))
    if summary_path is not None:
        texts.append((summary_path, trajectory.json_text(info)))
    if figure is not None:
        from hyperjump.planner.app.plot import render_png

        texts.append((figure, render_png(result, problem)))
    if page is not None:
        from hyperjump.planner.app.view import render_html

        texts.append((page, render_html(result, problem)))
    _commit(texts)
    if texts:
        print(f"  written           {', '.join(str(p) for p, _ in texts)}")
    return EXIT_OK


def _print_summary(problem: Any, info: dict[str, Any], elapsed: float) -> None:
    released = [r for r in info["released"] if r]
    print(f"{problem.name}: {info['outcome']}" + (f" ({info['reason']})" if info["reason"] else ""))
    jumps = f"{info['jumps']} jumps" + (f" ({', '.join(released)})" if released else "")
    print(f"  segments          {info['segments']}: {info['velocity_segments']} velocity, {jumps}")
    angle = info["object_angle_rad"]
    if getattr(problem.goal, "kind", "") == "rotate":
        print(
            f"  object motion     {angle:+.6g} rad ({math.degrees(angle):+.2f}°) about the goal "
            f"axis; rotated {info['object_rotation_rad']:.6g} rad, moved "
            f"{info['object_translation_m']:.3g} m"
        )
    else:
        print(
            f"  object motion     rotated {info['object_rotation_rad']:.6g} rad, moved "
            f"{info['object_translation_m']:.6g} m"
        )
    if info["goal_length"]:
        share = info["progress"] / info["goal_length"]
        error = ""
        if info["goal_error_m"] is not None:
            error = (
                f"; the last pose is {info['goal_error_m']:.3g} m and "
                f"{info['goal_error_rad']:.3g} rad from the goal's"
            )
        print(
            f"  goal ({problem.goal.kind}){' ' * max(11 - len(problem.goal.kind), 1)}"
            f"{share:.1%} of its path{error}"
        )
    if info["slowest"] < 1:
        print(
            f"  speed             down to {info['slowest']:.1%} of the goal's rate "
            "(joint velocity limits)"
        )
    smoothing = info["smoothing"]
    if smoothing is None:
        print(
            "  smoothing         off (--no-smooth or planner.smooth: false): the joint rates "
            "jump at every mode switch"
        )
    else:
        failed = smoothing["failed"]
        kept = sum(s["kept"] for s in smoothing["segments"])
        print(
            f"  smoothing         {len(smoothing['segments']) - failed} of "
            f"{len(smoothing['segments'])} velocity segments at rest at both ends, "
            f"{smoothing['time_s']:.2f} s ({smoothing['iterations']} IPOPT iterations)"
            + (f"; {kept} kept as planned (--smooth-fallback)" if kept else "")
        )
    print(f"  duration          {info['duration_s']:.4g} s")
    print(f"  closure residual  {info['max_closure_residual']:.3g} m|rad (eq. 35, largest)")
    print(f"  eq. 45 residual   {info['max_rolling_residual']:.3g} m/s|rad/s (largest)")
    if info["min_margin"] is None:
        print("  smallest margin   (no samples)")
    else:
        print(f"  smallest margin   {info['min_margin']:.3g} at {info['min_margin_where']}")
    smoothed = ""
    if info["smoothing"] is not None:
        smoothed = f", smoothing {info['smoothing']['time_s']:.2f} s"
    print(
        f"  time              {elapsed:.2f} s (planning {info['planning_time_s']:.2f} s"
        f"{smoothed}, seed {info['seed']})"
    )


# ---------------------------------------------------------------- plot


def _plot(args: argparse.Namespace) -> int:
    from hyperjump.planner.app.plan_files import read_csv

    given = args.out or str(Path(args.plan_csv).with_suffix(".png"))
    inputs = [args.plan_csv] + ([args.task] if args.task is not None else [])
    out = _outputs({"--out": given}, inputs)
    source = _plan_source(args.plan_csv)
    if args.overrides and args.task is None:
        raise BadInput("--set needs --task")
    problem = None if args.task is None else _load(args.task, args.overrides)
    if problem is not None:
        _check_inputs(out, problem.input_files)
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
    from hyperjump.planner.app.plot import render_png

    _commit([(out["--out"].path, render_png(plan, problem))])
    print(f"hyperjump: wrote {out['--out'].path}")
    return EXIT_OK


# ---------------------------------------------------------------- view


def _read_plan(source: Path, problem: Any, task: str) -> Any:
    """The plan in ``source`` (a CSV) with the joint names of ``problem``; BadInput for a file
    that is not a plan or whose fingers are not the task's."""
    from hyperjump.planner.app.plan_files import read_csv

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
    from hyperjump.planner.app.view import render_html

    given = args.html or str(Path(args.plan_csv).with_suffix(".html"))
    outputs = _outputs({"--html": given}, [args.plan_csv, args.task])
    source = _plan_source(args.plan_csv)
    problem = _load(args.task, args.overrides)
    _check_inputs(outputs, problem.input_files)
    plan = _read_plan(source, problem, args.task)
    try:
        page = render_html(plan, problem)
    except ValueError as error:  # the plan and the task do not fit together
        raise BadInput(f"{source} with {args.task}: {error}") from None
    out = outputs["--html"].path
    _commit([(out, page)])
    print(f"hyperjump: wrote {out} ({len(page.encode()) / 1e6:.2f} MB)")
    return EXIT_OK


# ---------------------------------------------------------------- batch


def _batch_parser(commands: Any, common: argparse.ArgumentParser) -> None:
    batch = commands.add_parser(
        "batch",
        parents=[common],
        help="run the plans of a sweep file into a results directory, or summarise one",
        description="Run every plan of SWEEP.yaml (each as `hyperjump plan` in its own process) "
        "into RESULTS_DIR, resuming a directory that has runs done; or, with --summary, "
        "summarise a results directory.",
    )
    batch.add_argument("sweep", nargs="?", metavar="SWEEP.yaml", help="the sweep file")
    batch.add_argument("--out", metavar="RESULTS_DIR", help="where the runs and the table go")
    batch.add_argument(
        "--jobs",
        type=_count,
        metavar="N",
        help="runs at once (default: the CPUs; with --ray-address the cluster decides)",
    )
    batch.add_argument(
        "--timeout", type=_positive, metavar="S", help="per-run limit in s (default: the sweep's)"
    )
    batch.add_argument("--ray", action="store_true", help="run on a local Ray started for this")
    batch.add_argument("--ray-address", metavar="ADDRESS", help="run on the Ray cluster there")
    batch.add_argument("--quiet", action="store_true", help="no progress bar")
    batch.add_argument("--summary", metavar="RESULTS_DIR", help="summarise a results directory")
    batch.add_argument(
        "--by",
        action="append",
        metavar="NAME",
        help="group by this parameter (or task, seed, settings; repeatable; default: the swept "
        "parameters)",
    )
    batch.add_argument(
        "--plot",
        nargs="?",
        const="",
        metavar="FIG.png",
        help="draw success rate and planning time against the keys (default RESULTS_DIR/"
        "summary.png)",
    )


def _count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected at least 1, got {text!r}")
    return value


def _batch(args: argparse.Namespace) -> int:
    """``batch``: a sweep's runs (``planner.app.batch``) or a summary
    (``planner.app.batch_report``)."""
    from hyperjump.planner.app import batch, batch_report

    try:
        return _batch_command(args, batch, batch_report)
    except batch.BatchError as error:
        raise BadInput(str(error)) from None


def _batch_command(args: argparse.Namespace, batch: Any, report: Any) -> int:
    if (args.sweep is None) == (args.summary is None):
        raise BadInput("batch: give SWEEP.yaml --out RESULTS_DIR, or --summary RESULTS_DIR")
    figure = None
    if args.summary is not None:
        ignored = [f"--{n}" for n in ("out", "jobs", "timeout", "ray") if getattr(args, n)]
        if ignored or args.ray_address:
            given = ", ".join(ignored) or "--ray-address"
            raise BadInput(f"batch --summary reads a table: {given} is for running a sweep")
        out = Path(args.summary)
        rows = batch.read_table(out)
        keys = args.by or report.default_keys(rows)
        report.check_keys(rows, keys)
    else:
        from hyperjump.problems.sweep import load_sweep

        if args.out is None:
            raise BadInput(f"batch {args.sweep}: --out RESULTS_DIR is required")
        if args.ray and args.ray_address:
            raise BadInput("batch: --ray (a local Ray) or --ray-address ADDRESS, not both")
        out = Path(args.out)
        sweep = load_sweep(args.sweep)
        batch.check_planners(sweep)
        for key in args.by or ():
            if key not in (*sweep.parameters, "task", "seed", "settings"):
                known = ", ".join((*sweep.parameters, "task", "seed", "settings"))
                raise BadInput(f"--by {key}: not a key of the sweep; expected one of {known}")
        jobs = args.jobs or batch.default_jobs()
        if args.ray or args.ray_address:
            batch.import_ray()  # a missing Ray is a message before any work
            backend = batch.RayCluster(args.ray_address, jobs)
        else:
            backend = batch.LocalPool(jobs)
    if args.plot:  # checked now; the default, RESULTS_DIR/summary.png, when it is drawn
        figure = _output(args.plot, "--plot")
    elif args.plot is not None:
        figure = out / "summary.png"
    if args.summary is None:
        previous = _terminate_as_interrupt()
        try:
            done = batch.run_batch(sweep, out, backend, args.timeout, progress=not args.quiet)
        except KeyboardInterrupt:
            print(
                f"hyperjump: interrupted; the runs that finished are recorded in {out}: "
                "the same command resumes",
                file=sys.stderr,
            )
            return EXIT_INTERRUPTED
        finally:
            if previous is not None:
                signal.signal(signal.SIGTERM, previous)
        planned = done.ran - done.failed
        print(
            f"hyperjump batch: {len(sweep.runs)} runs: {done.skipped} done before, {done.ran} "
            f"run ({planned} planned, {done.failed} failed) in {done.elapsed_s:.1f} s"
        )
        print(f"  table             {out / batch.TABLE}, {out / batch.TABLE_CSV}")
        rows = done.rows
        keys = args.by or report.default_keys(rows)
    print(report.format_summary(rows, keys, str(out)))
    if figure is not None:
        report.plot_summary(rows, keys, figure)
        print(f"  written           {figure}")
    return EXIT_OK


def _terminate_as_interrupt() -> Any:
    """SIGTERM raises KeyboardInterrupt (the batch then kills its runs); the old handler."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None

    def interrupt(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    return signal.signal(signal.SIGTERM, interrupt)
