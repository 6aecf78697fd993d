"""Plan the baton's half turn for several object radii in one process and plot the planning
time and the motion's duration against the radius.

    python examples/sweep_radii.py [OUT_DIR]

For many runs, in parallel and resumable, use ``hyperjump batch`` (see the README); this is
the same idea in a few lines of Python.
"""

import sys
from pathlib import Path

import hyperjump as hj
from hyperjump import problems

TASK = Path(problems.__file__).parent / "baton.yaml"
RADII = (0.008, 0.010, 0.012)


def main(out: Path) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for r_o in RADII:
        plan = hj.plan(hj.load(TASK, overrides={"r_o": r_o, "half_turns": 1}), seed=0)
        planned = plan.status is hj.PlanStatus.PLANNED
        motion = plan.segments[-1].t[-1] if planned else float("nan")
        rows.append((r_o, planned, plan.planning_time_s, motion))
        print(
            f"r_o = {r_o:.3f} m: {plan.status.value}, {plan.n_jumps} jumps, "
            f"planned in {plan.planning_time_s:.2f} s, {motion:.3f} s of motion"
        )
    figure, (left, right) = plt.subplots(1, 2, figsize=(8, 3), layout="constrained")
    left.plot([r[0] for r in rows], [r[2] for r in rows], "o-")
    left.set(xlabel="object radius r_o (m)", ylabel="planning time (s)")
    right.plot([r[0] for r in rows], [r[3] for r in rows], "o-")
    right.set(xlabel="object radius r_o (m)", ylabel="duration of the motion (s)")
    figure.savefig(out / "sweep_radii.png", dpi=100)
    plt.close(figure)
    return 0 if all(r[1] for r in rows) else 2


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1] if len(sys.argv) > 1 else "sweep_out")))
