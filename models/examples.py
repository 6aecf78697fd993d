"""The paper's baton of §3.5 built in code (the planar manipulator of Example 3, which only the
tests build, is in ``tests/systems.py``).

The baton geometry is correction 9: palm x right, y out of the page, z down; object axis
along palm +x; fingertip axes along palm +y; fingertip body-x axes (the centres of the legal
half-cylinders) 120° apart; Cartesian fingers with prismatic joints along palm x, y, z.
"""

from __future__ import annotations

import math

import numpy as np

from hyperjump.models.chain import Chain, Joint, JointType
from hyperjump.models.contact_types import ContactType
from hyperjump.models.surface import Cylinder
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
