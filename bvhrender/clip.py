"""``Clip``: a skeleton, its per-frame channel values and a frame time, as arrays.

Everything derived (world positions, bounds, the up axis) is computed from these on demand, in
chunks of frames so a 100,000-frame capture never needs all its transforms in memory at once.
"""

from __future__ import annotations

import math
from functools import cached_property
from os import PathLike
from pathlib import Path

import numpy as np

from . import bvh
from .errors import RenderError
from .kinematics import (
    READINGS,
    euler_to_matrix,
    forward_kinematics,
    matrix_to_euler,
    matrix_to_quaternion,
    position_readings,
    quaternion_to_matrix,
    rotation_columns,
    slerp,
)
from .skeleton import Skeleton

CHUNK_FRAMES = 2048  # keeps FK scratch (N x 3 x 3 x chunk doubles) to a few tens of MB
_SAMPLE_FRAMES = 256  # frames looked at to guess the up axis and the figure's size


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
        if positions not in READINGS:
            raise ValueError(f"positions must be one of {', '.join(READINGS)}, got {positions!r}")
        frames = np.ascontiguousarray(frames, dtype=np.float64)
        if frames.ndim != 2 or frames.shape[1] != skeleton.num_channels:
            raise ValueError(f"frames must be (F, {skeleton.num_channels}), got {frames.shape}")
        frames.flags.writeable = False
        self.skeleton = skeleton
        self.frames = frames
        self.frame_time = float(frame_time)
        self.source = str(source)
        self.position_readings = dict(readings) if readings is not None else position_readings(skeleton, frames, positions)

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

    def _world(self, frames: slice | np.ndarray | None, transforms: bool) -> np.ndarray:
        values = self.frames if frames is None else self.frames[frames]
        if values.ndim == 1:
            raise TypeError("select frames with a slice or an array of indices, not a single int")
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
    def _derive(self, frames: np.ndarray, frame_time: float) -> "Clip":
        return Clip(self.skeleton, frames, frame_time, source=self.source, readings=self.position_readings)

    def __getitem__(self, key: slice) -> "Clip":
        """Frames ``key`` (a slice; a step keeps every step-th frame at step times the frame time)."""
        if not isinstance(key, slice):
            raise TypeError("index a Clip with a slice, e.g. clip[10:100]")
        step = key.step or 1
        if step <= 0:
            raise ValueError("a Clip slice needs a positive step")
        return self._derive(self.frames[key], self.frame_time * step)

    def frame_number(self, spec: int | float | str, *, name: str = "time") -> int:
        """The first frame at or after ``spec``: an int is a frame number, a float seconds, a string
        either ("120" a frame; "2.5" or "2.5s" seconds)."""
        if isinstance(spec, str):
            text = spec.strip().lower()
            try:
                spec = float(text[:-1]) if text.endswith("s") else int(text)
            except ValueError:
                try:
                    spec = float(text)
                except ValueError:
                    raise RenderError(f"--{name} {spec!r} is neither a frame number nor seconds (e.g. 120 or 2.5s)") from None
        if isinstance(spec, bool) or not isinstance(spec, (int, float, np.integer, np.floating)):
            raise RenderError(f"--{name} must be a frame number or seconds, got {spec!r}")
        if isinstance(spec, (float, np.floating)):
            if not math.isfinite(spec):
                raise RenderError(f"--{name} must be finite, got {spec}")
            return math.ceil(spec / self.frame_time - 1e-6)
        return int(spec)

    def select(self, start: int | float | str | None = None, end: int | float | str | None = None) -> "Clip":
        """Frames from ``start`` up to, not including, ``end`` (see ``frame_number``)."""
        if start is None and end is None:
            return self
        first = 0 if start is None else self.frame_number(start, name="start")
        last = self.num_frames if end is None else self.frame_number(end, name="end")
        where = f"{self.source}: " if self.source != "<string>" else ""
        length = f"{self.num_frames} frames, {self.duration:.3f} s"
        if first < 0:
            raise RenderError(f"{where}--start {start} is before the first frame")
        if first >= self.num_frames:
            raise RenderError(f"{where}--start {start} is past the end of the clip ({length})")
        if last <= first:
            raise RenderError(f"{where}--end {end} is not after --start {start if start is not None else 0}")
        return self[first : min(last, self.num_frames)]

    def resample(self, fps: float) -> "Clip":
        """The clip sampled at ``fps`` over the same time span: positions interpolated linearly,
        three-axis rotations by quaternion slerp (not Euler angles), other rotations linearly."""
        if not fps > 0:
            raise ValueError(f"fps must be positive, got {fps}")
        frame_time = 1.0 / fps
        count = self.num_frames
        if count < 2 or abs(frame_time - self.frame_time) < 1e-12:
            return self._derive(self.frames, frame_time)
        span = (count - 1) * self.frame_time
        times = np.arange(math.floor(span / frame_time + 1e-9) + 1) * frame_time
        u = times / self.frame_time
        i0 = np.clip(np.floor(u + 1e-9).astype(np.int64), 0, count - 2)
        w = np.clip(u - i0, 0.0, 1.0)
        before, after = self.frames[i0], self.frames[i0 + 1]
        out = before + w[:, None] * (after - before)
        for j in range(len(self.names)):
            axes_cols = rotation_columns(self.skeleton, j)
            order = "".join("XYZ"[a] for a, _ in axes_cols)
            if len(set(order)) != 3 or len(order) != 3:
                continue  # one axis: linear is exact; two or repeated axes have no 3-angle inverse
            cols = [c for _, c in axes_cols]
            q = matrix_to_quaternion(euler_to_matrix(order, self.frames[:, cols]))
            blended = slerp(q[i0], q[i0 + 1], w)
            out[:, cols] = matrix_to_euler(order, quaternion_to_matrix(blended))
        return self._derive(out, frame_time)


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


def loads(data: str | bytes, positions: str = "auto", *, source: str = "<string>") -> Clip:
    """Parse BVH text into a Clip; ``positions``: "auto", "add" or "replace" (see kinematics)."""
    skeleton, frames, frame_time = bvh.parse(data, source)
    return Clip(skeleton, frames, frame_time, positions=positions, source=source)


def load(path: str | PathLike, positions: str = "auto") -> Clip:
    """Read a .bvh file into a Clip; errors are ``BVHError`` naming the file and line."""
    skeleton, frames, frame_time = bvh.parse_file(path)
    return Clip(skeleton, frames, frame_time, positions=positions, source=str(path))
