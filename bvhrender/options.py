"""Options, parsed and validated once: ``RenderOptions`` (how to draw and encode), ``ReadOptions``
(how to read a file) and ``Time`` (a place on a clip's clock).

The API, the command line, ``batch``, ``check`` and ``sheet`` all build these; nothing below
them parses an option again. A bad value is an ``OptionError`` naming the field, so the command
line can name its flag.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import numbers
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass
from os import PathLike, fspath
from typing import Any

import numpy as np

from .errors import OptionError

STYLES = ("bones", "points", "sticks", "points+sticks", "body")
CAMERAS = ("auto", "fit", "follow", "fixed")
VIEWS = ("front", "back", "left", "right", "side", "top", "three-quarter")  # side: from the left
UPS = ("auto", "y", "z", "-y", "-z")  # "-y": the head points down Y (a camera's coordinates)
LAYOUTS = ("side", "overlay", "grid")
FLOORS = ("auto", "lowest")  # the level the feet stand on; under the lowest point of the clip
READINGS = ("auto", "add", "replace")
MSAA = (0, 2, 4, 8)
MIN_SIZE, MAX_SIZE = 16, 8192
MIN_FPS, MAX_FPS = 0.01, 1000.0  # beyond these ffmpeg cannot express the rate or nothing plays it
PRESETS = ("ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow", "slower",
           "veryslow", "placebo")  # x264's
MAX_TITLE = 2000
_MAX_SECONDS = 1e9  # a time past this is a typo, not a capture (and would overflow frame counts)
_MAX_FRAME = 2**31 - 1

_NAMED_COLORS = {
    "black": "#000000", "white": "#ffffff", "gray": "#808080", "grey": "#808080",
    "red": "#d03c3c", "green": "#3ca04c", "blue": "#3c6cd0", "orange": "#e8902c",
    "yellow": "#e8d03c", "purple": "#8c4cc0", "cyan": "#3cb8c8", "magenta": "#c83ca8",
}


def parse_color(text: str, field: str = "color") -> tuple[float, float, float]:
    """``#rgb``, ``#rrggbb`` or a basic colour name to sRGB floats in [0, 1]."""
    value = _NAMED_COLORS.get(text.strip().lower(), text.strip()) if isinstance(text, str) else None
    m = re.fullmatch(r"#?([0-9a-fA-F]{3}|[0-9a-fA-F]{6})", value or "")
    if not m:
        raise OptionError(field, f"not a colour: {text!r} (use #rrggbb, #rgb or a name such as 'white')")
    hexs = m.group(1)
    if len(hexs) == 3:
        hexs = "".join(c * 2 for c in hexs)
    return tuple(int(hexs[i : i + 2], 16) / 255.0 for i in (0, 2, 4))  # type: ignore[return-value]


def parse_size(text: str) -> tuple[int, int]:
    """``1280x720`` to (width, height); ``RenderOptions`` checks the range."""
    m = re.fullmatch(r"\s*(\d{1,9})\s*[xX]\s*(\d{1,9})\s*", text)
    if not m:
        raise OptionError("size", f"not a size: {text!r} (use WIDTHxHEIGHT, e.g. 1280x720)")
    return int(m.group(1)), int(m.group(2))


def parse_floor(value: str | float) -> str | float:
    """``auto``, ``lowest`` or a height (a number, or its text)."""
    if isinstance(value, str):
        text = value.strip().lower()
        if text in FLOORS:
            return text
        try:
            value = float(text)
        except ValueError:
            raise OptionError("floor", f"{value!r}: use auto, lowest or a height such as 0 or -2.5") from None
    return _real("floor", value)


def parse_views(value: str | Any) -> tuple[str, ...]:
    """``"front,side"`` or a sequence of view names to a tuple of names from ``VIEWS``."""
    names = value.split(",") if isinstance(value, str) else value
    if not isinstance(names, (list, tuple)) or not all(isinstance(v, str) for v in names):
        raise OptionError("views", f"must be view names separated by commas, got {value!r}")
    out = tuple(v.strip() for v in names)
    if not out or any(v not in VIEWS for v in out):  # spelt as --view takes them: an empty one is a slip
        raise OptionError("views", f"{value!r}: choose views from {', '.join(VIEWS)}, separated by commas")
    twice = sorted({v for v in out if out.count(v) > 1})
    if twice:
        raise OptionError("views", f"{value!r}: {', '.join(twice)} given twice")
    return out


@dataclass(frozen=True)
class Time:
    """A place (or a length) on a clip's clock, the way users write it: whole frames (``120``)
    or seconds (``2.5s``; a bare decimal such as ``2.5`` is seconds too). Never negative."""

    amount: float  # frames (a whole number) or seconds
    in_seconds: bool

    @classmethod
    def parse(cls, value: Time | int | float | str, field: str = "time", *, signed: bool = False) -> Time:
        """A ``Time`` from an int (frames), a float (seconds) or text (``"120"``, ``"2.5s"``, ``"2.5"``);
        ``signed``: an offset, which may be negative (``"-0.5s"``)."""
        if isinstance(value, Time):
            return value
        if isinstance(value, str):
            text = value.strip().lower()
            try:
                if text.endswith("s"):
                    amount, seconds = float(text[:-1]), True
                elif re.fullmatch(r"[+-]?\d+", text):
                    amount, seconds = int(text), False
                else:
                    amount, seconds = float(text), True
            except ValueError:
                raise OptionError(field, f"{value!r} is neither a frame number nor seconds "
                                         "(e.g. 120 or 2.5s)") from None
        elif isinstance(value, numbers.Integral) and not isinstance(value, bool):
            amount, seconds = int(value), False
        elif isinstance(value, numbers.Real) and not isinstance(value, bool):
            amount, seconds = float(value), True
        else:
            raise OptionError(field, f"must be a frame number or seconds (e.g. 120 or '2.5s'), got {value!r}")
        if not math.isfinite(amount):
            raise OptionError(field, f"must be a finite time, got {value!r}")
        if amount < 0 and not signed:
            raise OptionError(field, f"must not be negative, got {value!r}")
        if abs(amount) > (_MAX_SECONDS if seconds else _MAX_FRAME):
            raise OptionError(field, f"{value!r} is longer than any capture")
        return cls(amount, seconds)

    def frames(self, frame_time: float) -> float:
        """This time in frames of ``frame_time`` seconds (fractional where it falls between)."""
        return self.amount / frame_time if self.in_seconds else self.amount

    def seconds(self, frame_time: float) -> float:
        """This time in seconds, frames counted at ``frame_time`` seconds each."""
        return self.amount if self.in_seconds else self.amount * frame_time

    def first_frame(self, frame_time: float) -> int:
        """The first frame at or after this time (a rounding hair early counts as on time)."""
        return math.ceil(self.frames(frame_time) - 1e-6) if self.in_seconds else int(self.amount)

    def __str__(self) -> str:
        return f"{self.amount:g}s" if self.in_seconds else str(int(self.amount))


def _choice(field: str, value: Any, allowed: tuple) -> Any:
    if value not in allowed or isinstance(value, bool) != isinstance(allowed[0], bool):
        raise OptionError(field, f"unknown value {value!r}; choose from {', '.join(map(str, allowed))}")
    return value


def _integer(field: str, value: Any, low: int, high: int) -> int:
    if not isinstance(value, numbers.Integral) or isinstance(value, bool):
        raise OptionError(field, f"must be a whole number, got {value!r}")
    if not low <= value <= high:
        raise OptionError(field, f"must be from {low} to {high}, got {value}")
    return int(value)


def _real(field: str, value: Any, *, positive: bool = False) -> float:
    if not isinstance(value, numbers.Real) or isinstance(value, bool):
        raise OptionError(field, f"must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or (positive and value <= 0):
        raise OptionError(field, f"must be a {'positive' if positive else 'finite'} number, got {value}")
    return value


def _flag(field: str, value: Any) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise OptionError(field, f"must be True or False, got {value!r}")
    return bool(value)


class _Options:
    """What both option records share: checked keyword replacement, plain-dict round trips, and
    equality and hashing by value that hold for a field given as an array (target points)."""

    def _key(self) -> tuple:
        return tuple((v.shape, v.dtype.str, v.tobytes()) if isinstance(v := getattr(self, f.name), np.ndarray) else v
                     for f in dataclasses.fields(self))  # type: ignore[arg-type]

    def __eq__(self, other: object) -> bool:
        return self._key() == other._key() if type(other) is type(self) else NotImplemented

    def __hash__(self) -> int:
        return hash(self._key())

    def replace(self, **changes: Any):
        """A copy with some fields changed (and validated again)."""
        check_names(type(self), changes)
        return dataclasses.replace(self, **changes)  # type: ignore[type-var]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: times as text (``"120"``, ``"2.5s"``); ``OptionError`` for what has no
        text form (target points given in memory)."""
        if isinstance(getattr(self, "targets", None), np.ndarray):
            raise OptionError("targets", "points given in memory cannot be stored as text (a golden set's "
                                         "options.json): save them with np.save and give the file")
        return {f.name: str(v) if isinstance(v := getattr(self, f.name), Time) else v
                for f in dataclasses.fields(self)}  # type: ignore[arg-type]

    @classmethod
    def from_dict(cls, doc: Mapping[str, Any]):
        """The inverse of ``to_dict``; unknown names and bad values are ``OptionError``."""
        if not isinstance(doc, Mapping):
            raise OptionError("options", f"expected a mapping of option names to values, got {doc!r}")
        check_names(cls, doc)
        return cls(**doc)


def check_names(cls: type, names) -> None:
    """``OptionError`` for a name that is not a field of ``cls``, with the nearest one offered."""
    fields = [f.name for f in dataclasses.fields(cls)]
    for name in names:
        if name not in fields:
            near = difflib.get_close_matches(str(name), fields, n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise OptionError(str(name), f"unknown {cls.__name__} field{hint}")


@dataclass(frozen=True, eq=False)  # _Options compares them
class RenderOptions(_Options):
    """Everything that decides what a render looks like and how it is encoded.

    ``start``/``end`` select a half-open range of the capture (``Time``, or what ``Time.parse``
    takes: ``120`` is a frame, ``2.5`` or ``"2.5s"`` seconds).
    """

    style: str = "bones"
    width: int = 1280
    height: int = 720
    fps: float | None = None  # None: the clip's own rate
    start: Time | None = None
    end: Time | None = None
    camera: str = "auto"  # fit when the figure stays a third of the frame tall, else follow
    azimuth: float | None = None  # degrees about the up axis; None: the view's default
    elevation: float | None = None  # degrees above the horizon
    distance: float | None = None  # file units from the target; None: fit the figure
    view: str | None = None  # one of VIEWS; None: three-quarter
    views: tuple[str, ...] | None = None  # several VIEWS, a tile each (not with ``view``)
    up: str = "auto"
    background: str = "#20242b"
    color: str = "#e8e4dc"
    label: bool = False
    msaa: int = 0  # 0: the analytic anti-aliasing; 2, 4, 8: multisampling on top
    crf: int = 23
    preset: str = "veryfast"
    layout: str = "side"  # several clips: side by side, overlaid in one scene, or in a grid
    columns: int | None = None  # grid columns; None: a file of samples' own, else about square
    title: str | tuple[str, ...] | None = None  # a caption across the top, word-wrapped; or one per frame
    rescale: bool = True  # several clips in different units: bring them to the first one's
    floor: str | float = "auto"  # one of FLOORS, or a height along the up axis in the first clip's units
    grid: bool = True  # grid lines on the floor (without, a moving camera's floor is drawn once)
    audio: str | None = None  # a sound file muxed into MP4 output
    audio_offset: Time = Time(0.0, True)  # where on the capture's clock the sound starts (positive delays it)
    texture: str | None = None  # an image wrapped around the body (style "body")
    # Overlays (overlays.py): any combination, in every camera and layout.
    contacts: bool = False  # planted feet coloured and marked on the floor, sliding ones as skating
    trail: tuple[str, ...] = ()  # each "root", "feet", "hands" or "JOINT[,JOINT...]" (names or indices)
    trail_length: Time | str = Time(1.0, True)  # how far back a trail reaches, or "all"
    highlight: tuple[str, ...] = ()  # joints (names or indices) drawn in highlight_color
    highlight_frames: str | None = None  # "0:20,150:196" or "0s:1.5s": the capture's frames, half-open
    highlight_color: str = "#f2c14e"
    targets: str | np.ndarray | None = None  # a .npy of points (K, 3) or (F, K, 3), NaN rows: none then;
    # or (the API) the points themselves
    targets_path: bool = False  # join the targets with a line

    def __post_init__(self) -> None:
        set_ = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731 - frozen
        for name, allowed in (("style", STYLES), ("camera", CAMERAS), ("up", UPS), ("layout", LAYOUTS),
                              ("preset", PRESETS)):
            _choice(name, getattr(self, name), allowed)
        if self.view is not None:
            _choice("view", self.view, VIEWS)
        if self.views is not None:
            set_("views", parse_views(self.views))
            if self.view is not None:
                raise OptionError("views", "give one view or several views, not both")
        set_("width", _integer("width", self.width, MIN_SIZE, MAX_SIZE))
        set_("height", _integer("height", self.height, MIN_SIZE, MAX_SIZE))
        set_("msaa", _integer("msaa", self.msaa, 0, 8))
        _choice("msaa", self.msaa, MSAA)
        set_("crf", _integer("crf", self.crf, 0, 51))
        if self.fps is not None:
            fps = _real("fps", self.fps, positive=True)
            if not MIN_FPS <= fps <= MAX_FPS:
                raise OptionError("fps", f"must be between {MIN_FPS} and {MAX_FPS:g}, got {fps:g}")
            set_("fps", fps)
        for name in ("azimuth", "elevation"):
            if getattr(self, name) is not None:
                set_(name, _real(name, getattr(self, name)))
        if self.distance is not None:
            set_("distance", _real("distance", self.distance, positive=True))
        for name in ("start", "end"):
            if getattr(self, name) is not None:
                set_(name, Time.parse(getattr(self, name), name))
        if self.columns is not None:
            set_("columns", _integer("columns", self.columns, 1, 1024))
        if self.title is not None:
            set_("title", _title(self.title))
        set_("floor", parse_floor(self.floor))
        set_("rescale", _flag("rescale", self.rescale))
        set_("grid", _flag("grid", self.grid))
        if self.audio is not None:
            if not isinstance(self.audio, (str, os.PathLike)) or not os.fspath(self.audio):
                raise OptionError("audio", f"must be a path to a sound file, got {self.audio!r}")
            set_("audio", os.fspath(self.audio))
        set_("audio_offset", Time.parse(self.audio_offset, "audio_offset", signed=True))
        parse_color(self.background, "background")
        parse_color(self.color, "color")
        set_("label", _flag("label", self.label))
        if self.texture is not None:
            if not isinstance(self.texture, (str, PathLike)) or not str(self.texture):
                raise OptionError("texture", f"must be an image file's path, got {self.texture!r}")
            set_("texture", fspath(self.texture))
        self._overlays(set_)

    def _overlays(self, set_) -> None:
        set_("contacts", _flag("contacts", self.contacts))
        set_("targets_path", _flag("targets_path", self.targets_path))
        set_("trail", tuple(",".join(_joint_list("trail", t)) for t in _items("trail", self.trail)))
        set_("highlight", tuple(j for h in _items("highlight", self.highlight) for j in _joint_list("highlight", h)))
        if self.highlight_frames is not None:
            frame_ranges(self.highlight_frames)
            set_("highlight_frames", self.highlight_frames.strip())
        parse_color(self.highlight_color, "highlight_color")
        set_("trail_length", parse_trail_length(self.trail_length))
        if self.targets is not None:
            from .targets import check_array, check_file

            given = self.targets
            set_("targets", check_file(given) if isinstance(given, (str, os.PathLike)) else check_array(given))


def _title(value: Any) -> str | tuple[str, ...]:
    """A title, or a list of them (one per frame of the first clip, as research code captions a
    motion whose text changes partway) as a tuple."""
    value = value.tolist() if isinstance(value, np.ndarray) else value  # an array of prompts, or of one
    texts = value if isinstance(value, (list, tuple)) else (value,)
    if not all(isinstance(t, str) and len(t) <= MAX_TITLE for t in texts):
        raise OptionError("title", f"must be text of at most {MAX_TITLE} characters, or a list of such texts, "
                                   "one per frame")
    return value if isinstance(value, str) else tuple(texts)


def _items(field: str, value: Any) -> tuple[str, ...]:
    """A text or a sequence of texts (or of joint indices) as a tuple of texts."""
    if isinstance(value, (str, numbers.Integral)) and not isinstance(value, bool):
        value = (value,)
    if not isinstance(value, (tuple, list)) or not all(
            isinstance(v, (str, numbers.Integral)) and not isinstance(v, bool) for v in value):
        raise OptionError(field, f"expected joint names or indices, got {value!r}")
    return tuple(str(v) for v in value)


def _joint_list(field: str, text: str) -> tuple[str, ...]:
    """Comma-separated joint names or indices, tidied; ``OptionError`` for an empty one."""
    parts = tuple(p.strip() for p in text.split(","))
    if not all(parts):
        raise OptionError(field, f"{text!r}: expected joint names or indices separated by commas")
    return parts


def frame_ranges(text: str | None) -> tuple[tuple[Time, Time], ...]:
    """``"0:20,150:196"`` (frames) or ``"0s:1.5s"`` (seconds): half-open ranges of a capture,
    each start before its end where both are in the same unit."""
    if text is None:
        return ()
    if not isinstance(text, str):
        raise OptionError("highlight_frames", f"expected ranges such as '0:20,150:196', got {text!r}")
    out = []
    for part in text.split(","):
        ends = part.split(":")
        if len(ends) != 2 or not all(e.strip() for e in ends):
            raise OptionError("highlight_frames", f"{part.strip()!r} is not a range START:END "
                                                  "(frames 0:20, or seconds 0s:1.5s)")
        start, end = (Time.parse(e, "highlight_frames") for e in ends)
        if start.in_seconds == end.in_seconds and end.amount <= start.amount:
            raise OptionError("highlight_frames", f"{part.strip()!r} ends {'where' if end == start else 'before'} "
                                                  "it starts (the end is not in the range)")
        out.append((start, end))
    return tuple(out)


def parse_trail_length(value: Time | str | float) -> Time | str:
    """How far back a trail reaches: a time (``30`` frames, ``1s``) longer than 0, or ``all``."""
    if isinstance(value, str) and value.strip().lower() == "all":
        return "all"
    try:
        length = Time.parse(value, "trail_length")
    except OptionError as e:
        if "neither" not in e.reason:
            raise
        raise OptionError("trail_length", f"{value!r} is neither a frame number, seconds nor 'all' "
                                          "(e.g. 30, 1s or all)") from None
    if length.amount == 0:
        raise OptionError("trail_length", "must be longer than 0 (or 'all')")
    return length


@dataclass(frozen=True, eq=False)
class ReadOptions(_Options):
    """How a file is read into a clip.

    ``positions``: how BVH position channels of joints with a non-zero OFFSET are read
    (``auto``, ``add`` or ``replace``; see ``kinematics``). For joint arrays: ``skeleton``, a
    preset name or a rig.json path (default: the preset with that many joints); ``key``, the
    array of an .npz; ``mean``/``std``, files to de-normalise feature vectors with;
    ``input_fps``, the arrays' frame rate (default the preset dataset's, else 30); ``sample``,
    one sample of a file of several (MDM's results.npy).
    """

    positions: str = "auto"
    skeleton: str | None = None
    key: str | None = None
    mean: str | None = None
    std: str | None = None
    input_fps: float | None = None
    sample: int | None = None

    def __post_init__(self) -> None:
        _choice("positions", self.positions, READINGS)
        for name in ("skeleton", "mean", "std"):  # files: a Path is one too
            if isinstance(getattr(self, name), PathLike):
                object.__setattr__(self, name, fspath(getattr(self, name)))
        for name in ("skeleton", "key", "mean", "std"):
            value = getattr(self, name)
            if value is not None and (not isinstance(value, str) or not value.strip()):
                raise OptionError(name, f"must be a non-empty string, got {value!r}")
        if (self.mean is None) != (self.std is None):
            given, missing = ("mean", "std") if self.std is None else ("std", "mean")
            raise OptionError(missing, f"{given} is given without {missing}: de-normalising needs both")
        if self.input_fps is not None:
            fps = _real("input_fps", self.input_fps, positive=True)
            if not MIN_FPS <= fps <= MAX_FPS:
                raise OptionError("input_fps", f"must be between {MIN_FPS} and {MAX_FPS:g}, got {fps:g}")
            object.__setattr__(self, "input_fps", fps)
        if self.sample is not None:
            object.__setattr__(self, "sample", _integer("sample", self.sample, 0, 2**31 - 1))


def build(options: RenderOptions | None = None, read: ReadOptions | None = None,
          overrides: Mapping[str, Any] | None = None) -> tuple[RenderOptions, ReadOptions]:
    """The two option records from an optional base of each and keyword overrides of either's
    fields (the API's ``render(clip, out, style="sticks", positions="add")``)."""
    options = RenderOptions() if options is None else options
    read = ReadOptions() if read is None else read
    if not isinstance(options, RenderOptions):
        raise OptionError("options", f"must be a RenderOptions, got {type(options).__name__}")
    if not isinstance(read, ReadOptions):
        raise OptionError("read", f"must be a ReadOptions, got {type(read).__name__}")
    if not overrides:
        return options, read
    read_names = {f.name for f in dataclasses.fields(ReadOptions)}
    read_changes = {k: v for k, v in overrides.items() if k in read_names}
    draw_changes = {k: v for k, v in overrides.items() if k not in read_names}
    return options.replace(**draw_changes), read.replace(**read_changes)
