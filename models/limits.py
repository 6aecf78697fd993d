"""Generalized joint limits (paper §3.2) as signed margins: positive inside, zero on the
boundary, negative outside.

Sources and units:

* ``joint``: min(θ - lower, upper - θ) per finger joint (rad or m);
* ``fingertip_patch`` / ``object_patch``: the distance of a contact's coordinates to the edge
  of its legal patch, a box in (u, v) (the coordinates' own units; metres for the cylinders
  of eq. 51, radians for latitude/longitude);
* ``form_closure``: the signed Ferrari-Canny margin of the contact set (``models.form_closure``,
  N of wrench per N of summed normal force);
* ``solidity``: the signed clearance of a collision scene (``models.geometry``, m), when the
  caller supplies the scene posed at the configuration.

``evaluate_limits`` evaluates them all and names the tightest.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from hyperjump.models.compiled import compile_function
from hyperjump.models.form_closure import MARGIN_UNIT, force_closure
from hyperjump.models.geometry import CollisionScene
from hyperjump.models.system import GraspedSystem

#: A legal patch: ((u_min, u_max), (v_min, v_max)) in the surface's coordinates.
Patch = tuple[tuple[float, float], tuple[float, float]]


@dataclass(frozen=True)
class Margin:
    """One generalized joint limit at one configuration.

    Attributes
    ----------
    kind
        ``joint``, ``fingertip_patch``, ``object_patch``, ``form_closure`` or ``solidity``.
    where
        What it belongs to: a joint name, a finger name, or the contact set.
    value
        Signed margin: > 0 inside, 0 on the boundary, < 0 outside.
    unit
        The unit of ``value``.
    """

    kind: str
    where: str
    value: float
    unit: str


@dataclass(frozen=True)
class LimitReport:
    """Every margin at one configuration."""

    margins: tuple[Margin, ...]

    @property
    def tightest(self) -> Margin:
        """The smallest margin (the limit closest to being crossed, or most crossed)."""
        return min(self.margins, key=lambda m: m.value)

    @property
    def ok(self) -> bool:
        """True when no limit is crossed (every margin >= 0)."""
        return all(m.value >= 0 for m in self.margins)


def _box_margin(u: np.ndarray, patch: Patch) -> float:
    (u0, u1), (v0, v1) = patch
    return float(min(u[0] - u0, u1 - u[0], u[1] - v0, v1 - u[1]))


def joint_margins(system: GraspedSystem, q: np.ndarray) -> list[Margin]:
    """Joint-limit margins of every finger joint with a finite limit (rad or m)."""
    margins = []
    for i, finger in enumerate(system.fingers):
        theta = q[system.theta_slice(i)]
        for joint, value in zip(finger.chain.joints, theta, strict=True):
            if math.isinf(joint.lower) and math.isinf(joint.upper):
                continue
            margin = min(value - joint.lower, joint.upper - value)
            unit = "rad" if joint.kind.value == "revolute" else "m"
            margins.append(Margin("joint", joint.name, float(margin), unit))
    return margins


def patch_margins(
    system: GraspedSystem,
    q: np.ndarray,
    fingertip_patches: Mapping[str, Patch] | None = None,
    object_patch: Patch | None = None,
) -> list[Margin]:
    """Contact-point limits on the fingertips and on the object (§3.2 (ii), (iii)).

    Parameters
    ----------
    fingertip_patches
        Legal patch per finger name; a finger without one uses its surface's box U.
    object_patch
        Legal patch on the object; default its surface's box U.
    """
    fingertip_patches = fingertip_patches or {}
    obj = system.object_surface
    object_patch = object_patch or (obj.u_range, obj.v_range)
    margins = []
    for i, finger in enumerate(system.fingers):
        phi = q[system.phi_slice(i)]
        patch = fingertip_patches.get(finger.name, (finger.tip.u_range, finger.tip.v_range))
        margins.append(Margin("fingertip_patch", finger.name, _box_margin(phi[2:4], patch), "u"))
        margins.append(
            Margin("object_patch", finger.name, _box_margin(phi[0:2], object_patch), "u")
        )
    return margins


def object_contact_frames(system: GraspedSystem, q: np.ndarray) -> np.ndarray:
    """The object contact frames C_co_i in the object frame: Gauss frames at u_oi, (m, 4, 4)."""
    return np.array(
        [system.object_surface.gauss_frame(q[system.phi_slice(i)][:2]) for i in range(system.m)]
    )


def form_closure_margin(
    system: GraspedSystem,
    q: np.ndarray,
    mu: float,
    torsional_mu: float = 0.0,
    characteristic_length: float | None = None,
) -> Margin:
    """Frictional form closure of the system's contact set with its contact types (§3.2 (iii))."""
    return _closure_margin(
        system, object_contact_frames(system, q), mu, torsional_mu, characteristic_length
    )[0]


def _closure_margin(
    system: GraspedSystem,
    frames: np.ndarray,
    mu: float,
    torsional_mu: float,
    characteristic_length: float | None,
    hint: Sequence[int] | None = None,
) -> tuple[Margin, tuple[int, ...]]:
    result = force_closure(
        frames,
        system.contact_types,
        mu,
        torsional_mu,
        characteristic_length=characteristic_length,
        hint=hint,
    )
    names = "+".join(f.name for f in system.fingers)
    return Margin("form_closure", names, float(result.margin), MARGIN_UNIT), result.support


class LimitEvaluator:
    """Every generalized joint limit of one system, evaluated fast and often.

    The object contact frames come from a compiled function of q (generated C) and each
    form-closure test is warm-started from the previous one's support set (the answer is
    exact either way; only the time changes). Use one evaluator per system for OMPL
    validity checks and integrator events.

    Parameters
    ----------
    system
        The grasped system (its contact types decide the friction models).
    mu, torsional_mu, characteristic_length
        Friction for the form-closure test (torsional_mu in m, L in m).
    fingertip_patches, object_patch
        Legal contact patches (see ``patch_margins``).
    """

    def __init__(
        self,
        system: GraspedSystem,
        mu: float,
        torsional_mu: float = 0.0,
        characteristic_length: float | None = None,
        fingertip_patches: Mapping[str, Patch] | None = None,
        object_patch: Patch | None = None,
    ) -> None:
        self.system = system
        self.mu, self.torsional_mu = mu, torsional_mu
        self.characteristic_length = characteristic_length
        self.fingertip_patches = fingertip_patches
        self.object_patch = object_patch
        q = ca.SX.sym("q", system.n_q)
        frames = [
            system.object_surface.gauss_frame(q[system.phi_slice(i)][:2]) for i in range(system.m)
        ]
        self._frames = compile_function(ca.Function("contact_frames", [q], [ca.horzcat(*frames)]))
        self._support: tuple[int, ...] | None = None

    def contact_frames(self, q: np.ndarray) -> np.ndarray:
        """C_co_i in the object frame, (m, 4, 4), from the compiled function."""
        (stacked,) = self._frames(q)
        return stacked.reshape(4, self.system.m, 4).transpose(1, 0, 2)

    def __call__(
        self, q: Sequence[float] | np.ndarray, scene: CollisionScene | None = None
    ) -> LimitReport:
        """All margins at q; ``scene``, already posed at q, adds the solidity margin."""
        system = self.system
        q = np.asarray(q, dtype=float)
        if q.shape != (system.n_q,):
            raise ValueError(f"q: expected shape ({system.n_q},), got {q.shape}")
        margins = joint_margins(system, q)
        margins += patch_margins(system, q, self.fingertip_patches, self.object_patch)
        closure, self._support = _closure_margin(
            system,
            self.contact_frames(q),
            self.mu,
            self.torsional_mu,
            self.characteristic_length,
            self._support,
        )
        margins.append(closure)
        if scene is not None:
            report = scene.solidity()
            worst = report.worst
            where = f"{worst.body_a}-{worst.body_b}" if worst is not None else "scene"
            margins.append(Margin("solidity", where, float(report.margin), "m"))
        return LimitReport(tuple(margins))


def evaluate_limits(
    system: GraspedSystem,
    q: Sequence[float] | np.ndarray,
    mu: float,
    torsional_mu: float = 0.0,
    characteristic_length: float | None = None,
    fingertip_patches: Mapping[str, Patch] | None = None,
    object_patch: Patch | None = None,
    scene: CollisionScene | None = None,
) -> LimitReport:
    """Every generalized joint limit at configuration q, as signed margins (one-off call).

    Parameters
    ----------
    q : shape (n_q,)
        The configuration [θ_1; φ_1; …].
    mu, torsional_mu, characteristic_length
        Friction for the form-closure test (torsional_mu in m, L in m).
    fingertip_patches, object_patch
        Legal contact patches (see ``patch_margins``).
    scene
        A collision scene already posed at q; its solidity margin is included when given.

    For repeated calls on one system use a ``LimitEvaluator``.
    """
    evaluator = LimitEvaluator(
        system, mu, torsional_mu, characteristic_length, fingertip_patches, object_patch
    )
    return evaluator(q, scene)
