"""The scripts in examples/ run as a reader would run them, and say what they claim."""

import subprocess
import sys
from pathlib import Path

import pytest

#: The slow tier (every test runs an example script: whole plans, a sweep).
pytestmark = pytest.mark.slow

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _run(*args: str) -> str:
    result = subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, check=False, timeout=600
    )
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout


@pytest.fixture(scope="module")
def baton_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("baton")
    return out, _run(str(EXAMPLES / "plan_baton.py"), str(out))


def test_plan_baton_writes_a_csv_and_figures_and_the_paper_gait(baton_out):
    out, stdout = baton_out
    assert (out / "baton.csv").stat().st_size > 0
    assert (out / "baton.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "12 segments, 6 jumps" in stdout
    assert "released in order: f3 f1 f2 f3 f1 f2" in stdout


def test_the_csv_reads_into_pandas(baton_out):
    out, _ = baton_out
    stdout = _run(str(EXAMPLES / "csv_in_pandas.py"), str(out / "baton.csv"))
    lines = stdout.splitlines()
    assert lines[0].split() == ["kind", "duration_s", "fastest_rate"]
    assert sum(" jump " in line for line in lines) == 6


def test_the_radius_sweep_plans_every_radius_and_plots(tmp_path):
    stdout = _run(str(EXAMPLES / "sweep_radii.py"), str(tmp_path))
    assert stdout.count(": planned, 3 jumps") == 3
    assert (tmp_path / "sweep_radii.png").exists()
