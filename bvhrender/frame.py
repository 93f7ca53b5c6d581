"""What one output frame is, as plain data: the renderer draws a ``Frame`` and knows nothing
else of clips, cameras or options. No GL here; a ``Scene`` makes these (``Scene.frame``).

A frame is tiles (views, each with its camera, its figures' capsule rows and its floor) and
labels. Coordinates are the scene's: the up axis is +Y or +Z, lengths in file units.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .camera import Camera

ROW = 12  # float32s per capsule instance: a.xyz, radius, b.xyz, depth bias, r, g, b, alpha
# (alpha 0: not drawn; below 0: not drawn but casting its shadow, a body's capsule)


@dataclass(frozen=True)
class Stage:
    """What stays the same for a whole render in one tile: colours, the floor, the scale."""

    background: tuple[float, float, float]
    up: tuple[float, float, float]
    ground: float  # floor height along ``up``
    spacing: float  # grid step
    size: float  # figure size: shadow softness, fog reach
    min_px: float = 0.0  # thinnest drawn radius in pixels (sticks stay visible when small)
    bones: bool = True  # bones cast the shadows (the balls on them add nothing but cost)
    grid: bool = True  # grid lines on the floor


@dataclass(frozen=True, eq=False)
class BodyPose:
    """A skinned body in one frame: its mesh (``body.model.BodyMesh``, made once per skeleton),
    the bone transforms of a whole chunk of frames as dual quaternions (K, N, 8) float32 (one
    array shared by the chunk's frames, so the renderer uploads it once) and this frame's row;
    ``tints``, if any, the overlays' colours of the chunk's joints (K, N, 4) float32: RGB and an
    alpha of 1 where a joint takes one (highlights, planted and skating feet), 0 where not."""

    mesh: Any
    bones: np.ndarray
    row: int
    tints: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class Tile:
    """One view in the frame: where it sits (x, y from the top, width, height, in pixels), its
    camera, its capsule rows (M, ROW) float32 sorted back to front, the floor point where the
    fog is thinnest and the fog's radius there, its stage, its skinned bodies (whose shadows
    and footprint come from capsule rows that draw nothing: alpha below 0), and, when it shows
    several clips, each one's rows again (``apart``, in any order): the pixels each may touch
    are bounded apart, not as one rectangle around them all.

    A scene's tiles also carry those pixels as it worked them out for a chunk of frames at once
    (``bounds``); a tile made or copied by hand (``dataclasses.replace``) does not, and the
    renderer works them out."""

    viewport: tuple[int, int, int, int]
    camera: Camera
    rows: np.ndarray
    centre: tuple[float, float, float]
    fade: float
    stage: Stage
    bodies: tuple[BodyPose, ...] = ()
    apart: tuple[np.ndarray, ...] = ()

    @property
    def bounds(self) -> tuple[tuple[int, int, int, int], ...] | None:
        """The frame pixels its figures and shadows may touch, a rectangle per clip with anything
        drawn (``bounds.footprints``), if its scene gave them (``with_bounds``)."""
        return self.__dict__.get("_bounds")

    def with_bounds(self, rects: tuple[tuple[int, int, int, int], ...]) -> Tile:
        """This tile, carrying ``rects`` as its ``bounds`` (not a field: a copy made with other
        rows or another camera must not keep them)."""
        object.__setattr__(self, "_bounds", rects)
        return self


@dataclass(frozen=True, eq=False)
class Label:
    """Text coverage (h, w) float32 with its top-left corner at (x, y) in frame pixels.

    ``fixed``: this very object comes in every frame of the render (a name, a caption, not a
    frame stamp), or of a stretch of it (a title that changes partway), so the renderer may keep
    it in its cached background and draw it only when a figure comes over it."""

    mask: np.ndarray
    x: int
    y: int
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    shadow: int = 1  # drop-shadow offset in pixels
    fixed: bool = False

    @property
    def rect(self) -> tuple[int, int, int, int]:
        """(x0, y0, x1, y1): the pixels the label and its shadow may touch."""
        h, w = self.mask.shape
        return self.x, self.y, self.x + w + self.shadow, self.y + h + self.shadow


@dataclass(frozen=True, eq=False)
class Frame:
    """Output frame ``index`` of a render: ``width`` x ``height`` pixels, ``msaa`` samples (0:
    the impostors' own anti-aliasing only), its tiles and labels."""

    index: int
    width: int
    height: int
    msaa: int
    tiles: tuple[Tile, ...]
    labels: tuple[Label, ...] = ()
