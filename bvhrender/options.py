"""Render options: one frozen record shared by the API, the CLI, batch and check."""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass

from .errors import RenderError

STYLES = ("bones", "points", "sticks", "points+sticks")
CAMERAS = ("fit", "follow", "fixed")
VIEWS = ("front", "side", "top")
UPS = ("auto", "y", "z")
LAYOUTS = ("side", "overlay")
MIN_FPS, MAX_FPS = 0.01, 1000.0  # beyond these ffmpeg cannot express the rate or nothing plays it
PRESETS = ("ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow", "slower",
           "veryslow", "placebo")  # x264's

_NAMED_COLORS = {
    "black": "#000000", "white": "#ffffff", "gray": "#808080", "grey": "#808080",
    "red": "#d03c3c", "green": "#3ca04c", "blue": "#3c6cd0", "orange": "#e8902c",
    "yellow": "#e8d03c", "purple": "#8c4cc0", "cyan": "#3cb8c8", "magenta": "#c83ca8",
}


def parse_color(text: str) -> tuple[float, float, float]:
    """``#rgb``, ``#rrggbb`` or a basic colour name to sRGB floats in [0, 1]."""
    value = _NAMED_COLORS.get(text.strip().lower(), text.strip())
    m = re.fullmatch(r"#?([0-9a-fA-F]{3}|[0-9a-fA-F]{6})", value)
    if not m:
        raise RenderError(f"not a colour: {text!r} (use #rrggbb, #rgb or a name such as 'white')")
    hexs = m.group(1)
    if len(hexs) == 3:
        hexs = "".join(c * 2 for c in hexs)
    return tuple(int(hexs[i : i + 2], 16) / 255.0 for i in (0, 2, 4))  # type: ignore[return-value]


def parse_size(text: str) -> tuple[int, int]:
    """``1280x720`` to (width, height); ``RenderOptions`` checks the range."""
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if not m:
        raise RenderError(f"not a size: {text!r} (use WIDTHxHEIGHT, e.g. 1280x720)")
    return int(m.group(1)), int(m.group(2))


@dataclass(frozen=True)
class RenderOptions:
    """Everything that decides what a render looks like and how it is encoded.

    ``start``/``end`` select a half-open range: an int is a frame number, a float is seconds,
    a string is parsed the same way (``"120"`` a frame, ``"2.5"`` or ``"2.5s"`` seconds).
    """

    style: str = "bones"
    width: int = 1280
    height: int = 720
    fps: float | None = None  # None: the clip's own rate
    start: int | float | str | None = None
    end: int | float | str | None = None
    camera: str = "fit"
    azimuth: float | None = None  # degrees about the up axis; None: the view's default
    elevation: float | None = None  # degrees above the horizon
    distance: float | None = None  # file units from the target; None: fit the figure
    view: str | None = None
    up: str = "auto"
    background: str = "#20242b"
    color: str = "#e8e4dc"
    label: bool = False
    msaa: int = 0  # 0: the analytic anti-aliasing; 2, 4, 8: multisampling on top
    crf: int = 23
    preset: str = "veryfast"
    layout: str = "side"  # several clips: side by side or overlaid in one scene

    def __post_init__(self) -> None:
        for field, allowed in (("style", STYLES), ("camera", CAMERAS), ("up", UPS), ("layout", LAYOUTS)):
            if getattr(self, field) not in allowed:
                raise RenderError(f"unknown {field} {getattr(self, field)!r}; choose from {', '.join(allowed)}")
        if self.view is not None and self.view not in VIEWS:
            raise RenderError(f"unknown view {self.view!r}; choose from {', '.join(VIEWS)}")
        if not (16 <= self.width <= 8192 and 16 <= self.height <= 8192):
            raise RenderError(f"size {self.width}x{self.height} out of range (16 to 8192 pixels a side)")
        if self.fps is not None and not MIN_FPS <= self.fps <= MAX_FPS:
            raise RenderError(f"--fps must be between {MIN_FPS} and {MAX_FPS:g}, got {self.fps}")
        for field in ("azimuth", "elevation"):
            if getattr(self, field) is not None and not math.isfinite(getattr(self, field)):
                raise RenderError(f"--{field} must be a finite number of degrees, got {getattr(self, field)}")
        if self.distance is not None and not (math.isfinite(self.distance) and self.distance > 0):
            raise RenderError(f"--distance must be a positive number of file units, got {self.distance}")
        if self.msaa not in (0, 2, 4, 8):
            raise RenderError(f"--msaa must be 0, 2, 4 or 8, got {self.msaa}")
        if not 0 <= self.crf <= 51:
            raise RenderError(f"--crf must be between 0 and 51, got {self.crf}")
        if self.preset not in PRESETS:
            raise RenderError(f"unknown x264 preset {self.preset!r}; choose from {', '.join(PRESETS)}")
        parse_color(self.background)
        parse_color(self.color)

    def replace(self, **changes: object) -> "RenderOptions":
        """A copy with some fields changed (validated again)."""
        unknown = set(changes) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            raise TypeError(f"unknown render option(s): {', '.join(sorted(unknown))}")
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]
