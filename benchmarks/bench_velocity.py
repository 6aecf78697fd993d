"""Benchmark: one baton phase (a->b, §3.5) integrated to its patch event.

Object-velocity control (eq. 50) drives the right-hand side; DOP853 with the module's
tolerances; the phase ends by the terminal event at u_f3[1] = π r_f/2 (t = π/(3 ω0)).
Reports the median wall time over several runs (compilation excluded: the compiled
functions are built before timing), accepted steps, right-hand-side evaluations, the end-time
error and the closure residual at the end. Also the cost of one object-velocity solve.

Run: ``python benchmarks/bench_velocity.py [--runs N]``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

from hyperjump.models.examples import (
    BATON_DEFAULT,
    BATON_SECOND,
    PI,
    baton_configuration_a,
    baton_system,
)
from hyperjump.models.motion import rotation_twist
from hyperjump.models.tolerances import INTEGRATION_ATOL, INTEGRATION_RTOL
from hyperjump.planner.control.events import patch_limits
from hyperjump.planner.control.follow import INTEGRATION_METHOD, integrate
from hyperjump.planner.control.kinematics import velocity_kinematics
from hyperjump.planner.control.rates import object_velocity_control


def bench(params, runs: int, calls: int) -> None:
    r_o, r_f, h, omega = params
    system = baton_system(r_o, r_f, h)
    q_a = baton_configuration_a(system, r_o, r_f)
    twist = rotation_twist(system.object_pose(q_a), [0, 1, 0], -omega)
    tips = {f.name: (f.tip.u_range, (-PI * r_f / 2, PI * r_f / 2)) for f in system.fingers}
    limits = patch_limits(system, tips, ((-h / 2, h / 2), (-math.inf, math.inf)))
    velocity_kinematics(system)  # compile (or load from the cache) before timing
    _ = system.closure_compiled
    times, traj = [], None
    for _ in range(runs):
        start = time.perf_counter()
        traj = integrate(system, q_a, twist, 10.0, limits)
        times.append(time.perf_counter() - start)
    start = time.perf_counter()
    for _ in range(calls):
        object_velocity_control(system, q_a, twist)
    per_call = (time.perf_counter() - start) / calls
    t_exact = PI / (3 * omega)
    print(f"(r_o, r_f, h, omega0) = {params}")
    print(f"  integrate a->b: median {1e3 * statistics.median(times):.2f} ms over {runs} runs")
    print(f"  status {traj.status.value}, event {traj.event}")
    print(f"  steps {traj.n_steps}, rhs evaluations {traj.nfev}")
    print(f"  end time error {abs(traj.t_end - t_exact) / t_exact:.2e} (relative)")
    print(f"  closure residual at the end {traj.closure_before[-1]:.2e} (m or rad)")
    print(f"  one object_velocity_control call: {1e6 * per_call:.1f} µs")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=9)
    parser.add_argument("--calls", type=int, default=2000)
    args = parser.parse_args()
    print(f"{INTEGRATION_METHOD}, rtol {INTEGRATION_RTOL:g}, atol {INTEGRATION_ATOL:g}")
    for params in (BATON_DEFAULT, BATON_SECOND):
        bench(params, args.runs, args.calls)


if __name__ == "__main__":
    main()
