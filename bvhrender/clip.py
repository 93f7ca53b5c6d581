"""``Clip``: a BVH capture as arrays: its skeleton, per-frame channel values and a frame time.
World positions come from forward kinematics (``kinematics.py``), in chunks of frames; resampling
blends rotations by quaternion slerp. ``load`` reads any supported file (``readers.py``).
"""

from __future__ import annotations

import os
from functools import cached_property
from os import PathLike
from typing import Any

import numpy as np

from . import bvh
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
from .motion import CHUNK_FRAMES, Motion
from .options import ReadOptions
from .skeleton import Skeleton


class Clip(Motion):
    """One BVH capture: ``skeleton``, ``frames`` (F, C) channel values, ``frame_time`` in seconds.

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
        super().__init__(skeleton, frames, frame_time, source, width=skeleton.num_channels)
        self.position_readings = (dict(readings) if readings is not None
                                  else position_readings(skeleton, self.frames, positions))

    # -- kinematics ------------------------------------------------------------------------
    def world_transforms(self, frames: slice | np.ndarray | None = None) -> np.ndarray:
        """World transforms (F, N, 4, 4) float64 of the chosen frames (default all)."""
        return self._world_of(self._selected(frames), transforms=True)

    def positions_from(self, values: np.ndarray) -> np.ndarray:
        """World positions (F, N, 3) of channel values (F, C): this clip's frames or blends of
        them (``blend``)."""
        return self._world_of(np.asarray(values, np.float64), transforms=False)

    def transforms_from(self, values: np.ndarray) -> np.ndarray:
        """World transforms (F, N, 4, 4) of channel values (F, C), as ``positions_from``."""
        return self._world_of(np.asarray(values, np.float64), transforms=True)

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

    # -- new clips from this one -----------------------------------------------------------
    def _derive(self, frames: np.ndarray, frame_time: float) -> Clip:
        return Clip(self.skeleton, frames, frame_time, source=self.source, readings=self.position_readings)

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


def loads(data: str | bytes, read: ReadOptions | None = None, *, source: str = "<string>", **fields: Any) -> Clip:
    """Parse BVH text into a Clip. ``read`` (or its fields as keywords, ``positions="add"``):
    how to read it; see ``ReadOptions``."""
    if not isinstance(data, (str, bytes, bytearray)):
        raise OptionError("data", f"loads() takes BVH text (str or bytes), got {type(data).__name__}")
    read = (read or ReadOptions()).replace(**fields)
    skeleton, frames, frame_time = bvh.parse(bytes(data) if isinstance(data, bytearray) else data, source)
    return Clip(skeleton, frames, frame_time, positions=read.positions, source=source)


def read_bvh(path: str | PathLike, read: ReadOptions) -> Clip:
    """A .bvh file as a Clip; errors are ``BVHError`` naming the file and line."""
    skeleton, frames, frame_time = bvh.parse_file(path)
    return Clip(skeleton, frames, frame_time, positions=read.positions, source=os.fspath(path))
