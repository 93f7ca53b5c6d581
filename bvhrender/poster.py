"""A clip's poster: its middle output frame as a small PNG, for the gallery's cards.

``batch --gallery`` writes one beside each output: ``a/b.mp4`` (or ``a/b.gif``, or the PNG
sequence folder ``a/b/``) gets ``a/b.poster.png``.
"""

from __future__ import annotations

import os

import numpy as np

from . import files
from .clip import Clip
from .gl import Renderer
from .options import RenderOptions
from .scene import Scene

SUFFIX = ".poster.png"
WIDTH = 320  # pixels at most: a card shows it at about 260


def path_for(target: str | os.PathLike, suffix: str) -> str:
    """The poster of the output ``target`` (a video, or a sequence's folder), whose extension is ``suffix``."""
    target = os.fspath(target)
    return (target[: len(target) - len(suffix)] if suffix else target) + SUFFIX


def shrink(image: np.ndarray, width: int = WIDTH) -> np.ndarray:
    """``image`` (H, W, C) uint8 reduced by the smallest whole factor that makes it at most
    ``width`` wide, each pixel the mean of its block (a box filter: no aliasing of thin bones)."""
    h, w = image.shape[:2]
    k = -(-w // width)
    if k <= 1:
        return image
    blocks = image[: h // k * k, : w // k * k].reshape(h // k, k, w // k, k, -1).astype(np.float32)
    return (blocks.mean(axis=(1, 3)) + 0.5).astype(np.uint8)


def write(target: str | os.PathLike, clip: Clip, options: RenderOptions, renderer: Renderer,
          max_fps: float | None = None) -> None:
    """Render ``clip``'s middle output frame (of the scene ``render`` drew, so ``max_fps`` as it
    had) with ``renderer`` and write it, shrunk, to ``target`` atomically."""
    scene = Scene([clip], options, max_fps=max_fps)
    if scene.length == 0:
        return
    renderer.resize(options.width, options.height, options.msaa)
    renderer.draw(next(iter(scene.frames([scene.length // 2]))))
    files.write_png(target, shrink(renderer.rgb()))
