"""``bvhrender sheet``: a clip's key frames in one labelled image, the way captures are shown in
papers (the point model and the stick model, four key frames each).

Panels are renders at the options' size; each has a caption band below it with the capture's
own frame number and time. Several styles make several row blocks, one style each, sharing the
same key frames. Panels sit on white with a ``GAP``-pixel gutter around and between them.

Everything about the sheet is known before anything is rendered, so an impossible one is
refused first (an ``OptionError`` naming the field): no key frames, one past the end, more than
``MAX_PANELS`` panels or more than ``MAX_PIXELS`` pixels. A typo such as one key frame every
``1e-300s`` can neither hang nor exhaust memory. Panels are drawn straight into the sheet.
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from . import files, timeline
from .encode import Output
from .errors import OptionError, OutputError
from .font import LINE_HEIGHT, draw_text, text_mask
from .gl import lent
from .motion import Motion
from .options import STYLES, ReadOptions, RenderOptions, Time
from .readers import load_one
from .scene import Scene

GAP = 8  # white pixels around and between panels
PAPER = 255
INK = (40, 40, 40)
KEY_FRAMES = 4  # key frames when none are chosen
MAX_PANELS = 500  # more is a typo, not a figure for a paper
ROW_PANELS = 8  # panels a row takes when no columns are given; more wrap into rows about as full
MAX_PIXELS = 200_000_000  # 600 MB of RGB: more is a typo too


def caption_scale(width: int) -> int:
    """Font scale for a panel this wide: readable, not shouting."""
    return 2 if width >= 240 else 1


def caption_text(parts: list[str], width: int) -> str:
    """The parts on one line when they fit the panel's width, else one part per line."""
    line = "  ".join(parts)
    return line if text_mask(line, caption_scale(width)).shape[1] <= width else "\n".join(parts)


def caption_height(lines: int, width: int) -> int:
    """The caption band under a panel this wide: ``lines`` of text, a margin above and below."""
    return (lines * LINE_HEIGHT - 1 + 6) * caption_scale(width)


@dataclass(frozen=True)
class Layout:
    """Rows of panels of one size, each captioned below (see ``caption_text``): where each
    goes and how large the sheet is, before any panel exists."""

    width: int  # of a panel
    height: int
    texts: tuple[tuple[str, ...], ...]  # per row, per panel

    @classmethod
    def of(cls, width: int, height: int, captions: Sequence[Sequence[list[str]]]) -> Layout:
        return cls(width, height, tuple(tuple(caption_text(parts, width) for parts in row) for row in captions))

    @property
    def band(self) -> int:
        return caption_height(max(t.count("\n") + 1 for row in self.texts for t in row), self.width)

    @property
    def size(self) -> tuple[int, int]:
        """The sheet's (width, height)."""
        columns = max(len(row) for row in self.texts)
        return GAP + columns * (self.width + GAP), GAP + len(self.texts) * (self.height + self.band + GAP)

    def place(self, row: int, column: int) -> tuple[int, int]:
        """Top-left (y, x) of a panel."""
        return GAP + row * (self.height + self.band + GAP), GAP + column * (self.width + GAP)

    def paper(self) -> np.ndarray:
        """The sheet with its captions, centred and clipped to the panels' width, and no panels."""
        width, height = self.size
        sheet = np.full((height, width, 3), PAPER, np.uint8)
        scale, band = caption_scale(self.width), self.band
        for r, row in enumerate(self.texts):
            for c, text in enumerate(row):
                y, x = self.place(r, c)
                caption = sheet[y + self.height : y + self.height + band, x : x + self.width]  # a view: clips drawing
                for i, line in enumerate(text.split("\n")):
                    left = max(0, (self.width - text_mask(line, scale).shape[1]) // 2)
                    draw_text(caption, line, left, (3 + i * LINE_HEIGHT) * scale, INK, scale, shadow=False)
        return sheet

    def paste(self, sheet: np.ndarray, row: int, column: int, panel: np.ndarray) -> None:
        y, x = self.place(row, column)
        sheet[y : y + self.height, x : x + self.width] = panel[..., :3]


def keyframes(length: int, fps: float, *, count: int | None = None, frames: Sequence[int] | None = None,
              every: Time | str | float | None = None, styles: int = 1) -> list[int]:
    """Output frame numbers for the panels: ``frames`` as given, else one ``every`` interval
    (output frames, or seconds at ``fps``; under one frame is every frame), else ``count``
    (default ``KEY_FRAMES``) spread evenly, first and last included. ``OptionError`` naming
    the field for none, one past the end, or more than ``MAX_PANELS`` panels over ``styles``
    styles: the count is known before any list is made."""
    if frames is not None:
        field, picks = "frames", [_whole("frames", f, 0) for f in frames]
        if not picks:
            raise OptionError("frames", "no key frames given")
        if max(picks) >= length:
            raise OptionError("frames", f"frame {max(picks)} is past the end of the render ({length} frames)")
        n, make = len(picks), lambda: picks
    elif every is not None:
        field, every = "every", Time.parse(every, "every")
        if every.amount <= 0:
            raise OptionError("every", f"must be positive, got {every}")
        step = max(every.frames(1.0 / fps), 1.0)
        n, make = math.floor((length - 1) / step + 1e-9) + 1, lambda: timeline.every(length, step)
    else:
        field = "count"
        n = min(_whole("count", KEY_FRAMES if count is None else count, 1), length)
        make = lambda: timeline.evenly_spaced(length, n)  # noqa: E731
    if n * styles > MAX_PANELS:
        raise OptionError(field, f"{n:,} key frames x {styles} style(s) would be more than the {MAX_PANELS} "
                                 "panels a sheet may have")
    return make()


def default_columns(panels: int) -> int:
    """Panels per row when none are asked for: all in one up to ``ROW_PANELS``, else as few
    rows as that allows, filled alike (12 panels: two rows of 6), so that a long clip's every
    frame or ``--every 0.5s`` is not one image thousands of pixels wide."""
    rows = -(-panels // ROW_PANELS)
    return -(-panels // rows)


def _whole(field: str, value: object, low: int) -> int:
    if not isinstance(value, numbers.Integral) or isinstance(value, bool) or value < low:
        raise OptionError(field, f"must be a whole number, at least {low}, got {value!r}")
    return int(value)


def captions(clock: timeline.Timeline, picks: list[int], style: str | None = None) -> list[list[str]]:
    """Each panel's caption parts: its style (when several share the sheet), the capture's own
    frame number and time."""
    stamps = [clock.capture_time(k) for k in picks]
    return [([style] if style else []) + [f"frame {frame}", f"{t:.2f} s"] for frame, t in stamps]


def _styled(options: RenderOptions, style: str) -> RenderOptions:
    """``options`` in ``style``; a ``texture`` is the body's alone (the other rows leave it)."""
    return options.replace(style=style, texture=options.texture if style == "body" else None)


def _styles(styles: Sequence[str] | None, default: str) -> list[str]:
    chosen = [default] if styles is None else list(styles)
    if not chosen:
        raise OptionError("styles", "no styles given")
    for style in chosen:
        if style not in STYLES:
            raise OptionError("styles", f"unknown style {style!r}; choose from {', '.join(STYLES)}")
    return chosen


def png_target(output: str | os.PathLike, source: str | os.PathLike | Motion, what: str = "a sheet") -> Output:
    """The sheet's (or another still's) file, checked before any work: one PNG, writable, not the input."""
    path = os.fspath(output)
    target = Output.parse(path) if os.path.splitext(path)[1].lower() == ".png" else None
    if target is None or target.sequence:
        raise OutputError(f"{what} is one PNG image, not {path!r}")
    target.check_writable()
    input_path = source.source if isinstance(source, Motion) else os.fspath(source)
    if input_path != "<string>" and target.overwrites(input_path):
        raise OutputError(f"output {path!r} would overwrite the input {input_path!r}")
    return target


def write_sheet(
    source: str | os.PathLike | Motion,
    output: str | os.PathLike,
    options: RenderOptions,
    read: ReadOptions | None = None,
    *,
    count: int | None = None,
    frames: Sequence[int] | None = None,
    every: Time | None = None,
    columns: int | None = None,
    styles: Sequence[str] | None = None,
    device: int | None = None,
) -> tuple[int, int]:
    """Write ``source``'s key-frame sheet to ``output``, one PNG, atomically; returns its
    (width, height). Key frames: see ``keyframes``; ``columns``: panels per row (default
    ``default_columns``); ``styles``: one block of rows each (default ``options.style``). Everything is
    checked before the first panel is drawn."""
    target = png_target(output, source)
    chosen = _styles(styles, options.style)
    if columns is not None:
        _whole("columns", columns, 1)
    clip = source if isinstance(source, Motion) else load_one(source, read)
    first = Scene(clip, _styled(options, chosen[0]))
    picks = keyframes(first.length, first.fps, count=count, frames=frames, every=every, styles=len(chosen))
    per_row = min(columns or default_columns(len(picks)), len(picks))
    block = -(-len(picks) // per_row)  # rows per style
    rows: list[list[list[str]]] = []
    for style in chosen:
        parts = captions(first.timelines[0], picks, style if len(chosen) > 1 else None)
        rows += [parts[at : at + per_row] for at in range(0, len(picks), per_row)]
    layout = Layout.of(options.width, options.height, rows)
    width, height = layout.size
    if width * height > MAX_PIXELS:
        raise OptionError("size", f"the sheet would be {width}x{height} pixels, more than "
                                  f"{MAX_PIXELS // 10**6} megapixels; choose a smaller size or fewer key frames")
    sheet = layout.paper()
    with lent(device=device) as renderer:
        for b, style in enumerate(chosen):
            scene = first if b == 0 else Scene(clip, _styled(options, style))
            for j, frame in enumerate(scene.frames(picks)):
                renderer.draw(frame)
                layout.paste(sheet, b * block + j // per_row, j % per_row, renderer.rgba())
    files.write_png(target.path, sheet)
    return width, height
