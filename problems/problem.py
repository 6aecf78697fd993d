"""What a loaded task is: the built system, the initial configuration, the goal and the settings.

Conventions (DESIGN.md): SI units, radians; ``T_ab`` is the pose of frame b in frame a;
``q = [θ_1; φ_1; …; θ_m; φ_m]`` with ``φ_i = [u_oi; u_fi; ψ_i]``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hyperjump.models import se3
from hyperjump.models.chain import Chain
from hyperjump.models.contact_types import ContactType
from hyperjump.models.geometry import CollisionScene, Shape
from hyperjump.models.limits import Patch
from hyperjump.models.system import GraspedSystem
from hyperjump.models.tolerances import CLEARANCE, PENETRATION_TOL

#: Name of the object's body in a collision scene.
OBJECT_BODY = "object"


@dataclass(frozen=True, eq=False)
class RotateGoal:
    """Turn the object by ``angle`` (rad, right-hand rule) about the unit ``axis`` (palm frame),
    through the object-frame origin, at angular speed ``rate`` (rad/s)."""

    axis: np.ndarray
    angle: float
    rate: float

    @property
    def angular_velocity(self) -> np.ndarray:
        """ω in the palm frame (rad/s), shape (3,): rate · sign(angle) · axis."""
        return self.rate * np.sign(self.angle) * self.axis

    @property
    def duration(self) -> float:
        """|angle| / rate (s)."""
        return abs(self.angle) / self.rate

    def target_pose(self, T_PO: np.ndarray) -> np.ndarray:
        """T_PO at the goal from T_PO at the start, (4, 4): the rotation acts in the palm frame
        about the axis through the object origin (the position stays)."""
        T = np.array(T_PO, dtype=float)
        T[:3, :3] = np.asarray(se3.rotation_about(self.axis, self.angle)) @ T[:3, :3]
        return T


@dataclass(frozen=True, eq=False)
class PoseGoal:
    """Bring the object to the pose ``T_PO`` (4, 4) in the palm."""

    T_PO: np.ndarray

    def target_pose(self, T_PO: np.ndarray) -> np.ndarray:
        """The goal pose, (4, 4)."""
        return np.array(self.T_PO)


Goal = RotateGoal | PoseGoal


@dataclass(frozen=True, eq=False)
class CollisionBody:
    """A rigid body of the collision scene.

    Attributes
    ----------
    name
        ``object``, a finger name (its fingertip) or ``<finger>_link<j>``.
    finger
        Index of the finger it belongs to; None for the object.
    link
        For a link body, the index j of the joint whose frame carries it (the frame after
        joint j, ``base · T_1 ⋯ T_{j+1}``); None for the object and the fingertips.
    shapes
        The shapes, each at its pose in the body frame.
    """

    name: str
    finger: int | None
    link: int | None
    shapes: tuple[Shape, ...]
    static: bool = False  # an obstacle: fixed in the palm, its shapes at their palm poses


@dataclass(frozen=True, eq=False)
class Problem:
    """A loaded task (see ``problems.load``).

    Attributes
    ----------
    name, path
        The task's name and file.
    parameters
        The final parameter values (after overrides).
    system
        The grasped system with the contact types of the velocity phases (all fingers on).
    holding_contact_types
        Per finger, its contact type while another finger jumps.
    q0 : shape (n_q,)
        The initial configuration; it closes the chain within ``CLOSURE_TOL``.
    T_PO0 : shape (4, 4)
        The initial object pose as the file gives it (``system.object_pose(q0)`` agrees
        within ``CLOSURE_TOL``).
    fingertip_patches, object_patch
        Legal contact patches ``((u0, u1), (v0, v1))`` per finger name, and on the object.
    mu, torsional_mu, characteristic_length
        Friction (torsional_mu in m) and the form-closure length (m; None: the default).
    goal
        ``RotateGoal`` or ``PoseGoal``.
    joint_velocity_limits : shape (Σ n_i,)
        Per joint (rad/s or m/s), in the order of the fingers and their joints (θ_1, θ_2, …).
    seed, time_limit
        Planner settings (time_limit in s).
    bodies
        The collision bodies (see ``collision_scene``).
    """

    name: str
    path: Path
    parameters: Mapping[str, float]
    system: GraspedSystem
    holding_contact_types: tuple[ContactType, ...]
    q0: np.ndarray
    T_PO0: np.ndarray
    fingertip_patches: Mapping[str, Patch]
    object_patch: Patch
    mu: float
    torsional_mu: float
    characteristic_length: float | None
    goal: Goal
    joint_velocity_limits: np.ndarray
    seed: int
    time_limit: float
    bodies: tuple[CollisionBody, ...]

    def collision_scene(
        self, penetration_tol: float = PENETRATION_TOL, clearance: float = CLEARANCE
    ) -> CollisionScene:
        """A new collision scene with every body of the task, at the identity pose.

        Bodies: ``object``, each fingertip ``<finger>`` and the links ``<finger>_link<j>`` that
        have shapes. Each fingertip's contact with the object is allowed (an intended contact).
        Place the bodies with ``pose_scene``.
        """
        scene = CollisionScene(penetration_tol=penetration_tol, clearance=clearance)
        for body in self.bodies:
            scene.add_body(body.name, body.shapes)
        names = set(scene.bodies)
        if OBJECT_BODY in names:
            for finger in self.system.fingers:
                if finger.name in names:
                    scene.allow_contact(finger.name, OBJECT_BODY)
        return scene

    def body_poses(
        self,
        q: np.ndarray,
        T_PO: np.ndarray | None = None,
        bodies: Sequence[CollisionBody] | None = None,
    ) -> dict[str, np.ndarray]:
        """The palm-frame pose T_PB (4, 4) of collision bodies at configuration q (n_q,).

        Parameters
        ----------
        T_PO : (4, 4), optional
            The object's pose; default read through finger 1 (``system.object_pose``). Give
            it when finger 1 may be free (in a jump's transit).
        bodies
            The bodies to place (default every body of the task); obstacles sit at the
            identity (their shapes carry their palm poses).
        """
        q = np.asarray(q, dtype=float)
        if q.shape != (self.system.n_q,):
            raise ValueError(f"q: expected shape ({self.system.n_q},), got {q.shape}")
        poses = {}
        for body in self.bodies if bodies is None else bodies:
            if body.static:
                poses[body.name] = np.eye(4)
                continue
            if body.finger is None:
                poses[body.name] = (
                    np.asarray(self.system.object_pose(q)) if T_PO is None else np.asarray(T_PO)
                )
                continue
            theta = q[self.system.theta_slice(body.finger)]
            chain = self.system.fingers[body.finger].chain
            if body.link is None:
                poses[body.name] = chain.forward_compiled(theta)[0]
            else:
                links = Chain(chain.joints[: body.link + 1], base=chain.base)
                poses[body.name] = np.asarray(links.forward(theta[: body.link + 1]))
        return poses

    def pose_scene(
        self, scene: CollisionScene, q: np.ndarray, T_PO: np.ndarray | None = None
    ) -> None:
        """Place the bodies of ``scene`` (built by ``collision_scene``) at configuration q:
        the object at T_PO (default ``system.object_pose(q)``), each fingertip and link
        through its chain."""
        present = set(scene.bodies)
        scene.set_poses({k: T for k, T in self.body_poses(q, T_PO).items() if k in present})
