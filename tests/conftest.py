"""Shared fixtures: the baton task and the planner's plan of its half turn (built once)."""

from pathlib import Path

import pytest

import problems

TASKS = Path(problems.__file__).parent
BATON = TASKS / "baton.yaml"
PLANAR = TASKS / "planar_sphere.yaml"


@pytest.fixture(scope="session")
def baton_problem():
    return problems.load(BATON)


@pytest.fixture(scope="session")
def baton_plan(baton_problem):
    """``planner.search.plan`` on the baton: a->b, jump f3, c->d, jump f1, e->f, jump f2."""
    from planner.search import plan

    return plan(baton_problem)
