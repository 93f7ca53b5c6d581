"""Per-frame bone transforms for skinning, as arrays: dual quaternions of rigid transforms, and
transforms for skeletons that only have joint positions (no rotations).

Both run once per chunk of frames, vectorised over frames (the loop over joints in
``swing_transforms`` is the tree's order, as forward kinematics has).
"""

from __future__ import annotations

import numpy as np

from ..kinematics import matrix_to_quaternion


def dual_quaternions(m: np.ndarray) -> np.ndarray:
    """Unit dual quaternions (..., 8) float32 of rigid transforms (..., 4, 4): the rotation
    (x, y, z, w) then the dual part (x, y, z, w) = translation (0, t) times the rotation, halved."""
    q = matrix_to_quaternion(m[..., :3, :3])  # (w, x, y, z)
    w, v = q[..., :1], q[..., 1:]
    t = m[..., :3, 3]
    out = np.empty(m.shape[:-2] + (8,), np.float32)
    out[..., 0:3] = v
    out[..., 3:4] = w
    out[..., 4:7] = 0.5 * (w * t + np.cross(t, v))
    out[..., 7] = -0.5 * np.einsum("...k,...k->...", t, v)
    return out


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 1e-12, n, 1.0)


def swing(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The least rotation (..., 3, 3) taking unit directions ``a`` to ``b`` (..., 3); half a turn
    about some perpendicular where they are opposite."""
    c = np.einsum("...k,...k->...", a, b)
    v = np.cross(a, b)
    anti = c < -1 + 1e-9
    if anti.any():  # any axis perpendicular to a
        other = np.where(np.abs(a[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
        axis = _unit(np.cross(a, other))
        v = np.where(anti[..., None], axis, v)
    k = np.zeros(a.shape[:-1] + (3, 3))
    k[..., 0, 1], k[..., 0, 2], k[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    k[..., 1, 0], k[..., 2, 0], k[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    scale = np.where(anti, 1.0, 1.0 / np.maximum(1.0 + c, 1e-12))[..., None, None]
    return np.eye(3) + np.where(anti[..., None, None], 0.0, k) + (k @ k) * np.where(anti[..., None, None], 2.0, scale)


def _best_fit(src: np.ndarray, dst: np.ndarray, weight: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rotation (F, 3, 3) best taking directions ``src`` (F, C, 3) to ``dst`` (F, C, 3)
    (Kabsch), and whether the fit is determined (the directions are not all on one line)."""
    h = np.einsum("fck,fcl,c->fkl", src, dst, weight)
    u, s, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(vt.transpose(0, 2, 1) @ u.transpose(0, 2, 1)))
    fix = np.ones((len(h), 3))
    fix[:, 2] = np.where(d == 0, 1.0, d)
    r = vt.transpose(0, 2, 1) @ (fix[:, :, None] * u.transpose(0, 2, 1))
    return r, s[:, 1] > 1e-3 * np.maximum(s[:, 0], 1e-30)


def swing_transforms(parents: np.ndarray, rest: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """World transforms (F, N, 4, 4) for joint positions (F, N, 3) of a skeleton with no
    rotations, relative to its rest pose ``rest`` (N, 3): each joint turns by its parent's
    rotation and then the least further turn that points its bone where its child now is (the
    best fit over its children where it branches), and sits at its actual position: the
    transform of the joint's frame, as forward kinematics gives for BVH, whose rest pose has
    every rotation the identity (so a rest point ``x`` near joint ``j`` goes to
    ``R[j] (x - rest[j]) + positions[j]``)."""
    parents = np.asarray(parents)
    f, n = positions.shape[:2]
    kids: list[list[int]] = [[] for _ in range(n)]
    for i, p in enumerate(parents):
        if p >= 0 and np.linalg.norm(rest[i] - rest[p]) > 1e-9:
            kids[p].append(i)
    rot = np.empty((f, n, 3, 3))
    for j in range(n):
        base = rot[:, parents[j]] if parents[j] >= 0 else np.broadcast_to(np.eye(3), (f, 3, 3))
        if not kids[j]:
            rot[:, j] = base
            continue
        src = np.einsum("fkl,cl->fck", base, _unit(rest[kids[j]] - rest[j]))
        dst = _unit(positions[:, kids[j]] - positions[:, j:j + 1])
        mean = _unit(src.sum(axis=1)), _unit(dst.sum(axis=1))
        turn = swing(*mean)
        if len(kids[j]) > 1:
            fit, ok = _best_fit(src, dst, np.linalg.norm(rest[kids[j]] - rest[j], axis=1))
            turn = np.where(ok[:, None, None], fit, turn)
        rot[:, j] = turn @ base
    out = np.zeros((f, n, 4, 4))
    out[..., :3, :3] = rot
    out[..., :3, 3] = positions
    out[..., 3, 3] = 1.0
    return out
