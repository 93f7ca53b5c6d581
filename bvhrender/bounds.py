"""The frame pixels a tile's figures and their shadows may touch: its *footprint*, what the
renderer restores and converts each frame (``gl/background.py``).

A capsule touches at most what its two ends project to, widened by its radius; its shadow, the
floor below those ends out to ``shadow_reach`` (the numbers of shaders/shadow_reach.glsl). The
scene works footprints out for a chunk of frames in one go (a grid of samples asks for ten a
frame, and per frame they would cost a dozen NumPy calls each); the renderer, for a tile made
without them.
"""

from __future__ import annotations

import numpy as np

from .camera import Camera
from .frame import Stage

Rect = tuple[int, int, int, int]  # x0, y0, x1, y1 in frame pixels, top-left origin

# Soft shadows straight down: parts higher than SHADOW_HEIGHT x figure size cast none, and a
# shadow reaches further from its capsule the higher it is (shaders/shadow_reach.glsl).
SHADOW_HEIGHT = 0.35
SHADOW_SPREAD = 0.30
SHADOW_BASE = 0.02

_ENDS = [0, 1, 2, 4, 5, 6]  # a.xyz and b.xyz of a capsule row (frame.ROW)
_MARGIN = 3  # pixels beyond the projected discs, for the soft edges


def clip_rect(rect, width: int, height: int) -> Rect | None:
    """``rect`` (floats allowed) cut to the frame, in whole pixels; None when nothing is left."""
    x0, y0, x1, y1 = rect
    x0, y0 = max(0, int(x0)), max(0, int(y0))
    x1, y1 = min(width, int(np.ceil(x1))), min(height, int(np.ceil(y1)))
    return (x0, y0, x1, y1) if x1 > x0 and y1 > y0 else None


def shadow_reach(radius: np.ndarray, height: np.ndarray, size: float) -> np.ndarray:
    """How far from its axis a capsule's shadow reaches on the floor (shaders/shadow_reach.glsl)."""
    return radius + SHADOW_SPREAD * np.clip(height, 0, SHADOW_HEIGHT * size) + SHADOW_BASE * size


def footprints(rows: np.ndarray, eyes: np.ndarray, camera: Camera, stage: Stage,
               viewport: tuple[int, int, int, int]) -> list[Rect | None]:
    """For each of K frames, what its capsule rows (K, M, ROW) may touch, seen by ``camera``
    moved to ``eyes`` (K, 3) (a follow camera only slides), cut to the tile ``viewport``: the
    whole tile where a capsule comes near the camera, None where nothing is drawn. Rows of alpha
    0 draw nothing and are left out; a body's shadow casters (alpha below 0) count."""
    k, m = rows.shape[:2]
    x, y, w, h = viewport
    up = np.asarray(stage.up, float)
    rot = camera.view()[:3, :3]
    ends = rows[..., _ENDS].reshape(k, 2 * m, 3)
    radius = np.repeat(rows[..., 3], 2, axis=1)
    drawn = np.repeat(rows[..., 11] != 0, 2, axis=1)
    height = ends @ up - stage.ground
    low = drawn & (height < SHADOW_HEIGHT * stage.size)  # higher parts cast no shadow
    rel = ends - np.asarray(eyes, float)[:, None, :]
    # camera space, a (K, 2M) array an axis (reductions along a contiguous last axis are fast)
    ahead = [rel @ axis for axis in rot]
    below = [a - height * u for a, u in zip(ahead, rot @ up)]  # the floor under each end
    near, lo, hi = _discs(ahead, radius, drawn, camera, (w, h))
    near_s, lo_s, hi_s = _discs(below, shadow_reach(radius, height, stage.size), low, camera, (w, h))
    near |= near_s
    lo = np.where(near[:, None], 0.0, np.maximum(np.minimum(lo, lo_s), 0.0)) + (x, y)
    hi = np.where(near[:, None], (w, h), np.minimum(np.maximum(hi, hi_s), (w, h))) + (x, y)
    out: list[Rect | None] = []
    for a, b, c, d in np.concatenate([np.floor(lo), np.ceil(hi)], axis=1).tolist():
        out.append((int(a), int(b), int(c), int(d)) if c > a and d > b else None)
    return out


def _discs(p: list[np.ndarray], reach: np.ndarray, used: np.ndarray, camera: Camera, size: tuple[int, int]):
    """For points in camera space (x, y, z: each (K, N)), each with its reach (K, N), those
    ``used``: per frame whether any comes within reach of the camera, and the corners (K, 2)
    of the box around the rest's discs on screen, in pixels of a tile of ``size``."""
    proj = camera.projection()
    depth = -p[2]
    near = (used & (depth - reach <= camera.near)).any(axis=1)
    far = used & ~near[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):  # points behind the camera are near ones
        # a sphere off the axis projects to an ellipse up to ~15% longer than its disc
        extent = reach * (abs(proj[1, 1]) * size[1] / 2 * 1.15) / (depth - reach) + _MARGIN
        screen = [(proj[i, i] * p[i] / depth + 1) * (size[i] / 2) for i in (0, 1)]
    lo = np.stack([np.where(far, s - extent, np.inf).min(axis=1, initial=np.inf) for s in screen], axis=1)
    hi = np.stack([np.where(far, s + extent, -np.inf).max(axis=1, initial=-np.inf) for s in screen], axis=1)
    return near, lo, hi
