"""Click parameter types for bvhrender's values, and the flag each library field is given by.

Each type parses its text once, with the library's own parser, so a bad value is a usage error
(one line, exit 2) naming its flag before any work is done.
"""

from __future__ import annotations

import os
import shlex
from typing import Any

import click

from ..errors import OptionError
from ..options import STYLES, Time, frame_ranges, parse_color, parse_floor, parse_size, parse_trail_length, parse_views

# Library field -> command-line flag, where they differ by more than "--" and dashes.
FLAGS = {"width": "--size", "height": "--size", "size": "--size", "background": "--bg",
         "indices": "--frames", "count": "--frames", "skip_existing": "--skip-existing",
         "audio_dir": "--audio-dir"}


def flag(field: str) -> str:
    """The flag that sets library field ``field`` (``width`` -> ``--size``)."""
    return FLAGS.get(field, "--" + field.replace("_", "-"))


class _LibraryType(click.ParamType):
    """A type whose ``parse`` raises the library's ``OptionError``, shown as click's."""

    def parse(self, text: str) -> Any:
        raise NotImplementedError

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        if not isinstance(value, str):
            return value
        try:
            return self.parse(value)
        except OptionError as e:
            self.fail(e.reason, param, ctx)


class TimeType(_LibraryType):
    """A frame number (``120``) or seconds (``2.5s``, or ``2.5``)."""

    name = "time"

    def parse(self, text: str) -> Time:
        return Time.parse(text)


class OffsetType(_LibraryType):
    """A time that may be negative: ``-0.5s``, ``2.5s``, ``12`` (frames)."""

    name = "time"

    def parse(self, text: str) -> Time:
        return Time.parse(text, "audio_offset", signed=True)


class FloorType(_LibraryType):
    """``auto``, ``lowest`` or a height."""

    name = "auto|lowest|HEIGHT"

    def parse(self, text: str) -> str | float:
        return parse_floor(text)
class SpanType(_LibraryType):
    """A time (``30`` frames, ``1s``) or ``all``."""

    name = "time|all"

    def parse(self, text: str) -> Time | str:
        return parse_trail_length(text)


class RangesType(_LibraryType):
    """Half-open ranges ``0:20,150:196`` (frames) or ``0s:1.5s`` (seconds), kept as text."""

    name = "ranges"

    def parse(self, text: str) -> str:
        frame_ranges(text)
        return text


class SizeType(_LibraryType):
    """``WIDTHxHEIGHT`` in pixels."""

    name = "WxH"

    def parse(self, text: str) -> tuple[int, int]:
        return parse_size(text)


class ColorType(_LibraryType):
    """``#rrggbb``, ``#rgb`` or a basic colour name, kept as text (the options store text)."""

    name = "colour"

    def parse(self, text: str) -> str:
        parse_color(text)
        return text


class FrameListType(_LibraryType):
    """Output frame numbers, ``0,50,100``: sorted, distinct, not negative."""

    name = "frames"

    def parse(self, text: str) -> tuple[int, ...]:
        parts = [part.strip() for part in text.split(",") if part.strip()]
        if not parts or not all(part.isdigit() and part.isascii() for part in parts):
            raise OptionError("frames", f"{text!r}: expected frame numbers separated by commas, e.g. 0,50,100")
        return tuple(sorted({int(part) for part in parts}))


class FrameChoiceType(FrameListType):
    """How many key frames (``4``) or which ones (``0,40,80``): an int or a tuple of them."""

    name = "N|frames"

    def parse(self, text: str) -> int | tuple[int, ...]:
        if "," in text:
            return super().parse(text)
        if not text.strip().isdigit() or int(text) < 1:
            raise OptionError("frames", f"{text!r}: expected a count of at least 1 (4) or frame numbers (0,40,80)")
        return int(text)


class StylesType(_LibraryType):
    """Styles separated by commas, each one of ``options.STYLES``."""

    name = "styles"

    def parse(self, text: str) -> tuple[str, ...]:
        styles = tuple(s.strip() for s in text.split(",") if s.strip())
        bad = [s for s in styles if s not in STYLES]
        if not styles or bad:
            raise OptionError("styles", f"{text!r}: choose styles from {', '.join(STYLES)}, separated by commas")
        return styles


class ViewsType(_LibraryType):
    """View names separated by commas, each one of ``options.VIEWS``."""

    name = "views"

    def parse(self, text: str) -> tuple[str, ...]:
        return parse_views(text)


class ShardType(_LibraryType):
    """``K/N``: shard K (0 to N-1) of N."""

    name = "K/N"

    def parse(self, text: str) -> tuple[int, int]:
        from ..dataset import parse_shard

        return parse_shard(text)


class DeviceType(_LibraryType):
    """An EGL device number, or ``all`` (batch: spread the workers over every device)."""

    name = "N"

    def __init__(self, allow_all: bool = False):
        self.allow_all = allow_all
        if allow_all:
            self.name = "N|all"

    def parse(self, text: str) -> int | str:
        text = text.strip().lower()
        if self.allow_all and text == "all":
            return "all"
        if not text.isdigit():
            raise OptionError("device", f"{text!r}: expected a device number (0, 1, ...)"
                                        + (" or 'all'" if self.allow_all else ""))
        return int(text)


class ClipPath(click.Path):
    """A capture to render: a file; a folder is refused with the command that renders one."""

    def __init__(self) -> None:
        super().__init__(dir_okay=False)

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        if isinstance(value, str) and os.path.isdir(value):
            batch = f"bvhrender batch {shlex.quote(value)} -o OUT_DIR"
            self.fail(f"{value!r} is a folder; to render every capture in it: {batch}", param, ctx)
        return super().convert(value, param, ctx)


TIME = TimeType()
FLOOR = FloorType()
OFFSET = OffsetType()
SPAN = SpanType()
RANGES = RangesType()
SIZE = SizeType()
COLOR = ColorType()
FRAME_LIST = FrameListType()
FRAME_CHOICE = FrameChoiceType()
STYLE_LIST = StylesType()
VIEW_LIST = ViewsType()
SHARD = ShardType()
