"""The paper's example systems built in code: the baton of §3.5 and the planar manipulator of
Example 3 (Figure 8, reconstructed in correction 17).

The baton geometry is correction 9: palm x right, y out of the page, z down; object axis
along palm +x; fingertip axes along palm +y; fingertip body-x axes (the centres of the legal
half-cylinders) 120° apart; Cartesian fingers with prismatic joints along palm x, y, z.
"""

from __future__ import annotations

import math

import numpy as np

from hyperjump.models import se3
from hyperjump.models.chain import Chain, Joint, JointType
from hyperjump.models.contact import solve_contact_coordinates
from hyperjump.models.contact_types import ContactType
from hyperjump.models.surface import Cylinder, Plane, Sphere
from hyperjump.models.system import Finger, GraspedSystem

SQRT3 = math.sqrt(3)
PI = math.pi

#: The paper's baton parameters and the second set of correction 10: (r_o, r_f, h, omega0).
BATON_DEFAULT = (0.01, 0.008, 0.1, 1.0)
BATON_SECOND = (0.013, 0.0061, 0.05, 2.3)

#: Body x of fingertips 1-3 in the palm frame at configuration (a) (correction 9).
BATON_TIP_X = (
    np.array([0.5, 0.0, -SQRT3 / 2]),
    np.array([-1.0, 0.0, 0.0]),
    np.array([0.5, 0.0, SQRT3 / 2]),
)


def baton_finger(k: int, r_f: float) -> Finger:
    """Finger k (0-based) of the baton hand: joints x, y, z in the palm, fixed tip orientation."""
    x = BATON_TIP_X[k]
    z = np.array([0.0, 1.0, 0.0])
    end = np.eye(4)
    end[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    joints = [
        Joint(JointType.PRISMATIC, axis, name=f"f{k + 1}_{name}")
        for axis, name in zip(np.eye(3), "xyz", strict=True)
    ]
    return Finger(f"f{k + 1}", Chain(joints, end=end), Cylinder(r_f, 2 * r_f, name=f"f{k + 1}_tip"))


def baton_system(r_o: float, r_f: float, h: float, contact_type=ContactType.POINT_WITH_FRICTION):
    """The three-finger baton system of §3.5."""
    fingers = [baton_finger(k, r_f) for k in range(3)]
    return GraspedSystem(fingers, Cylinder(r_o, h, name="baton"), contact_type)


def baton_configuration_a(system: GraspedSystem, r_o: float, r_f: float) -> np.ndarray:
    """Configuration (a): eqs. 53-56, θ(a) of correction 9 (palm origin at the object centre)."""
    theta = [
        (-PI * r_f / 6, 0.0, r_o + r_f),
        (PI * r_f / 2, 0.0, -(r_o + r_f)),
        (-PI * r_f / 6, 0.0, -(r_o + r_f)),
    ]
    phi = [
        (-PI * r_f / 6, r_o * PI, 0.0, -PI * r_f / 6, -PI / 2),  # eq. 53, psi_1 of eq. 56
        (PI * r_f / 2, 0.0, 0.0, -PI * r_f / 2, PI / 2),  # eq. 54
        (-PI * r_f / 6, 0.0, 0.0, PI * r_f / 6, PI / 2),  # eq. 55
    ]
    return system.join(theta, phi)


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
        phis.append(solve_contact_coordinates(sphere, finger.tip, se3.inverse(T) @ T_PO, guess))
    return system, system.join(thetas, phis)
