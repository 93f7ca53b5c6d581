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

from .. import figure
from ..clip import Clip
from .model import Body, BodyMesh, bind_pose
from .pose import swing_transforms
from .surface import cells_for
from .texture import load_texture

__all__ = ["Body", "BodyMesh", "for_clip", "load_texture", "transforms"]


_BIND_SAMPLES = 9  # frames of a BVH looked at for a bind pose with the limbs apart
# ``spread`` of a rest pose with the arms at the sides, below which a wider frame binds instead:
# on the corpus, T-poses measure 0.22-0.30, A-poses 0.11-0.18, arms hanging 0.03-0.06 (there a
# frame's bind fixes the fused arms; elsewhere the rest pose binds better than a bent frame)
_NARROW = 0.08


def bind_world(clip) -> np.ndarray:
    """The world transforms (N, 4, 4) of the pose a clip's body is made in: for BVH the rest pose
    or the first frame (``model.bind_pose``), unless, in a figure with limbs (left and right
    sides), that hangs the arms (``spread`` under ``_NARROW``) and a frame holds them clearly
    farther apart: a surface made with the arms at the sides fuses them to the torso; for joint
    positions their rest pose (the first frame's directions, the median bone lengths), unturned."""
    rest = clip.rest_positions()
    out = np.tile(np.eye(4), (len(rest), 1, 1))
    out[:, :3, 3] = rest  # every channel zero: no rotation anywhere
    if not isinstance(clip, Clip):
        return out
    frames = clip.world_transforms(np.unique(np.linspace(0, len(clip) - 1, _BIND_SAMPLES).astype(int)))
    bind = out if bind_pose(rest, frames[0][:, :3, 3], clip.parents) else frames[0]
    if not (figure.sides(clip.names, clip.parents) == figure.LEFT).any():
        return bind
    widths = [spread(f[:, :3, 3], clip.up_vector()) for f in frames]
    if spread(bind[:, :3, 3], clip.up_vector()) >= min(_NARROW, 0.9 * max(widths)):
        return bind
    return frames[int(np.argmax(widths))]  # the first of the widest


def spread(points: np.ndarray, up: np.ndarray) -> float:
    """How far a pose's points (N, 3) lie from the vertical through the first (the root), on
    average, as a share of the pose's height: a T-pose's arms make it wide, arms at the sides
    narrow."""
    offsets = points - points[0]
    across = offsets - np.outer(offsets @ up, up)
    return float(np.linalg.norm(across, axis=1).mean()) / max(float(np.ptp(points @ up)), 1e-12)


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
