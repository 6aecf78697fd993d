"""The fuzz layer: hypothesis mutates the bundled task files and command lines, and every run
must keep the command line's contract.

The mutations are those of the fuzzing run of issue 12, drawn at random: a key deleted, a
scalar replaced by a wrong type, a huge, tiny or non-finite number, an expression attack, a
physically absurd value, a key renamed to a hostile one (a newline, an ANSI escape, a bidi
control, 10 000 characters); YAML-level attacks (deep nesting, aliases that expand, tags,
duplicate keys, bytes that are not UTF-8, a file cut short); and command lines that misuse
the outputs (the task itself, a link to it, a FIFO, a directory, a missing directory, two
outputs on one file) and the options (seeds, time limits, ``--set``).

The contract, for every example: the exit code is 0, 1 (bad input) or 2 (infeasible), never
3; no traceback; every message line starts with ``hyperjump`` (or is argparse's usage) and
holds no control character; no file changed, no temporary file left. ``plan`` runs with a
stand-in planner (the baton's plan, computed once), so that the examples stay quick.

Bounded time: an example that runs for ``HANG_S`` (orders of magnitude above the ~0.5 s an
example takes) fails as a hang; that is a hang detector, not a speed test. The examples are
derandomised (a fixed seed, no example database): the suite is deterministic.
"""

from __future__ import annotations

import contextlib
import copy
import hashlib
import io
import math
import os
import re
import signal
import tempfile
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hyperjump import cli
from tests.paths import TASKS

#: The slow tier (property tests: many task files and command lines, each one planned or checked).
pytestmark = pytest.mark.slow

#: An example running this long (s) is a hang.
HANG_S = 60

#: The bundled tasks the mutations start from (anchors expanded).
BASES = {
    name: yaml.safe_load((TASKS / name).read_text())
    for name in (
        "baton.yaml",
        "planar_sphere.yaml",
        "baton_adhesive.yaml",
        "three_finger_ball.yaml",
    )
}

#: Mutated task files checked per run: ~0.5 s each. The suite's share is kept small (CI's
#: budget); a long fuzzing run sets HYPERJUMP_FUZZ_EXAMPLES (thousands) for the same test.
MUTATED_TASKS = int(os.environ.get("HYPERJUMP_FUZZ_EXAMPLES", "80"))

FUZZ = settings(
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=[
        HealthCheck.too_slow,
        HealthCheck.data_too_large,
        HealthCheck.function_scoped_fixture,
        HealthCheck.filter_too_much,
    ],
)

#: Characters that must never reach a terminal raw (a newline only between lines).
_CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f\u200b-\u200f\u2028-\u202e\u2066-\u2069]")


class Hang(BaseException):
    """An example that ran for ``HANG_S`` (a BaseException: the CLI must not catch it)."""


@contextlib.contextmanager
def _hang_guard():
    def hang(signum, frame):
        raise Hang(f"no answer within {HANG_S} s")

    previous = signal.signal(signal.SIGALRM, hang)
    signal.alarm(HANG_S)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def _digest(directory: Path) -> dict[str, str]:
    out = {}
    for path in sorted(directory.rglob("*")):
        if path.is_symlink() or not path.is_file():
            out[path.name] = "special"
        else:
            out[path.name] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out


def _run(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with (
        _hang_guard(),
        contextlib.redirect_stdout(out),
        contextlib.redirect_stderr(err),
    ):
        code = cli.main(argv)
    return code, out.getvalue(), err.getvalue()


def _contract(code: int, out: str, err: str) -> None:
    assert code in (0, 1, 2), (code, err)
    assert "Traceback" not in err
    assert not _CONTROL.search(err), err
    assert not _CONTROL.search(out), out
    lines = err.splitlines()
    assert len(lines) <= 60, err[:2000]
    assert all(len(line) <= 1100 for line in lines)
    if code != 0:
        assert any(line.startswith("hyperjump") for line in lines), err
        assert all(line.startswith(("hyperjump", "usage:", " ", "/")) for line in lines), err


def _unchanged(directory: Path, before: dict[str, str], written: set[str]) -> None:
    after = _digest(directory)
    assert not [name for name in after if name.endswith(".tmp")], after
    changed = {n for n in set(before) | set(after) if before.get(n) != after.get(n)}
    assert changed <= written, (changed, written)


# ---------------------------------------------------------------- strategies: values


def _nested_list(depth: int) -> list:
    value: list = []
    for _ in range(depth):
        value = [value]
    return value


#: The values of the fuzzing run: wrong types, huge and non-finite numbers, expression
#: attacks, physically absurd values.
SPECIAL = [
    None,
    True,
    "",
    "not a number",
    [],
    {},
    [1, 2],
    {"type": "nothing"},
    0,
    -1,
    1e-300,
    1e308,
    -1e308,
    1e10,
    10**400,
    math.inf,
    -math.inf,
    math.nan,
    "10**400",
    "1e999",
    "exp(1000)",
    "-" * 990 + "1",
    "sin(" * 60 + "1" + ")" * 60,
    "atan2(1)",
    "sin()",
    "sin(1, 2)",
    "__import__('os').system('true')",
    "().__class__",
    "lambda: 1",
    "1/0",
    "sqrt(-1)",
    "r_o +",
    "nothing * 2",
    "x" * 10_000,
    "bad\nhyperjump: forged",
    "\x1b[31mred",
    "bidi\u202eevil",
    [math.inf, math.inf],
    [-math.inf, -math.inf],
    [1e308, 1e308, 1e308],
    [0, 0, 0, 0],
    _nested_list(100),
]

HOSTILE_KEYS = ["bad\nhyperjump: forged", "\x1b[2J", "bidi\u202e", "k" * 10_000, "", "__import__"]

values = st.one_of(
    st.sampled_from(SPECIAL),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.text(max_size=20),
)


def _paths(node, prefix=()) -> list[tuple]:
    """Every key path of a parsed YAML document (mappings and lists)."""
    out = []
    if isinstance(node, dict):
        items = node.items()
    elif isinstance(node, list):
        items = enumerate(node)
    else:
        return out
    for key, value in items:
        path = (*prefix, key)
        out.append(path)
        out.extend(_paths(value, path))
    return out


def _parent(data, path):
    node = data
    for key in path[:-1]:
        node = node[key]
    return node


@st.composite
def mutated_tasks(draw) -> tuple[str, dict]:
    """A bundled task with one to three mutations."""
    name = draw(st.sampled_from(sorted(BASES)))
    data = copy.deepcopy(BASES[name])
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(data)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, key = _parent(data, path), path[-1]
        action = draw(st.sampled_from(["delete", "replace", "replace", "scale", "rename"]))
        if action == "delete":
            del parent[key]
        elif action == "replace":
            parent[key] = draw(values)
        elif action == "scale" and isinstance(parent[key], int | float | str):
            factor = draw(st.sampled_from([0, -1, 1e-3, 1e3, 1e6, 1e-9]))
            old = parent[key]
            try:
                parent[key] = f"({old}) * {factor}" if isinstance(old, str) else old * factor
            except OverflowError:  # an earlier mutation put a huge int there (10**400)
                parent[key] = f"({old}) * {factor}"
        elif action == "rename" and isinstance(parent, dict):
            parent[draw(st.sampled_from(HOSTILE_KEYS))] = parent.pop(key)
    return name, data


def _dump(data) -> str:
    try:
        return yaml.safe_dump(data, sort_keys=False, allow_unicode=True, width=10**6)
    except (yaml.YAMLError, RecursionError, ValueError):
        return "name: unrepresentable\n"


#: YAML-level attacks, as text.
_LAUGHS = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{n}: &{n} [{', '.join([f'*{p}'] * 9)}]\n" for p, n in zip("abcdefgh", "bcdefghi", strict=True)
)
RAW = [
    "a: " + "[" * 500 + "]" * 500 + "\n",
    "a: " + "{b: " * 200 + "1" + "}" * 200 + "\n",
    _LAUGHS,
    "!!python/object/apply:os.system ['true']\n",
    "a: !!python/name:os.system\n",
    "a: 1\na: 2\n",
    "- 1\n- 2\n",
    "just text\n",
    "\t: tab\n",
    "a: *missing\n",
    "",
    "---\na: 1\n---\nb: 2\n",
    "a: !!binary aGVsbG8=\n",
    "a: !!set {x, y}\n",
    "? [1, 2]\n: unhashable\n",
    "<<: *nothing\n",
]


@st.composite
def raw_documents(draw) -> bytes:
    """A YAML attack, or a bundled task cut short or with bytes spliced in."""
    kind = draw(st.sampled_from(["attack", "cut", "splice", "prefix"]))
    base = (TASKS / draw(st.sampled_from(sorted(BASES)))).read_bytes()
    if kind == "attack":
        return draw(st.sampled_from(RAW)).encode()
    if kind == "cut":
        return base[: draw(st.integers(0, len(base)))]
    junk = draw(st.sampled_from([b"\xff\xfe", b"\x00", b"\t", b"&a ", b"*a", b"!!str ", b": :"]))
    if kind == "prefix":
        return junk + base
    at = draw(st.integers(0, len(base)))
    return base[:at] + junk + base[at:]


# ---------------------------------------------------------------- the task files


@settings(FUZZ, max_examples=MUTATED_TASKS)
@given(task=mutated_tasks())
def test_mutated_task_files_keep_the_contract(task):
    name, data = task
    with tempfile.TemporaryDirectory() as tmp:
        directory = Path(tmp)
        path = directory / name
        path.write_text(_dump(data), encoding="utf-8")
        before = _digest(directory)
        code, out, err = _run(["check", str(path)])
        _contract(code, out, err)
        _unchanged(directory, before, set())


@settings(FUZZ, max_examples=60)
@given(document=raw_documents())
def test_yaml_attacks_keep_the_contract(document):
    with tempfile.TemporaryDirectory() as tmp:
        directory = Path(tmp)
        path = directory / "task.yaml"
        path.write_bytes(document)
        before = _digest(directory)
        code, out, err = _run(["check", str(path)])
        _contract(code, out, err)
        assert code != 0 or b"\xff" not in document
        _unchanged(directory, before, set())


# ---------------------------------------------------------------- command lines


@pytest.fixture(scope="module")
def stand_in(baton_plan):
    """planner.registry.plan replaced by the baton's plan for this module's examples."""
    from hyperjump.planner import registry

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(registry, "plan", lambda problem, **kwargs: baton_plan)
        yield


#: Where an output may be sent: good names and every misuse of the fuzzing run.
TARGETS = ["new", "existing", "task", "link", "hard", "fifo", "dir", "missing/x", "/dev/null"]
#: --plot and --html are rendered only when every output is good: misuse only (quick).
BAD_TARGETS = TARGETS[2:]

option_values = st.sampled_from(
    ["0", "1", "-1", "1e300", "2e-300", "nan", "inf", "1e18", "abc", "", "9" * 30, "0.5"]
)
set_items = st.one_of(
    st.sampled_from(
        [
            *("r_o=0.011", "r_o=", "=1", "r_o", "r_o=1e308", "r_x=1", "r_o=__import__('os')"),
            *("r_o=" + "1" * 5000, "h=-" * 3 + "1", "r_o=sin()", "r_o=bad\nline", "omega=2*omega"),
        ]
    ),
    st.text(max_size=30).map(lambda t: f"r_o={t}"),
)


def _setup(directory: Path) -> dict[str, Path]:
    task = directory / "task.yaml"
    task.write_bytes((TASKS / "baton.yaml").read_bytes())
    (directory / "existing").write_text("an earlier file\n")
    (directory / "link").symlink_to("task.yaml")
    os.link(task, directory / "hard")
    os.mkfifo(directory / "fifo")
    (directory / "dir").mkdir()
    return {"task": task}


@st.composite
def plan_lines(draw) -> list[str]:
    argv = ["plan", "TASK", "--quiet"]
    used = []
    for flag, choices in (
        ("--out", TARGETS),
        ("--json", TARGETS),
        ("--partial", TARGETS),
        ("--plot", BAD_TARGETS),
        ("--html", BAD_TARGETS),
    ):
        if draw(st.booleans()):
            target = draw(st.sampled_from(choices))
            if target == "new":
                target = f"new{len(used)}"
            if draw(st.integers(0, 9)) == 0 and used:
                target = draw(st.sampled_from(used))  # two outputs on one file
            used.append(target)
            argv += [flag, target]
    for flag in ("--seed", "--time-limit", "--sample-rate"):
        if draw(st.booleans()):
            argv += [flag, draw(option_values)]
    for _ in range(draw(st.integers(0, 2))):
        argv += ["--set", draw(set_items)]
    if draw(st.integers(0, 9)) == 0:
        argv.append(draw(st.sampled_from(["--bogus", "extra\x1b[31m", "-", "--out"])))
    return argv


@settings(FUZZ, max_examples=120)
@given(argv=plan_lines())
def test_command_lines_keep_the_contract(stand_in, argv):
    with tempfile.TemporaryDirectory() as tmp:
        directory = Path(tmp)
        _setup(directory)
        resolved = [
            str(directory / a) if a in TARGETS or a.startswith("new") or a == "missing/x" else a
            for a in argv
        ]
        resolved = [str(directory / "task.yaml") if a == "TASK" else a for a in resolved]
        before = _digest(directory)
        code, out, err = _run(resolved)
        _contract(code, out, err)
        written = set()
        if code == 0:  # what a planned run may write: its outputs, never an input
            written = {
                Path(resolved[k + 1]).name
                for k, a in enumerate(resolved[:-1])
                if a in ("--out", "--json", "--plot", "--html")
            }
        assert not written & {"task.yaml", "link", "hard", "fifo"}
        _unchanged(directory, before, written)
