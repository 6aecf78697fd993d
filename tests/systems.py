"""Systems the tests build: random systems for property tests (seeded generators only) and the
planar manipulator of Example 3 (Figure 8, reconstructed in correction 17)."""

from __future__ import annotations

import math

import numpy as np

from hyperjump.models import se3
from hyperjump.models.chain import Chain, Joint, JointType
from hyperjump.models.contact import contact_transform, solve_contact_coordinates
from hyperjump.models.contact_types import ContactType
from hyperjump.models.surface import ParametricSurface, Plane, Sphere
from hyperjump.models.system import Finger, GraspedSystem
from hyperjump.models.tolerances import POSE_SOLVE_ACCEPT

PI = math.pi
SQRT3 = math.sqrt(3)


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


#: J_f of Example 3 as printed (eq. 41), for the configuration of correction 17.
EQ41_J_F = np.array(
    [
        [-4, -7, 0, 3],
        [0, 0, 0, 0],
        [-3 * SQRT3, 0, -3 * SQRT3, 0],
        [0, 0, 0, 0],
        [1, 1, 1, 1],
        [0, 0, 0, 0],
    ]
)


def planar_finger(name: str, base_x: float, axis_sign: float, l1: float, l2: float) -> Finger:
    """A finger of Example 3 (correction 17): Trans(base) Rot(a, θ1) Trans(0,0,l1) Rot(a, θ2)
    Trans(0,0,l2), with a flat pad facing the fingertip's body z."""
    a = np.array([0.0, axis_sign, 0.0])
    j1 = Joint(JointType.REVOLUTE, a, se3.transform(np.eye(3), [base_x, 0, 0]), name=f"{name}_1")
    j2 = Joint(JointType.REVOLUTE, a, se3.transform(np.eye(3), [0, 0, l1]), name=f"{name}_2")
    end = se3.transform(np.eye(3), [0, 0, l2])
    return Finger(
        name, Chain([j1, j2], end=end), Plane((-1.0, 1.0), (-1.0, 1.0), name=f"{name}_pad")
    )


def example3_system(
    theta1: float,
    theta2: float,
    l1: float = 6.0,
    l2: float = 3.0,
    contact_type=ContactType.SOFT_FINGER,
):
    """Example 3's two-finger planar manipulator holding a sphere between its pads, closed.

    The pads of both fingers face each other; the sphere's radius is half their distance and
    its centre sits midway, at the height of the fingertip origins (so u_f = 0 on both pads).
    """
    fingers = [planar_finger("f1", -2.0, -1.0, l1, l2), planar_finger("f2", 2.0, 1.0, l1, l2)]
    thetas = [np.array([theta1, theta2]), np.array([theta1, theta2])]
    T_PF = [f.chain.forward(t) for f, t in zip(fingers, thetas, strict=True)]
    gap = T_PF[1][:3, 3] - T_PF[0][:3, 3]
    radius = np.linalg.norm(gap) / 2
    sphere = Sphere(radius, name="ball")
    T_PO = se3.transform(
        se3.rotation_about([0, 0, 1], PI / 2), (T_PF[0][:3, 3] + T_PF[1][:3, 3]) / 2
    )
    system = GraspedSystem(fingers, sphere, contact_type)
    phis = []
    guesses = ([0, -PI / 2, 0, 0, PI], [0, PI / 2, 0, 0, 0])
    for T, finger, guess in zip(T_PF, fingers, guesses, strict=True):
        phi, error = solve_contact_coordinates(sphere, finger.tip, se3.inverse(T) @ T_PO, guess)
        assert error <= POSE_SOLVE_ACCEPT, f"{finger.name}: the pads do not touch the sphere"
        phis.append(phi)
    return system, system.join(thetas, phis)
