"""The public interface (``import hyperjump as hj``): cheap to import, the documented names,
and one route to the same plan as the command line."""

import subprocess
import sys
from importlib import metadata

import numpy as np
import pytest

import hyperjump as hj
from tests.paths import BATON


def test_importing_the_package_loads_no_numerics():
    code = "import sys, hyperjump; print(sorted({'casadi', 'ompl', 'fcl'} & set(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_every_public_name_resolves_and_is_listed():
    for name in hj.__all__:
        assert getattr(hj, name) is not None
        assert name in dir(hj)
    assert hj.__version__ == metadata.version("hyperjump")
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        hj.nothing


@pytest.mark.slow
def test_plan_through_the_interface_round_trips_through_csv(tmp_path):
    problem = hj.load(BATON, overrides={"half_turns": 1})
    plan = hj.plan(problem, seed=0)
    assert plan.status is hj.PlanStatus.PLANNED
    assert [s.kind for s in plan.segments][:2] == [hj.SegmentKind.VELOCITY, hj.SegmentKind.JUMP]
    path = tmp_path / "baton.csv"
    hj.write_csv(plan, path)
    back = hj.read_csv(path, summary=hj.summary(plan))
    assert len(back.segments) == len(plan.segments)
    for a, b in zip(back.segments, plan.segments, strict=True):
        np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-12)
    assert hj.summary(plan)["outcome"] == "planned"


class _StandIn:
    """A planner outside ``PLANNERS`` (the ``Planner`` protocol): it plans nothing, or it
    refuses the task, and it keeps what it was called with."""

    name = "stand_in"
    description = "a planner of the test's own"

    def __init__(self, refusal: str | None = None) -> None:
        self.refusal = refusal
        self.calls: list[dict] = []

    def applies(self, problem) -> str | None:
        return self.refusal

    def plan(self, problem, *, seed, time_limit, progress=None):
        self.calls.append({"seed": seed, "time_limit": time_limit})
        system = problem.system
        return hj.Plan(
            hj.PlanStatus.INFEASIBLE,
            "the stand-in plans nothing",
            tuple(f.name for f in system.fingers),
            tuple(tuple(j.name for j in f.chain.joints) for f in system.fingers),
            seed=seed,
        )


def test_a_planner_is_passed_as_an_object_as_well_as_by_name():
    problem = hj.load(BATON)
    stand_in = _StandIn()
    result = hj.plan(problem, planner=stand_in, seed=3, time_limit=7.0)
    assert stand_in.calls == [{"seed": 3, "time_limit": 7.0}]
    assert result.status is hj.PlanStatus.INFEASIBLE
    assert result.reason == "the stand-in plans nothing"
    refusing = _StandIn(refusal="not this task")
    result = hj.plan(problem, planner=refusing)
    assert refusing.calls == []
    assert result.reason == "planner stand_in: not this task"
    # hj.check takes the same objects: it names the planner that would run, or why none can
    assert hj.check(problem, planner=stand_in).planner == "stand_in"
    report = hj.check(problem, planner=refusing)
    assert not report.ok
    assert "planner stand_in: not this task" in report.failures
