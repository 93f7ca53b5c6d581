"""Drop-in replacements for the plotting functions research code copies from repository to
repository, so that switching to bvhrender is one changed import.

``plot_3d_motion`` takes the arguments of the matplotlib function of that name in the
HumanML3D, MDM and T2M-GPT code bases (and their forks) and writes the same kind of video: the
figure followed by the camera over a floor, the title above it, ground-truth frames in a second
colour. It needs neither matplotlib nor a system ffmpeg. ``plot_3d_motion_mld`` takes the other
argument order research code copies, MLD's and MotionLCM's. Both take the control ``hint`` of
OmniControl and MotionLCM, drawn as target markers.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from . import camera, skeletons
from .errors import OptionError
from .joints import IN_MEMORY, as_positions, make
from .options import RenderOptions
from .pipeline import RenderStats, render

DPI = 100  # matplotlib's default: figsize (inches) x 100 = pixels
GENERATED, GROUND_TRUTH = "#dd5a37", "#4d84aa"  # the original's first orange and first blue
# The original scales some datasets "for visualisation" (two of them flipped, stored upside down)
# before ``radius`` sets its axis limits: radius is in those scaled units.
_FLIPPED = ("humanact12", "uestc")
_SCALE = {"kit": 0.003, "humanml": 1.3, "humanact12": 1.5, "uestc": 1.5}


def _rig(kinematic_tree: Sequence[Sequence[int]], joints: int) -> skeletons.Rig:
    """The skeleton the chains describe: a preset's of that many joints (with its joint names,
    so sides are tinted) when every bone they draw is one of its bones, in any order, and only
    its leaves go undrawn (action2motion's humanact12 chains are SMPL's; MDM draws its 24 SMPL
    joints with t2m's chains, the hands left out), else joints named by number."""
    parents = [-1] * joints
    for chain in kinematic_tree:
        chain = [int(j) for j in chain]
        for parent, child in zip(chain, chain[1:]):
            if not (0 <= parent < joints and 0 <= child < joints):
                raise OptionError("kinematic_tree", f"joint {max(parent, child)} is not among the {joints} joints")
            parents[child] = parent
    drawn = {child: parent for child, parent in enumerate(parents) if parent >= 0}
    for preset in skeletons.PRESETS.values():
        undrawn = [j for j, p in enumerate(preset.parents) if p >= 0 and j not in drawn]
        if (len(preset) == joints and drawn and all(preset.parents[c] == p for c, p in drawn.items())
                and not any(p in undrawn for p in preset.parents)):
            return preset
    names = tuple(f"joint{j}" for j in range(joints))
    skeletons.check_parents(names, tuple(parents), "kinematic_tree")
    return skeletons.Rig("kinematic_tree", names, tuple(parents))


def plot_3d_motion(save_path: str | os.PathLike, kinematic_tree: Sequence[Sequence[int]], joints: Any,
                   title: str | Sequence[str], dataset: str | None = None, figsize: tuple[float, float] = (3, 3),
                   fps: float = 120, radius: float = 3, vis_mode: str = "default", gt_frames: Sequence[int] = (),
                   hint: Any = None, **options: Any) -> RenderStats:
    """Write the motion ``joints`` (F, J, 3) as the MP4 or GIF ``save_path`` names.

    ``kinematic_tree``: the chains of joint indices drawn as lines; ``title``: the caption
    (wrapped to the width), or a list of one per frame, each shown on its frame; ``dataset``:
    the original's scale for ``radius`` (``humanact12`` and ``uestc`` are stored upside down and
    flipped, as the original does); ``figsize``: inches at 100 dpi; ``fps``: the motion's (and
    the video's) rate; ``radius``: the extent of the view, as the original's axis limits
    (widened where the motion is taller: the original draws past them); ``vis_mode``:
    ``gt`` draws the whole motion in the ground-truth colour; ``gt_frames``: frames drawn in that
    colour; ``hint``: the control points of OmniControl and MotionLCM, (F, J, 3) in the motion's
    units with zeros where a joint is not controlled (or any array of points), every one of them
    drawn as a fixed target marker on every frame, as the original scatters them.
    ``options``: any ``RenderOptions`` field, to go beyond the original (``style="bones"``,
    ``label=True``).
    """
    data = as_positions(joints, IN_MEMORY)
    if dataset in _FLIPPED:
        data = -data
    width, height = (2 * max(8, round(DPI * float(s) / 2)) for s in figsize)  # even, as H.264 needs
    clip = make(data, skeleton=_rig(kinematic_tree, data.shape[1]), fps=fps)
    # The original's axes span ``radius`` in height, but it draws past them, so a motion taller
    # than they are (a KIT body at the default radius: 0.003 x 1700 mm is 5 of its units) still
    # shows whole: the view widens to keep it the share of the frame a follow camera keeps.
    extent = max(float(radius) / _SCALE.get(dataset or "", 1.0), float(np.ptp(data[..., 1])) / camera.FOLLOW_FILL)
    distance = extent / (2 * math.tan(math.radians(camera.FOV_Y) / 2))  # a camera this far shows about that
    # The original's floor is a plain plane: no grid lines, so the floor under the moving camera
    # is drawn once
    base = RenderOptions(style="bones", width=width, height=height, camera="follow", distance=distance,
                         title=(title or None) if isinstance(title, str) else title,
                         color=GROUND_TRUTH if vis_mode == "gt" else GENERATED, up="y", grid=False)
    points = None if hint is None else _hint_points(hint)
    if points is not None:
        options.setdefault("targets", points)
    frames = sorted({int(f) for f in gt_frames})
    if frames:
        options.setdefault("highlight_frames", ",".join(f"{f}:{f + 1}" for f in frames))
        options.setdefault("highlight_color", GROUND_TRUTH)
    return render(clip, save_path, base.replace(**options))


def plot_3d_motion_mld(save_path: str | os.PathLike, joints: Any, title: str | Sequence[str],
                       figsize: tuple[float, float] = (3, 3), fps: float = 120, radius: float = 3,
                       kinematic_tree: Sequence[Sequence[int]] = skeletons.T2M_CHAINS, hint: Any = None,
                       **options: Any) -> RenderStats:
    """``plot_3d_motion`` called as MLD's and MotionLCM's copy is: the joints and title first,
    the chains (t2m's unless given) by keyword, the motion scaled by 1.3 before ``radius``
    applies, as HumanML3D's (``dataset="humanml"``); MotionLCM's control ``hint`` drawn as
    ``plot_3d_motion`` draws it."""
    return plot_3d_motion(save_path, kinematic_tree, joints, title, dataset="humanml", figsize=figsize, fps=fps,
                          radius=radius, hint=hint, **options)


def _hint_points(hint: Any) -> np.ndarray | None:
    """The points (K, 3) of a control ``hint``: all of its points but the all-zero ones, which
    the original takes for "no control here" (its mask is a zero sum of the three coordinates);
    None for none."""
    try:
        points = np.asarray(hint, np.float64)
    except (ValueError, TypeError) as e:  # ragged lists, text
        raise OptionError("hint", f"expected control points (..., 3) of numbers: {' '.join(str(e).split())}") from None
    if points.ndim < 1 or points.shape[-1] != 3:
        raise OptionError("hint", f"expected control points (..., 3), got shape {points.shape}")
    points = points.reshape(-1, 3)
    points = points[points.sum(axis=1) != 0]
    return points if len(points) else None
