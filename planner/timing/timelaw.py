"""Timing a velocity segment's path from rest to rest: the time law s(t), found by IPOPT.

The path q(s) of a velocity segment (``Segment.path``: velocity control's own path, which
closes the chain and satisfies eq. 45 at every s, inside the joint limits and the contact
patches, its events on them exact) is kept; only how fast it is followed changes. The time
law is piecewise quadratic on a grid s_0 = 0 < s_1 < … < s_K = S of the path (uniform for a
velocity-control path, the samples for a sampled one): the path acceleration s̈ = a_i is
constant on each interval, so b = ṡ² is linear in s there, b(s) = c_i² + 2 a_i (s - s_i),
with c_i = ṡ(s_i) at the grid points and a_i = (c_{i+1}² - c_i²) / (2 Δs_i). The decision
variables are c_1 … c_{K-1}; c_0 = c_K = 0 (at rest at both ends: every joint and contact
coordinate, hence the object's twist, is still).

With θ' = dθ/ds and θ'' = d²θ/ds² of the path the joint rates and accelerations are

    θ̇ = θ' ṡ,        θ̈ = θ'' ṡ² + θ' s̈,

continuous and piecewise continuous in t respectively (s̈ jumps at grid points: the
trajectory is C¹). Constraints (Σ n_i joints j, limits v_j, a_j):

* |θ'_j| ṡ ≤ (1 - m) v_j at every grid point and interval midpoint;
* |θ''_j b + θ'_j a_i| ≤ (1 - m) a_j at both ends and the middle of every interval;
* ṡ ≤ the goal's nominal speed (``SegmentPath.speed``: never faster than velocity control
  meant to move), and the duration T = Σ_i 2 Δs_i / (c_i + c_{i+1}) at most ``max_duration``;

m = ``TIME_LAW_LIMIT_MARGIN`` keeps room for the variation of θ' and θ'' between the points
where the limits are imposed; where that is not enough, ``planner.timing.smooth`` refines the
grid and solves again, and ``planner.verify`` checks the limits themselves on a finer grid.
Objective: T + w ∫ Σ_j (θ̈_j / a_j)² dt (w = ``effort_weight``, dimensionless; the effort
integral is taken by the midpoint rule in each interval, weighted by its duration).

The NLP is built symbolically once per (K, Σ n_i) (``timing_nlp``) and reused: the path's
derivatives, the limits and the bounds are parameters. The joint positions and contact
patches need no constraint: the path is the planned one.

Failures are outcomes: ``TimingResult`` carries IPOPT's status and iterations; a failed solve
is never replaced by the guess.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from hyperjump.models.tolerances import (
    TIME_LAW_IPOPT_TOL,
    TIME_LAW_LIMIT_MARGIN,
    TIME_LAW_MAX_ITER,
)

_SUCCESS = {"Solve_Succeeded", "Solved_To_Acceptable_Level"}


@dataclass(frozen=True)
class TimeLaw:
    """A piecewise quadratic s(t) on grid points (module docstring).

    Attributes
    ----------
    t : (K + 1,)
        Times of the grid points from 0 (s).
    s : (K + 1,)
        The grid points (the path's parameter).
    rate : (K + 1,)
        ṡ at the grid points (per s); 0 at both ends.
    accel : (K,)
        s̈ on each interval (per s²).
    """

    t: np.ndarray
    s: np.ndarray
    rate: np.ndarray
    accel: np.ndarray

    @property
    def duration(self) -> float:
        """T (s)."""
        return float(self.t[-1])

    def on_interval(
        self, k: np.ndarray, tau: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """s, ṡ, s̈ at ``tau`` s after the start of interval ``k`` (arrays of one shape)."""
        k = np.asarray(k, dtype=int)
        tau = np.asarray(tau, dtype=float)
        s = self.s[k] + self.rate[k] * tau + 0.5 * self.accel[k] * tau**2
        rate = self.rate[k] + self.accel[k] * tau
        return np.minimum(s, self.s[-1]), np.maximum(rate, 0.0), self.accel[k]

    def __call__(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """s, ṡ, s̈ at ``times`` (m,) in [0, T]; at a grid point s̈ is the left limit (the
        interval that ends there), at t = 0 the right limit."""
        times = np.clip(np.atleast_1d(np.asarray(times, dtype=float)), 0.0, self.t[-1])
        k = np.clip(np.searchsorted(self.t, times, side="left") - 1, 0, self.t.size - 2)
        tau = times - self.t[k]
        s = self.s[k] + self.rate[k] * tau + 0.5 * self.accel[k] * tau**2
        rate = self.rate[k] + self.accel[k] * tau
        on_knot = times == self.t[k + 1]
        s[on_knot], rate[on_knot] = self.s[k + 1][on_knot], self.rate[k + 1][on_knot]
        s = np.minimum(s, self.s[-1])
        return s, np.maximum(rate, 0.0), self.accel[k]


@dataclass(frozen=True)
class TimingResult:
    """The time law of one path (or why there is none).

    Attributes
    ----------
    success
        IPOPT converged.
    ipopt_status
        IPOPT's ``return_status``.
    iterations
        IPOPT iterations.
    solve_time
        Wall time of the IPOPT call (s).
    law
        The time law (IPOPT's last iterate when it failed: a report, not a result).
    effort
        ∫ Σ_j (θ̈_j / a_j)² dt (s) of the law, by the objective's quadrature.
    """

    success: bool
    ipopt_status: str
    iterations: int
    solve_time: float
    law: TimeLaw
    effort: float


class TimingNLP:
    """The time-law NLP for K intervals and n joints (module docstring), built once."""

    def __init__(self, intervals: int, n_joints: int) -> None:
        if int(intervals) != intervals or intervals < 2:
            raise ValueError(f"intervals: expected an integer >= 2, got {intervals!r}")
        started = time.perf_counter()
        K, n = int(intervals), int(n_joints)
        self.intervals, self.n_joints = K, n
        x = ca.SX.sym("x", K - 1)  # c_1 … c_{K-1} divided by the nominal speed
        # p = [speed, w, cost_ref, Δs (K), v (n), a (n), θ' at points (n (2K+1)), θ'' (same)],
        # the points in order s_0, mid_0, s_1, mid_1, …, s_K
        n_points = 2 * K + 1
        p = ca.SX.sym("p", 3 + K + 2 * n + 2 * n * n_points)
        speed, weight, cost_ref = p[0], p[1], p[2]
        ds = p[3 : 3 + K]
        v = p[3 + K : 3 + K + n]
        a = p[3 + K + n : 3 + K + 2 * n]
        start = 3 + K + 2 * n
        d1 = ca.reshape(p[start : start + n * n_points], n, n_points)
        d2 = ca.reshape(p[start + n * n_points :], n, n_points)
        c = ca.vertcat(0, speed * x, 0)
        b = c**2
        accel = (b[1:] - b[:-1]) / (2 * ds)
        g, self._rows = [], []

        def add(name: str, value: ca.SX) -> None:
            g.append(ca.vec(value))
            self._rows.append((name, int(value.numel())))

        # velocity: |θ'| ṡ / v at grid points (interior) and midpoints; midpoint ṡ² = mean b
        b_mid = 0.5 * (b[:-1] + b[1:])
        knots = d1[:, 2 : 2 * K : 2]
        add("velocity_knot", knots * ca.repmat(c[1:K].T, n, 1) / ca.repmat(v, 1, K - 1))
        add(
            "velocity_mid",
            d1[:, 1 : 2 * K : 2] ** 2 * ca.repmat(b_mid.T, n, 1) / ca.repmat(v**2, 1, K),
        )
        # acceleration at the start, middle and end of every interval
        A_rows = []
        for offset, b_at in ((0, b[:-1]), (1, b_mid), (2, b[1:])):
            cols = list(range(offset, 2 * K + offset, 2))
            A_rows.append(
                (d2[:, cols] * ca.repmat(b_at.T, n, 1) + d1[:, cols] * ca.repmat(accel.T, n, 1))
                / ca.repmat(a, 1, K)
            )
        add("acceleration", ca.horzcat(*A_rows))
        dt = 2 * ds / (c[:-1] + c[1:])
        duration = ca.sum1(dt)
        add("duration", duration)
        effort = ca.sum1(dt * ca.sum1(A_rows[1] ** 2).T)
        self.f_duration = ca.Function("duration", [x, p], [duration, effort])
        nlp = {"x": x, "p": p, "f": (duration + weight * effort) / cost_ref, "g": ca.vertcat(*g)}
        options = {
            "print_time": False,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "ipopt.linear_solver": "mumps",
            "ipopt.tol": TIME_LAW_IPOPT_TOL,
            "ipopt.max_iter": TIME_LAW_MAX_ITER,
            "ipopt.mu_strategy": "adaptive",
            "ipopt.bound_relax_factor": 0.0,
        }
        self.solver = ca.nlpsol("time_law", "ipopt", nlp, options)
        self.n_p = int(p.numel())
        self.build_time = time.perf_counter() - started

    def grid(self, length: float) -> np.ndarray:
        """The uniform grid s_0 = 0, …, s_K = ``length`` (K + 1,)."""
        return np.linspace(0.0, float(length), self.intervals + 1)

    @staticmethod
    def points(grid: np.ndarray) -> np.ndarray:
        """The s values where the path's derivatives are wanted: s_0, mid_0, s_1, …, s_K."""
        grid = np.asarray(grid, dtype=float)
        out = np.empty(2 * grid.size - 1)
        out[0::2] = grid
        out[1::2] = 0.5 * (grid[:-1] + grid[1:])
        return out

    def solve(
        self,
        grid: np.ndarray,
        speed: float,
        d1: np.ndarray,
        d2: np.ndarray,
        v_max: np.ndarray,
        a_max: np.ndarray,
        effort_weight: float,
        max_duration: float,
        guess: np.ndarray,
    ) -> TimingResult:
        """The time law of a path of ``length`` (its parameter's range).

        Parameters
        ----------
        grid : (K + 1,)
            The grid points, from 0 to S (the path's range of s), increasing.
        speed
            The nominal ds/dt (per s), the largest allowed.
        d1, d2 : (2K + 1, n)
            dθ/ds and d²θ/ds² at ``points(grid)``.
        v_max, a_max : (n,)
            Joint velocity and acceleration limits (per s, per s²), > 0.
        effort_weight
            w >= 0 (dimensionless).
        max_duration
            The longest T allowed (s).
        guess : (K + 1,)
            ṡ at the grid points to start from (its ends are ignored: 0).
        """
        K, n = self.intervals, self.n_joints
        if d1.shape != (2 * K + 1, n) or d2.shape != d1.shape:
            raise ValueError(f"d1, d2: expected shape {(2 * K + 1, n)}, got {d1.shape}, {d2.shape}")
        margin = 1.0 - TIME_LAW_LIMIT_MARGIN
        grid = np.asarray(grid, dtype=float)
        if grid.shape != (K + 1,) or np.any(np.diff(grid) <= 0):
            raise ValueError(f"grid: expected {K + 1} increasing values, got shape {grid.shape}")
        p = np.r_[
            float(speed),
            float(effort_weight),
            1.0,
            np.diff(grid),
            np.asarray(v_max, dtype=float),
            np.asarray(a_max, dtype=float),
            np.asarray(d1, dtype=float).T.ravel(order="F"),
            np.asarray(d2, dtype=float).T.ravel(order="F"),
        ]
        x0 = np.clip(np.asarray(guess, dtype=float)[1:-1] / speed, 1e-6, 1.0)
        duration, effort = (float(v) for v in self.f_duration(x0, p))
        p[2] = duration + effort_weight * effort
        lbg, ubg = [], []
        for name, rows in self._rows:
            if name == "velocity_mid":  # (θ' ṡ / v)², from below by 0 already
                lbg.append(np.full(rows, -np.inf))
                ubg.append(np.full(rows, margin**2))
            elif name == "duration":
                lbg.append(np.zeros(1))
                ubg.append(np.array([float(max_duration)]))
            else:
                lbg.append(np.full(rows, -margin))
                ubg.append(np.full(rows, margin))
        started = time.perf_counter()
        sol = self.solver(
            x0=x0,
            p=p,
            lbx=np.zeros(K - 1),
            ubx=np.ones(K - 1),
            lbg=np.concatenate(lbg),
            ubg=np.concatenate(ubg),
        )
        solve_time = time.perf_counter() - started
        stats = self.solver.stats()
        status = str(stats.get("return_status", "unknown"))
        x = np.asarray(sol["x"], dtype=float).ravel()
        _, effort = (float(v) for v in self.f_duration(x, p))
        c = np.r_[0.0, speed * np.clip(x, 0.0, 1.0), 0.0]
        law = law_from_rates(grid, c)
        return TimingResult(
            success=status in _SUCCESS and math.isfinite(law.duration),
            ipopt_status=status,
            iterations=int(stats.get("iter_count", -1)),
            solve_time=solve_time,
            law=law,
            effort=effort,
        )


def law_from_rates(s: np.ndarray, rate: np.ndarray) -> TimeLaw:
    """The time law through grid points s (K + 1,) with rates ṡ there (K + 1,), each
    interval at constant s̈ (its time 2 Δs / (ṡ_i + ṡ_{i+1}))."""
    s, rate = np.asarray(s, dtype=float), np.asarray(rate, dtype=float)
    ds = np.diff(s)
    with np.errstate(divide="ignore"):
        dt = 2 * ds / (rate[:-1] + rate[1:])
    accel = (rate[1:] ** 2 - rate[:-1] ** 2) / (2 * ds)
    return TimeLaw(np.r_[0.0, np.cumsum(dt)], s.copy(), rate.copy(), accel)


_NLPS: dict[tuple[int, int], TimingNLP] = {}


def timing_nlp(intervals: int, n_joints: int) -> TimingNLP:
    """The cached ``TimingNLP`` for (intervals, n_joints), built on first use."""
    key = (int(intervals), int(n_joints))
    if key not in _NLPS:
        _NLPS[key] = TimingNLP(*key)
    return _NLPS[key]


def rest_guess(grid: np.ndarray, speed: float, ramp: float) -> np.ndarray:
    """ṡ at the grid points (K + 1,) of a trapezoid: from rest to ``speed`` in ``ramp`` s,
    then back to rest at the end (a triangle when the path is too short to reach it)."""
    s = np.asarray(grid, dtype=float)
    accel = speed / max(ramp, 1e-12)
    # ṡ² = 2 s̈ s from either end, capped at the speed
    rise = np.sqrt(2 * accel * np.minimum(s, s[-1] - s).clip(min=0.0))
    return np.minimum(rise, speed)
