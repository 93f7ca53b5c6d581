"""``Motion``: what every clip is, whatever it was read from: a skeleton's points, per-frame
values (F, C), a frame time and where it came from.

Two kinds exist: ``clip.Clip`` (BVH: channel values, world positions by forward kinematics) and
``joints.JointClip`` (joint-position arrays: the values are the positions). Everything below the
readers (the scene, cameras, figures, ``info``, ``check``) uses only what is defined here.
Derived values (bounds, up axis, size) are computed in chunks of frames, so a 100,000-frame
capture never needs all its positions in memory at once.
"""

from __future__ import annotations

from functools import cached_property
from pathlib import Path

import numpy as np

from . import timeline
from .errors import OptionError
from .options import RenderOptions, Time
from .skeleton import Skeleton

CHUNK_FRAMES = 2048  # keeps FK scratch (N x 3 x 3 x chunk doubles) to a few tens of MB
_SAMPLE_FRAMES = 256  # frames looked at to guess the up axis and the figure's size
MAX_RESAMPLED_VALUES = 2**27  # values a resampled copy may hold (1 GiB); a render streams instead


class Motion:
    """One motion: ``skeleton``, ``frames`` (F, C) per-frame values, ``frame_time`` in seconds,
    ``source`` (a path, or ``<string>``), an optional ``caption`` (a generated sample's prompt)
    and ``part`` (which sample of a file of several).

    Subclasses say how values become positions (``positions_from``), how two frames blend
    (``blend``), what the rest pose is and how a copy with other frames is made (``_derive``).
    """

    doubt: str | None = None  # what looks wrong with the file's numbers (a JointClip's), said to the user

    def __init__(self, skeleton: Skeleton, frames: np.ndarray, frame_time: float, source: str, *, width: int,
                 caption: str | None = None, part: str | None = None):
        frames = np.ascontiguousarray(frames, dtype=np.float64)
        if frames.ndim != 2 or frames.shape[1] != width:
            raise OptionError("frames", f"must be (F, {width}), got {frames.shape}")
        frames.flags.writeable = False  # slices and resampled copies share them
        self.skeleton = skeleton
        self.frames = frames
        self.frame_time = float(frame_time)
        self.source = str(source)
        self.caption = caption
        self.part = part  # which sample of a file of several ("03"), for names

    # -- what a kind of motion defines --------------------------------------------------------
    def positions_from(self, values: np.ndarray) -> np.ndarray:
        """World positions (F, N, 3) of per-frame values (F, C): this clip's frames or blends of
        them (``blend``)."""
        raise NotImplementedError

    def blend(self, before: np.ndarray, weight: np.ndarray) -> np.ndarray:
        """Values (K, C) a fraction ``weight`` (K,) of the way from frames ``before`` (K,) to the
        frames after them."""
        raise NotImplementedError

    def rest_positions(self) -> np.ndarray:
        """Positions (N, 3) of the skeleton's rest pose."""
        raise NotImplementedError

    def _derive(self, frames: np.ndarray, frame_time: float) -> Motion:
        raise NotImplementedError

    # -- what the skeleton and the file say ---------------------------------------------------
    names = property(lambda self: self.skeleton.names)
    parents = property(lambda self: self.skeleton.parents)
    offsets = property(lambda self: self.skeleton.offsets)
    is_end_site = property(lambda self: self.skeleton.is_end_site)

    @property
    def name(self) -> str:
        """The file's stem (with ``_part`` for a sample of several), for labels and output
        names; ``clip`` for text that came from no file."""
        stem = Path(self.source).stem if self.source != "<string>" else "clip"
        return stem if self.part is None else f"{stem}_{self.part}"

    @property
    def num_frames(self) -> int:
        return self.frames.shape[0]

    def __len__(self) -> int:
        return self.num_frames

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time

    @property
    def duration(self) -> float:
        """Seconds the clip plays: one frame time per frame."""
        return self.num_frames * self.frame_time

    def __repr__(self) -> str:
        return (f"<{type(self).__name__} {self.name!r}: {len(self.names)} points, {self.num_frames} frames "
                f"at {self.fps:.6g} fps>")

    # -- positions ----------------------------------------------------------------------------
    def world_positions(self, frames: slice | np.ndarray | None = None) -> np.ndarray:
        """World positions (F, N, 3) float64 of the chosen frames (default all), file units and axes."""
        return self.positions_from(self._selected(frames))

    def _selected(self, frames: slice | np.ndarray | None) -> np.ndarray:
        if frames is None or isinstance(frames, slice):
            return self.frames if frames is None else self.frames[frames]
        index = np.asarray(frames)
        index = index.astype(np.int64) if index.size == 0 else index  # [] is float
        if index.ndim != 1 or index.dtype.kind not in "iu":
            raise OptionError("frames", "select frames with a slice or an array of frame indices, not "
                                        f"{type(frames).__name__} {frames!r:.40}")
        if index.size and not (-self.num_frames <= index.min() and index.max() < self.num_frames):
            bad = int(index.max() if index.max() >= self.num_frames else index.min())
            raise OptionError("frames", f"frame {bad} is outside the clip's {self.num_frames} frames")
        return self.frames[index]

    @property
    def _posed(self) -> bool:
        """False when every frame is the rest pose (no frames, or no values that move anything)."""
        return self.num_frames > 0 and self.frames.shape[1] > 0

    @cached_property
    def _bounds(self) -> np.ndarray:
        if not self._posed:
            rest = self.rest_positions()
            return np.stack([rest.min(axis=0), rest.max(axis=0)])
        lo = np.full(3, np.inf)
        hi = np.full(3, -np.inf)
        for start in range(0, self.num_frames, CHUNK_FRAMES):
            pos = self.world_positions(slice(start, start + CHUNK_FRAMES))
            lo = np.minimum(lo, pos.min(axis=(0, 1)))
            hi = np.maximum(hi, pos.max(axis=(0, 1)))
        return np.stack([lo, hi])

    def bounds(self) -> np.ndarray:
        """(2, 3): the min and max corner of the box holding every point in every frame."""
        return self._bounds.copy()

    def _sample_positions(self) -> np.ndarray:
        if not self._posed:
            return self.rest_positions()[None]
        picks = np.unique(np.linspace(0, self.num_frames - 1, min(self.num_frames, _SAMPLE_FRAMES)).astype(int))
        return self.world_positions(picks)

    @cached_property
    def _extents(self) -> np.ndarray:
        pos = self._sample_positions()
        return np.median(pos.max(axis=1) - pos.min(axis=1), axis=0)

    @cached_property
    def _up(self) -> tuple[str, bool]:
        """(axis, upside down): see ``up_axis`` and ``upside_down``."""
        head, feet = head_and_feet(self.skeleton)
        if head is not None and feet:
            pos = self._sample_positions()
            rise = np.median(pos[:, head] - pos[:, feet].mean(axis=1), axis=0)
            axis = 2 if abs(rise[2]) > abs(rise[1]) else 1
            return "yz"[axis - 1], bool(rise[axis] < 0)
        extents = self._extents
        return ("z" if extents[2] > extents[1] else "y"), False

    def up_axis(self) -> str:
        """"y" or "z": the direction from the feet to the head where the names show them, else
        the axis along which the figure is, frame by frame, the taller (median)."""
        return self._up[0]

    def upside_down(self) -> bool:
        """Whether the names show the head below the feet along ``up_axis`` (a pose estimator's
        camera coordinates, Y pointing down): a render turns the figure upright."""
        return self._up[1]

    def up_vector(self) -> np.ndarray:
        """The direction from the feet to the head: ``up_axis``'s unit vector, negated when
        ``upside_down``."""
        v = np.zeros(3)
        v["xyz".index(self.up_axis())] = -1.0 if self.upside_down() else 1.0
        return v

    def figure_height(self) -> float:
        """The figure's typical size along its up axis (median over frames), in file units."""
        extents = self._extents
        return float(extents[2] if self.up_axis() == "z" else extents[1])

    # -- new clips from this one --------------------------------------------------------------
    def __getitem__(self, key: slice) -> Motion:
        """Frames ``key`` (a slice; a step keeps every step-th frame at step times the frame time)."""
        if not isinstance(key, slice):
            raise OptionError("key", f"index a {type(self).__name__} with a slice, e.g. clip[10:100]")
        step = key.step or 1
        if step <= 0:
            raise OptionError("key", f"a {type(self).__name__} slice needs a positive step")
        return self._derive(self.frames[key], self.frame_time * step)

    def select(self, start: Time | int | float | str | None = None,
               end: Time | int | float | str | None = None) -> Motion:
        """Frames from ``start`` up to, not including, ``end``: each a frame number (``120``) or
        seconds (``2.5``, ``"2.5s"``); see ``options.Time``."""
        if start is None and end is None:
            return self
        span = timeline.select(self.num_frames, self.frame_time,
                               None if start is None else Time.parse(start, "start"),
                               None if end is None else Time.parse(end, "end"))
        return self[span.first : span.first + span.count]

    def resample(self, fps: float) -> Motion:
        """The motion sampled at ``fps`` over the same time span, frames blended as ``blend``
        does. A render resamples as it goes and needs no copy; this one is refused past
        ``MAX_RESAMPLED_VALUES``."""
        fps = RenderOptions(fps=fps).fps  # validated as everywhere
        if len(self) == 0:
            return self._derive(self.frames, 1.0 / fps)
        span = timeline.select(self.num_frames, self.frame_time, fps=fps)
        if span.length * max(self.frames.shape[1], 1) > MAX_RESAMPLED_VALUES:
            raise OptionError("fps", f"resampling to {fps:g} fps makes {span.length:,} frames, too many to hold; "
                                     "render the clip at that rate instead (it streams)")
        if not span.resampled:
            return self._derive(self.frames, 1.0 / fps)
        out = np.empty((span.length, self.frames.shape[1]))
        for s in range(0, span.length, CHUNK_FRAMES):
            out[s : s + CHUNK_FRAMES] = self.blend(*span.sources(np.arange(s, min(s + CHUNK_FRAMES, span.length))))
        return self._derive(out, 1.0 / fps)


def head_and_feet(skeleton: Skeleton) -> tuple[int | None, list[int]]:
    """The first joint named like a head, and every joint named like a foot, ankle or toe."""
    head, feet = None, []
    for i, name in enumerate(skeleton.names):
        if skeleton.is_end_site[i]:
            continue
        base = name.rsplit(":", 1)[-1].lower()  # "mixamorig:Head" -> "head"
        if head is None and base.startswith("head"):
            head = i
        elif any(word in base for word in ("foot", "ankle", "toe")):
            feet.append(i)
    return head, feet

