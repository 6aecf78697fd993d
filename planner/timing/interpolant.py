"""The trajectory between a plan's samples, named in one place.

A plan's samples are what it writes; between them the trajectory is, by segment kind:

* **A smoothed velocity segment** (``planner.timing.smooth.smooth_plan``): its path q(s)
  (``Segment.path``, velocity control's own, closed and rolling at every s) followed by its
  time law s(t) (``Segment.time_law``, ``planner.timing.timelaw``: piecewise quadratic, at rest at
  both ends). So q(t) = path(s(t)), q̇ = q' ṡ, q̈ = q'' ṡ² + q' s̈ (primes d/ds). Its samples
  are the time law's grid points.
* **A jump** (``planner.timing.rest_to_rest.rest_to_rest``) and **any segment without a time law**
(a
  velocity segment as velocity control sampled it, ``plan --no-smooth``; a plan read from a
  CSV, in the joints): on each interval [t_k, t_{k+1}] every coordinate is the cubic
  polynomial with the samples' values and rates at both ends (cubic Hermite). A jump is that
  exactly: its profile is quadratic between switching instants, each of which is a sample.
  The released finger's contact coordinates are not interpolated: they hold their values
  until the jump's last sample, where they take the new contact's. For an unsmoothed velocity
  segment the Hermite interpolant is an O(h⁴) approximation of its path, and its joint rates
  jump at every mode switch: it is not meant to be executed.

Accelerations jump where the time law's s̈ changes (its grid points) and at a Hermite
interpolant's samples; the acceleration reported at a sample (``Segment.theta_ddot``, the
CSV's ``thetaddot`` columns) is the left limit, the acceleration with which the sample is
reached, and at a segment's first sample the right limit. ``rest_to_rest`` reports its
accelerations the same way, so for a jump both routes agree. Evaluated at a time t the
trajectory uses the interval (t_k, t_{k+1}] that holds t (the first interval at t = t_0).

``segment_states`` evaluates any segment; ``--sample-rate`` (``planner.timing.resample``) and
``planner.verify``'s fine-grid check use it. Units: those of the coordinates (m or rad), per
s and per s².
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import scipy.interpolate

from hyperjump.planner.plan import Segment, SegmentKind


def cubic_hermite(
    x0: np.ndarray,
    d0: np.ndarray,
    x1: np.ndarray,
    d1: np.ndarray,
    h: float | np.ndarray,
    s: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cubic Hermite interpolant, its rate and its acceleration at local fractions s.

    Parameters
    ----------
    x0, d0, x1, d1 : shape (n,) or (m, n)
        Values and rates at both ends of the interval (one row per point when 2-D).
    h : float or shape (m, 1)
        The interval's length (s).
    s : shape (m,)
        Fractions of the interval, in [0, 1].

    Returns
    -------
    value, rate, acceleration : shape (m, n)
    """
    s = np.asarray(s, dtype=float)[:, None]
    delta = x1 - x0  # written about x0, so that a constant stays exactly constant
    h01, h10, h11 = -2 * s**3 + 3 * s**2, s**3 - 2 * s**2 + s, s**3 - s**2
    value = x0 + h01 * delta + h * (h10 * d0 + h11 * d1)
    g01, g10, g11 = (-6 * s**2 + 6 * s) / h, 3 * s**2 - 4 * s + 1, 3 * s**2 - 2 * s
    rate = g01 * delta + g10 * d0 + g11 * d1
    a01, a10, a11 = (-12 * s + 6) / h**2, (6 * s - 4) / h, (6 * s - 2) / h
    acceleration = a01 * delta + a10 * d0 + a11 * d1
    return value, rate, acceleration


def _check(t: np.ndarray, x: np.ndarray, xdot: np.ndarray) -> tuple[np.ndarray, ...]:
    t = np.asarray(t, dtype=float).ravel()
    x, xdot = np.asarray(x, dtype=float), np.asarray(xdot, dtype=float)
    if x.ndim != 2 or x.shape[0] != t.size or xdot.shape != x.shape:
        raise ValueError(
            f"t, x, xdot: expected shapes (k,), (k, n), (k, n); got {t.shape}, {x.shape}, "
            f"{xdot.shape}"
        )
    if np.any(np.diff(t) <= 0):
        raise ValueError("t: expected strictly increasing sample times")
    return t, x, xdot


def knot_accelerations(t: np.ndarray, x: np.ndarray, xdot: np.ndarray) -> np.ndarray:
    """The interpolant's acceleration at its samples (left limits; the first, a right limit).

    t (k,) in s, x and xdot (k, n); returns (k, n). A single sample has acceleration 0.
    """
    t, x, xdot = _check(t, x, xdot)
    out = np.zeros_like(x)
    if t.size < 2:
        return out
    ends = interval_accelerations(t, x, xdot)
    out[1:] = ends[:, 1]  # the end of each interval
    out[0] = ends[0, 0]  # the start of the first
    return out


def interval_accelerations(t: np.ndarray, x: np.ndarray, xdot: np.ndarray) -> np.ndarray:
    """The acceleration at both ends of every interval, (k - 1, 2, n): [:, 0] at its start
    (right limit), [:, 1] at its end (left limit). The acceleration is linear in an interval,
    so these bound it there exactly."""
    t, x, xdot = _check(t, x, xdot)
    h = np.diff(t)[:, None]
    delta = np.diff(x, axis=0)
    v0, v1 = xdot[:-1], xdot[1:]
    start = (6 * delta / h - 4 * v0 - 2 * v1) / h
    end = (-6 * delta / h + 2 * v0 + 4 * v1) / h
    return np.stack([start, end], axis=1)


def evaluate(
    t: np.ndarray, x: np.ndarray, xdot: np.ndarray, times: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The interpolant of samples (t (k,), x and xdot (k, n)) at ``times`` (m,) in [t_0, t_end].

    Returns the values, rates and accelerations, each (m, n). A time on a sample gives the
    sample's value and rate exactly, and the left-limit acceleration (module docstring).
    """
    t, x, xdot = _check(t, x, xdot)
    times = np.asarray(times, dtype=float).ravel()
    if times.size and (times.min() < t[0] or times.max() > t[-1]):
        raise ValueError(
            f"times: expected values in [{t[0]!r}, {t[-1]!r}], got [{times.min()!r}, "
            f"{times.max()!r}]"
        )
    if t.size == 1:
        n = np.broadcast_to(x[0], (times.size, x.shape[1])).copy()
        return n, np.zeros_like(n), np.zeros_like(n)
    k = np.clip(np.searchsorted(t, times, side="left") - 1, 0, t.size - 2)
    h = (t[k + 1] - t[k])[:, None]
    s = (times - t[k]) / h[:, 0]
    value, rate, acceleration = cubic_hermite(x[k], xdot[k], x[k + 1], xdot[k + 1], h, s)
    on_start, on_end = times == t[k], times == t[k + 1]
    value[on_start], rate[on_start] = x[k][on_start], xdot[k][on_start]
    value[on_end], rate[on_end] = x[k + 1][on_end], xdot[k + 1][on_end]
    return value, rate, acceleration


def segment_states(
    segment: Segment, times: np.ndarray, released_phi: slice | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The segment's configuration q, its rate and its acceleration at ``times`` (m,) in
    [t_0, t_end] (module docstring); three (m, n_q) arrays.

    In a jump, ``released_phi`` (where the released finger's φ sits in q) holds its first
    sample's values at every time before the last sample, with zero rates.

    Raises
    ------
    ValueError
        A segment without the rates of its contact coordinates (a plan read from a CSV holds
        the joint rates only) and without a time law: its trajectory is not known.
    """
    times = np.atleast_1d(np.asarray(times, dtype=float))
    if segment.time_law is not None and segment.path is not None:
        s, rate, accel = segment.time_law(times - segment.t[0])
        q, d1, d2 = segment.path(s)
        q_dot = d1 * rate[:, None]
        q_ddot = d2 * (rate**2)[:, None] + d1 * accel[:, None]
        return q, q_dot, q_ddot
    if segment.q_dot is None:
        raise ValueError(
            "the segment has no contact-coordinate rates (a plan read from a CSV): its "
            "trajectory is known in the joints only"
        )
    q, rate, acceleration = evaluate(segment.t, segment.q, segment.q_dot, times)
    if segment.kind is SegmentKind.JUMP and released_phi is not None:
        before = times < segment.t[-1]
        q[before, released_phi] = segment.q[0, released_phi]
        rate[:, released_phi] = 0.0
        acceleration[:, released_phi] = 0.0
    return q, rate, acceleration


def fine_states(
    segment: Segment, per_interval: int, released_phi: slice | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The segment's trajectory at ``per_interval + 1`` uniform instants of every interval
    between its samples, both ends included and each evaluated on its own interval (so that
    the one-sided accelerations at every sample are there).

    Returns times (k - 1, per_interval + 1) and q, q̇, q̈ (k - 1, per_interval + 1, n_q).
    ``released_phi`` as in ``segment_states``.
    """
    t = np.asarray(segment.t, dtype=float)
    n_q = segment.q.shape[1]
    if t.size < 2:
        q = segment.q[None]
        zero = np.zeros_like(q)
        return t[None], q, zero, zero.copy()
    frac = np.linspace(0.0, 1.0, int(per_interval) + 1)
    h = np.diff(t)
    times = t[:-1, None] + h[:, None] * frac[None, :]
    times[:, -1] = t[1:]
    k = np.repeat(np.arange(t.size - 1), frac.size)
    if segment.time_law is not None and segment.path is not None:
        law = segment.time_law
        tau = (h[:, None] * frac[None, :]).ravel()
        s, rate, accel = law.on_interval(k, tau)
        q, d1, d2 = segment.path(s)
        q_dot = d1 * rate[:, None]
        q_ddot = d2 * (rate**2)[:, None] + d1 * accel[:, None]
    else:
        if segment.q_dot is None:
            raise ValueError(
                "the segment has no contact-coordinate rates (a plan read from a CSV): its "
                "trajectory is known in the joints only"
            )
        x, v = segment.q, segment.q_dot
        fr = np.tile(frac, t.size - 1)
        q, q_dot, q_ddot = cubic_hermite(x[k], v[k], x[k + 1], v[k + 1], h[k][:, None], fr)
        if segment.kind is SegmentKind.JUMP and released_phi is not None:
            before = times.ravel() < t[-1]
            q[before, released_phi] = segment.q[0, released_phi]
            q_dot[:, released_phi] = 0.0
            q_ddot[:, released_phi] = 0.0
    shape = (t.size - 1, frac.size, n_q)
    return times, q.reshape(shape), q_dot.reshape(shape), q_ddot.reshape(shape)


@dataclass(frozen=True, eq=False)
class SplinePath:
    """A path known by its samples only: the C² cubic spline (not-a-knot) through them.

    For a velocity segment whose motion is a sequence of closed samples rather than an ODE
    (``planner.search.within_mode``'s parallel mechanism along OMPL's densified path), parametrised
    by its planned time (``speed`` 1: never faster than planned). Between the samples the
    spline closes the chain only to O(h⁴) (exactly where closure is linear in q); the fine
    grid of ``planner.verify`` checks it.

    Attributes
    ----------
    knots : (k,)
        The parameter at the samples, from 0 (s of planned time).
    speed
        The largest ds/dt allowed (1).
    samples : (k, n_q)
        The samples' configurations.
    """

    knots: np.ndarray
    speed: float
    samples: np.ndarray

    @classmethod
    def through(cls, t: np.ndarray, q: np.ndarray) -> SplinePath:
        """The path through samples q (k, n_q) planned at times t (k,)."""
        t = np.asarray(t, dtype=float)
        return cls(t - t[0], 1.0, np.asarray(q, dtype=float))

    @property
    def _spline(self) -> scipy.interpolate.CubicSpline:
        if len(self.knots) < 3:
            return scipy.interpolate.make_interp_spline(self.knots, self.samples, k=1)
        return scipy.interpolate.CubicSpline(self.knots, self.samples, bc_type="not-a-knot")

    def head(self, k: int) -> SplinePath:
        """The path of the first ``k + 1`` samples."""
        if not 1 <= k < len(self.knots):
            raise ValueError(f"k: expected 1 <= k < {len(self.knots)}, got {k}")
        return dataclasses.replace(self, knots=self.knots[: k + 1], samples=self.samples[: k + 1])

    def __call__(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, dq/ds and d²q/ds² at s (m,) in the path's range; (m, n_q) each."""
        s = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), self.knots[0], self.knots[-1])
        spline = self._spline
        q = spline(s)
        d1 = spline.derivative(1)(s)
        d2 = spline.derivative(2)(s) if len(self.knots) >= 3 else np.zeros_like(q)
        at = np.searchsorted(self.knots, s)
        exact = (at < len(self.knots)) & (self.knots[np.minimum(at, len(self.knots) - 1)] == s)
        q[exact] = self.samples[at[exact]]
        return q, d1, d2
