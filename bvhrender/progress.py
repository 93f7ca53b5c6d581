"""The tool's one progress bar: a status line on stderr, drawn only on a terminal and only for
work that lasts, with messages printed above it. The command line makes one; the library only
reports progress through callbacks."""

from __future__ import annotations

import sys
import time
from typing import TextIO

_WAIT = 0.7  # seconds before the bar appears: short work stays silent
_EVERY = 0.1  # seconds between redraws
_WIDTH = 30


class Bar:
    """``total`` things to do (frames of one render, or the files of a batch); ``advance``
    as they are done, with the frames drawn so far for the rate."""

    def __init__(self, total: int, unit: str = "frames", label: str = "", *, enabled: bool = True,
                 stream: TextIO | None = None):
        self.stream = stream or sys.stderr
        self.enabled = enabled and self.stream.isatty()
        self.total, self.unit, self.label = max(total, 0), unit, label
        self.done = self.frames = 0
        self._start = time.perf_counter()
        self._drawn = 0.0
        self._shown = False

    def advance(self, done: int = 0, frames: int = 0) -> None:
        """``done`` more things finished, ``frames`` more frames drawn."""
        self.done += done
        self.frames += frames
        now = time.perf_counter()
        if now - self._start >= _WAIT and (now - self._drawn >= _EVERY or self.done >= self.total):
            self._draw(now)

    def say(self, text: str) -> None:
        """A message on its own line above the bar (always shown, terminal or not)."""
        self._clear()
        print(text, file=self.stream, flush=True)
        if self._shown:
            self._draw(time.perf_counter())

    def close(self) -> None:
        self._clear()
        self._shown = False

    def _draw(self, now: float) -> None:
        if not self.enabled:
            return
        self._drawn, self._shown = now, True
        filled = _WIDTH * min(self.done, self.total) // max(self.total, 1)
        rate = self.frames / max(now - self._start, 1e-9)
        line = f"[{'#' * filled}{'-' * (_WIDTH - filled)}] {self.done}/{self.total} {self.unit}, {rate:.0f} frames/s"
        if self.unit == "frames" and rate > 0:
            line += f", {(self.total - self.done) / rate:.0f} s left"
        self.stream.write(f"\r{self.label + ' ' if self.label else ''}{line}\x1b[K")
        self.stream.flush()

    def _clear(self) -> None:
        if self.enabled and self._shown:
            self.stream.write("\r\x1b[K")
            self.stream.flush()
