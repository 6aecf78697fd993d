"""A ``Plan`` on disk: CSV (one row per time sample) and a JSON summary.

CSV layout (one header row, comma-separated, SI units, every value finite, floats written
``repr``-exact so that reading gives back the same doubles). Columns, in this order:

* ``t`` (s), ``segment`` (0, 1, …), ``kind`` (``velocity`` / ``jump``);
* per finger F (system order), its joints j = 0, 1, … (task order): first every
  ``theta_F_j`` (m or rad), then every ``thetadot_F_j`` (m/s or rad/s), then every
  ``thetaddot_F_j`` (m/s² or rad/s²: the trajectory's acceleration at the sample, its left
  limit where it jumps, ``planner.timing.interpolant``);
* per finger F: ``contact_F`` (1 touching, 0 free), ``uo1_F``, ``uo2_F``, ``uf1_F``,
  ``uf2_F`` (the surfaces' coordinate units: m for cylinders and planes, rad for spheres),
  ``psi_F`` (rad): φ_F = [u_o; u_f; ψ], the last contact values held while the finger is free;
* the object pose in the palm: ``obj_x``, ``obj_y``, ``obj_z`` (m), ``obj_qw``, ``obj_qx``,
  ``obj_qy``, ``obj_qz`` (unit quaternion, w first, sign fixed by
  ``models.se3.quaternion_from_rotation``);
* ``closure_residual`` (m or rad, eq. 35), ``rolling_residual`` (m/s or rad/s, eq. 45),
  ``min_margin`` (the unit of its limit), ``min_margin_where`` (text, ``kind:where``).

Segments are the runs of equal ``segment``; a segment's first and last instants are rows, so
the instant between two segments appears twice. ``read_csv`` gives back every array bit for
bit except the rotation block of ``T_PO``, which passes through the quaternion (a few ulp;
writing what was read gives the same file but for the last digit of a quaternion), and the
limits of ``min_margin_where`` and the events as ``LimitId`` and ``Event`` values again
(``LimitId.parse``, ``planner.plan.parse_event``: a limit's fingers as far as the finger and
joint names tell them). What the CSV does not hold (status, reason, seed, planning time,
object angle, the goal's progress and error, events, slowdowns, joint names) comes from the
JSON summary (``summary``) when it is passed to ``read_csv``, else it is defaulted there.
Neither holds a segment's ``progress`` samples, nor what makes its trajectory between the
samples (``planner.timing.interpolant``): the contact coordinates' rates (``q_dot``), the path
and time law, the ``rest_to_rest`` claim and a jump's ``transit`` times. A plan read back is
its samples (the joints' Hermite interpolant between them is known from θ and θ̇).

Writing is atomic (``planner.app.outputs.atomic_write``): a temporary file in the target's
directory, renamed over the target only when complete; on any error the temporary file is
removed and an existing target stays as it was.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hyperjump.models import se3
from hyperjump.models.limits import LimitId
from hyperjump.models.tolerances import ROTATION_TOL
from hyperjump.planner.app.outputs import atomic_write
from hyperjump.planner.plan import (
    Event,
    Plan,
    PlanStatus,
    Segment,
    SegmentKind,
    StateLayout,
    event_text,
    parse_event,
)
from hyperjump.planner.timing.interpolant import knot_accelerations

_PHI_NAMES = ("uo1", "uo2", "uf1", "uf2", "psi")
_OBJECT_NAMES = ("obj_x", "obj_y", "obj_z", "obj_qw", "obj_qx", "obj_qy", "obj_qz")
_TAIL_NAMES = ("closure_residual", "rolling_residual", "min_margin", "min_margin_where")


# ---------------------------------------------------------------- rotations


def _pose_from_row(position: Sequence[float], quaternion: Sequence[float]) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = se3.quaternion_rotation(np.asarray(quaternion, dtype=float))
    T[:3, 3] = position
    return T


# ---------------------------------------------------------------- CSV


def csv_header(finger_names: Sequence[str], joint_counts: Sequence[int]) -> list[str]:
    """The CSV's column names for fingers with the given numbers of joints (see the module)."""
    names = ["t", "segment", "kind"]
    for finger, n in zip(finger_names, joint_counts, strict=True):
        names += [f"theta_{finger}_{j}" for j in range(n)]
        names += [f"thetadot_{finger}_{j}" for j in range(n)]
        names += [f"thetaddot_{finger}_{j}" for j in range(n)]
    for finger in finger_names:
        names += [f"contact_{finger}"] + [f"{p}_{finger}" for p in _PHI_NAMES]
    return names + list(_OBJECT_NAMES) + list(_TAIL_NAMES)


def _check_plan(plan: Plan) -> None:
    """Shapes and finiteness of every segment; ValueError naming what is wrong."""
    m = len(plan.finger_names)
    if len(plan.joint_names) != m:
        raise ValueError(f"plan: {m} finger names but {len(plan.joint_names)} joint-name groups")
    layout = plan.layout
    n_q = layout.n_q
    n_theta = sum(len(n) for n in plan.joint_names)
    for s, seg in enumerate(plan.segments):
        k = np.asarray(seg.t).shape[0] if np.ndim(seg.t) == 1 else -1
        expected = {
            "t": (k,),
            "q": (k, n_q),
            "theta_dot": (k, n_theta),
            "T_PO": (k, 4, 4),
            "in_contact": (m,),
            "closure_residual": (k,),
            "rolling_residual": (k,),
            "min_margin": (k,),
            "theta_ddot": (k, n_theta),  # last: from t, q and theta_dot when not given
        }
        for name, shape in expected.items():
            if name == "theta_ddot":
                value = _accelerations(seg, layout)
            else:
                value = np.asarray(getattr(seg, name))
            if value.shape != shape or k < 1:
                raise ValueError(f"segment {s}: {name}: expected shape {shape}, got {value.shape}")
            if name != "in_contact" and not np.all(np.isfinite(value)):
                bad = tuple(int(x) for x in np.argwhere(~np.isfinite(value))[0])
                raise ValueError(
                    f"segment {s}: {name}{list(bad)} = {value[bad]}: refusing to write "
                    "a value that is not finite"
                )
        if len(seg.min_margin_where) != k:
            raise ValueError(
                f"segment {s}: min_margin_where: expected {k} entries, "
                f"got {len(seg.min_margin_where)}"
            )


def _rows(plan: Plan) -> Iterator[list[str]]:
    layout = plan.layout
    theta, phi, joints = layout.theta, layout.phi, layout.joints
    for s, seg in enumerate(plan.segments):
        contact = ["1" if on else "0" for on in np.asarray(seg.in_contact, dtype=bool)]
        accelerations = _accelerations(seg, layout)
        for k in range(seg.t.shape[0]):
            q, qd, qdd, T = seg.q[k], seg.theta_dot[k], accelerations[k], seg.T_PO[k]
            row = [repr(float(seg.t[k])), str(s), seg.kind.value]
            for i in range(len(plan.finger_names)):
                row += [repr(float(x)) for x in q[theta[i]]]
                row += [repr(float(x)) for x in qd[joints[i]]]
                row += [repr(float(x)) for x in qdd[joints[i]]]
            for i in range(len(plan.finger_names)):
                row.append(contact[i])
                row += [repr(float(x)) for x in q[phi[i]]]
            row += [repr(float(x)) for x in T[:3, 3]]
            row += [repr(float(x)) for x in se3.quaternion_from_rotation(T[:3, :3])]
            row += [
                repr(float(seg.closure_residual[k])),
                repr(float(seg.rolling_residual[k])),
                repr(float(seg.min_margin[k])),
                str(seg.min_margin_where[k]),
            ]
            yield row


def _accelerations(segment: Segment, layout: StateLayout) -> np.ndarray:
    """The joint accelerations at the samples: the segment's, or its Hermite interpolant's
    (``planner.timing.interpolant.knot_accelerations``) when it has none; ``layout`` is the plan's
    (``Plan.layout``)."""
    if segment.theta_ddot is not None:
        return np.asarray(segment.theta_ddot, dtype=float)
    q = np.asarray(segment.q, dtype=float)
    return knot_accelerations(segment.t, q[:, layout.theta_index], segment.theta_dot)


def write_csv(plan: Plan, path: str | Path) -> None:
    """Write ``plan`` as CSV (columns in the module docstring), atomically.

    Raises
    ------
    ValueError
        A segment with a wrong shape or a value that is not finite (NaN, inf): nothing is
        written and an existing file stays as it was.
    """
    text = csv_text(plan)
    atomic_write(path, text)


def csv_text(plan: Plan) -> str:
    """The CSV of ``plan`` as text (what ``write_csv`` writes); ValueError as there."""
    _check_plan(plan)
    out = io.StringIO(newline="")
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(csv_header(plan.finger_names, [len(n) for n in plan.joint_names]))
    writer.writerows(_rows(plan))
    return out.getvalue()


def _parse_header(header: Sequence[str], path: str) -> tuple[list[str], list[int]]:
    fingers = [name[len("contact_") :] for name in header if name.startswith("contact_")]
    counts = [
        sum(1 for name in header if name.startswith(f"theta_{f}_") and name[len(f) + 7 :].isdigit())
        for f in fingers
    ]
    expected = csv_header(fingers, counts)
    if list(header) != expected:
        raise ValueError(
            f"{path}: not a hyperjump plan CSV: expected the columns {', '.join(expected)}; "
            f"got {', '.join(header)}"
        )
    return fingers, counts


def read_csv(
    path: str | Path,
    summary: Mapping[str, Any] | None = None,
    joint_names: Sequence[Sequence[str]] | None = None,
) -> Plan:
    """Read a plan written by ``write_csv``.

    Parameters
    ----------
    path
        The CSV file.
    summary
        The JSON summary of the same plan (``summary``), for what the CSV does not hold:
        ``outcome``, ``reason``, ``seed``, ``planning_time_s``, ``object_angle_rad``,
        ``events`` (per segment), ``joint_names``. Without it: status planned, reason "",
        seed 0, planning time 0, object angle 0, no events.
    joint_names
        Per finger its joints' names; default the summary's, else ``<finger>_<j>``.

    Each segment's ``in_contact`` comes from its ``contact_F`` columns (which must not change
    within a segment) and a jump's ``released`` is its finger with contact 0.

    Raises
    ------
    ValueError
        The file is not a plan CSV (columns, numbers, segment numbering, a
        ``min_margin_where`` that is not a limit), naming the line; an event of the summary
        that is not one.
    """
    file = str(path)
    with open(path, encoding="utf-8", newline="") as stream:
        reader = csv.reader(stream)
        try:
            header = next(reader)
        except StopIteration:
            raise ValueError(f"{file}: empty file, expected a header row") from None
        fingers, counts = _parse_header(header, file)
        rows = list(reader)
    summary = dict(summary or {})
    if joint_names is None:
        joint_names = summary.get("joint_names") or [
            [f"{f}_{j}" for j in range(n)] for f, n in zip(fingers, counts, strict=True)
        ]
    joint_names = tuple(tuple(names) for names in joint_names)
    if [len(n) for n in joint_names] != counts:
        raise ValueError(f"{file}: joint names {joint_names} do not match the columns")
    layout = StateLayout.of(counts)
    width = len(header)
    groups: list[list[list[str]]] = []
    for line, row in enumerate(rows, start=2):
        if len(row) != width:
            raise ValueError(f"{file}:{line}: expected {width} values, got {len(row)}")
        try:
            number = int(row[1])
        except ValueError:
            raise ValueError(f"{file}:{line}: segment = {row[1]!r}: expected an integer") from None
        if number == len(groups):
            groups.append([])
        elif number != len(groups) - 1:
            raise ValueError(
                f"{file}:{line}: segment = {number}: expected {len(groups) - 1} or {len(groups)}"
            )
        groups[-1].append(row)
    texts = list(summary.get("events") or [""] * len(groups))
    if len(texts) != len(groups):
        raise ValueError(f"{file}: {len(groups)} segments but {len(texts)} events in the summary")
    try:
        events = [parse_event(str(text), fingers, joint_names) for text in texts]
    except ValueError as error:
        raise ValueError(f"{file}: the summary's events: {error}") from None
    limits = _Limits(fingers, joint_names, file)
    slowdowns = list(summary.get("slowdowns") or [1.0] * len(groups))
    if len(slowdowns) != len(groups):
        raise ValueError(f"{file}: {len(groups)} segments but {len(slowdowns)} slowdowns")
    segments = [
        dataclasses.replace(
            _segment(group, fingers, counts, layout, events[s], limits, file),
            slowdown=float(slowdowns[s]),
        )
        for s, group in enumerate(groups)
    ]
    error = (summary.get("goal_error_m"), summary.get("goal_error_rad"))
    outcome = summary.get("outcome", PlanStatus.PLANNED.value)
    return Plan(
        status=PlanStatus(outcome),
        reason=str(summary.get("reason", "")),
        finger_names=tuple(fingers),
        joint_names=joint_names,
        segments=tuple(segments),
        seed=int(summary.get("seed", 0)),
        planning_time_s=float(summary.get("planning_time_s", 0.0)),
        object_angle=float(summary.get("object_angle_rad", 0.0)),
        progress=float(summary.get("progress", 0.0)),
        goal_length=float(summary.get("goal_length", 0.0)),
        goal_error=None if None in error else (float(error[0]), float(error[1])),
        timings=dict(summary.get("timings_s") or {}),
    )


class _Limits:
    """The ``min_margin_where`` texts of one file as ``LimitId`` values, each parsed once."""

    def __init__(
        self, fingers: Sequence[str], joint_names: Sequence[Sequence[str]], file: str
    ) -> None:
        self.fingers, self.joint_names, self.file = fingers, joint_names, file
        self.found: dict[str, LimitId] = {}

    def __call__(self, text: str, where: str) -> LimitId:
        """The limit of ``text``, read at ``where`` (segment and row, for the error)."""
        limit = self.found.get(text)
        if limit is None:
            try:
                limit = LimitId.parse(text, self.fingers, self.joint_names)
            except ValueError as error:
                raise ValueError(f"{self.file}: {where}: min_margin_where: {error}") from None
            self.found[text] = limit
        return limit


def _segment(
    rows: list[list[str]],
    fingers: list[str],
    counts: list[int],
    layout: StateLayout,
    event: Event | None,
    limits: _Limits,
    file: str,
) -> Segment:
    m = len(fingers)
    kind_text = rows[0][2]
    try:
        kind = SegmentKind(kind_text)
    except ValueError:
        raise ValueError(f"{file}: kind = {kind_text!r}: expected velocity or jump") from None
    n_theta = sum(counts)
    k = len(rows)
    numbers = np.empty((k, len(rows[0]) - 3))
    for r, row in enumerate(rows):
        if row[2] != kind_text:
            raise ValueError(f"{file}: segment {row[1]} mixes kinds {kind_text!r}, {row[2]!r}")
        try:
            numbers[r, 0] = float(row[0])
            numbers[r, 1:] = [float(x) for x in row[3:-1]]
        except ValueError as error:
            raise ValueError(f"{file}: segment {row[1]}, row {r}: {error}") from None
    if not np.all(np.isfinite(numbers)):
        raise ValueError(f"{file}: segment {rows[0][1]}: a value that is not finite")
    t = numbers[:, 0]
    col = 1
    q = np.empty((k, layout.n_q))
    theta_dot = np.empty((k, n_theta))
    theta_ddot = np.empty((k, n_theta))
    for i, n in enumerate(counts):
        q[:, layout.theta[i]] = numbers[:, col : col + n]
        theta_dot[:, layout.joints[i]] = numbers[:, col + n : col + 2 * n]
        theta_ddot[:, layout.joints[i]] = numbers[:, col + 2 * n : col + 3 * n]
        col += 3 * n
    contact = np.empty((k, m))
    for i in range(m):
        contact[:, i] = numbers[:, col]
        q[:, layout.phi[i]] = numbers[:, col + 1 : col + 6]
        col += 6
    if not np.all((contact == 0) | (contact == 1)) or np.any(contact != contact[0]):
        raise ValueError(
            f"{file}: segment {rows[0][1]}: contact_F must be 0 or 1 and constant in a segment"
        )
    in_contact = contact[0].astype(bool)
    norms = np.linalg.norm(numbers[:, col + 3 : col + 7], axis=1)
    if np.any(np.abs(norms - 1.0) > ROTATION_TOL):
        r = int(np.argmax(np.abs(norms - 1.0)))
        raise ValueError(
            f"{file}: segment {rows[0][1]}, row {r}: obj_qw..obj_qz has norm {norms[r]:.6g}; "
            "expected a unit quaternion"
        )
    T_PO = np.array([_pose_from_row(x[col : col + 3], x[col + 3 : col + 7]) for x in numbers])
    col += 7
    free = [i for i in range(m) if not in_contact[i]]
    return Segment(
        kind=kind,
        t=t,
        q=q,
        theta_dot=theta_dot,
        T_PO=T_PO,
        in_contact=in_contact,
        closure_residual=numbers[:, col].copy(),
        rolling_residual=numbers[:, col + 1].copy(),
        min_margin=numbers[:, col + 2].copy(),
        min_margin_where=tuple(
            limits(row[-1], f"segment {row[1]}, row {r}") for r, row in enumerate(rows)
        ),
        released=free[0] if kind is SegmentKind.JUMP and free else None,
        event=event,
        theta_ddot=theta_ddot,
    )


# ---------------------------------------------------------------- JSON summary


def _finite_or_none(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def summary(plan: Plan) -> dict[str, Any]:
    """What a run achieved, for the JSON file and the CLI's report.

    Keys: ``outcome`` (planned / infeasible), ``reason``, ``segments``, ``velocity_segments``,
    ``jumps``, ``samples``, ``duration_s``, ``planning_time_s``, ``max_closure_residual``
    (m or rad), ``max_rolling_residual`` (m/s or rad/s), ``min_margin`` and
    ``min_margin_where`` (its ``LimitId``; None for an empty plan), ``seed``,
    ``object_angle_rad`` (about the goal axis), ``object_rotation_rad`` and
    ``object_translation_m`` (start to end),
    ``progress`` and ``goal_length`` (the goal's progress made and in all, radian-equivalents),
    ``goal_error_m`` and ``goal_error_rad`` (the last pose against the goal's; None when not
    measured), ``slowest`` (the smallest fraction of the goal's nominal speed any segment
    moved at: below 1 where joint velocity limits slowed the object), ``finger_names``,
    ``joint_names``, ``events`` (as text, ``planner.plan.event_text``), ``released`` (the
    finger's name, None for a velocity segment) and ``slowdowns`` (per segment), ``timings_s``
    (wall time per stage of the planner, ``planner.stopwatch``, and ``smoothing``),
    ``smoothed`` (whether the velocity segments were smoothed) and ``smoothing`` (None, or
    ``time_s``, ``build_time_s``, ``effort_weight``, ``fallback``, ``iterations``,
    ``failed`` (count) and per velocity segment ``segments``: ``segment`` (index),
    ``status``, ``ipopt_status``, ``message``, ``iterations``, ``nodes``, ``solve_time_s``,
    ``duration_before_s``, ``duration_after_s``, ``effort`` (s; None when not solved),
    ``kept``).
    """
    low, where = plan.min_margin()
    rotation = translation = 0.0
    if plan.segments:
        T0, T1 = plan.segments[0].T_PO[0], plan.segments[-1].T_PO[-1]
        rotation = se3.rotation_angle(T1[:3, :3] @ T0[:3, :3].T)
        translation = float(np.linalg.norm(T1[:3, 3] - T0[:3, 3]))
    return {
        "outcome": plan.status.value,
        "reason": plan.reason,
        "segments": len(plan.segments),
        "velocity_segments": plan.n_velocity_segments,
        "jumps": plan.n_jumps,
        "samples": int(sum(s.t.shape[0] for s in plan.segments)),
        "duration_s": float(plan.segments[-1].t[-1] - plan.segments[0].t[0])
        if plan.segments
        else 0.0,
        "planning_time_s": float(plan.planning_time_s),
        "max_closure_residual": float(plan.max_closure_residual),
        "max_rolling_residual": float(plan.max_rolling_residual),
        "min_margin": _finite_or_none(low),
        "min_margin_where": where,
        "seed": int(plan.seed),
        "object_angle_rad": float(plan.object_angle),
        "object_rotation_rad": rotation,
        "object_translation_m": translation,
        "finger_names": list(plan.finger_names),
        "joint_names": [list(n) for n in plan.joint_names],
        "progress": float(plan.progress),
        "goal_length": float(plan.goal_length),
        "goal_error_m": None if plan.goal_error is None else float(plan.goal_error[0]),
        "goal_error_rad": None if plan.goal_error is None else float(plan.goal_error[1]),
        "slowest": min((float(s.slowdown) for s in plan.segments), default=1.0),
        "events": [event_text(s.event) for s in plan.segments],
        "released": [
            None if s.released is None else plan.finger_names[s.released] for s in plan.segments
        ],
        "slowdowns": [float(s.slowdown) for s in plan.segments],
        "timings_s": {k: float(v) for k, v in plan.timings.items()},
        "smoothed": plan.smoothing is not None,
        "smoothing": _smoothing(plan),
    }


def _smoothing(plan: Plan) -> dict[str, Any] | None:
    record = plan.smoothing
    if record is None:
        return None
    return {
        "time_s": float(record.time_s),
        "build_time_s": float(record.build_time_s),
        "effort_weight": float(record.effort_weight),
        "fallback": bool(record.fallback),
        "iterations": int(record.iterations),
        "failed": len(record.failed),
        "segments": [
            {
                "segment": int(s.segment),
                "status": s.status.value,
                "ipopt_status": s.ipopt_status,
                "message": s.message,
                "iterations": int(s.iterations),
                "nodes": int(s.nodes),
                "solve_time_s": float(s.solve_time_s),
                "duration_before_s": float(s.duration_before_s),
                "duration_after_s": float(s.duration_after_s),
                "effort": _finite_or_none(s.effort),
                "kept": bool(s.kept),
            }
            for s in record.segments
        ],
    }


def write_json(data: Mapping[str, Any], path: str | Path) -> None:
    """Write a summary (``summary``) as JSON, atomically; NaN and infinities are refused
    (ValueError, nothing written)."""
    text = json_text(data)
    atomic_write(path, text)


def json_text(data: Mapping[str, Any]) -> str:
    """The JSON of a summary (what ``write_json`` writes), a limit as its text ("kind:where");
    ValueError for NaN or infinities."""
    return json.dumps(data, indent=2, allow_nan=False, default=_limit_text) + "\n"


def _limit_text(value: Any) -> str:
    """A summary's ``LimitId`` as JSON writes it; TypeError for anything else (as ``json``)."""
    if isinstance(value, LimitId):
        return str(value)
    raise TypeError(f"Object of type {type(value).__name__} is not JSON serializable")


def read_json(path: str | Path) -> dict[str, Any]:
    """Read a JSON summary."""
    with open(path, encoding="utf-8") as stream:
        return json.load(stream)
