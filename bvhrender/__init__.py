"""bvhrender: BVH motion capture to video and images, headless, fast and exact.

    import bvhrender
    clip = bvhrender.load("walk.bvh")           # a Clip of NumPy arrays (also .npy/.npz joint arrays)
    xyz = clip.world_positions()                # (frames, points, 3)
    bvhrender.render(clip, "walk.mp4", style="sticks")
    for image in bvhrender.frames(clip[:10]):   # (H, W, 3) uint8
        ...
    scene = bvhrender.prepare(clip, width=640, height=480)   # the pipeline's middle, public
    frame = scene.frame(0)                      # what the renderer draws: pure data

The names below are imported on first use, so ``import bvhrender`` (and the command line's
start) costs nothing until they are needed.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

_EXPORTS = {
    "BVHError": "errors", "BVHRenderError": "errors", "OptionError": "errors", "OutputError": "errors",
    "RenderError": "errors",
    "Clip": "clip", "loads": "clip", "load": "readers", "Samples": "readers",
    "plot_3d_motion": "compat", "JointClip": "joints", "from_joints": "joints", "Motion": "motion",
    "InputError": "errors",
    "ReadOptions": "options", "RenderOptions": "options", "Time": "options",
    "Scene": "scene", "prepare": "scene",
    "Renderer": "gl",
    "RenderStats": "pipeline", "frames": "pipeline", "render": "pipeline",
    "Skeleton": "skeleton",
    "onion": "onionskin",
}
__all__ = [
    "BVHError", "BVHRenderError", "Clip", "InputError", "JointClip", "Motion", "OptionError", "OutputError",
    "ReadOptions", "RenderError", "RenderOptions", "RenderStats", "Renderer", "Samples", "Scene", "Skeleton", "Time",
    "frames", "from_joints", "load", "loads", "onion", "plot_3d_motion", "prepare", "render",
]

if TYPE_CHECKING:  # what the lazy names are, for type checkers and editors
    from .clip import Clip, loads
    from .compat import plot_3d_motion
    from .errors import BVHError, BVHRenderError, InputError, OptionError, OutputError, RenderError
    from .gl import Renderer
    from .joints import JointClip, from_joints
    from .motion import Motion
    from .onionskin import onion
    from .options import ReadOptions, RenderOptions, Time
    from .pipeline import RenderStats, frames, render
    from .readers import Samples, load
    from .scene import Scene, prepare
    from .skeleton import Skeleton


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'bvhrender' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
