"""Batched forward kinematics: channel values of many frames to world transforms.

One pass over the points in file order (a parent always comes before its children), each step
vectorised over all frames. Rotation channels compose in the order the file lists them, as
intrinsic rotations on column vectors (``Zrotation Xrotation Yrotation`` is Rz @ Rx @ Ry), in
degrees; a joint's local transform is translate(t) then that rotation, and
world = parent_world @ local.

Multiplying by an elementary rotation on the right only mixes two columns of a matrix, so every
joint's world rotation is its parent's with each channel's rotation applied in place: no 3x3
matrix products at all, a handful of elementwise operations per channel.

Position channels are read one of two ways, chosen per joint (see ``position_readings``):
``add`` (t = OFFSET + channels, the classic rule) or ``replace`` (t = channels, as Blender reads
them).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .skeleton import Skeleton

READINGS = ("auto", "add", "replace")
_AXIS = {"X": 0, "Y": 1, "Z": 2}
# The two columns that R @ R_axis(theta) mixes, (a, b): a' = c*a + s*b, b' = c*b - s*a.
_MIXED_COLUMNS = {0: (1, 2), 1: (2, 0), 2: (0, 1)}


def position_columns(skeleton: Skeleton, joint: int) -> list[tuple[int, int]]:
    """(axis, column in the motion array) of each position channel of ``joint``."""
    base = int(skeleton.channel_index[joint])
    return [
        (_AXIS[name[0]], base + k)
        for k, name in enumerate(skeleton.channels[joint])
        if name.endswith("position")
    ]


def rotation_columns(skeleton: Skeleton, joint: int) -> list[tuple[int, int]]:
    """(axis, column in the motion array) of each rotation channel of ``joint``, in file order."""
    base = int(skeleton.channel_index[joint])
    return [
        (_AXIS[name[0]], base + k)
        for k, name in enumerate(skeleton.channels[joint])
        if name.endswith("rotation")
    ]


def position_readings(skeleton: Skeleton, frames: np.ndarray, mode: str = "auto") -> dict[str, str]:
    """How each joint with position channels and a non-zero OFFSET reads them: "add" or "replace".

    Joints with a zero OFFSET read the same either way and are left out. ``auto`` picks
    ``replace`` when, over the clip, the channel vector p comes closer to the OFFSET o than to
    zero (min_f |p_f - o| < min_f |p_f|): the exporter wrote absolute local positions.
    """
    if mode not in READINGS:
        raise ValueError(f"positions must be one of {', '.join(READINGS)}, got {mode!r}")
    readings = {}
    for j, name in enumerate(skeleton.names):
        cols = position_columns(skeleton, j)
        offset = skeleton.offsets[j]
        if not cols or not offset.any():
            continue
        if mode != "auto":
            readings[name] = mode
            continue
        axes = [a for a, _ in cols]
        p = frames[:, [c for _, c in cols]]
        if len(p) == 0:
            readings[name] = "add"
            continue
        near_offset = np.linalg.norm(p - offset[axes], axis=1).min()
        near_zero = np.linalg.norm(p, axis=1).min()
        readings[name] = "replace" if near_offset < near_zero else "add"
    return readings


def forward_kinematics(
    skeleton: Skeleton,
    frames: np.ndarray,
    readings: Mapping[str, str] | None = None,
    *,
    rotations: bool = True,
) -> tuple[np.ndarray, np.ndarray | None]:
    """World positions (N, 3, F) and, if asked, world rotations (N, 3, 3, F) of every point.

    Arrays are laid out frames-last so each per-joint step works on contiguous rows.
    ``readings`` maps joint names to "add"/"replace" (missing: "add"); see ``position_readings``.
    """
    readings = readings or {}
    frames = np.asarray(frames, dtype=np.float64)
    num_frames = frames.shape[0]
    n = len(skeleton)
    positions = np.empty((n, 3, num_frames))
    world_rot = np.empty((n, 3, 3, num_frames))
    radians = np.deg2rad(frames.T)  # (C, F): one contiguous row per channel
    for j in range(n):
        parent = int(skeleton.parents[j])
        local_t = _local_translation(skeleton, frames, j, readings.get(skeleton.names[j], "add"))
        rot = world_rot[j]
        if parent < 0:
            rot[:] = np.eye(3)[:, :, None]
            positions[j] = local_t[:, None] if local_t.ndim == 1 else local_t
        else:
            rot[:] = world_rot[parent]
            # parent_rotation @ t, summed column by column.
            positions[j] = positions[parent]
            for axis in range(3):
                t = local_t[axis]
                if np.ndim(t) or t != 0.0:
                    positions[j] += rot[:, axis] * t
        for axis, col in rotation_columns(skeleton, j):
            a, b = _MIXED_COLUMNS[axis]
            c, s = np.cos(radians[col]), np.sin(radians[col])
            col_a, col_b = rot[:, a].copy(), rot[:, b]
            rot[:, a] = c * col_a + s * col_b
            rot[:, b] = c * col_b - s * col_a
    return positions, (world_rot if rotations else None)


def _local_translation(skeleton: Skeleton, frames: np.ndarray, joint: int, reading: str) -> np.ndarray:
    """The joint's translation: (3,) when constant, else (3, F)."""
    offset = skeleton.offsets[joint]
    cols = position_columns(skeleton, joint)
    if not cols:
        return offset
    t = np.repeat(offset[:, None], frames.shape[0], axis=1)
    for axis, col in cols:
        if reading == "replace":
            t[axis] = frames[:, col]
        else:
            t[axis] += frames[:, col]
    return t


def euler_to_matrix(order: str, degrees: np.ndarray) -> np.ndarray:
    """Intrinsic rotation matrices (..., 3, 3) for angles (..., len(order)) in ``order`` (e.g. "ZXY")."""
    degrees = np.asarray(degrees, dtype=np.float64)
    out = np.broadcast_to(np.eye(3), degrees.shape[:-1] + (3, 3)).copy()
    for k, letter in enumerate(order):
        a, b = _MIXED_COLUMNS[_AXIS[letter]]
        r = np.deg2rad(degrees[..., k])
        c, s = np.cos(r)[..., None], np.sin(r)[..., None]
        col_a, col_b = out[..., :, a].copy(), out[..., :, b].copy()
        out[..., :, a] = c * col_a + s * col_b
        out[..., :, b] = c * col_b - s * col_a
    return out


def matrix_to_euler(order: str, matrix: np.ndarray) -> np.ndarray:
    """Angles in degrees (..., 3) with R = R_order[0] @ R_order[1] @ R_order[2]; three distinct axes.

    The middle angle lies in [-90, 90]; at gimbal lock the last angle is set to zero.
    """
    i, j, k = (_AXIS[letter] for letter in order)
    sign = 1.0 if (j - i) % 3 == 1 else -1.0  # +1 for the cyclic orders XYZ, YZX, ZXY
    m = np.asarray(matrix, dtype=np.float64)
    sin_mid = np.clip(sign * m[..., i, k], -1.0, 1.0)
    mid = np.arcsin(sin_mid)
    first = np.arctan2(-sign * m[..., j, k], m[..., k, k])
    last = np.arctan2(-sign * m[..., i, j], m[..., i, i])
    locked = np.abs(sin_mid) > 1.0 - 1e-12
    if locked.any():
        # R_j(+-90) lets first and last turn about one axis; put it all on the first angle.
        first = np.where(locked, np.arctan2(sign * m[..., k, j], m[..., j, j]), first)
        last = np.where(locked, 0.0, last)
    return np.rad2deg(np.stack([first, mid, last], axis=-1))


def matrix_to_quaternion(matrix: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) as (w, x, y, z) from rotation matrices (..., 3, 3)."""
    m = np.asarray(matrix, dtype=np.float64)
    (a, b, c), (d, e, f), (g, h, i) = (np.moveaxis(m[..., r, :], -1, 0) for r in range(3))
    trace = a + e + i
    # Each of the four candidates is accurate where its own component is large; take the largest.
    candidates = np.stack(
        [
            np.stack([1 + trace, h - f, c - g, d - b], -1),
            np.stack([h - f, 1 + a - e - i, b + d, c + g], -1),
            np.stack([c - g, b + d, 1 - a + e - i, f + h], -1),
            np.stack([d - b, c + g, f + h, 1 - a - e + i], -1),
        ],
        axis=-2,
    )
    diag = np.stack([trace, a, e, i], axis=-1)
    best = np.argmax(diag, axis=-1)
    q = np.take_along_axis(candidates, best[..., None, None], axis=-2)[..., 0, :]
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quaternion_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) from unit quaternions (..., 4) as (w, x, y, z)."""
    w, x, y, z = np.moveaxis(np.asarray(q, dtype=np.float64), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=-2,
    )


def slerp(q0: np.ndarray, q1: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Spherical interpolation of unit quaternions (..., 4) by fractions t (...), shortest arc."""
    dot = np.sum(q0 * q1, axis=-1)
    q1 = np.where((dot < 0)[..., None], -q1, q1)
    dot = np.abs(dot)
    angle = np.arccos(np.clip(dot, -1.0, 1.0))
    sin_angle = np.sin(angle)
    near = sin_angle < 1e-9  # nearly equal: linear interpolation is exact enough and stable
    safe = np.where(near, 1.0, sin_angle)
    w0 = np.where(near, 1 - t, np.sin((1 - t) * angle) / safe)
    w1 = np.where(near, t, np.sin(t * angle) / safe)
    q = w0[..., None] * q0 + w1[..., None] * q1
    return q / np.linalg.norm(q, axis=-1, keepdims=True)
