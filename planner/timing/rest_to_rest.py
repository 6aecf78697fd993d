"""Time-parametrising a joint-space path that a hand can execute: rest to rest, within the
joint velocity and acceleration limits.

A path of straight pieces in joint space (a jump's lift, transit and approach; a parallel
mechanism's path on its closure manifold) is followed piece by piece, each from rest to rest
with the time-optimal trapezoidal profile of its progress σ ∈ [0, 1]: accelerate at the
largest rate every joint allows, cruise at the largest speed every joint allows, decelerate.
The direction changes only at rest, so joint positions, rates and accelerations are exact
(piecewise quadratic, linear and constant) and the whole motion is C¹. Consecutive pieces
that go the same way are merged first.

The samples are the profile's switching instants and ``samples`` uniform instants per piece:
between two samples the rates are linear in time, so the trapezoidal rule on the rates gives
back the positions exactly.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from hyperjump.models.tolerances import COLLINEAR_TOL, TIMING_SAMPLE_GAP_RTOL


@dataclass(frozen=True)
class TimedPath:
    """A path with its timing.

    Attributes
    ----------
    t : (k,)
        Times from 0 (s).
    theta, theta_dot, theta_ddot : (k, n)
        Joint positions (m or rad), rates (per s) and accelerations (per s²) at the samples;
        at a switching instant the acceleration is that of the phase that ends there (at a
        piece's start, of its first phase).
    corners : (c,)
        The sample indices of the path's corners (rest), first and last included.
    stops : (s,)
        The sample indices of the path points given as ``stops`` (each a corner).
    """

    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    theta_ddot: np.ndarray
    corners: np.ndarray
    stops: np.ndarray


def _merged(path: np.ndarray, stops: set[int]) -> tuple[np.ndarray, list[int]]:
    """The corners of the path (points where the direction changes, the ends and the
    ``stops``), and for each stop in order the index of its corner."""
    keep = [0]
    for k in range(1, len(path) - 1):
        if np.array_equal(path[k], path[keep[-1]]):
            continue
        if k in stops:
            keep.append(k)
            continue
        a = path[k] - path[keep[-1]]
        b = path[k + 1] - path[k]
        na, nb = np.linalg.norm(a), np.linalg.norm(b)
        if nb == 0 or 1 - float(a @ b) / (na * nb) > COLLINEAR_TOL:
            keep.append(k)
    if len(path) > 1 and not np.array_equal(path[-1], path[keep[-1]]):
        keep.append(len(path) - 1)
    where = []
    for stop in sorted(stops):
        same = [j for j, k in enumerate(keep) if np.array_equal(path[k], path[stop])]
        where.append(same[0] if same else 0)
    return path[keep], where


def _profile(delta: np.ndarray, v_max: np.ndarray, a_max: np.ndarray) -> tuple[float, float, float]:
    """(peak σ̇, σ̈, duration) of the rest-to-rest trapezoid for the piece θ_a + σ Δ."""
    moving = np.abs(delta) > 0
    speed = float(np.min(v_max[moving] / np.abs(delta[moving])))
    accel = float(np.min(a_max[moving] / np.abs(delta[moving])))
    if speed * speed >= accel:  # the cruising speed is never reached: a triangle
        speed = math.sqrt(accel)
        return speed, accel, 2.0 / speed
    return speed, accel, 1.0 / speed + speed / accel


def _instants(uniform: np.ndarray, switches: list[float], duration: float) -> np.ndarray:
    """The sample instants of a piece: the switching instants and the uniform ones that are
    not within ``TIMING_SAMPLE_GAP_RTOL`` of the duration from one (distinct samples, so
    that the times stay strictly increasing), the end included."""
    gap = TIMING_SAMPLE_GAP_RTOL * duration
    switches = np.clip(np.asarray(switches, dtype=float), 0.0, duration)
    near = np.min(np.abs(uniform[:, None] - switches[None, :]), axis=1) <= gap
    local = np.unique(np.r_[uniform[~near], switches])
    keep = np.r_[True, np.diff(local) > gap]
    local = local[keep]
    if local[-1] != duration:  # the end replaces a switching instant just before it
        local[-1] = duration
    return local


def rest_to_rest(
    path: np.ndarray,
    v_max: np.ndarray,
    a_max: np.ndarray,
    samples: int = 8,
    stops: tuple[int, ...] = (),
) -> TimedPath:
    """Time a joint path (k, n) of straight pieces, each from rest to rest (module docstring).

    Parameters
    ----------
    path : (k, n)
        The corners and intermediate points of the path, k >= 1.
    v_max, a_max : (n,)
        Joint velocity (per s) and acceleration (per s²) limits, > 0.
    samples
        Uniform instants per piece besides the switching instants (count, >= 2).
    stops
        Indices of path points that stay corners even where the path goes straight on (the
        end of a lift, the start of an approach).
    """
    path = np.asarray(path, dtype=float)
    v_max, a_max = np.asarray(v_max, dtype=float), np.asarray(a_max, dtype=float)
    if path.ndim != 2 or path.shape[0] < 1 or v_max.shape != (path.shape[1],):
        raise ValueError(f"path: expected (k, {v_max.size}), got {path.shape}")
    if not (np.all(v_max > 0) and np.all(a_max > 0)) or a_max.shape != v_max.shape:
        raise ValueError("v_max, a_max: expected positive limits, one per joint")
    corners, stop_corners = _merged(path, set(stops))
    n = path.shape[1]
    if len(corners) == 1:
        zero = np.zeros((1, n))
        first = np.zeros(1, dtype=int)
        return TimedPath(
            np.zeros(1), corners.copy(), zero, zero.copy(), first, np.zeros(len(stops), dtype=int)
        )
    times, thetas, rates, accels, corner_index = [], [], [], [], [0]
    t0 = 0.0
    for a, b in itertools.pairwise(corners):
        delta = b - a
        speed, accel, duration = _profile(delta, v_max, a_max)
        ramp = speed / accel  # time to reach the peak
        switches = [0.0, ramp, duration - ramp, duration]
        local = _instants(np.linspace(0.0, duration, samples), switches, duration)
        if times:
            local = local[1:]  # the corner is the previous piece's last sample
        for tau in local:
            if tau <= ramp:
                sigma, rate, acc = 0.5 * accel * tau**2, accel * tau, accel
            elif tau <= duration - ramp:
                sigma, rate, acc = speed * (tau - 0.5 * ramp), speed, 0.0
            else:
                left = duration - tau
                sigma, rate, acc = 1.0 - 0.5 * accel * left**2, accel * left, -accel
            if tau == duration:
                sigma, rate = 1.0, 0.0
            times.append(t0 + tau)
            thetas.append(b if tau == duration else a + sigma * delta)
            rates.append(rate * delta)
            accels.append(acc * delta)
        t0 += duration
        corner_index.append(len(times) - 1)
    return TimedPath(
        np.array(times),
        np.array(thetas),
        np.array(rates),
        np.array(accels),
        np.array(corner_index),
        np.array([corner_index[j] for j in stop_corners], dtype=int),
    )


def at_velocity_limits(path: np.ndarray, v_max: np.ndarray) -> np.ndarray:
    """Times (s) along a densely sampled joint path (k, n) moved at the joint velocity limits:
    each step takes the time of its slowest joint. Returns (k,) starting at 0. (Not at rest at
    its ends: for paths that are smoothed afterwards, or checked by their samples only.)"""
    steps = np.abs(np.diff(np.asarray(path, dtype=float), axis=0)) / np.asarray(v_max)[None, :]
    return np.r_[0.0, np.cumsum(steps.max(axis=1))]
