"""``bvhrender sheet``: a clip's key frames in one labelled image, the way captures are shown in
papers (the point model and the stick model, four key frames each).

Panels are renders at the options' size; each has a caption band below it with the capture's
own frame number and time. Several styles make several row blocks, one style each, sharing the
same key frames. Panels sit on white with a ``GAP``-pixel gutter around and between them.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from .check import evenly_spaced, output_length, parse_frames, write_png
from .errors import OutputError, RenderError
from .font import LINE_HEIGHT, draw_text, text_mask
from .options import STYLES, RenderOptions

GAP = 8  # white pixels around and between panels
PAPER = 255
INK = (40, 40, 40)


def parse_frame_choice(text: str) -> tuple[int | None, list[int] | None]:
    """``--frames``: ``"4"`` is a count (4, None); ``"0,40,80"`` a list (None, [0, 40, 80])."""
    if "," in text:
        return None, parse_frames(text)
    try:
        count = int(text)
    except ValueError:
        raise RenderError(f"--frames {text!r}: expected a count (4) or frame numbers (0,40,80)") from None
    if count < 1:
        raise RenderError(f"--frames must be at least 1, got {count}")
    return count, None


def parse_every(text: str, fps: float) -> float:
    """An interval in output frames: ``"0.5s"`` seconds, or ``"30"`` frames."""
    value = text.strip().lower()
    try:
        step = float(value[:-1]) * fps if value.endswith("s") else float(int(value))
    except ValueError:
        raise RenderError(f"--every {text!r}: expected seconds (0.5s) or a frame count (30)") from None
    if not step > 0:
        raise RenderError(f"--every {text!r} must be positive")
    return step


def keyframes(length: int, *, count: int | None = None, every: float | None = None) -> list[int]:
    """Output frame numbers: one every ``every`` frames from the first, else ``count`` (default
    ``check.DEFAULT_COUNT``) spread evenly, first and last included."""
    if length <= 0:
        raise RenderError("the clip has no frames to put on a sheet")
    if every is not None:
        return sorted({int(round(i * every)) for i in range(int(math.floor((length - 1) / every + 1e-9)) + 1)})
    return evenly_spaced(length, count) if count else evenly_spaced(length)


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


def compose(rows: list[list[np.ndarray]], captions: list[list[list[str]]]) -> np.ndarray:
    """Panels (all the same size) in rows on white, each captioned below with its parts (see
    ``caption_text``), centred and clipped to the panel's width."""
    h, w = rows[0][0].shape[:2]
    scale = caption_scale(w)
    texts = [[caption_text(parts, w) for parts in row] for row in captions]
    band = caption_height(max(t.count("\n") + 1 for row in texts for t in row), w)
    columns = max(len(r) for r in rows)
    sheet = np.full((GAP + len(rows) * (h + band + GAP), GAP + columns * (w + GAP), 3), PAPER, np.uint8)
    for r, (panels, row) in enumerate(zip(rows, texts)):
        y = GAP + r * (h + band + GAP)
        for c, (panel, text) in enumerate(zip(panels, row)):
            x = GAP + c * (w + GAP)
            sheet[y : y + h, x : x + w] = panel[..., :3]
            caption = sheet[y + h : y + h + band, x : x + w]  # a view: drawing is clipped to it
            for i, line in enumerate(text.split("\n")):
                left = max(0, (w - text_mask(line, scale).shape[1]) // 2)
                draw_text(caption, line, left, (3 + i * LINE_HEIGHT) * scale, INK, scale, shadow=False)
    return sheet


def make_sheet(
    clip,
    options: RenderOptions,
    *,
    count: int | None = None,
    every: str | None = None,
    frames: list[int] | None = None,
    styles: list[str] | None = None,
    columns: int | None = None,
) -> np.ndarray:
    """The sheet as an (H, W, 3) uint8 image. Key frames: ``frames`` (output frame numbers),
    else one ``every`` interval, else ``count`` evenly spaced."""
    from .gl import Renderer
    from .render import capture_time
    from .render import frames as render_frames

    styles = styles or [options.style]
    for style in styles:
        if style not in STYLES:
            raise RenderError(f"unknown style {style!r}; choose from {', '.join(STYLES)}")
    length = output_length(clip, options)
    fps = options.fps or clip.fps
    picks = frames or keyframes(length, count=count, every=parse_every(every, fps) if every else None)
    if picks[-1] >= length:
        raise RenderError(f"frame {picks[-1]} is past the end ({length} frames)")
    columns = min(columns or len(picks), len(picks))
    start = 0.0 if options.start is None else clip.frame_number(options.start, name="start") * clip.frame_time
    stamps = [capture_time(start, clip.frame_time, i, fps) for i in picks]
    labels = [[f"frame {frame}", f"{t:.2f} s"] for frame, t in stamps]
    rows, captions = [], []
    with Renderer(options.width, options.height, msaa=options.msaa) as renderer:  # one GL context
        for style in styles:
            panels = list(render_frames(clip, options.replace(style=style), indices=picks, renderer=renderer))
            prefix = [style] if len(styles) > 1 else []
            for at in range(0, len(picks), columns):
                rows.append(panels[at : at + columns])
                captions.append([prefix + parts for parts in labels[at : at + columns]])
    return compose(rows, captions)


def write_sheet(
    source: str | os.PathLike,
    output: str | os.PathLike,
    options: RenderOptions,
    *,
    positions: str = "auto",
    **choice,
) -> tuple[int, int]:
    """Load ``source``, make its sheet (``choice``: ``make_sheet``'s keywords) and write it to
    ``output`` as one PNG, atomically; returns the sheet's (width, height)."""
    from .clip import load
    from .encode import check_writable, is_sequence, output_kind

    if output_kind(output) != "png" or is_sequence(output):
        raise OutputError(f"a sheet is one PNG image, not {os.fspath(output)!r}")
    check_writable(output)
    image = make_sheet(load(source, positions), options, **choice)
    write_png(Path(output), image)
    return image.shape[1], image.shape[0]
