"""What ends a velocity segment: a generalized joint limit as an event (``Limit``, from the
margins of ``models.limits``) and the integration's status."""

from __future__ import annotations

import enum
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from hyperjump.models.limits import LimitId, Margin, Patch, patch_margins
from hyperjump.models.system import GraspedSystem


@dataclass(frozen=True)
class Limit:
    """A generalized joint limit as a signed margin function of q.

    Attributes
    ----------
    name
        For reports, e.g. ``fingertip_patch:f3``.
    margin
        q (n_q,) -> float: > 0 inside, 0 on the boundary, < 0 outside.
    id
        Which limit it is (``models.limits.LimitId``), for code that acts on it; None for an
        ad-hoc limit.
    """

    name: str
    margin: Callable[[np.ndarray], float]
    id: LimitId | None = None


class Status(enum.Enum):
    """How an integration ended."""

    LIMIT = "limit"  # a limit margin reached zero (terminal event)
    GOAL_ANGLE = "goal_angle"  # the object turned by the goal angle
    TIME = "time"  # t_max (or the end of the progress asked for) reached
    NOT_ACHIEVABLE = "not_achievable"  # the twist could not be followed (eq. 50 residual)
    LIMIT_AT_START = "limit_at_start"  # a limit was already crossed at q0
    SOLVER_FAILED = "solver_failed"  # solve_ivp reported a failure


def margin_limits(
    system: GraspedSystem, margins: Callable[[np.ndarray], Sequence[Margin]]
) -> list[Limit]:
    """Margins of ``models.limits`` as one event ``Limit`` each, named and identified by their
    ``LimitId``: the adapter from the limits' one definition to velocity control's events.

    Parameters
    ----------
    system
        The system whose configurations q (n_q,) the limits take.
    margins
        q -> the same limits' ``Margin``s in the same order at every q (e.g.
        ``joint_margins``, ``patch_margins`` of ``system``).

    All limits evaluate ``margins`` once per configuration (q's bytes are the key: a fifth
    of the time of ``np.array_equal``, as ``KernelConstraint``'s).
    """
    memo: list = [None, None]  # q's bytes and the values at q

    def values(q: np.ndarray) -> list[float]:
        key = np.asarray(q, dtype=float).tobytes()
        if key != memo[0]:
            memo[0], memo[1] = key, [mg.value for mg in margins(q)]
        return memo[1]

    ids = [mg.limit for mg in margins(np.zeros(system.n_q))]
    return [Limit(str(i), lambda q, k=k: values(q)[k], i) for k, i in enumerate(ids)]


def patch_limits(
    system: GraspedSystem,
    fingertip_patches: Mapping[str, Patch] | None = None,
    object_patch: Patch | None = None,
) -> list[Limit]:
    """The contact-patch limits of ``models.limits.patch_margins`` as one ``Limit`` each
    (``margin_limits``).

    Names are ``fingertip_patch:<finger>`` and ``object_patch:<finger>``. A periodic
    coordinate is given an infinite range (e.g. ``(-math.inf, math.inf)`` for the angle
    around a cylinder).
    """
    return margin_limits(
        system, lambda q: patch_margins(system, q, fingertip_patches, object_patch)
    )
