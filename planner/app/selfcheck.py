"""``hyperjump selfcheck``: build the baton of §3.5 at configuration (a) and report.

It proves an installation works end to end on the kinematics core: surfaces, chains, the
closed system, the eq. 45 rank test and the compiled closure kernel (compiling it warms the
cache that later runs use).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from hyperjump.models.examples import BATON_DEFAULT, baton_configuration_a, baton_system
from hyperjump.models.tolerances import CLOSURE_TOL


@dataclass(frozen=True)
class SelfCheck:
    """What ``run_selfcheck`` found."""

    closure_residual: float  # m or rad, the largest entry at configuration (a)
    rank: int  # rank([J~_c; Q~]) of eq. 45
    n_contact_velocities: int  # 6m
    compiled: bool  # True when the closure kernel runs as generated C
    call_us: float  # median time of one closure residual + Jacobian call (µs)

    @property
    def ok(self) -> bool:
        """True when the chain closes and the contact velocities are determined."""
        return self.closure_residual <= CLOSURE_TOL and self.rank == self.n_contact_velocities


def run_selfcheck(calls: int = 2000) -> SelfCheck:
    """Build the baton system at configuration (a) with the paper's parameters and check it."""
    r_o, r_f, h, _ = BATON_DEFAULT
    system = baton_system(r_o, r_f, h)
    q = baton_configuration_a(system, r_o, r_f)
    kernel = system.closure_compiled
    residual, _ = kernel(q)
    samples = []
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(calls):
            kernel(q)
        samples.append((time.perf_counter() - start) / calls * 1e6)
    determination = system.kinematic_determination(q)
    return SelfCheck(
        closure_residual=float(np.abs(residual).max()),
        rank=determination.rank,
        n_contact_velocities=determination.n_contact_velocities,
        compiled=kernel.is_compiled,
        call_us=float(np.median(samples)),
    )
