"""The output clock: which instant of a capture each output frame shows.

A render selects a half-open range of a capture (``start``/``end``) and plays it at an output
rate for as long as the range lasts: two seconds of a 24 fps capture are 48 frames, or 60 at
30 fps. At the capture's own rate output frame k is capture frame ``first + k``; at another rate
it falls between two capture frames, and ``Timeline.sources`` says which two and how far between,
for the clip to blend (``Clip.blend``): the last ones between the range's last frame and the one
after it, where the capture has one; at the capture's end the output stops at its last frame.
Nothing here holds a frame: a render asks for one chunk of output frames at a time, however long
the output is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import OptionError
from .options import Time

MAX_FRAMES = 2**22  # output frames a render may have (19 hours at 60 fps); more is a typo


@dataclass(frozen=True)
class Timeline:
    """``length`` output frames at ``fps`` showing capture frames ``first`` to
    ``first + count - 1`` of a capture with ``frame_time`` seconds per frame; ``step`` capture
    frames pass per output frame (exactly 1.0 at the capture's own rate). A resampled output's
    frames blend capture frames ``first`` to ``first + reach - 1``: the range's, and the frame
    after it where there is one."""

    first: int
    count: int
    frame_time: float
    fps: float
    length: int
    step: float
    reach: int

    @property
    def resampled(self) -> bool:
        return self.step != 1.0

    def sources(self, k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For output frames ``k`` (past the end: the last one, held), the capture frame before
        each (absolute index) and the fraction of the way to the next one, in [0, 1]."""
        k = np.minimum(np.asarray(k, np.int64), self.length - 1)
        if not self.resampled:
            return self.first + k, np.zeros(len(k))
        u = k * (1.0 / self.fps) / self.frame_time  # as the output times are: k output frame times
        i0 = np.clip(np.floor(u + 1e-9).astype(np.int64), 0, self.reach - 2)
        return self.first + i0, np.clip(u - i0, 0.0, 1.0)

    def capture_time(self, k: int) -> tuple[int, float]:
        """Output frame ``k`` on the capture's own clock: its frame number and time in seconds."""
        t = self.first * self.frame_time + k / self.fps
        return round(t / self.frame_time), t


# Rates this close are one: a BVH frame time has 6 or 7 digits (0.0333333 s is 30.00003 fps), and
# resampling it to 30 fps would drop the last frame to a rounding.
SAME_RATE = 1e-5
# Output frames this close to a range's end are on it: rounded frame times put a frame due exactly
# at the end a hair before or after it.
ROUNDING = 0.01


def select(num_frames: int, frame_time: float, start: Time | None = None, end: Time | None = None,
           fps: float | None = None, name: str = "the clip") -> Timeline:
    """The timeline of capture frames ``start`` up to, not including, ``end``, played at ``fps``
    (default the capture's rate). ``OptionError`` naming the field for a range outside the
    capture (``name``, as the message calls it) or an output too long to render."""
    first = 0 if start is None else start.first_frame(frame_time)
    stop = num_frames if end is None else min(end.first_frame(frame_time), num_frames)
    if first >= num_frames:  # the last frame's time, not the clip's length, is the latest start
        frames = f"{num_frames} frame{'s' if num_frames != 1 else ''}"
        raise OptionError("start", f"{start} is past the end of {name} ({frames}; the last, frame {num_frames - 1}, "
                                   f"at {(num_frames - 1) * frame_time:.3f} s)")
    if stop <= first:
        raise OptionError("end", f"{end} is not after start {start if start is not None else 0}")
    count = stop - first
    fps = 1.0 / frame_time if fps is None else fps
    step = 1.0 if count < 2 or abs(fps * frame_time - 1.0) <= SAME_RATE else 1.0 / (fps * frame_time)
    # Output frames while the range lasts (before the time of the frame after it, which they may
    # blend towards) or, at the capture's end, up to its last frame: nothing lies past it.
    reach = count + (stop < num_frames)
    if step == 1.0:
        out = count
    elif reach > count:
        out = math.ceil(count / step - ROUNDING)
    else:
        out = math.floor((count - 1) / step + ROUNDING) + 1
    if out > MAX_FRAMES:
        raise OptionError("fps", f"{fps:g} fps over {count * frame_time:.6g} s of {name} makes {out:,} frames, "
                                 f"more than the {MAX_FRAMES:,} a render may have; choose a lower rate or a "
                                 "shorter range")
    return Timeline(first, count, frame_time, fps, out, step, reach)


def evenly_spaced(length: int, count: int) -> list[int]:
    """``count`` frame numbers spread over ``length`` frames, first and last included."""
    if length <= 0 or count <= 0:
        return []
    return sorted({int(round(x)) for x in np.linspace(0, length - 1, min(count, length))})


def every(length: int, step: float) -> list[int]:
    """One frame number every ``step`` frames from the first (a step under one frame: every frame)."""
    step = max(step, 1.0)
    return sorted({int(round(i * step)) for i in range(int(math.floor((length - 1) / step + 1e-9)) + 1)})
