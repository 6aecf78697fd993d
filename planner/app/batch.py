"""Many plans at once: the runs of a sweep file (``problems.sweep``) on a local pool of
processes or on Ray, one results table.

A run *is* ``hyperjump plan TASK --set NAME=VALUE ... [--seed N] [--planner NAME]
[--time-limit S] [--smooth | --no-smooth] --out plan.csv --json summary.json --quiet`` in a fresh
interpreter (``execute``): its outputs are those of the single-run command by construction,
and a crash or a hang (killed at the run's timeout) stays inside its process and becomes a
row. That process boundary is ``execute`` alone. It was needed when OMPL was seeded once per
process; now that every plan reseeds it (``planner.search.manifold.seed_ompl``), ``execute`` could
call ``cli_app.run(plan_arguments(...))`` in a long-lived worker instead (saving the
interpreter's start-up and imports, about a second a run), giving up the isolation of crashes
and hangs, and nothing else here would change.

The results directory::

    RESULTS_DIR/results.parquet, results.csv   one row per run of the sweep (``COLUMNS``)
    RESULTS_DIR/runs/<name>/plan.csv            the run's plan (planned runs only), as `plan --out`
    RESULTS_DIR/runs/<name>/summary.json        its summary, as `plan --json`
    RESULTS_DIR/runs/<name>/log.txt             what the run printed (stdout, then stderr)
    RESULTS_DIR/runs/<name>/row.json            its row, written last: the run is recorded

``<name>`` is the task file's stem and 12 hex digits of the run's digest (a hash of the task
file's bytes, the parameters, the seed and the settings, ``problems.sweep.Run.digest``). A
second batch into the same directory skips the runs whose ``row.json`` says planned and whose
files are there, and runs the others again (failed or missing). Every file is written
atomically (``planner.app.outputs.atomic_write``) and ``row.json`` after the others, so a
killed batch leaves no half-written file and never a row for outputs that are not complete.
Outputs travel back to the driver as bytes, so a Ray cluster needs no shared file system for
them (each node must see the task files at the driver's paths; a node that sees a different
file reports it).
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
import logging
import math
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hyperjump.planner.app.outputs import atomic_write
from hyperjump.problems.sweep import Run, Sweep

log = logging.getLogger(__name__)

#: How ``hyperjump batch --ray`` tells a user without Ray what to do.
RAY_MISSING = (
    "Ray is not installed: install the cluster extra, pip install 'hyperjump[cluster]' "
    "(or run without --ray / --ray-address: a local pool of processes)"
)

#: A run's outcome: planned (exit 0), bad_input (exit 1: e.g. a value the task rejects),
#: infeasible (exit 2), error (exit 3, or a run that could not start), crashed (killed by a
#: signal or another exit code), timeout (killed at the per-run timeout), interrupted (130).
OUTCOMES = ("planned", "bad_input", "infeasible", "error", "crashed", "timeout", "interrupted")
_EXIT_OUTCOMES = {0: "planned", 1: "bad_input", 2: "infeasible", 3: "error", 130: "interrupted"}

#: The results table: (column, type) with type one of "string", "int", "float", in order.
#: ``params`` and ``settings`` are JSON objects (params: name -> the ``--set`` string);
#: ``csv`` and ``json`` are relative to RESULTS_DIR (null for a run without a plan); the
#: residuals are the largest over the plan (closure m|rad, eq. 45 m/s|rad/s), ``min_margin``
#: the smallest generalized-joint-limit margin (its limit's unit) and ``min_margin_where`` its
#: limit; ``progress`` the share of the goal's path done, ``goal_error_m`` and
#: ``goal_error_rad`` how far the end is from the goal (as in the JSON summary);
#: ``wall_time_s`` is the whole run (interpreter start-up included), ``host`` where it ran.
COLUMNS: tuple[tuple[str, str], ...] = (
    ("run", "string"),
    ("task", "string"),
    ("params", "string"),
    ("seed", "int"),
    ("settings", "string"),
    ("outcome", "string"),
    ("reason", "string"),
    ("segments", "int"),
    ("velocity_segments", "int"),
    ("jumps", "int"),
    ("samples", "int"),
    ("duration_s", "float"),
    ("planning_time_s", "float"),
    ("smoothing_time_s", "float"),
    ("max_closure_residual", "float"),
    ("max_rolling_residual", "float"),
    ("min_margin", "float"),
    ("min_margin_where", "string"),
    ("object_angle_rad", "float"),
    ("progress", "float"),
    ("goal_error_m", "float"),
    ("goal_error_rad", "float"),
    ("csv", "string"),
    ("json", "string"),
    ("exit_code", "int"),
    ("wall_time_s", "float"),
    ("host", "string"),
)
#: Columns that differ between two batches of the same sweep (times and places).
VOLATILE_COLUMNS = frozenset({"planning_time_s", "smoothing_time_s", "wall_time_s", "host"})
#: Summary keys copied into a row as they are.
_SUMMARY_KEYS = (
    "segments",
    "velocity_segments",
    "jumps",
    "samples",
    "duration_s",
    "planning_time_s",
    "max_closure_residual",
    "max_rolling_residual",
    "min_margin",
    "min_margin_where",
    "object_angle_rad",
    "progress",
    "goal_error_m",
    "goal_error_rad",
)

TABLE = "results.parquet"
TABLE_CSV = "results.csv"
RUNS = "runs"
_PLAN, _SUMMARY, _LOG, _ROW = "plan.csv", "summary.json", "log.txt", "row.json"


class BatchError(ValueError):
    """Input the user must fix (a results directory without a table, a parameter that is not
    swept, Ray missing): the CLI's exit code 1."""


# ---------------------------------------------------------------- one run


@dataclass(frozen=True)
class RunResult:
    """What one run gave back (to the driver, from a thread or a Ray worker).

    Attributes
    ----------
    outcome, reason
        One of ``OUTCOMES``; why it is not planned (None when planned).
    exit_code
        The plan process's exit code (negative: killed by that signal), None when it did not
        run to an end (timeout) or did not start.
    plan_csv, summary_json
        The bytes of the plan's CSV and JSON summary (planned runs only).
    log
        What the process printed: stdout, then stderr.
    wall_time_s
        The whole run (s): interpreter start-up, loading, planning, writing (None when the
        run's task failed before it started, on Ray).
    host
        The host name of the machine that ran it.
    """

    outcome: str
    reason: str | None
    exit_code: int | None
    plan_csv: bytes | None
    summary_json: bytes | None
    log: str
    wall_time_s: float | None
    host: str | None


def plan_arguments(run: Run, plan_csv: str | Path, summary_json: str | Path) -> list[str]:
    """The ``hyperjump plan`` arguments (after ``hyperjump``) of ``run``, writing its plan to
    ``plan_csv`` and its summary to ``summary_json``."""
    arguments = ["plan", str(run.task_path)]
    for name, value in run.params.items():
        arguments += ["--set", f"{name}={value}"]
    if run.seed is not None:
        arguments += ["--seed", str(run.seed)]
    if run.settings.get("planner") is not None:
        arguments += ["--planner", str(run.settings["planner"])]
    if run.settings.get("time_limit") is not None:
        arguments += ["--time-limit", repr(float(run.settings["time_limit"]))]
    if run.settings.get("smooth") is not None:
        arguments.append("--smooth" if run.settings["smooth"] else "--no-smooth")
    return [*arguments, "--out", str(plan_csv), "--json", str(summary_json), "--quiet"]


#: The plan processes running in this process (for ``kill_children`` on an interrupt).
_CHILDREN: set[subprocess.Popen] = set()
_CHILDREN_LOCK = threading.Lock()
#: Set by ``kill_children``: a plan process started after it is killed at once.
_STOPPING = threading.Event()


def kill_children() -> None:
    """Kill every plan process that ``execute`` started in this process and has not reaped,
    and any that a thread starts from now on (until ``_STOPPING`` is cleared)."""
    with _CHILDREN_LOCK:
        _STOPPING.set()
        children = list(_CHILDREN)
    for child in children:
        with contextlib.suppress(OSError):
            child.kill()


def execute(run: Run, timeout_s: float) -> RunResult:
    """Run one plan in a fresh interpreter (``python -m hyperjump plan ...``) and collect it.

    The process boundary of a batch (see the module docstring). The task file must be the one
    the sweep read (same SHA-256): a cluster node that sees another file, or none, gives an
    ``error`` result naming it. After ``timeout_s`` (s) of wall-clock time the process is
    killed and the result is a ``timeout``. Never raises for what a run does.
    """
    host = socket.gethostname()
    start = time.perf_counter()

    def failed(
        outcome: str, reason: str, exit_code: int | None = None, text: str = ""
    ) -> RunResult:
        return RunResult(
            outcome, reason, exit_code, None, None, text, time.perf_counter() - start, host
        )

    try:
        sha = hashlib.sha256(run.task_path.read_bytes()).hexdigest()
    except OSError as error:
        return failed("error", f"cannot read the task file {run.task_path} on {host}: {error}")
    if sha != run.task_sha256:
        return failed(
            "error",
            f"the task file {run.task_path} on {host} is not the one the sweep read "
            "(it changed, or this machine has another copy)",
        )
    with tempfile.TemporaryDirectory(prefix="hyperjump-run-") as tmp:
        plan_csv, summary_json = Path(tmp, _PLAN), Path(tmp, _SUMMARY)
        command = [sys.executable, "-m", "hyperjump", *plan_arguments(run, plan_csv, summary_json)]
        try:
            child = subprocess.Popen(
                command,
                stdin=subprocess.DEVNULL,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
                encoding="utf-8",
                errors="replace",
            )
        except OSError as error:
            return failed("error", f"cannot start {sys.executable} on {host}: {error}")
        with _CHILDREN_LOCK:
            _CHILDREN.add(child)
            if _STOPPING.is_set():  # the batch is being interrupted
                child.kill()
        timed_out = False
        try:
            try:
                stdout, stderr = child.communicate(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                timed_out = True
                child.kill()
                stdout, stderr = child.communicate()
        finally:
            with _CHILDREN_LOCK:
                _CHILDREN.discard(child)
        text = stdout + stderr
        if timed_out:
            return failed("timeout", f"not done within the timeout of {timeout_s:g} s", None, text)
        outcome, reason = classify(child.returncode, stderr)
        if outcome != "planned":
            return failed(outcome, reason or "", child.returncode, text)
        try:
            csv_bytes, json_bytes = plan_csv.read_bytes(), summary_json.read_bytes()
        except OSError as error:
            return failed("error", f"the run exited 0 but wrote no plan: {error}", 0, text)
    return RunResult(
        "planned", None, 0, csv_bytes, json_bytes, text, time.perf_counter() - start, host
    )


def classify(exit_code: int, stderr: str) -> tuple[str, str | None]:
    """A plan process's outcome and reason from its exit code and stderr.

    The reason is what ``hyperjump plan`` said (its ``hyperjump: ...`` message, lines joined
    by ``; ``; an infeasible run's ``infeasible:`` and ``(no output written)`` dropped), or the
    signal that killed the process, or the last line it printed.
    """
    if exit_code == 0:
        return "planned", None
    if exit_code < 0:
        try:
            name = signal.Signals(-exit_code).name
        except ValueError:
            name = f"signal {-exit_code}"
        return "crashed", f"killed by {name}" + _last_words(stderr)
    outcome = _EXIT_OUTCOMES.get(exit_code, "crashed")
    lines = [line.rstrip() for line in stderr.splitlines()]
    first = next((k for k, line in enumerate(lines) if line.startswith("hyperjump: ")), None)
    if first is None:
        tail = next((line for line in reversed(lines) if line.strip()), "")
        return outcome, f"exit code {exit_code}" + (f": {tail.strip()}" if tail else "")
    message = "; ".join(line.strip() for line in lines[first:] if line.strip())
    message = message.removeprefix("hyperjump: ")
    if outcome == "infeasible":
        message = message.removeprefix("infeasible: ").removesuffix(" (no output written)")
    return outcome, message


def _last_words(stderr: str) -> str:
    tail = next((line.strip() for line in reversed(stderr.splitlines()) if line.strip()), "")
    return f" ({tail})" if tail else ""


# ---------------------------------------------------------------- backends


class LocalPool:
    """Runs on this machine, ``jobs`` at once (each in its own process, started by a thread
    of the driver)."""

    def __init__(self, jobs: int) -> None:
        self.jobs = max(1, int(jobs))

    def results(self, runs: Sequence[Run], timeout_s: float) -> Iterator[tuple[Run, RunResult]]:
        """Each run with its result, as they finish; an interrupt kills the running plans."""
        _STOPPING.clear()
        pool = ThreadPoolExecutor(max_workers=self.jobs, thread_name_prefix="hyperjump-run")
        try:
            futures = {pool.submit(execute, run, timeout_s): run for run in runs}
            for future in as_completed(futures):
                yield futures[future], future.result()
        finally:
            pool.shutdown(wait=False, cancel_futures=True)
            kill_children()
            pool.shutdown(wait=True)


def import_ray() -> Any:
    """The ``ray`` module, or ``BatchError(RAY_MISSING)``."""
    try:
        import ray
    except ImportError:
        raise BatchError(RAY_MISSING) from None
    return ray


class RayCluster:
    """Runs as Ray tasks (one CPU each): on a local Ray started for the batch (``address``
    None, ``jobs`` CPUs, no dashboard, on the loopback address, usage statistics off) or on the
    cluster at ``address``. Each task runs ``execute``, so each plan still has its own process.
    An interrupt cancels the tasks (``ray.cancel(force=True)``, which ends their workers); a
    plan process already started then ends by its own time limit.
    """

    def __init__(self, address: str | None, jobs: int) -> None:
        self.address = address
        self.jobs = max(1, int(jobs))

    def _start(self, ray: Any) -> bool:
        """Connect (or start); True if this call started Ray (then it shuts it down)."""
        if ray.is_initialized():
            return False
        if self.address is None:
            os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
            ray.init(
                num_cpus=self.jobs,
                include_dashboard=False,
                log_to_driver=False,
                logging_level=logging.WARNING,
                _node_ip_address="127.0.0.1",
            )
        else:
            ray.init(address=self.address, log_to_driver=False, logging_level=logging.WARNING)
        return True

    def results(self, runs: Sequence[Run], timeout_s: float) -> Iterator[tuple[Run, RunResult]]:
        """Each run with its result, as they finish; a Ray task that fails is an ``error``."""
        ray = import_ray()
        started = self._start(ray)
        remote = ray.remote(num_cpus=1)(execute)
        refs = {remote.remote(run, timeout_s): run for run in runs}
        pending = list(refs)
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                for ref in done:
                    run = refs.pop(ref)
                    try:
                        result = ray.get(ref)
                    except ray.exceptions.RayError as error:
                        first = (str(error).strip().splitlines() or [""])[0]
                        reason = f"the Ray task failed: {type(error).__name__}: {first}"
                        result = RunResult("error", reason, None, None, None, "", None, None)
                    yield run, result
        finally:
            for ref in pending:
                with contextlib.suppress(Exception):
                    ray.cancel(ref, force=True)
            if started:
                ray.shutdown()


# ---------------------------------------------------------------- the results directory


def run_dir(out: Path, run: Run) -> Path:
    """Where ``run``'s files go."""
    return out / RUNS / run.name


def _relative(out: Path, path: Path) -> str:
    return path.relative_to(out).as_posix()


def base_row(run: Run) -> dict[str, Any]:
    """The columns of a row that the run's description gives (the rest None)."""
    row: dict[str, Any] = dict.fromkeys(name for name, _ in COLUMNS)
    row.update(
        run=run.name,
        task=run.task,
        params=json.dumps(dict(run.params)),
        seed=run.seed,
        settings=json.dumps(dict(run.settings), sort_keys=True),
    )
    return row


def record(out: Path, run: Run, result: RunResult) -> dict[str, Any]:
    """Write a run's files (atomically, the row last) and return its row.

    A row from before goes first: until the new one is written the run counts as not done."""
    folder = run_dir(out, run)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / _ROW).unlink(missing_ok=True)
    row = base_row(run)
    row.update(
        outcome=result.outcome,
        reason=result.reason,
        exit_code=result.exit_code,
        wall_time_s=result.wall_time_s,
        host=result.host,
    )
    plan_csv, summary_json = folder / _PLAN, folder / _SUMMARY
    if result.outcome == "planned" and result.plan_csv is not None and result.summary_json:
        summary = json.loads(result.summary_json)
        row.update({key: summary.get(key) for key in _SUMMARY_KEYS})
        row["smoothing_time_s"] = (summary.get("smoothing") or {}).get("time_s")
        row["seed"] = summary.get("seed", run.seed)
        for path, data in ((plan_csv, result.plan_csv), (summary_json, result.summary_json)):
            atomic_write(path, data)
        row.update(csv=_relative(out, plan_csv), json=_relative(out, summary_json))
    else:  # no stale plan beside a failed row
        for path in (plan_csv, summary_json):
            path.unlink(missing_ok=True)
    atomic_write(folder / _LOG, result.log)
    stored = {**row, "digest": run.digest}
    atomic_write(folder / _ROW, json.dumps(stored, indent=2) + "\n")
    return row


def recorded(out: Path, run: Run) -> dict[str, Any] | None:
    """The row of a run done before (planned, same digest, its files there), else None."""
    folder = run_dir(out, run)
    try:
        stored = json.loads((folder / _ROW).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(stored, dict) or stored.get("digest") != run.digest:
        return None
    if stored.get("outcome") != "planned":
        return None
    if not all((out / str(stored.get(key) or "")).is_file() for key in ("csv", "json")):
        return None
    row = base_row(run)  # the description from the sweep, the results from the file
    row.update({k: stored.get(k) for k, _ in COLUMNS if k not in row or row[k] is None})
    return row


def _remove_leftovers(out: Path) -> None:
    """Temporary files of a batch that was killed while writing (never a target)."""
    for tmp in [*out.glob(".*.tmp"), *out.glob(f"{RUNS}/*/.*.tmp")]:
        with contextlib.suppress(OSError):
            tmp.unlink()


@contextlib.contextmanager
def _lock(out: Path) -> Iterator[None]:
    """One batch at a time in a results directory (released when the process ends)."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock
        yield
        return
    with open(out / ".lock", "a") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise BatchError(f"{out}: another batch is writing to this directory") from None
        yield


# ---------------------------------------------------------------- the table


def _cell(value: Any, kind: str) -> Any:
    if value is None:
        return None
    if kind == "int":
        return int(value)
    if kind == "float":
        number = float(value)
        return number if math.isfinite(number) else None  # never a NaN in a table
    return str(value)


def normalise(rows: Iterable[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The rows with exactly ``COLUMNS``, in order, typed (None where there is no value)."""
    return [{name: _cell(row.get(name), kind) for name, kind in COLUMNS} for row in rows]


def write_table(out: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    """``results.parquet`` and its copy ``results.csv`` (atomically, each)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    types = {"string": pa.string(), "int": pa.int64(), "float": pa.float64()}
    schema = pa.schema([(name, types[kind]) for name, kind in COLUMNS])
    rows = normalise(rows)
    table = pa.Table.from_pylist(rows, schema=schema)
    buffer = io.BytesIO()
    pq.write_table(table, buffer)
    data = buffer.getvalue()
    atomic_write(out / TABLE, data)
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow([name for name, _ in COLUMNS])
    for row in rows:
        writer.writerow(
            "" if row[n] is None else (repr(row[n]) if k == "float" else row[n]) for n, k in COLUMNS
        )
    atomic_write(out / TABLE_CSV, text.getvalue())


def read_table(out: str | Path) -> list[dict[str, Any]]:
    """The rows of ``RESULTS_DIR/results.parquet``."""
    import pyarrow.parquet as pq

    path = Path(out) / TABLE
    if not path.is_file():
        raise BatchError(
            f"{out}: no results table ({TABLE}); run hyperjump batch SWEEP.yaml --out {out}"
        )
    try:
        return pq.read_table(path).to_pylist()
    except Exception as error:  # pyarrow raises several kinds for a file that is not Parquet
        raise BatchError(f"{path}: not a results table: {error}") from None


# ---------------------------------------------------------------- the batch


@dataclass
class BatchReport:
    """What a batch did: every row of the sweep (in sweep order) and the counts."""

    rows: list[dict[str, Any]]
    skipped: int = 0
    ran: int = 0
    failed: int = 0
    elapsed_s: float = 0.0
    outcomes: dict[str, int] = field(default_factory=dict)


Backend = LocalPool | RayCluster


def run_batch(
    sweep: Sweep,
    out: str | Path,
    backend: Backend,
    timeout_s: float | None = None,
    progress: bool = True,
) -> BatchReport:
    """Run every run of ``sweep`` not done before into ``out`` and write the results table.

    Parameters
    ----------
    sweep
        The runs (``problems.sweep.load_sweep``).
    out
        The results directory (made if missing).
    backend
        ``LocalPool(jobs)`` or ``RayCluster(address, jobs)``.
    timeout_s
        Wall-clock limit of one run (s); default the sweep's.
    progress
        Show a progress bar on stderr (only where stderr is a terminal).

    Returns
    -------
    BatchReport
        The table's rows (runs done before included) and what this call did. On an interrupt
        (KeyboardInterrupt) the running plans are killed, what finished is recorded, no table
        is written and the interrupt propagates: the same call again resumes.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise BatchError(f"--out {out}: is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    timeout = sweep.timeout_s if timeout_s is None else timeout_s
    start = time.perf_counter()
    with _lock(out):
        _remove_leftovers(out)
        rows: dict[str, dict[str, Any]] = {}
        todo: list[Run] = []
        for run in sweep.runs:
            row = recorded(out, run)
            if row is None:
                todo.append(run)
            else:
                rows[run.name] = row
        report = BatchReport(rows=[], skipped=len(rows))
        bar = _progress_bar(len(todo), report.skipped, progress)
        try:
            for run, result in backend.results(todo, timeout) if todo else ():
                row = record(out, run, result)
                rows[run.name] = row
                report.ran += 1
                report.failed += row["outcome"] != "planned"
                bar.set_postfix_str(f"failed {report.failed}", refresh=False)
                bar.update(1)
        finally:
            bar.close()
        report.rows = [rows[run.name] for run in sweep.runs]
        write_table(out, report.rows)
    for row in report.rows:
        report.outcomes[row["outcome"]] = report.outcomes.get(row["outcome"], 0) + 1
    report.elapsed_s = time.perf_counter() - start
    return report


def check_planners(sweep: Sweep) -> None:
    """``BatchError`` for a ``settings[k].planner`` that names no planner of the registry."""
    names = [(k, s["planner"]) for k, s in enumerate(sweep.settings) if s.get("planner")]
    if not names:
        return
    from hyperjump.planner.registry import PLANNERS

    for k, name in names:
        if name not in PLANNERS:
            raise BatchError(
                f"{sweep.path}: settings[{k}].planner = {name!r}: expected one of "
                f"{', '.join(PLANNERS)}"
            )


def _progress_bar(total: int, skipped: int, enabled: bool) -> Any:
    """tqdm on stderr: runs done, failed, time left (silent unless stderr is a terminal)."""
    from tqdm import tqdm

    shown = enabled and sys.stderr.isatty()
    description = "batch" + (f" ({skipped} done before)" if skipped else "")
    return tqdm(
        total=total,
        desc=description,
        unit="run",
        file=sys.stderr,
        disable=not shown,
        dynamic_ncols=True,
        postfix="failed 0",
    )


def default_jobs() -> int:
    """The CPUs this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1
