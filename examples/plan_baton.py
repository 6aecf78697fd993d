"""Plan the baton of §3.5 from Python and write its trajectory.

    python examples/plan_baton.py [OUT_DIR]

Loads the bundled task with one parameter changed, plans, checks the outcome, writes the CSV
and the figures, and prints what a reader of the plan wants first.
"""

import sys
from pathlib import Path

import hyperjump as hj
from hyperjump import problems

TASK = Path(problems.__file__).parent / "baton.yaml"


def main(out: Path) -> int:
    out.mkdir(parents=True, exist_ok=True)
    problem = hj.load(TASK, overrides={"half_turns": 2})  # a full turn: two paper gaits
    plan = hj.plan(problem, seed=0)
    if plan.status is not hj.PlanStatus.PLANNED:
        print(f"no plan: {plan.reason}")
        return 2
    hj.write_csv(plan, out / "baton.csv")
    hj.plot(plan, problem, out / "baton.png")
    info = hj.summary(plan)
    jumps = [s for s in plan.segments if s.kind is hj.SegmentKind.JUMP]
    duration = plan.segments[-1].t[-1] - plan.segments[0].t[0]
    print(f"{info['segments']} segments, {len(jumps)} jumps, {duration:.3f} s of motion")
    print("released in order:", " ".join(plan.finger_names[s.released] for s in jumps))
    print(f"smallest margin {info['min_margin']:.3g} at {info['min_margin_where']}")
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1] if len(sys.argv) > 1 else "baton_out")))
