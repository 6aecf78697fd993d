"""Shared fixtures: the baton task and the planner's plan of its half turn (built once)."""

import pytest

from hyperjump import problems
from tests.paths import BATON


@pytest.fixture(scope="session")
def baton_problem():
    return problems.load(BATON)


@pytest.fixture(scope="session")
def baton_plan(baton_problem):
    """``planner.plan`` on the baton: a->b, jump f3, c->d, jump f1, e->f, jump f2."""
    from hyperjump.planner.registry import plan

    return plan(baton_problem)
