"""The geometric path of a velocity segment between its samples, as velocity control integrated
it (``DensePath``): configurations and their derivatives along the path parameter."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hyperjump.models.system import GraspedSystem
from hyperjump.models.tolerances import (
    DRIFT_TOL,
)
from hyperjump.planner.control.kinematics import project_to_closure

#: The step of the differences that give d²q/ds² along a path (``DensePath``), in the path's
#: parameter (radian-equivalents): the truncation error is ~ step² |q⁗| / 6, the rounding of
#: the dense output (~ ``INTEGRATION_ATOL``) divided by the step stays below 1e-9.
PATH_DIFFERENCE_STEP = 1e-4


@dataclass(frozen=True, eq=False)
class DensePath:
    """The geometric path of a velocity segment between its samples: q(s), dq/ds, d²q/ds².

    q(s) is the ODE solver's dense output (DOP853's 7th-order interpolant) of the integration
    in progress s that produced the samples, with the same projection rule (Gauss-Newton onto
    the closure manifold where the drift exceeds ``DRIFT_TOL``, ``project``); at a sample's
    s it is that sample exactly. dq/ds is the velocity-control field at q(s) (object-velocity
    control of the goal's twist per unit of progress: it satisfies eq. 45), and d²q/ds² its
    central difference along the path (one-sided at the ends: the goal's twist may change
    beyond them), step ``PATH_DIFFERENCE_STEP`` (at most a quarter of the path).

    Attributes
    ----------
    knots : (k,)
        s at the segment's samples, from 0 (radian-equivalents).
    speed
        The goal's nominal ds/dt (per s): how fast velocity control meant to move.
    samples : (k, n_q)
        The samples' configurations.
    """

    knots: np.ndarray
    speed: float
    samples: np.ndarray
    system: GraspedSystem
    solution: Callable[[np.ndarray], np.ndarray]
    field: Callable[[float, np.ndarray], np.ndarray]
    project: str = "auto"

    @property
    def length(self) -> float:
        """The path's range of s (radian-equivalents)."""
        return float(self.knots[-1] - self.knots[0])

    def head(self, k: int) -> DensePath:
        """The path of the first ``k + 1`` samples."""
        if not 1 <= k < len(self.knots):
            raise ValueError(f"k: expected 1 <= k < {len(self.knots)}, got {k}")
        return dataclasses.replace(self, knots=self.knots[: k + 1], samples=self.samples[: k + 1])

    def configuration(self, s: float) -> np.ndarray:
        """q(s) (n_q,), s in [knots[0], knots[-1]] (clipped)."""
        s = min(max(float(s), float(self.knots[0])), float(self.knots[-1]))
        k = int(np.searchsorted(self.knots, s))
        if k < len(self.knots) and self.knots[k] == s:
            return self.samples[k].copy()
        q = np.asarray(self.solution(s), dtype=float)[: self.system.n_q]
        if self.project == "always" or (
            self.project == "auto"
            and np.abs(self.system.closure_compiled(q)[0]).max(initial=0.0) > DRIFT_TOL
        ):
            q = project_to_closure(self.system, q)[0]
        return q

    def __call__(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, dq/ds and d²q/ds² at the values s (m,) of the path's range; (m, n_q) each."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        lo, hi = float(self.knots[0]), float(self.knots[-1])
        step = min(PATH_DIFFERENCE_STEP, 0.25 * (hi - lo))
        n_q = self.system.n_q
        Q, D, A = (np.empty((s.size, n_q)) for _ in range(3))

        def rate(x: float) -> np.ndarray:
            return np.asarray(self.field(x, self.configuration(x)), dtype=float)

        for k, x in enumerate(s):
            Q[k] = self.configuration(x)
            D[k] = np.asarray(self.field(min(max(x, lo), hi), Q[k]), dtype=float)
            if step <= 0:
                A[k] = 0.0
            elif x - step < lo:
                A[k] = (-3 * D[k] + 4 * rate(x + step) - rate(x + 2 * step)) / (2 * step)
            elif x + step > hi:
                A[k] = (3 * D[k] - 4 * rate(x - step) + rate(x - 2 * step)) / (2 * step)
            else:
                A[k] = (rate(x + step) - rate(x - step)) / (2 * step)
        return Q, D, A
