"""Benchmark: every generalized joint limit of the baton system at one configuration.

Medians over many calls, in one run: the whole ``LimitEvaluator`` call (joint, patch,
form-closure and solidity margins), cold (no warm start: what a random OMPL sample costs)
and warm (the previous call's support set: what an integrator step costs), with the share of
its parts: the compiled contact frames, the form-closure test and the FCL scene; then the
same for ``problems/baton.yaml`` as the planner evaluates it (``Problem.limit_report``, solidity
from compiled distances), against the compiled closure kernel.

Run: ``python benchmarks/bench_limits.py [--calls N]``.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from timing import median_us

from hyperjump.models.examples import BATON_DEFAULT, PI, baton_configuration_a, baton_system
from hyperjump.models.geometry import Capsule, CollisionScene
from hyperjump.models.limits import LimitEvaluator, joint_margins, patch_margins

MU = 0.5


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=300)
    args = parser.parse_args()
    r_o, r_f, h, _ = BATON_DEFAULT
    system = baton_system(r_o, r_f, h)
    q = baton_configuration_a(system, r_o, r_f)
    patches = {f.name: (f.tip.u_range, (-PI * r_f / 2, PI * r_f / 2)) for f in system.fingers}
    periodic = ((-h / 2, h / 2), (-math.inf, math.inf))  # the whole circumference is legal
    evaluator = LimitEvaluator(
        system, MU, characteristic_length=r_o, fingertip_patches=patches, object_patch=periodic
    )
    scene = CollisionScene()
    scene.add_body("object", [Capsule(r_o, h)])
    for finger in system.fingers:
        scene.add_body(finger.name, [Capsule(r_f, 2 * r_f)])
        scene.allow_contact(finger.name, "object")
    poses = {"object": system.object_pose(q)}
    for i, finger in enumerate(system.fingers):
        poses[finger.name] = finger.chain.forward(q[system.theta_slice(i)])

    def cold():
        evaluator._support = None
        scene.set_poses(poses)
        return evaluator(q, scene)

    def warm():
        scene.set_poses(poses)
        return evaluator(q, scene)

    def tightest_cold():
        """The tightest limit only, exactly (what validity and the diagnostics ask): form
        closure computed only as far as it takes to show that another limit is tighter."""
        evaluator._support = None
        scene.set_poses(poses)
        return evaluator.tightest(q, (evaluator.solidity(scene),))

    report = cold()
    assert tightest_cold() == report.tightest
    print(f"tightest at configuration (a): {report.tightest}")
    calls = args.calls
    t_cold, t_warm = median_us(cold, calls), median_us(warm, calls)
    t_tightest = median_us(tightest_cold, calls)
    t_frames = median_us(lambda: evaluator.contact_frames(q), calls * 10)
    t_scene = median_us(lambda: (scene.set_poses(poses), scene.solidity()), calls)
    t_joint_patch = median_us(
        lambda: (joint_margins(system, q), patch_margins(system, q, patches)), calls
    )
    t_closure_cold = t_cold - t_frames - t_scene - t_joint_patch
    t_closure_warm = t_warm - t_frames - t_scene - t_joint_patch
    print("baton, all generalized joint limits at one configuration, median µs per call:")
    print(f"  whole evaluation, cold       {t_cold:8.1f}")
    print(f"  whole evaluation, warm       {t_warm:8.1f}")
    print(f"  tightest limit only, cold    {t_tightest:8.1f}")
    print(f"  contact frames (compiled)    {t_frames:8.1f}")
    print(f"  joint + patch margins        {t_joint_patch:8.1f}")
    rows = [
        ("FCL scene: poses + solidity", t_scene, t_cold, "cold"),
        ("form closure, cold (rest)", t_closure_cold, t_cold, "cold"),
        ("form closure, warm (rest)", t_closure_warm, t_warm, "warm"),
    ]
    for label, value, whole, which in rows:
        print(f"  {label:28s} {value:8.1f}   ({value / whole:5.1%} of {which})")
    print(
        f"  ratios to the contact frames: whole cold {t_cold / t_frames:.0f}x, "
        f"tightest cold {t_tightest / t_frames:.0f}x"
    )
    task_limits(calls)


def task_limits(calls: int) -> None:
    """What the planner evaluates: ``Problem.limit_report`` and ``Problem.tightest_limit`` of
    ``problems/baton.yaml`` at its start (solidity from the compiled round-shape distances),
    cold, against the compiled closure kernel (eq. 35's residual and Jacobian)."""
    from hyperjump import problems

    problem = problems.load(Path(__file__).parents[1] / "problems" / "baton.yaml")
    evaluator = problem.limit_evaluator()
    q = problem.q0
    T_PO = problem.system.extended_compiled(q)[0][:, :4]

    def report():
        evaluator._support = None
        return problem.limit_report(evaluator, q, T_PO)

    def tightest():
        evaluator._support = None
        return problem.tightest_limit(evaluator, q, T_PO)

    assert tightest() == report().tightest
    t_report, t_tightest = median_us(report, calls), median_us(tightest, calls)
    t_kernel = median_us(lambda: problem.system.closure_compiled(q), calls * 10)
    t_solidity = median_us(lambda: problem.solidity(q, T_PO), calls)
    print("problems/baton.yaml at its start, as the planner evaluates it, median µs per call:")
    print(f"  every limit, cold            {t_report:8.1f}")
    print(f"  tightest limit only, cold    {t_tightest:8.1f}")
    print(f"  solidity (compiled)          {t_solidity:8.1f}")
    print(f"  closure kernel (compiled)    {t_kernel:8.1f}")
    print(
        f"  ratios to the closure kernel: every limit cold {t_report / t_kernel:.0f}x, "
        f"tightest cold {t_tightest / t_kernel:.0f}x"
    )


if __name__ == "__main__":
    main()
