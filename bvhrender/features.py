"""HumanML3D and KIT-ML feature vectors to joint positions.

A feature frame is ``[ω, vx, vz, h, ric (J-1)x3, rot6d (J-1)x6, local velocity Jx3, contacts 4]``:
the root's turn rate about Y and its velocity in its own heading frame, its height, then the
other joints relative to the root in that frame. Decoding integrates the heading and the root
path and turns the joints back into the world, as the datasets' own ``recover_from_ric`` does;
the 6-D rotations and velocities are redundant for positions and ignored.
"""

from __future__ import annotations

import numpy as np

# Feature width -> joints: 4 + 3(J-1) + 6(J-1) + 3J + 4 = 12J - 1.
WIDTHS = {263: 22, 251: 21}


def joints_of(width: int) -> int | None:
    """The joint count of a feature vector ``width`` wide, or None if it is no known layout."""
    return WIDTHS.get(width)


_CONTACT_SLACK = 0.5  # how far outside 0..1 a foot contact may stray before the vectors look normalised


def normalised_doubt(features: np.ndarray) -> str | None:
    """What says that feature vectors (F, 12J - 1) are still normalised, or None: their last
    four values, the foot contacts, are 0 or 1 in the datasets (a model's near that), but
    (c - mean) / std falls well outside (-0.8 and 1.2 for HumanML3D's)."""
    contacts = np.asarray(features[:, -4:], np.float64)
    low, high = float(contacts.min()), float(contacts.max())
    if low >= -_CONTACT_SLACK and high <= 1 + _CONTACT_SLACK:
        return None
    return (f"its foot contacts (the last 4 values) span {low:.2f} to {high:.2f}, not 0 to 1: the vectors look "
            "normalised; pass --mean and --std (the dataset's Mean.npy and Std.npy)")


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Vectors ``v`` (..., 3) rotated by unit quaternions ``q`` (..., 4) as (w, x, y, z)."""
    w, u = q[..., :1], q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def decode(features: np.ndarray) -> np.ndarray:
    """Positions (F, J, 3) of feature vectors (F, 12J - 1), already de-normalised."""
    features = np.asarray(features, np.float64)
    joints = (features.shape[1] + 1) // 12
    # Heading: θ_0 = 0, θ_t = θ_{t-1} + ω_{t-1}; q_t = (cos θ_t, 0, sin θ_t, 0), used inverted.
    theta = np.concatenate([[0.0], np.cumsum(features[:-1, 0])])
    inverse = np.zeros((len(features), 4))
    inverse[:, 0], inverse[:, 2] = np.cos(theta), -np.sin(theta)
    # Root: p_0 = 0, p_t = p_{t-1} + q_t⁻¹ (vx_{t-1}, 0, vz_{t-1}); its height is h_t.
    step = np.zeros((len(features), 3))
    step[1:, [0, 2]] = features[:-1, 1:3]
    root = np.cumsum(_rotate(inverse, step), axis=0)
    root[:, 1] = features[:, 3]
    ric = features[:, 4 : 4 + 3 * (joints - 1)].reshape(len(features), joints - 1, 3)
    body = _rotate(inverse[:, None, :], ric)
    body[:, :, [0, 2]] += root[:, None, [0, 2]]
    return np.concatenate([root[:, None, :], body], axis=1)
