"""Plans are deterministic for a seed: the same bytes in one process or in fresh ones, whatever
the time limit (while it is not reached), and the paper's gait for every seed.

The search's budgets are counts (samples, candidates, checks), not seconds; OMPL's random
numbers restart with the plan's seed at every plan (``planner.search.manifold.seed_ompl``).
"""

import json
import subprocess
import sys

import pytest

from hyperjump import problems
from hyperjump.planner.app.plan_files import csv_text
from hyperjump.planner.registry import plan
from tests.paths import BALL, BATON


def _cli_plan(tmp_path, name, *extra):
    out = tmp_path / f"{name}.csv"
    summary = tmp_path / f"{name}.json"
    argv = [sys.executable, "-m", "hyperjump", "plan", str(BATON), "--out", str(out)]
    argv += ["--json", str(summary), "--quiet", *extra]
    done = subprocess.run(argv, capture_output=True, text=True, check=False, timeout=600)
    assert done.returncode == 0, done.stderr
    return out.read_bytes(), json.loads(summary.read_text())


@pytest.mark.slow
def test_plan_twice_in_one_process_gives_the_same_plan():
    """Two plans of the baton with other plans (another task, another seed) between them."""
    problem = problems.load(BATON)
    first = csv_text(plan(problem, seed=3))
    plan(problems.load(BALL, {"turns": "1/12"}), seed=9)
    plan(problem, seed=4)
    assert csv_text(plan(problem, seed=3)) == first


@pytest.mark.slow
def test_two_processes_and_two_time_limits_give_the_same_bytes(tmp_path):
    """Fresh processes, one with a 30 s and one with a 3000 s safety net: identical CSVs."""
    short, _ = _cli_plan(tmp_path, "short", "--seed", "5", "--time-limit", "30")
    long, info = _cli_plan(tmp_path, "long", "--seed", "5", "--time-limit", "3000")
    assert short == long
    assert info["outcome"] == "planned"


@pytest.mark.parametrize(
    "seed", [0, *(pytest.param(seed, marks=pytest.mark.slow) for seed in (1, 2, 7))]
)
def test_five_half_turns_give_the_papers_gait_for_every_seed(seed):
    """N = 5: 30 segments, 15 jumps releasing f3, f1, f2 in turn, exactly 5π (the paper's gait
    did not come out for every seed before: a jump that is always possible was missed). The
    search's gait only: not smoothed (``test_search`` smooths five half turns). Seed 0 is in
    the fast tier, the others in the slow one."""
    result = plan(problems.load(BATON, {"half_turns": "5"}), seed=seed, smooth=False)
    assert result.status.value == "planned", result.reason
    assert (len(result.segments), result.n_jumps) == (30, 15)
    assert [s.released for s in result.segments if s.released is not None] == [2, 0, 1] * 5
    assert result.object_angle == pytest.approx(-5 * 3.141592653589793, abs=1e-9)
