"""Where the floor is, from each frame's lowest point: ``--floor lowest`` (under the lowest point
of the whole clip) or ``auto`` (the level the feet stand on).

``auto`` looks only at frames where the lowest point is planted, moving along the floor slower
than ``PLANTED`` figure sizes a second (a standing foot, not one swinging or a figure falling),
and takes a low percentile of those heights: a capture whose feet drift down in a few frames (or
a take with a glitch) keeps its floor where the feet stand in most, instead of under the worst.
Pure NumPy.
"""

from __future__ import annotations

import numpy as np

PLANTED = 0.25  # figure sizes a second: slower than this, the lowest point stands on the floor
PERCENTILE = 20  # of the planted heights: a drift through the floor in up to a fifth of them is ignored
_MIN_PLANTED = 3  # fewer planted frames than this say nothing: the lowest point it is


def lowest_points(pos: np.ndarray, up: np.ndarray, before: np.ndarray | None) -> np.ndarray:
    """Per frame of ``pos`` (K, N, 3): the lowest point's height along ``up`` and how far it
    moved along the floor since the frame before (``before`` (N, 3): the frame before the first;
    None: the first frame has not moved), as (K, 2)."""
    height = pos @ up
    j = np.argmin(height, axis=1)
    k = np.arange(len(pos))
    prev = np.concatenate([pos[:1] if before is None else before[None], pos[:-1]])
    step = pos[k, j] - prev[k, j]
    step -= np.outer(step @ up, up)
    return np.stack([height[k, j], np.linalg.norm(step, axis=1)], axis=1)


def level(lowest: np.ndarray, size: float, fps: float, rule: str = "auto") -> float:
    """The floor's height under the frames' lowest points (``lowest_points``) of a figure of
    ``size`` played at ``fps``: ``"lowest"`` the lowest of all, ``"auto"`` see the module."""
    heights, moved = lowest[:, 0], lowest[:, 1]
    if rule == "auto":
        planted = heights[moved < PLANTED * size / fps]
        if len(planted) >= _MIN_PLANTED:
            return float(np.percentile(planted, PERCENTILE))
    return float(heights.min())
