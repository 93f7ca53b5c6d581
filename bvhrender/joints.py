"""``JointClip``: motion given as joint positions (F, J, 3), as motion-generation models and pose
estimators write it, with a skeleton from a preset or a rig file (``skeletons.py``).

Its per-frame values are the positions themselves, flattened to (F, J*3): world positions need
no kinematics, and resampling blends positions linearly.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from . import skeletons
from .errors import InputError, OptionError
from .motion import Motion
from .options import ReadOptions
from .skeleton import Skeleton


class JointClip(Motion):
    """Joint positions ``frames`` (F, J*3) in file units, on ``skeleton`` (whose offsets are a
    rest pose made from the positions), ``frame_time`` seconds apart. ``rig_reason`` and
    ``fps_reason`` say which skeleton and frame rate were taken and why, ``doubt`` what looks
    wrong with the file's numbers (``info`` and the render's summary say them)."""

    def __init__(self, skeleton: Skeleton, frames: np.ndarray, frame_time: float, *, source: str = "<string>",
                 caption: str | None = None, part: str | None = None, rig_reason: str = "", fps_reason: str = "",
                 doubt: str | None = None):
        super().__init__(skeleton, frames, frame_time, source, width=3 * len(skeleton), caption=caption, part=part)
        self.rig_reason = rig_reason
        self.fps_reason = fps_reason
        self.doubt = doubt

    def positions_from(self, values: np.ndarray) -> np.ndarray:
        return np.asarray(values, np.float64).reshape(len(values), -1, 3)

    def blend(self, before: np.ndarray, weight: np.ndarray) -> np.ndarray:
        """Positions (K, J*3) a fraction ``weight`` of the way from frames ``before`` to the next: linearly."""
        after = np.minimum(before + 1, self.num_frames - 1)
        a, b = self.frames[before], self.frames[after]
        return a + weight[:, None] * (b - a)

    def rest_positions(self) -> np.ndarray:
        """The first frame's pose with every bone at its median length, the root where it stood
        (at the origin for a slice with no frames)."""
        out = np.zeros((len(self.names), 3))
        first = self.frames[0].reshape(-1, 3) if self.num_frames else out.copy()
        for j, p in enumerate(self.parents):  # once per skeleton; a parent precedes its children
            out[j] = first[j] if p < 0 else out[p] + self.offsets[j]
        return out

    def _derive(self, frames: np.ndarray, frame_time: float) -> JointClip:
        return JointClip(self.skeleton, frames, frame_time, source=self.source, caption=self.caption,
                         part=self.part, rig_reason=self.rig_reason, fps_reason=self.fps_reason, doubt=self.doubt)


IN_MEMORY = "<array>"  # what errors call positions that came from no file (the clip's source stays "<string>")
POSITION_LAYOUTS = "joint positions (frames, joints, 3), (frames, joints*3) or MDM's (joints, 3, frames)"
MAX_REACH = 1e15  # float64 steps an eighth of a unit here: farther out a figure is drawn coarse, then as a point
MAX_SPAN = 1e9  # as BVH's values: a motion larger than this is corrupt, and its squares overflow


def check_frames(values: np.ndarray, where: str) -> None:
    """``InputError`` for an array of frames (F, ...) with no frames, with NaN or infinite values,
    or with values past ±``MAX_REACH``, naming its shape: a file's own array is checked before
    any arithmetic, so what is wrong is said of what the file holds (and no NumPy warning)."""
    if values.shape[0] == 0:
        raise InputError(f"shape {values.shape}: no frames", where)
    flat = values.reshape(len(values), -1)
    bad = ~np.isfinite(flat).all(axis=1)
    if bad.any():
        frames = np.flatnonzero(bad)
        listed = ", ".join(map(str, frames[:5])) + (", ..." if len(frames) > 5 else "")
        raise InputError(f"shape {values.shape}: NaN or infinite values in {len(frames)} frame"
                         f"{'s' if len(frames) != 1 else ''} ({listed})", where)
    reach = float(np.abs(flat).max(initial=0.0))
    if reach > MAX_REACH:
        raise InputError(f"shape {values.shape}: {reach:.4g} is out of range (joint arrays' values must be "
                         "within ±1e15)", where)


def check_positions(positions: np.ndarray, where: str) -> None:
    """``check_frames`` for positions (F, J, 3), and ``InputError`` for a motion spanning more than
    ``MAX_SPAN`` (a figure far from the origin is fine: the scene is moved to it)."""
    check_frames(positions, where)
    span = float(np.ptp(positions, axis=(0, 1)).max()) if positions.size else 0.0
    if span > MAX_SPAN:
        raise InputError(f"shape {positions.shape}: the joints span {span:.4g} units (joint positions may span "
                         "at most 1e9)", where)


def layout(shape: tuple[int, ...]) -> str | None:
    """How an array of ``shape`` holds joint positions: "positions" (F, J, 3), "mdm" (J, 3, F),
    "flat" (F, J*3), or None."""
    if len(shape) == 3 and shape[2] == 3:
        return "positions"
    if len(shape) == 3 and shape[1] == 3:
        return "mdm"
    if len(shape) == 2 and shape[1] % 3 == 0 and shape[1] > 0:
        return "flat"
    return None


def as_positions(array: np.ndarray, where: str) -> np.ndarray:
    """Positions (F, J, 3) of joint positions in any ``layout`` (a view where one will do)."""
    array = np.asarray(array, np.float64)
    found = layout(array.shape)
    if found is None:
        raise InputError(f"shape {array.shape}: expected {POSITION_LAYOUTS}", where)
    if found == "mdm":
        return np.transpose(array, (2, 0, 1))
    return array.reshape(len(array), -1, 3) if found == "flat" else array


def point_doubt(positions: np.ndarray) -> str | None:
    """What says that (F, J, 3) positions hold no figure, or None: every joint at one point in
    every frame (a model's output of zeros, a padded sample) draws as a dot."""
    spread = float(np.ptp(positions, axis=1).max()) if positions.shape[1] > 1 else 1.0
    if spread > 1e-9 * max(1.0, float(np.abs(positions).max())):
        return None
    return "every joint is at one point in every frame: there is no figure to draw (an array of zeros?)"


def make(positions: np.ndarray, *, skeleton: str | skeletons.Rig | None = None, fps: float | None = None,
         names: Sequence[str] | None = None, source: str = "<string>", caption: str | None = None,
         part: str | None = None, doubt: str | None = None) -> JointClip:
    """A ``JointClip`` of joint positions in any ``layout``: ``skeleton`` a preset name, a rig
    file, a ``Rig`` or None (the one preset with J joints); ``fps`` the capture's rate (default
    the preset's dataset rate, else 30); ``names`` replace the rig's joint names. Errors name
    ``source``, or ``<array>`` for positions from no file."""
    where = IN_MEMORY if source == "<string>" else source
    positions = as_positions(positions, where)
    check_positions(positions, where)
    doubt = "; ".join(filter(None, (doubt, point_doubt(positions)))) or None
    if isinstance(skeleton, skeletons.Rig):
        rig, reason = skeleton, "given"
        if len(rig) != positions.shape[1]:
            raise InputError(f"has {positions.shape[1]} joints but the skeleton {rig.name!r} has {len(rig)}", where)
    else:
        rig, reason = skeletons.choose(positions.shape[1], skeleton, where)
    joint_names = tuple(rig.names if names is None else names)
    if len(joint_names) != len(rig) or not all(isinstance(n, str) for n in joint_names):
        raise OptionError("names", f"must be {len(rig)} strings, one per joint")
    if fps is None:
        given = f"{rig.name}'s dataset rate" if rig.name in skeletons.PRESETS else f"the rate {rig.name} gives"
        rate, fps_reason = rig.fps or skeletons.DEFAULT_FPS, given if rig.fps else "the default for arrays"
    else:
        rate, fps_reason = ReadOptions(input_fps=fps).input_fps, "given"
    parents = np.asarray(rig.parents, np.int64)
    n = len(rig)
    sk = Skeleton(joint_names, parents, skeletons.bone_offsets(parents, positions), np.zeros(n, bool),
                  tuple(() for _ in range(n)), np.zeros(n, np.int64))
    return JointClip(sk, positions.reshape(len(positions), -1), 1.0 / rate, source=source, caption=caption,
                     part=part, rig_reason=f"{rig.name}: {reason}", fps_reason=fps_reason, doubt=doubt)


def from_joints(positions: np.ndarray, skeleton: str | None = None, fps: float | None = None,
                names: Sequence[str] | None = None) -> JointClip:
    """Wrap an in-memory array of joint positions (F, J, 3), (F, J*3) or MDM's (J, 3, F), or a
    batch of one of them ((1, F, J, 3), as a model's output is often kept), as a file of them is
    read, as a clip: ``skeleton`` a preset (``t2m``/``humanml3d``, ``kit``, ``smpl``, ``h36m``)
    or a rig.json path (default: the preset with J joints), ``fps`` the motion's rate (default
    the dataset's), ``names`` own joint names. Errors name ``<array>``."""
    array = np.asarray(positions)
    if array.ndim == 4 and len(array) == 1:
        array = array[0]
    return make(array, skeleton=skeleton, fps=fps, names=names)
