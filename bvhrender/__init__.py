"""bvhrender: BVH motion capture to video and images, headless, fast and exact.

    import bvhrender
    clip = bvhrender.load("walk.bvh")           # a Clip of NumPy arrays
    xyz = clip.world_positions()                # (frames, points, 3)
    bvhrender.render(clip, "walk.mp4", style="sticks")
    for image in bvhrender.frames(clip[:10]):   # (H, W, 3) uint8
        ...
"""

from typing import Any

from .clip import Clip, load, loads
from .errors import BVHError, BVHRenderError, OutputError, RenderError
from .options import RenderOptions
from .skeleton import Skeleton

__version__ = "0.1.0"
__all__ = [
    "BVHError", "BVHRenderError", "Clip", "OutputError", "RenderError", "RenderOptions",
    "Skeleton", "frames", "load", "loads", "render",
]


def __getattr__(name: str) -> Any:
    # The renderer pulls in moderngl and the encoder; only pay for them when rendering.
    if name in ("render", "frames"):
        from . import render as _render

        return getattr(_render, name)
    raise AttributeError(f"module 'bvhrender' has no attribute {name!r}")
