"""Overlays as more capsule rows in the figure's own impostor pass: foot contacts, trails,
highlighted joints and frames, target points. Pure NumPy, per chunk of output frames.

``Overlays(scene)`` is made once per scene: it reads what it needs of every output frame in one
chunked pass (the few points it tracks, not whole poses) and resolves names against each
skeleton, so a joint a skeleton lacks fails before any frame is drawn. ``add(chunk, rows)`` then
recolours each clip's figure rows (planted and skating feet, highlights) and appends its overlay
rows. Every overlay array has a fixed width per chunk; rows not shown on a frame have alpha 0,
which the renderer skips. Translucent rows (alpha under 1) cast no shadow.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import contacts
from .frame import ROW
from .options import RenderOptions

PLANTED = (0.30, 0.85, 0.45)  # a foot planted on the floor, and its mark there
SKATING = (0.95, 0.28, 0.25)  # a foot in contact but sliding
MARK_ALPHA = 0.8
# Sizes as fractions of the figure size.
MARK_RADIUS = 0.011
LIFT = 0.002  # floor marks and the root's trail sit this far over the floor


def wanted(o: RenderOptions) -> bool:
    """Whether ``o`` asks for any overlay."""
    return bool(o.contacts or o.trail or o.highlight or o.highlight_frames or o.targets)


def row_block(count: int, frames: int) -> np.ndarray:
    """(frames, count, ROW) float32 zeros: rows not drawn until given an alpha."""
    return np.zeros((frames, count, ROW), np.float32)


def on_floor(p: np.ndarray, up: np.ndarray, height: float) -> np.ndarray:
    """Points moved along ``up`` to ``height``."""
    return p - (p @ up - height)[..., None] * up


@dataclass
class _Feet:
    """One clip's feet as drawn: which figure rows each colours, the states per output frame,
    and each frame's floor mark (heel and toe on the floor where the planted run began)."""

    rows: list[np.ndarray]  # per foot, (M,) bool over the figure's rows
    planted: np.ndarray  # (F, K) bool
    skating: np.ndarray  # (F, K) bool
    mark_a: np.ndarray  # (F, K, 3)
    mark_b: np.ndarray  # (F, K, 3)


class Overlays:
    """The overlays of one scene (see the module)."""

    def __init__(self, scene):
        self.scene = scene
        o = scene.options
        self.up = np.asarray(scene.upv, float)
        self.grounds = [next(v.stage.ground for v in scene.views if i in v.clips) for i in range(len(scene.clips))]
        self.sizes = [max(v.stage.size for v in scene.views if i in v.clips) for i in range(len(scene.clips))]
        self.feet = [self._feet(i) if o.contacts else None for i in range(len(scene.clips))]

    # -- made once -----------------------------------------------------------------------------
    def _track(self, i: int, points: list[int]) -> np.ndarray:
        """Positions (F, P, 3) of clip ``i``'s ``points`` at every output frame, in the scene's axes."""
        n = self.scene.length
        out = np.empty((n, len(points), 3))
        for s in range(0, n, 4096):
            out[s : s + 4096] = self.scene.positions(i, np.arange(s, min(s + 4096, n)))[:, points]
        return out

    def _feet(self, i: int) -> _Feet | None:
        scene, clip = self.scene, self.scene.clips[i]
        fig = scene.figures[i]
        sample = scene.positions(i, np.unique(np.linspace(0, scene.length - 1, min(scene.length, 64)).astype(int)))
        feet = contacts.find_feet(clip.names, clip.parents, sample, self.up)
        if not feet:
            return None
        # The heel is the foot's top point; the toe its point farthest from it.
        toes = [f.points[int(np.argmax(np.linalg.norm(sample[0, list(f.points)] - sample[0, f.points[0]], axis=1)))]
                for f in feet]
        track = self._track(i, [f.points[0] for f in feet] + toes)
        k = len(feet)
        found = contacts.detect(track[:, :k], feet, self.up, scene.fps, clip.figure_height())
        planted = found.planted
        f = np.arange(len(planted))[:, None]
        begins = planted & ~np.concatenate([np.zeros_like(planted[:1]), planted[:-1]])
        start = np.maximum.accumulate(np.where(begins, f, 0), axis=0)  # where each planted run began
        floor = self.grounds[i] + LIFT * self.sizes[i]
        ends = on_floor(np.take_along_axis(track, np.concatenate([start, start], axis=1)[:, :, None], axis=0),
                        self.up, floor)
        rows = [np.isin(fig.a, foot.points) for foot in feet]
        return _Feet(rows, planted, found.skating, ends[:, :k], ends[:, k:])

    # -- per chunk -----------------------------------------------------------------------------
    def add(self, chunk: np.ndarray, rows: list[np.ndarray]) -> list[np.ndarray]:
        """Each clip's figure rows (C, M, ROW) for output frames ``chunk``, recoloured, with its
        overlay rows appended."""
        out = []
        for i, fig_rows in enumerate(rows):
            extra = []
            feet = self.feet[i]
            if feet is not None:
                extra.append(self._contacts(feet, chunk, fig_rows, self.sizes[i]))
            out.append(np.concatenate([fig_rows, *extra], axis=1) if extra else fig_rows)
        return out

    def _contacts(self, feet: _Feet, chunk: np.ndarray, fig_rows: np.ndarray, size: float) -> np.ndarray:
        """Planted and skating feet recoloured in ``fig_rows``; the floor marks of planted feet."""
        planted, skating = feet.planted[chunk], feet.skating[chunk]
        for k, sel in enumerate(feet.rows):
            for state, color in ((planted[:, k], PLANTED), (skating[:, k], SKATING)):
                fig_rows[np.ix_(state, sel, [8, 9, 10])] = color
        marks = row_block(planted.shape[1], len(chunk))
        marks[:, :, 0:3] = feet.mark_a[chunk]
        marks[:, :, 3] = MARK_RADIUS * size
        marks[:, :, 4:7] = feet.mark_b[chunk]
        marks[:, :, 8:11] = PLANTED
        marks[:, :, 11] = np.where(planted, MARK_ALPHA, 0.0)
        return marks


def visible(rows: np.ndarray) -> np.ndarray:
    """A frame's rows (M, ROW) without those not drawn (alpha 0)."""
    return rows[rows[:, 11] > 0]

