"""``Clip``: a skeleton, its per-frame channel values and a frame time, as arrays.

Everything derived (world positions, bounds, the up axis) is computed from these on demand, in
chunks of frames so a 100,000-frame capture never needs all its transforms in memory at once.
"""

from __future__ import annotations

import os
from functools import cached_property
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from . import bvh, timeline
from .errors import OptionError
from .kinematics import (
    euler_to_matrix,
    forward_kinematics,
    matrix_to_euler,
    matrix_to_quaternion,
    position_readings,
    quaternion_to_matrix,
    rotation_columns,
    slerp,
)
from .options import ReadOptions, Time
from .skeleton import Skeleton

CHUNK_FRAMES = 2048  # keeps FK scratch (N x 3 x 3 x chunk doubles) to a few tens of MB
_SAMPLE_FRAMES = 256  # frames looked at to guess the up axis and the figure's size
MAX_RESAMPLED_VALUES = 2**27  # channel values a resampled copy may hold (1 GiB); a render streams instead


class Clip:
    """One capture: ``skeleton``, ``frames`` (F, C) channel values, ``frame_time`` in seconds.

    ``position_readings`` says, per joint with position channels and a non-zero OFFSET, whether
    they add to the OFFSET or replace it; it is decided once for the whole capture, so slices
    and resampled copies read their positions the same way.
    """

    def __init__(
        self,
        skeleton: Skeleton,
        frames: np.ndarray,
        frame_time: float,
        *,
        positions: str = "auto",
        source: str = "<string>",
        readings: dict[str, str] | None = None,
    ):
        ReadOptions(positions=positions)  # validates it
        frames = np.ascontiguousarray(frames, dtype=np.float64)
        if frames.ndim != 2 or frames.shape[1] != skeleton.num_channels:
            raise OptionError("frames", f"must be (F, {skeleton.num_channels}), got {frames.shape}")
        frames.flags.writeable = False
        self.skeleton = skeleton
        self.frames = frames
        self.frame_time = float(frame_time)
        self.source = str(source)
        self.position_readings = (dict(readings) if readings is not None
                                  else position_readings(skeleton, frames, positions))

    # -- what the file says ------------------------------------------------------------------
    names = property(lambda self: self.skeleton.names)
    parents = property(lambda self: self.skeleton.parents)
    offsets = property(lambda self: self.skeleton.offsets)
    is_end_site = property(lambda self: self.skeleton.is_end_site)

    @property
    def name(self) -> str:
        """The file's stem, for labels; ``clip`` for text that came from no file."""
        return Path(self.source).stem if self.source != "<string>" else "clip"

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
        return (
            f"<Clip {self.name!r}: {len(self.names)} points, {self.num_frames} frames "
            f"at {self.fps:.6g} fps>"
        )

    # -- kinematics ------------------------------------------------------------------------
    def world_positions(self, frames: slice | np.ndarray | None = None) -> np.ndarray:
        """World positions (F, N, 3) float64 of the chosen frames (default all), file units and axes."""
        return self._world(frames, transforms=False)

    def world_transforms(self, frames: slice | np.ndarray | None = None) -> np.ndarray:
        """World transforms (F, N, 4, 4) float64 of the chosen frames (default all)."""
        return self._world(frames, transforms=True)

    def positions_from(self, values: np.ndarray) -> np.ndarray:
        """World positions (F, N, 3) of channel values (F, C): this clip's frames or blends of
        them (``blend``)."""
        return self._world_of(np.asarray(values, np.float64), transforms=False)

    def transforms_from(self, values: np.ndarray) -> np.ndarray:
        """World transforms (F, N, 4, 4) of channel values (F, C), as ``positions_from``."""
        return self._world_of(np.asarray(values, np.float64), transforms=True)

    def _world(self, frames: slice | np.ndarray | None, transforms: bool) -> np.ndarray:
        values = self.frames if frames is None else self.frames[frames]
        if values.ndim == 1:
            raise OptionError("frames", "select frames with a slice or an array of indices, not a single int")
        return self._world_of(values, transforms)

    def _world_of(self, values: np.ndarray, transforms: bool) -> np.ndarray:
        n = len(self.names)
        out = np.empty((len(values), n, 4, 4) if transforms else (len(values), n, 3))
        for start in range(0, len(values), CHUNK_FRAMES):
            chunk = values[start : start + CHUNK_FRAMES]
            pos, rot = forward_kinematics(self.skeleton, chunk, self.position_readings, rotations=transforms)
            if transforms:
                block = out[start : start + len(chunk)]
                block[:, :, :3, :3] = rot.transpose(3, 0, 1, 2)
                block[:, :, :3, 3] = pos.transpose(2, 0, 1)
                block[:, :, 3, :] = (0.0, 0.0, 0.0, 1.0)
            else:
                out[start : start + len(chunk)] = pos.transpose(2, 0, 1)
        return out

    def rest_positions(self) -> np.ndarray:
        """Positions (N, 3) with every channel at zero: the pose the OFFSETs describe."""
        zero = np.zeros((1, self.skeleton.num_channels))
        pos, _ = forward_kinematics(self.skeleton, zero, self.position_readings, rotations=False)
        return pos[:, :, 0]

    @cached_property
    def _bounds(self) -> np.ndarray:
        if self.num_frames == 0 or self.skeleton.num_channels == 0:  # one pose, however many frames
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
        if self.num_frames == 0 or self.skeleton.num_channels == 0:
            return self.rest_positions()[None]
        picks = np.unique(np.linspace(0, self.num_frames - 1, min(self.num_frames, _SAMPLE_FRAMES)).astype(int))
        return self.world_positions(picks)

    @cached_property
    def _extents(self) -> np.ndarray:
        pos = self._sample_positions()
        return np.median(pos.max(axis=1) - pos.min(axis=1), axis=0)

    @cached_property
    def _up_axis(self) -> str:
        head, feet = _head_and_feet(self.skeleton)
        if head is not None and feet:
            pos = self._sample_positions()
            rise = np.median(pos[:, head] - pos[:, feet].mean(axis=1), axis=0)
            return "z" if abs(rise[2]) > abs(rise[1]) else "y"
        extents = self._extents
        return "z" if extents[2] > extents[1] else "y"

    def up_axis(self) -> str:
        """"y" or "z": the direction from the feet to the head where the names show them, else
        the axis along which the figure is, frame by frame, the taller (median)."""
        return self._up_axis

    def figure_height(self) -> float:
        """The figure's typical size along its up axis (median over frames), in file units."""
        extents = self._extents
        return float(extents[2] if self.up_axis() == "z" else extents[1])

    # -- new clips from this one -----------------------------------------------------------
    def _derive(self, frames: np.ndarray, frame_time: float) -> Clip:
        return Clip(self.skeleton, frames, frame_time, source=self.source, readings=self.position_readings)

    def __getitem__(self, key: slice) -> Clip:
        """Frames ``key`` (a slice; a step keeps every step-th frame at step times the frame time)."""
        if not isinstance(key, slice):
            raise OptionError("key", "index a Clip with a slice, e.g. clip[10:100]")
        step = key.step or 1
        if step <= 0:
            raise OptionError("key", "a Clip slice needs a positive step")
        return self._derive(self.frames[key], self.frame_time * step)

    def select(self, start: Time | int | float | str | None = None,
               end: Time | int | float | str | None = None) -> Clip:
        """Frames from ``start`` up to, not including, ``end``: each a frame number (``120``) or
        seconds (``2.5``, ``"2.5s"``); see ``options.Time``."""
        if start is None and end is None:
            return self
        span = timeline.select(self.num_frames, self.frame_time,
                               None if start is None else Time.parse(start, "start"),
                               None if end is None else Time.parse(end, "end"))
        return self[span.first : span.first + span.count]

    def resample(self, fps: float) -> Clip:
        """The clip sampled at ``fps`` over the same time span: positions interpolated linearly,
        three-axis rotations by quaternion slerp (not Euler angles), other rotations linearly.
        A render resamples as it goes and needs no copy; this one is refused past
        ``MAX_RESAMPLED_VALUES``."""
        from .options import RenderOptions

        fps = RenderOptions(fps=fps).fps  # validated as everywhere
        if len(self) == 0:
            return self._derive(self.frames, 1.0 / fps)
        span = timeline.select(self.num_frames, self.frame_time, fps=fps)
        if span.length * max(self.skeleton.num_channels, 1) > MAX_RESAMPLED_VALUES:
            raise OptionError("fps", f"resampling to {fps:g} fps makes {span.length:,} frames, too many to hold; "
                                     "render the clip at that rate instead (it streams)")
        if not span.resampled:
            return self._derive(self.frames, 1.0 / fps)
        out = np.empty((span.length, self.skeleton.num_channels))
        for s in range(0, span.length, CHUNK_FRAMES):
            out[s : s + CHUNK_FRAMES] = self.blend(*span.sources(np.arange(s, min(s + CHUNK_FRAMES, span.length))))
        return self._derive(out, 1.0 / fps)

    def blend(self, before: np.ndarray, weight: np.ndarray) -> np.ndarray:
        """Channel values (K, C) a fraction ``weight`` (K,) of the way from frames ``before``
        (K,) to the frames after them: positions linearly, three-axis rotations by quaternion
        slerp (converted back to each joint's Euler order), other rotations linearly."""
        after = np.minimum(before + 1, self.num_frames - 1)
        a, b = self.frames[before], self.frames[after]
        out = a + weight[:, None] * (b - a)
        for order, cols in self._euler_joints:
            q0, q1 = (matrix_to_quaternion(euler_to_matrix(order, v[:, cols])) for v in (a, b))
            out[:, cols] = matrix_to_euler(order, quaternion_to_matrix(slerp(q0, q1, weight)))
        return out

    @cached_property
    def _euler_joints(self) -> list[tuple[str, list[int]]]:
        """(rotation order, motion columns) of every joint with three distinct rotation axes."""
        joints = []
        for j in range(len(self.names)):
            axes_cols = rotation_columns(self.skeleton, j)
            order = "".join("XYZ"[a] for a, _ in axes_cols)
            if len(order) == 3 and len(set(order)) == 3:  # fewer or repeated axes: linear is all there is
                joints.append((order, [c for _, c in axes_cols]))
        return joints


def _head_and_feet(skeleton: Skeleton) -> tuple[int | None, list[int]]:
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


def loads(data: str | bytes, read: ReadOptions | None = None, *, source: str = "<string>", **fields: Any) -> Clip:
    """Parse BVH text into a Clip. ``read`` (or its fields as keywords, ``positions="add"``):
    how to read it; see ``ReadOptions``."""
    if not isinstance(data, (str, bytes, bytearray)):
        raise OptionError("data", f"loads() takes BVH text (str or bytes), got {type(data).__name__}")
    read = (read or ReadOptions()).replace(**fields)
    skeleton, frames, frame_time = bvh.parse(bytes(data) if isinstance(data, bytearray) else data, source)
    return Clip(skeleton, frames, frame_time, positions=read.positions, source=source)


def load(path: str | PathLike, read: ReadOptions | None = None, **fields: Any) -> Clip:
    """Read a .bvh file into a Clip; errors are ``BVHError`` naming the file and line. ``read``
    (or its fields as keywords): see ``ReadOptions``."""
    if not isinstance(path, (str, PathLike)):
        hint = "; to parse BVH text use loads()" if isinstance(path, (bytes, bytearray)) else ""
        raise OptionError("path", f"load() takes a file path (str or os.PathLike), got {type(path).__name__}{hint}")
    read = (read or ReadOptions()).replace(**fields)
    skeleton, frames, frame_time = bvh.parse_file(path)
    return Clip(skeleton, frames, frame_time, positions=read.positions, source=os.fspath(path))
