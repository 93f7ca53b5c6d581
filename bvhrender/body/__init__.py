"""``--style body``: a smooth skinned figure made once per skeleton, deformed on the GPU.

    profile   the capsules a skeleton's body is made of, by the joints' roles (from their names)
    surface   their smooth union as a closed mesh (signed distances, surface nets)
    skin      each vertex's joints and weights, texture coordinates, silhouette edges
    pose      per-frame bone transforms: dual quaternions; swing transforms for joint positions
              (clips of joint arrays have no rotations)
    model     ``Body``: the mesh, the shadow capsules, the transforms in a scene's axes
    texture   reading the image ``--texture`` wraps around the body

Pure NumPy; the GL pass is ``gl/body.py`` with ``shaders/body.*.glsl``.
"""

from __future__ import annotations

import numpy as np

from ..clip import Clip
from .model import Body, BodyMesh, bind_pose
from .pose import swing_transforms
from .surface import cells_for
from .texture import load_texture

__all__ = ["Body", "BodyMesh", "for_clip", "load_texture", "transforms"]


def bind_world(clip) -> np.ndarray:
    """The world transforms (N, 4, 4) of the pose a clip's body is made in: for BVH the rest pose
    or the first frame (``model.bind_pose``); for joint positions their rest pose (the first
    frame's directions, the median bone lengths), unturned."""
    rest = clip.rest_positions()
    if isinstance(clip, Clip):
        first = clip.world_transforms(np.arange(1))[0]
        if not bind_pose(rest, first[:, :3, 3], clip.parents):
            return first
    out = np.tile(np.eye(4), (len(rest), 1, 1))
    out[:, :3, 3] = rest  # every channel zero: no rotation anywhere
    return out


def for_clip(clip, to_scene: np.ndarray, up: np.ndarray, side: np.ndarray, color, texture=None, *,
             height: int = 720) -> Body:
    """The body of ``clip`` for a scene whose axes are ``to_scene`` (4, 4) @ the file's, drawn
    in frames ``height`` pixels tall."""
    return Body(clip.skeleton, bind_world(clip), up, to_scene, side, color, texture, cells_for(height))


def transforms(clip, before: np.ndarray, weight: np.ndarray, resampled: bool) -> np.ndarray:
    """World transforms (K, N, 4, 4) in the file's axes at frames ``before`` (K,), or, where the
    output clock falls between frames, ``weight`` of the way to the next (``blend``): the BVH's
    own, or for joint positions the swing transforms from the rest pose (``pose``)."""
    if isinstance(clip, Clip):
        return clip.world_transforms(before) if not resampled else clip.transforms_from(clip.blend(before, weight))
    positions = clip.world_positions(before) if not resampled else clip.positions_from(clip.blend(before, weight))
    return swing_transforms(clip.parents, clip.rest_positions(), positions)
