"""Print a Markdown table: the baton's printed values (Montana §3.5, as corrected in
docs/corrections.md) next to the values this code computes.

The computed values come from a plan's CSV: by default the planner's own half turn
(``planner.registry.plan`` on ``problems/baton.yaml``), written with
``planner.app.plan_files.write_csv`` and read back, so that the table tests the file users get.
``--csv PLAN.csv`` reads a plan written by ``hyperjump plan`` instead.

Rows: the contacts at the end of each phase (eqs. 69-71, 76-78, 83-85) as (u_o, u_f) in units
of π r_f and π r_o, and the joint translations of the jumps (b->c, d->e, f->a') in units of
r_o + r_f (corrections 10-11).

    python scripts/paper_table.py [--set r_o=0.013 --set r_f=0.0061 ...] [--csv PLAN.csv]
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


from hyperjump import problems  # noqa: E402
from hyperjump.planner.app.plan_files import read_csv, write_csv  # noqa: E402
from hyperjump.planner.plan import SegmentKind  # noqa: E402
from hyperjump.planner.registry import plan as search_plan  # noqa: E402

S3 = math.sqrt(3)
#: End contacts per phase and finger, (a, b, c): u_o = (a π r_f, b π r_o), u_f = (0, c π r_f).
END_CONTACTS = {
    "a->b": ("eqs. 69-71", ((1 / 6, 1, 1 / 6), (1 / 6, 0, -1 / 6), (-1 / 2, 0, 1 / 2))),
    "c->d": ("eqs. 76-78", ((1 / 2, 1, 1 / 2), (-1 / 6, 0, 1 / 6), (-1 / 6, 1, -1 / 6))),
    "e->f": ("eqs. 83-85", ((1 / 6, 0, -1 / 6), (-1 / 2, 0, 1 / 2), (1 / 6, 1, 1 / 6))),
}
#: Jump translations of the released finger's joints, in units of r_o + r_f (corrections 10-11).
JUMPS = {
    "b->c": ("f3", "correction 10 (printed)", (-S3, 0, 1)),
    "d->e": ("f1", "correction 11 (derived)", (S3, 0, 1)),
    "f->a'": ("f2", "correction 11 (derived)", (0, 0, -2)),
}


def _fraction(x: float) -> str:
    for den in (1, 2, 3, 6):
        num = round(x * den)
        if abs(num / den - x) < 1e-12:
            return str(num) if den == 1 else f"{num}/{den}"
    return "√3" if abs(x - S3) < 1e-12 else ("-√3" if abs(x + S3) < 1e-12 else f"{x:g}")


def table(problem, plan) -> list[str]:
    """The Markdown rows (header first)."""
    system = problem.system
    r_o, r_f = problem.parameters["r_o"], problem.parameters["r_f"]
    velocity = [s for s in plan.segments if s.kind is SegmentKind.VELOCITY]
    jumps = [s for s in plan.segments if s.kind is SegmentKind.JUMP]
    rows = [
        "| quantity | paper | computed | largest difference |",
        "|---|---|---|---|",
    ]
    for (phase, (eqs, contacts)), seg in zip(END_CONTACTS.items(), velocity, strict=False):
        q = seg.q[-1]
        for i, (a, b, c) in enumerate(contacts):
            phi = q[system.phi_slice(i)]
            got = (phi[0] / (math.pi * r_f), phi[1] / (math.pi * r_o), phi[3] / (math.pi * r_f))
            diff = max(abs(g - e) for g, e in zip(got, (a, b, c), strict=True))
            paper = f"({_fraction(a)} π r_f, {_fraction(b)} π r_o), (0, {_fraction(c)} π r_f)"
            mine = f"({got[0]:.12f}, {got[1]:.12f}), (0, {got[2]:.12f})"
            rows.append(f"| {phase} end, contact {i + 1} ({eqs}) | {paper} | {mine} | {diff:.1e} |")
    ends = [(s.q[0], s.q[-1], s.released) for s in jumps]
    for (jump, (finger, source, expected)), (q0, q1, i) in zip(JUMPS.items(), ends, strict=False):
        released = system.fingers[i].name
        d = (q1[system.theta_slice(i)] - q0[system.theta_slice(i)]) / (r_o + r_f)
        diff = float(np.abs(d - np.array(expected)).max())
        paper = "[" + ", ".join(_fraction(x) for x in expected) + "] (r_o + r_f)"
        mine = "[" + ", ".join(f"{x:.12f}" for x in d) + "]"
        label = f"jump {jump}, {released} ({source})"
        if released != finger:
            label += f", but the paper's jumping finger is {finger}"
        rows.append(f"| {label} | {paper} | {mine} | {diff:.1e} |")
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    parser.add_argument("--csv", help="a plan of the baton task (default: plan it now)")
    args = parser.parse_args(argv)
    overrides = dict(item.split("=", 1) for item in args.set)
    problem = problems.load(ROOT / "problems" / "baton.yaml", overrides)
    if args.csv:
        plan = read_csv(args.csv)
    else:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "baton.csv"
            write_csv(search_plan(problem), path)
            plan = read_csv(path)
    p = problem.parameters
    print(
        f"Baton (§3.5), r_o = {p['r_o']:g} m, r_f = {p['r_f']:g} m, h = {p['h']:g} m, "
        f"ω0 = {p['omega']:g} rad/s (`python scripts/paper_table.py"
        + "".join(f" --set {s}" for s in args.set)
        + "`):\n"
    )
    print("\n".join(table(problem, plan)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
