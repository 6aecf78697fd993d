"""The paper's baton for several test modules: its configurations from the printed contact
coordinates (§3.5, eqs. 53-86, corrections 9-11), and the re-engagement of finger 3 at b.

Configurations are built from the paper's numbers alone: the object turned about palm y, the
contact coordinates of the equations and ψ per finger; θ follows from closure. The Cartesian
fingertips cannot rotate, so the chain closes only if the printed coordinates are right.
"""

from __future__ import annotations

import numpy as np

from hyperjump.models import se3
from hyperjump.models.contact import contact_transform
from hyperjump.models.examples import BATON_DEFAULT, PI, baton_configuration_a, baton_system
from hyperjump.models.limits import LimitEvaluator
from hyperjump.models.system import GraspedSystem
from hyperjump.planner.search.manifold import BatchKernel, KernelConstraint

#: Contact coordinates of a plan agree with the paper's to this, relative to r_f (the issue's
#: bound; the plans are at ~1e-10).
RTOL = 1e-6


def paper_contacts(r_o: float, r_f: float) -> dict[str, list[tuple[float, float, float, float]]]:
    """(u_o, u_f) (m, 4 numbers) of every finger at a, b, c, d, e, f, a' (eqs. 53-86,
    correction 11), by configuration label: three tuples each, fingers 1-3."""
    a, b = PI * r_f, PI * r_o
    return {
        "a": [(-a / 6, b, 0, -a / 6), (a / 2, 0, 0, -a / 2), (-a / 6, 0, 0, a / 6)],
        "b": [(a / 6, b, 0, a / 6), (a / 6, 0, 0, -a / 6), (-a / 2, 0, 0, a / 2)],
        "c": [(a / 6, b, 0, a / 6), (a / 6, 0, 0, -a / 6), (-a / 2, b, 0, -a / 2)],
        "d": [(a / 2, b, 0, a / 2), (-a / 6, 0, 0, a / 6), (-a / 6, b, 0, -a / 6)],
        "e": [(a / 2, 0, 0, -a / 2), (-a / 6, 0, 0, a / 6), (-a / 6, b, 0, -a / 6)],
        "f": [(a / 6, 0, 0, -a / 6), (-a / 2, 0, 0, a / 2), (a / 6, b, 0, a / 6)],
        "a'": [(a / 6, 0, 0, -a / 6), (-a / 2, b, 0, -a / 2), (a / 6, b, 0, a / 6)],
    }


def configuration_from_paper(
    system: GraspedSystem,
    q_a: np.ndarray,
    angle: float,
    contacts: list[tuple[tuple[float, float], tuple[float, float]]],
    psis: tuple[float, float, float],
) -> np.ndarray:
    """q with the object turned by ``angle`` (rad) about palm y from ``q_a``, the given contact
    coordinates [(u_o, u_f)] (m) per finger and ψ (rad) per finger; θ follows from closure,
    and the fingertip orientations (fixed on Cartesian fingers) must come out unchanged."""
    turn = se3.transform(se3.rotation_about([0, 1, 0], angle), np.zeros(3))
    T_PO = turn @ system.object_pose(q_a)
    thetas, phis = [], []
    for finger, (u_o, u_f), psi in zip(system.fingers, contacts, psis, strict=True):
        phi = np.r_[u_o, u_f, psi]
        T_PF = T_PO @ se3.inverse(contact_transform(system.object_surface, finger.tip, phi))
        np.testing.assert_allclose(T_PF[:3, :3], finger.chain.end[:3, :3], atol=1e-14)
        thetas.append(T_PF[:3, 3])
        phis.append(phi)
    return system.join(thetas, phis)


def configuration_b(system: GraspedSystem, q_a: np.ndarray, r_o: float, r_f: float) -> np.ndarray:
    """b: turned by -π/3, contacts of eqs. 69-71, ψ unchanged from (a) (ψ̇ = 0, eq. 59)."""
    contacts = [
        ((PI * r_f / 6, r_o * PI), (0, PI * r_f / 6)),  # eq. 69
        ((PI * r_f / 6, 0), (0, -PI * r_f / 6)),  # eq. 70
        ((-PI * r_f / 2, 0), (0, PI * r_f / 2)),  # eq. 71
    ]
    return configuration_from_paper(system, q_a, -PI / 3, contacts, (-PI / 2, PI / 2, PI / 2))


def configuration_d(system: GraspedSystem, q_a: np.ndarray, r_o: float, r_f: float) -> np.ndarray:
    """d: turned by -2π/3, eqs. 76-78; ψ_3 = -π/2 since finger 3 re-engaged at c (correction 11)."""
    contacts = [
        ((PI * r_f / 2, r_o * PI), (0, PI * r_f / 2)),  # eq. 76
        ((-PI * r_f / 6, 0), (0, PI * r_f / 6)),  # eq. 77
        ((-PI * r_f / 6, r_o * PI), (0, -PI * r_f / 6)),  # eq. 78
    ]
    return configuration_from_paper(system, q_a, -2 * PI / 3, contacts, (-PI / 2, PI / 2, -PI / 2))


def configuration_f(system: GraspedSystem, q_a: np.ndarray, r_o: float, r_f: float) -> np.ndarray:
    """f: turned by -π, eqs. 83-85; ψ_1 = +π/2 since finger 1 re-engaged at e (correction 11)."""
    contacts = [
        ((PI * r_f / 6, 0), (0, -PI * r_f / 6)),  # eq. 83
        ((-PI * r_f / 2, 0), (0, PI * r_f / 2)),  # eq. 84
        ((PI * r_f / 6, r_o * PI), (0, PI * r_f / 6)),  # eq. 85
    ]
    return configuration_from_paper(system, q_a, -PI, contacts, (PI / 2, PI / 2, -PI / 2))


def reengagement_case() -> dict:
    """The re-engagement of finger 3 at b on the paper's baton (``BATON_DEFAULT``): the object
    held still by fingers 1 and 2, finger 3's joints and contact coordinates (8 numbers) to
    close onto it (6 equations). Keys: ``system``, ``finger3`` (its one-finger subsystem),
    ``T_PO`` (4, 4), ``x_b`` (8,) finger 3 at b, ``q_a`` configuration a, ``lower``/``upper``
    (8,) sampling bounds, ``valid(x)`` (the three-finger grasp in form closure) and
    ``grasp(x)`` (q at b with finger 3 at ``x``)."""
    r_o, r_f, h, _ = BATON_DEFAULT
    system = baton_system(r_o, r_f, h)
    q_a = baton_configuration_a(system, r_o, r_f)
    q_b = configuration_b(system, q_a, r_o, r_f)
    finger3 = system.subsystem([2])
    T_PO = system.object_pose(q_b)
    x_b = system.restrict(q_b, [2])
    lower = np.r_[x_b[:3] - 0.05, -h / 2, -PI * r_o, -r_f, -PI * r_f / 2, -PI]
    upper = np.r_[x_b[:3] + 0.05, h / 2, PI * r_o, r_f, PI * r_f / 2, PI]
    limits = LimitEvaluator(system, 0.5, characteristic_length=r_o)

    def grasp(x: np.ndarray) -> np.ndarray:
        q = q_b.copy()
        q[system.finger_slice(2)] = x
        return q

    def valid(x: np.ndarray) -> bool:
        closure = next(m for m in limits(grasp(x)).margins if m.kind == "form_closure")
        return closure.value > 0

    return {
        "system": system,
        "finger3": finger3,
        "T_PO": T_PO,
        "x_b": x_b,
        "q_a": q_a,
        "lower": lower,
        "upper": upper,
        "valid": valid,
        "grasp": grasp,
    }


def reengagement_constraint(case: dict) -> KernelConstraint:
    """OMPL's constraint of ``reengagement_case``: finger 3's pose residual (6 of 8 numbers)."""
    return KernelConstraint(case["finger3"].pose_compiled, 8, 6, [case["T_PO"].ravel(order="F")])


def reengagement_batch(case: dict) -> BatchKernel:
    """The batched kernel of ``reengagement_case``'s pose residual (``sample_projected``'s)."""
    return BatchKernel(case["finger3"].pose_batch_compiled, 8, 6, [case["T_PO"].ravel(order="F")])
