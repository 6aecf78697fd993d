"""Write the bundled four-finger hand: ``problems/hands/allegro_like.urdf`` and its collision
meshes ``problems/hands/meshes/*.stl`` (convex rounded boxes made with trimesh).

An Allegro-like layout (Wonik Robotics' Allegro Hand v4: its link lengths, link cross-sections
and joint limits), written for this project: index, middle and ring fingers side by side on
the top edge of the palm, an opposed thumb on the bottom edge, four joints each: a base joint
about the finger's own length axis (the Allegro's "abduction": with the finger bent, it swings
the tip sideways), then three flexion joints. The thumb is the fingers' mirror image across
the palm's middle (its own flexion limits are the Allegro thumb's), so that it opposes the
three fingers.

Frames (palm frame P = the URDF's root link ``palm``): the origin at the centre of the palm's
front face, x out of the palm (the side the fingers curl to), z along the fingers, y towards
the index finger. A finger's frames have z along the finger and flex about y (positive curls
the finger towards +x of the palm).

    python scripts/make_hand.py        # rewrites the URDF and the meshes
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import trimesh

ROOT = Path(__file__).resolve().parent.parent
HANDS = ROOT / "problems" / "hands"

# --- dimensions (m) and limits (rad), the Allegro Hand v4's
PALM = (0.0408, 0.113, 0.095)  # palm box: thickness (x), width (y), height (z)
AXIS_DEPTH = 0.0111  # the finger axes lie this far behind the palm's front face
FINGER_SPACING = 0.0435  # between the index, middle and ring fingers' bases (y)
SPLAY = 0.0873  # the index and ring fingers lean outwards by this (rad, about x)
SECTION = (0.0196, 0.0275)  # link cross-section: thickness (x), width (y)
FINGER_LINKS = (0.0164, 0.054, 0.0384)  # base, proximal, medial link lengths
FINGER_TIP = 0.0557  # distal joint -> fingertip sphere centre
THUMB_LINKS = (0.0177, 0.0514, 0.0423)
THUMB_TIP = 0.0443
TIP_RADIUS = 0.012  # fingertip sphere
FINGER_LIMITS = ((-0.47, 0.47), (-0.196, 1.61), (-0.174, 1.709), (-0.227, 1.618))
THUMB_LIMITS = ((-0.47, 0.47), (-0.105, 1.163), (-0.189, 1.644), (-0.162, 1.719))
VELOCITY = 3.0  # rad/s, every joint
EFFORT = 0.7  # N m (not used by the planner)
LINK_GAP = 0.001  # a link's mesh stops this short of the next joint and of the fingertip (m)
ROUNDING = 0.003  # edge radius of the link meshes (m)
DISTAL_END_WIDTH = 0.018  # the distal link's width where it meets the fingertip sphere (m)


def rounded_box(
    thickness: float, width: float, z0: float, z1: float, end_width: float | None = None
) -> trimesh.Trimesh:
    """A convex box with rounded edges from z0 to z1 along z, centred on the z axis; its
    width (y) tapers to ``end_width`` at z1 when given."""
    end = width if end_width is None else end_width
    corners = [
        (sx * (thickness / 2 - ROUNDING), sy * (w / 2 - ROUNDING), z)
        for sx in (-1, 1)
        for sy in (-1, 1)
        for z, w in ((z0 + ROUNDING, width), (z1 - ROUNDING, end))
    ]
    ball = trimesh.creation.icosphere(subdivisions=1, radius=ROUNDING)
    points = np.vstack([ball.vertices + np.array(c) for c in corners])
    return trimesh.convex.convex_hull(points)


def meshes() -> dict[str, trimesh.Trimesh]:
    """The link meshes, each in its link's frame (the joint at z = 0)."""
    t, w = SECTION
    out = {}
    for kind, links, tip in (
        ("finger", FINGER_LINKS, FINGER_TIP),
        ("thumb", THUMB_LINKS, THUMB_TIP),
    ):
        for name, length in zip(("base", "proximal", "medial"), links, strict=True):
            out[f"{kind}_{name}"] = rounded_box(t, w, LINK_GAP, length - LINK_GAP)
        # the distal link ends where the fingertip sphere takes over, narrowed to the
        # sphere's width so that the sphere's sides can touch the object
        out[f"{kind}_distal"] = rounded_box(
            t, w, LINK_GAP, tip - TIP_RADIUS - LINK_GAP, end_width=DISTAL_END_WIDTH
        )
    return out


def _f(x: float) -> str:
    text = f"{x:.6f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _origin(xyz=(0, 0, 0), rpy=(0, 0, 0)) -> str:
    return f'<origin xyz="{" ".join(_f(v) for v in xyz)}" rpy="{" ".join(_f(v) for v in rpy)}"/>'


def finger_xml(name: str, xyz, rpy, links, tip, limits) -> list[str]:
    kind = "thumb" if name == "thumb" else "finger"
    parts = ("base", "proximal", "medial", "distal")
    lines = [f"  <!-- {name}: base joint about its length axis, three flexion joints -->"]
    parent = "palm"
    offsets = [
        (xyz, rpy),
        ((0, 0, links[0]), (0, 0, 0)),
        ((0, 0, links[1]), (0, 0, 0)),
        ((0, 0, links[2]), (0, 0, 0)),
    ]
    for j, (part, (p, r), (lo, hi)) in enumerate(zip(parts, offsets, limits, strict=True)):
        link = f"{name}_{part}"
        axis = "0 0 1" if j == 0 else "0 1 0"
        lines += [
            f'  <joint name="{name}_j{j}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="{link}"/>',
            f"    {_origin(p, r)}",
            f'    <axis xyz="{axis}"/>',
            f'    <limit lower="{_f(lo)}" upper="{_f(hi)}" velocity="{_f(VELOCITY)}" '
            f'effort="{_f(EFFORT)}"/>',
            "  </joint>",
            f'  <link name="{link}">',
            "    <collision>",
            f'      <geometry><mesh filename="meshes/{kind}_{part}.stl"/></geometry>',
            "    </collision>",
            "  </link>",
        ]
        parent = link
    lines += [
        f'  <joint name="{name}_tip_joint" type="fixed">',
        f'    <parent link="{parent}"/>',
        f'    <child link="{name}_tip"/>',
        f"    {_origin((0, 0, tip))}",
        "  </joint>",
        f'  <link name="{name}_tip">',
        f'    <collision><geometry><sphere radius="{_f(TIP_RADIUS)}"/></geometry></collision>',
        "  </link>",
    ]
    return lines


def urdf() -> str:
    top = PALM[2] / 2
    x = -AXIS_DEPTH
    lines = [
        '<?xml version="1.0"?>',
        "<!-- An Allegro-like four-finger hand for hyperjump, written by scripts/make_hand.py",
        "     (see its docstring): the Allegro Hand v4's link lengths, cross-sections and joint",
        "     limits; index, middle and ring fingers on the palm's top edge, an opposed thumb on",
        "     its bottom edge. Palm frame: origin at the centre of the palm's front face, x out",
        "     of the palm, z along the fingers, y towards the index finger. Collision: a box",
        "     for the palm, convex meshes (meshes/*.stl) for the links, spheres for the tips. -->",
        '<robot name="allegro_like_hand">',
        '  <link name="palm">',
        "    <collision>",
        f"      {_origin((-PALM[0] / 2, 0, 0))}",
        f'      <geometry><box size="{" ".join(_f(v) for v in PALM)}"/></geometry>',
        "    </collision>",
        "  </link>",
    ]
    fingers = (
        ("index", (x, FINGER_SPACING, top), (-SPLAY, 0, 0)),
        ("middle", (x, 0, top), (0, 0, 0)),
        ("ring", (x, -FINGER_SPACING, top), (SPLAY, 0, 0)),
    )
    for name, xyz, rpy in fingers:
        lines += finger_xml(name, xyz, rpy, FINGER_LINKS, FINGER_TIP, FINGER_LIMITS)
    # the thumb: the fingers' mirror image across the palm's middle (turned by pi about x)
    lines += finger_xml(
        "thumb", (x, 0, -top), (math.pi, 0, 0), THUMB_LINKS, THUMB_TIP, THUMB_LIMITS
    )
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def main() -> None:
    (HANDS / "meshes").mkdir(parents=True, exist_ok=True)
    for name, mesh in meshes().items():
        mesh.export(HANDS / "meshes" / f"{name}.stl")
    (HANDS / "allegro_like.urdf").write_text(urdf())


if __name__ == "__main__":
    main()
