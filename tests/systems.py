"""Random systems for property tests (seeded generators only)."""

from __future__ import annotations

import math

import numpy as np

from hyperjump.models import se3
from hyperjump.models.chain import Chain, Joint, JointType
from hyperjump.models.contact import contact_transform
from hyperjump.models.contact_types import ContactType
from hyperjump.models.surface import ParametricSurface
from hyperjump.models.system import Finger, GraspedSystem

PI = math.pi


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    return se3.quaternion_rotation(q / np.linalg.norm(q))


def random_transform(rng: np.random.Generator, scale: float = 0.1) -> np.ndarray:
    return se3.transform(random_rotation(rng), rng.normal(scale=scale, size=3))


def random_chain_joints(rng: np.random.Generator, n: int, prefix: str) -> list[Joint]:
    joints = []
    for j in range(n):
        axis = rng.normal(size=3)
        kind = JointType.REVOLUTE if rng.random() < 0.7 else JointType.PRISMATIC
        joints.append(
            Joint(kind, axis / np.linalg.norm(axis), random_transform(rng), name=f"{prefix}_{j}")
        )
    return joints


def random_closed_system(
    rng: np.random.Generator,
    object_surface: ParametricSurface,
    tips: list[ParametricSurface],
    n_joints: int = 6,
    contact_type=ContactType.POINT_WITH_FRICTION,
):
    """A closed system with random fingers: each finger's base is solved so that the chain
    closes at random joint values and random contact coordinates inside the patches."""
    T_PO = random_transform(rng)
    fingers, thetas, phis = [], [], []
    for k, tip in enumerate(tips):
        joints = random_chain_joints(rng, n_joints, f"f{k}")
        end = random_transform(rng)
        theta = rng.uniform(-1, 1, size=n_joints)
        phi = np.concatenate(
            [_inside(rng, object_surface), _inside(rng, tip), [rng.uniform(-PI, PI)]]
        )
        local = Chain(joints, end=end).forward(theta)
        T_FO = contact_transform(object_surface, tip, phi)
        base = T_PO @ se3.inverse(local @ T_FO)
        fingers.append(Finger(f"f{k}", Chain(joints, base=base, end=end), tip))
        thetas.append(theta)
        phis.append(phi)
    system = GraspedSystem(fingers, object_surface, contact_type)
    return system, system.join(thetas, phis)


def _inside(rng: np.random.Generator, surface: ParametricSurface) -> np.ndarray:
    (u0, u1), (v0, v1) = surface.u_range, surface.v_range
    return np.array(
        [
            rng.uniform(u0 + 0.2 * (u1 - u0), u1 - 0.2 * (u1 - u0)),
            rng.uniform(v0 + 0.2 * (v1 - v0), v1 - 0.2 * (v1 - v0)),
        ]
    )


def helicoid(pitch: float = 0.05) -> ParametricSurface:
    """A helicoid (orthogonal coordinates, non-diagonal K, non-zero Q), from expression strings."""
    return ParametricSurface(
        ["u*cos(v)", "u*sin(v)", "c*v"],
        (0.02, 0.2),
        (-2.0, 2.0),
        parameters={"c": pitch},
        name="helicoid",
    )
