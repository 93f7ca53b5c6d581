"""Frame labels: each clip's name, and with ``label`` the capture's own frame and time, in the
built-in font. A label's fixed part is fitted to its tile and rasterised once per render; only
the stamp (``frame 51  2.13 s``) is drawn per frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .font import ADVANCE, LINE_HEIGHT, text_mask
from .frame import Label
from .timeline import Timeline

TEXT_COLOR = (0.93, 0.93, 0.93)


def label_scale(height: int) -> int:
    """Font scale for a frame this tall: about 9 font pixels per 360 rows."""
    return max(1, round(height / 360))


def fit(text: str, width: int, scale: int, keep: int = 0) -> str:
    """``text`` shortened with "..." so its mask is at most ``width`` pixels wide, keeping room
    for ``keep`` more characters after it."""
    room = max(0, (width // scale + 1) // ADVANCE - keep)  # characters that fit
    if len(text) <= room:
        return text
    return text[: room - 3] + "..." if room > 3 else text[:room]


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

    ``names``/``colors``: per clip; ``tiles``: (viewport, clip indices, view name or None) per
    tile; ``overlay``: all clips in one tile, a line per name in the clip's colour (and each tile
    its view's name above them); ``stamped``: add the stamp.
    """

    def __init__(self, names: list[str], colors: list, clocks: list[Timeline], tiles: list,
                 width: int, height: int, *, overlay: bool, stamped: bool, length: int):
        sc = self.scale = label_scale(height)
        margin = 6 * sc
        self.parts: list[_Part] = []
        if overlay:
            for vp, _, view in tiles:
                if view:
                    room = vp[2] - 2 * margin
                    self.parts.append(_Part(vp[0] + margin, vp[1] + 5 * sc, text_mask(fit(view, room, sc), sc),
                                            None, room, TEXT_COLOR))
            vp, _, view = tiles[0]
            top, room = vp[1] + 5 * sc + (LINE_HEIGHT * sc if view else 0), vp[2] - 2 * margin
            for n, (name, col) in enumerate(zip(names, colors)):
                self.parts.append(_Part(vp[0] + margin, top + n * LINE_HEIGHT * sc,
                                        text_mask(fit(name, room, sc), sc), None, room, col))
            if stamped:
                self.parts.append(_Part(vp[0] + margin, top + len(names) * LINE_HEIGHT * sc, None, clocks[0], room,
                                        TEXT_COLOR))
            return
        if not (len(tiles) > 1 or stamped):
            return
        for vp, group, view in tiles:
            i = group[0]
            room = vp[2] - 2 * margin
            suffix = f": {view}" if view else ""
            keep = len(suffix) + (len("  " + stamp(clocks[i], length - 1)) if stamped else 0)  # the widest stamp
            name = fit(names[i], room, sc, keep) + suffix
            mask = text_mask(name + ("  " if stamped else ""), sc) if name else None
            self.parts.append(_Part(vp[0] + margin, vp[1] + 5 * sc, mask, clocks[i] if stamped else None, room,
                                    TEXT_COLOR))

    def at(self, k: int) -> tuple[Label, ...]:
        """The labels of output frame ``k``."""
        sc = self.scale
        out = []
        for part in self.parts:
            mask = part.mask
            if part.clock is not None:
                text = text_mask(stamp(part.clock, k), sc)
                if mask is not None:  # one blank font column between, as in one string
                    text = np.concatenate([mask, np.zeros((mask.shape[0], sc), np.float32), text], axis=1)
                mask = text
            out.append(Label(mask[:, : max(part.room, 0)], part.x, part.y, part.color, sc))
        return tuple(out)
