"""Tiny synthetic captures for the dataset-command tests (batch, check, sheet).

A 15-point figure about 170 units tall, Y up, that swings its arms and legs: small enough to
render in milliseconds, human enough that every style draws something in every frame.
"""

from __future__ import annotations

import math
from pathlib import Path

# name, parent index, offset; End Sites are the entries named None.
_POINTS = [
    ("Hips", -1, (0, 95, 0)),
    ("Spine", 0, (0, 15, 0)),
    ("Head", 1, (0, 45, 0)),
    (None, 2, (0, 15, 0)),
    ("LeftArm", 1, (18, 38, 0)),
    ("LeftForeArm", 4, (0, -28, 0)),
    (None, 5, (0, -26, 0)),
    ("RightArm", 1, (-18, 38, 0)),
    ("RightForeArm", 7, (0, -28, 0)),
    (None, 8, (0, -26, 0)),
    ("LeftUpLeg", 0, (9, -5, 0)),
    ("LeftLeg", 10, (0, -44, 0)),
    (None, 11, (0, -44, 0)),
    ("RightUpLeg", 0, (-9, -5, 0)),
    ("RightLeg", 13, (0, -44, 0)),
    (None, 14, (0, -44, 0)),
]
JOINTS = [name for name, _, _ in _POINTS if name]
ROTATION = "Zrotation Xrotation Yrotation"


def column(joint: str, axis: str) -> int:
    """The motion column of ``joint``'s rotation about ``axis`` ("X", "Y" or "Z")."""
    return 6 + 3 * (JOINTS.index(joint) - 1) + "ZXY".index(axis) if joint != "Hips" else 3 + "ZXY".index(axis)


def _hierarchy(index: int, depth: int) -> list[str]:
    name, _, offset = _POINTS[index]
    pad = "  " * depth
    head = "ROOT Hips" if index == 0 else (f"JOINT {name}" if name else "End Site")
    lines = [f"{pad}{head}", f"{pad}{{", f"{pad}  OFFSET {offset[0]} {offset[1]} {offset[2]}"]
    if name == "Hips":
        lines.append(f"{pad}  CHANNELS 6 Xposition Yposition Zposition {ROTATION}")
    elif name:
        lines.append(f"{pad}  CHANNELS 3 {ROTATION}")
    for child, (_, parent, _) in enumerate(_POINTS):
        if parent == index:
            lines += _hierarchy(child, depth + 1)
    return lines + [f"{pad}}}"]


def motion(frames: int, stride: float = 2.0) -> list[list[float]]:
    """Channel values: walking forward along Z by ``stride`` a frame, limbs swinging about X."""
    rows = []
    for f in range(frames):
        swing = 30.0 * math.sin(2 * math.pi * f / 30)
        height = 95.0 + 2 * math.cos(4 * math.pi * f / 30)
        row = [0.0, height, stride * f, 0.0, 0.0, 5.0 * math.sin(2 * math.pi * f / 60)]
        angles = {"LeftArm": -swing, "RightArm": swing, "LeftForeArm": -20 - abs(swing) / 2,
                  "RightForeArm": -20 - abs(swing) / 2, "LeftUpLeg": swing, "RightUpLeg": -swing,
                  "LeftLeg": abs(swing) / 2, "RightLeg": abs(swing) / 2}
        for joint in JOINTS[1:]:
            row += [0.0, angles.get(joint, 0.0), 0.0]  # Z X Y
        rows.append(row)
    return rows


def bvh_text(frames: int = 5, rows: list[list[float]] | None = None, frame_time: float = 1 / 30) -> str:
    rows = motion(frames) if rows is None else rows
    body = "\n".join(" ".join(f"{v:.6f}" for v in row) for row in rows)
    return "\n".join(["HIERARCHY", *_hierarchy(0, 0), "MOTION", f"Frames: {len(rows)}",
                      f"Frame Time: {frame_time:.6f}", body]) + "\n"


def write_bvh(path: Path, frames: int = 5, rows: list[list[float]] | None = None) -> Path:
    """Write a synthetic capture (parent folders made) and return its path."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(bvh_text(frames, rows))
    return path
