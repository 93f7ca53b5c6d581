"""bvhrender: BVH motion capture to video and images, headless, fast and exact.

    import bvhrender
    clip = bvhrender.load("walk.bvh")           # a Clip of NumPy arrays
    xyz = clip.world_positions()                # (frames, points, 3)
    bvhrender.render(clip, "walk.mp4", style="sticks")
    for image in bvhrender.frames(clip[:10]):   # (H, W, 3) uint8
        ...
"""

from .clip import Clip, load, loads
from .errors import BVHError, BVHRenderError, OutputError, RenderError
from .options import RenderOptions
from .render import frames, render  # binds the functions over the submodule of the same name
from .skeleton import Skeleton

__version__ = "0.1.0"
__all__ = [
    "BVHError", "BVHRenderError", "Clip", "OutputError", "RenderError", "RenderOptions",
    "Skeleton", "frames", "load", "loads", "render",
]

