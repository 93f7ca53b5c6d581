"""The skeleton as flat arrays: what the parser builds and the kinematics reads."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

POSITION_CHANNELS = ("Xposition", "Yposition", "Zposition")
ROTATION_CHANNELS = ("Xrotation", "Yrotation", "Zrotation")
CHANNEL_NAMES = POSITION_CHANNELS + ROTATION_CHANNELS


@dataclass(frozen=True, eq=False)
class Skeleton:
    """Joints and End Sites in file order; every array has one row per point.

    ``channels[i]`` lists point i's channel names as the file does (empty for End Sites) and
    its values sit in columns ``channel_index[i] : channel_index[i] + len(channels[i])`` of the
    motion array.
    """

    names: tuple[str, ...]
    parents: np.ndarray  # (N,) int64, -1 for a root; a parent always precedes its children
    offsets: np.ndarray  # (N, 3) float64
    is_end_site: np.ndarray  # (N,) bool
    channels: tuple[tuple[str, ...], ...]
    channel_index: np.ndarray  # (N,) int64

    def __len__(self) -> int:
        return len(self.names)

    @property
    def num_channels(self) -> int:
        return sum(len(c) for c in self.channels)

    @property
    def roots(self) -> np.ndarray:
        return np.flatnonzero(self.parents < 0)

    def index(self, name: str) -> int:
        """The index of the point called ``name``; KeyError if there is none."""
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(name) from None
