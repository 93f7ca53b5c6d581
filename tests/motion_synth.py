"""Joint arrays made from a real capture, the way motion-generation datasets and models store
them: HumanML3D-style positions (F, 22, 3) in metres, feature vectors encoded from positions,
and MDM-style results dicts. Tests make their own; nothing is downloaded."""

from __future__ import annotations

import numpy as np

import bvhrender

from conftest import WALK

# The t2m (SMPL body) joint for each, from the fixture walk's joints; spine3 is between two.
T2M_FROM_WALK = ["Hips", "LeftUpLeg", "RightUpLeg", "Spine", "LeftLeg", "RightLeg", "Spine1", "LeftFoot",
                 "RightFoot", ("Spine1", "Neck"), "LeftFoot_end", "RightFoot_end", "Neck", "LeftShoulder",
                 "RightShoulder", "Head", "LeftArm", "RightArm", "LeftForeArm", "RightForeArm", "LeftHand",
                 "RightHand"]


def t2m_walk(frames: int | None = None) -> np.ndarray:
    """The fixture walk as HumanML3D joints: (F, 22, 3) float32, metres, Y up (repeated from
    its start when more frames are asked for than it has)."""
    clip = bvhrender.load(WALK)
    pos = clip.world_positions() / 100.0  # the capture is in centimetres
    cols = []
    for joint in T2M_FROM_WALK:
        if isinstance(joint, tuple):
            cols.append(pos[:, [clip.names.index(j) for j in joint]].mean(axis=1))
        else:
            cols.append(pos[:, clip.names.index(joint)])
    out = np.stack(cols, axis=1).astype(np.float32)
    return out if frames is None else np.resize(out, (frames,) + out.shape[1:])


def _rotate_y(theta: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``v`` (F, ..., 3) rotated as the quaternion (cos θ, 0, sin θ, 0) rotates it: by 2θ about Y."""
    c, s = np.cos(2 * theta), np.sin(2 * theta)
    c, s = c.reshape((-1,) + (1,) * (v.ndim - 2)), s.reshape((-1,) + (1,) * (v.ndim - 2))
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    return np.stack([c * x + s * z, y, -s * x + c * z], axis=-1)


def encode_features(positions: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Feature vectors (F, 12J - 1) of positions (F, J, 3) whose root starts at x = z = 0, with
    headings ``theta`` (F,), θ_0 = 0: the inverse of the documented decode."""
    f, j = positions.shape[:2]
    out = np.zeros((f, 12 * j - 1))
    root = positions[:, 0]
    out[:-1, 0] = np.diff(theta)
    # p_{t+1} = p_t + rotate(q_{t+1}⁻¹, v_t), so v_t = rotate(q_{t+1}, p_{t+1} - p_t)
    step = np.zeros((f, 3))
    step[:-1, [0, 2]] = (root[1:] - root[:-1])[:, [0, 2]]
    v = _rotate_y(np.concatenate([theta[1:], theta[-1:]]), step)
    out[:-1, 1:3] = v[:-1, [0, 2]]
    out[:, 3] = root[:, 1]
    rel = positions[:, 1:] - root[:, None] * np.array([1.0, 0.0, 1.0])
    out[:, 4 : 4 + 3 * (j - 1)] = _rotate_y(theta, rel).reshape(f, -1)
    return out


def mdm_results(samples: int = 3, repetitions: int = 2, frames: int = 40) -> dict:
    """An MDM-style results dict: ``motion`` (N, 22, 3, frames), N = samples x repetitions."""
    walk = t2m_walk(frames)
    n = samples * repetitions
    motion = np.stack([np.roll(walk, 3 * i, axis=0) for i in range(n)]).transpose(0, 2, 3, 1)
    texts = [f"a person walks forward, take {i}" for i in range(n)]
    lengths = np.array([frames - 2 * (i % 3) for i in range(n)])
    return {"motion": motion.astype(np.float32), "text": texts, "lengths": lengths, "num_samples": samples,
            "num_repetitions": repetitions}
