"""Frame labels: each clip's name, and with ``label`` the capture's own frame and time, in the
built-in font; a title across the top and each clip's caption (a generated sample's prompt),
word-wrapped. A label's fixed part is fitted to its tile and rasterised once per render; only
the stamp (``frame 51  2.13 s``) is drawn per frame. A title may change partway (a text per
frame): each text is rasterised once, and shown on the frames that have it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .font import ADVANCE, LINE_HEIGHT, text_mask
from .frame import Label
from .timeline import Timeline

TEXT_COLOR = (0.93, 0.93, 0.93)  # on a dark background, with a drop shadow
DARK_TEXT = (0.12, 0.12, 0.14)  # on a light one (a shadow would only thicken it)
MAX_CAPTION_LINES = 4  # a longer prompt ends in "..." on the last line


def label_scale(height: int) -> int:
    """Font scale for a frame this tall: about 9 font pixels per 360 rows."""
    return max(1, round(height / 360))


def fit(text: str, width: int, scale: int, keep: int = 0) -> str:
    """``text`` shortened with "..." so its mask is at most ``width`` pixels wide, keeping room
    for ``keep`` more characters after it."""
    return _shorten(text, (width // scale + 1) // ADVANCE - keep)


def _shorten(text: str, room: int) -> str:
    """``text`` in at most ``room`` characters, ending in "..." where it is cut."""
    if len(text) <= room:
        return text
    return text[: room - 3] + "..." if room > 3 else text[: max(room, 0)]


def tile_names(names: list[str], views: list[str | None], widths: list[int], scale: int,
               keeps: list[int]) -> list[str]:
    """Each tile's label, its clip's name and view (``walk: side``) at most its ``widths``
    pixels wide with room for ``keeps`` more characters: the name is shortened first, alike in
    every tile that shows it, and where less than three of its letters would show in any tile,
    every tile shows its view alone (tiles of one render read alike), shortened last."""
    room = [(w // scale + 1) // ADVANCE - k - len(f": {v}") for w, k, v in zip(widths, keeps, views)]
    named = all(len(n) <= r or r >= 6 for n, v, r in zip(names, views, room) if v)  # three letters and "..."
    least: dict[str, int] = {}
    for n, v, r in zip(names, views, room):
        if v:
            least[n] = min(r, least.get(n, r))
    return [_shorten(n, least[n]) + f": {v}" if v and named else fit(v or n, w, scale, k)
            for n, v, w, k in zip(names, views, widths, keeps)]


def wrap(text: str, width: int, scale: int, lines: int = MAX_CAPTION_LINES) -> str:
    """``text`` broken into lines at most ``width`` pixels wide (at words where it can, inside a
    word too long for a line), at most ``lines`` of them, the last shortened with "..."."""
    room = max(1, (width // scale + 1) // ADVANCE)
    out: list[str] = []
    for paragraph in text.splitlines() or [""]:
        line = ""
        for word in paragraph.split():
            while len(word) > room:  # a word longer than the line is cut where the line ends
                if line:
                    out.append(line)
                out.append(word[:room])
                line, word = "", word[room:]
            if not line:
                line = word
            elif len(line) + 1 + len(word) <= room:
                line += " " + word
            else:
                out.append(line)
                line = word
        out.append(line)
    if len(out) > lines:
        out = out[: lines - 1] + [fit(" ".join(out[lines - 1 :]), width, scale)]
    return "\n".join(out)


def stamp(clock: Timeline, k: int) -> str:
    """Output frame ``k`` named on a capture's clock: its own frame number and time."""
    frame, t = clock.capture_time(k)
    return f"frame {frame}  {t:.2f} s"


@dataclass(frozen=True)
class _Part:
    x: int
    y: int
    mask: np.ndarray | None  # the fixed text, or None
    clock: Timeline | None  # the clip whose clock stamps it, or None
    room: int  # pixels it may take
    color: tuple[float, float, float]


class Labels:
    """The labels of every frame of one render.

    ``names``/``colors``/``captions``: per clip; ``tiles``: (viewport, clip indices, view name
    or None) per tile; ``overlay``: all clips in one tile, a line per name in the clip's colour
    (and each tile its view's name above them); ``stamped``: add the stamp; ``title``: a caption
    across the top of the frame, or one per frame of the first clip's capture (the labels below
    sit under the tallest). ``background``: text is light on a dark one, dark on a light one.
    """

    def __init__(self, names: list[str], colors: list, clocks: list[Timeline], tiles: list,
                 width: int, height: int, *, overlay: bool, stamped: bool, length: int,
                 captions: list[str | None] | None = None, title: str | tuple[str, ...] | None = None,
                 background: tuple[float, float, float] = (0.0, 0.0, 0.0)):
        sc = self.scale = label_scale(height)
        light = float(np.dot(background, (0.299, 0.587, 0.114))) >= 0.5
        self._ink, self._shadow = (DARK_TEXT, 0) if light else (TEXT_COLOR, sc)
        self._fixed: dict[int, Label] = {}  # each fixed part's Label, one object for every frame
        margin = 6 * sc
        captions = captions or [None] * len(names)
        self.parts: list[_Part] = []
        self._clock = clocks[0]
        self._titles = None if title is None or isinstance(title, str) else title  # per capture frame
        top = self._title_block(title, margin, width - 2 * margin)
        if overlay:
            for vp, _, view in tiles:
                if view:
                    self._text(fit(view, vp[2] - 2 * margin, sc), vp[0] + margin, max(vp[1] + 5 * sc, top),
                               vp[2] - 2 * margin)
            vp, _, view = tiles[0]
            top += LINE_HEIGHT * sc if view else 0
            room = vp[2] - 2 * margin
            for n, (name, col) in enumerate(zip(names, colors)):
                self.parts.append(_Part(vp[0] + margin, top + n * LINE_HEIGHT * sc, text_mask(fit(name, room, sc), sc),
                                        None, room, col))
            if stamped:
                self.parts.append(_Part(vp[0] + margin, top + len(names) * LINE_HEIGHT * sc, None, clocks[0], room,
                                        self._ink))
            return
        named = len(tiles) > 1 or stamped
        labelled = ([names[group[0]] for _, group, _ in tiles], [view for _, _, view in tiles],
                    [vp[2] - 2 * margin for vp, _, _ in tiles], sc)
        labels = tile_names(*labelled, [0] * len(tiles))
        keeps = [len("  " + stamp(clocks[group[0]], length - 1)) if stamped else 0 for _, group, _ in tiles]  # widest
        beside = tile_names(*labelled, keeps)
        own_line = stamped and beside != labels  # a stamp beside the names would cut them: it goes below
        labels = labels if own_line else beside
        for (vp, group, _), name in zip(tiles, labels):
            i = group[0]
            room = vp[2] - 2 * margin
            y = max(vp[1] + 5 * sc, top if vp[1] == 0 else 0)
            clock = clocks[i] if stamped else None
            lines = [(name, None), ("", clock)] if own_line else [(name + ("  " if name and stamped else ""), clock)]
            for text, at in lines if named else ():
                if text or at:  # a tile too narrow for any of its name shows none
                    self.parts.append(_Part(vp[0] + margin, y, text_mask(text, sc) if text else None, at, room,
                                            self._ink))
                    y += LINE_HEIGHT * sc
            titled = bool(self._hidden) and len(tiles) == 1  # one tile: the title is its caption
            caption = captions[i] if not titled else None
            if caption:
                self._text(wrap(caption, room, sc), vp[0] + margin, y, room)

    def _title_block(self, title: str | tuple[str, ...] | None, x: int, room: int) -> int:
        """Each distinct title's lines at the top of the frame, and by title the others' parts
        (``_hidden``); the y below the tallest."""
        sc = self.scale
        top = bottom = 5 * sc
        lines: dict[str, range] = {}
        for text in dict.fromkeys([title] if isinstance(title, str) else title or ()):
            if text:
                start = len(self.parts)
                bottom = max(bottom, self._text(wrap(text, room, sc), x, top, room) + 3 * sc)
                lines[text] = range(start, len(self.parts))
        self._title_parts = frozenset(i for span in lines.values() for i in span)
        self._hidden: dict[str, frozenset[int]] = {text: self._title_parts.difference(span)
                                                   for text, span in lines.items()}
        return bottom

    def _text(self, text: str, x: int, y: int, room: int) -> int:
        """A fixed block of text at (x, y), a label a line (the renderer redraws a fixed label
        where a figure comes over it: only the lines it reaches); the y just below it."""
        sc = self.scale
        lines = text.split("\n")
        for i, line in enumerate(lines):
            self.parts.append(_Part(x, y + i * LINE_HEIGHT * sc, text_mask(line, sc), None, room, self._ink))
        return y + (len(lines) * LINE_HEIGHT - 1) * sc

    def at(self, k: int) -> tuple[Label, ...]:
        """The labels of output frame ``k``."""
        sc = self.scale
        out = []
        hidden = self._hidden_at(k)
        for i, part in enumerate(self.parts):
            if i in hidden:
                continue
            mask = part.mask
            if part.clock is None:
                if i not in self._fixed:
                    self._fixed[i] = Label(mask[:, : max(part.room, 0)], part.x, part.y, part.color, self._shadow,
                                          fixed=True)
                out.append(self._fixed[i])
                continue
            text = text_mask(stamp(part.clock, k), sc)
            if mask is not None:  # one blank font column between, as in one string
                text = np.concatenate([mask, np.zeros((mask.shape[0], sc), np.float32), text], axis=1)
            out.append(Label(text[:, : max(part.room, 0)], part.x, part.y, part.color, self._shadow))
        return tuple(out)

    def _hidden_at(self, k: int) -> frozenset[int]:
        """The title parts output frame ``k`` does not show: those of every title but its own."""
        if self._titles is None:
            return frozenset()
        frame = min(max(self._clock.capture_time(k)[0], 0), len(self._titles) - 1)
        return self._hidden.get(self._titles[frame], self._title_parts)  # an empty title: none shown
