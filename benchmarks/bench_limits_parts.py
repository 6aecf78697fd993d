"""Benchmark the parts of the generalized-joint-limit evaluation for the baton (paper §3.5).

Run ``python benchmarks/bench_limits_parts.py``; prints medians over N_CALLS calls.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable

import numpy as np

from hyperjump.models import form_closure
from hyperjump.models.contact_types import ContactType
from hyperjump.models.form_closure import WrenchModel, force_closure, lp_closure, primitive_wrenches
from hyperjump.models.geometry import Capsule, CollisionScene

N_CALLS = 1000
R_O, R_F, H, TIP_LENGTH = 0.01, 0.008, 0.1, 0.02  # m


def median_us(fn: Callable[[], object], n: int = N_CALLS) -> float:
    """Median wall time of ``fn()`` over ``n`` calls, in microseconds."""
    fn()
    times = np.empty(n)
    for i in range(n):
        t0 = time.perf_counter()
        fn()
        times[i] = time.perf_counter() - t0
    return float(np.median(times) * 1e6)


def cylinder_frame(u: float, v: float, r: float = R_O) -> np.ndarray:
    c, s = np.cos(v / r), np.sin(v / r)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2] = [0, 0, 1], [-s, -c, 0], [c, -s, 0]
    T[:3, 3] = [r * c, -r * s, u]
    return T


def pose(R: np.ndarray | None = None, p=(0.0, 0.0, 0.0)) -> np.ndarray:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    T[:3, 3] = p
    return T


def main() -> None:
    T = np.array(
        [
            cylinder_frame(-np.pi * R_F / 6, np.pi * R_O),
            cylinder_frame(np.pi * R_F / 2, 0.0),
            cylinder_frame(-np.pi * R_F / 6, 0.0),
        ]
    )
    types = [ContactType.POINT_WITH_FRICTION] * 3
    rows = []
    for n_edges in (4, 8):
        model = WrenchModel.of(types, 0.5, n_edges=n_edges, characteristic_length=R_O)
        first = force_closure(T, model)
        W = primitive_wrenches(T, model)
        rows += [
            (
                f"primitive_wrenches, n_edges={n_edges}",
                median_us(lambda model=model: primitive_wrenches(T, model)),
            ),
            (
                f"force_closure support, n_edges={n_edges}",
                median_us(lambda model=model: force_closure(T, model)),
            ),
            (
                f"force_closure support warm, n_edges={n_edges}",
                median_us(lambda model=model, h=first.support: force_closure(T, model, hint=h)),
            ),
            (
                f"support search over qhull subset hulls (no compiler), n_edges={n_edges}",
                median_us(lambda W=W: form_closure._support_search(W.T, None)),
            ),
            (
                f"force_closure full hull, n_edges={n_edges}",
                median_us(
                    lambda model=model: force_closure(T, model, method="hull"), n=N_CALLS // 4
                ),
            ),
            (
                f"lp_closure (decision only), n_edges={n_edges}",
                median_us(lambda W=W: lp_closure(W), n=N_CALLS // 4),
            ),
        ]

    z_to_x = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    z_to_y = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    scene = CollisionScene()
    scene.add_body("object", [Capsule(R_O, H, T_BS=pose(z_to_x))])
    centres = {
        "tip1": (-np.pi * R_F / 6, 0.0, R_O + R_F),
        "tip2": (np.pi * R_F / 2, 0.0, -(R_O + R_F)),
        "tip3": (-np.pi * R_F / 6, 0.0, -(R_O + R_F)),
    }
    for name in centres:
        scene.add_body(name, [Capsule(R_F, TIP_LENGTH, T_BS=pose(z_to_y))])
        scene.allow_contact(name, "object")
    poses = {"object": np.eye(4), **{n: pose(p=c) for n, c in centres.items()}}

    def set_and_min() -> None:
        scene.set_poses(poses)
        scene.min_distance()

    def set_and_solidity() -> None:
        scene.set_poses(poses)
        scene.solidity()

    rows += [
        ("scene set_poses (4 bodies)", median_us(lambda: scene.set_poses(poses))),
        ("scene distance(tip1, object)", median_us(lambda: scene.distance("tip1", "object"))),
        ("scene set_poses + min_distance", median_us(set_and_min)),
        ("scene set_poses + solidity (3 contacts + broad phase)", median_us(set_and_solidity)),
    ]
    width = max(len(name) for name, _ in rows)
    for name, us in rows:
        sys.stdout.write(f"{name:<{width}}  {us:9.1f} us\n")


if __name__ == "__main__":
    main()
