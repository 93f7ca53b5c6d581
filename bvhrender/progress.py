"""A one-line progress bar on stderr, shown only on a terminal and only for longer renders."""

from __future__ import annotations

import sys
import time
from typing import Callable, TextIO

_WAIT = 0.7  # seconds before the bar appears: short renders stay silent
_EVERY = 0.1  # seconds between redraws


class Progress:
    """``update(done)`` as frames finish; ``close()`` clears the line."""

    def __init__(self, total: int, label: str = "", stream: TextIO | None = None):
        self.total = max(1, total)
        self.label = label
        self.stream = stream or sys.stderr
        self._start = time.perf_counter()
        self._last = 0.0
        self._shown = False

    def update(self, done: int) -> None:
        now = time.perf_counter()
        if now - self._start < _WAIT or (now - self._last < _EVERY and done < self.total):
            return
        self._last = now
        self._shown = True
        frac = min(1.0, done / self.total)
        width = 30
        bar = "#" * int(frac * width) + "-" * (width - int(frac * width))
        rate = done / max(now - self._start, 1e-9)
        left = (self.total - done) / rate if rate > 0 else 0.0
        self.stream.write(f"\r{self.label} [{bar}] {done}/{self.total} {rate:5.0f} fps {left:4.0f} s left ")
        self.stream.flush()

    def close(self) -> None:
        if self._shown:
            self.stream.write("\r\033[K")
            self.stream.flush()


class _Callback:
    def __init__(self, fn: Callable[[int, int], None], total: int):
        self.fn, self.total = fn, total

    def update(self, done: int) -> None:
        self.fn(done, self.total)

    def close(self) -> None:
        pass


def make(progress: bool | Callable[[int, int], None] | None, total: int, label: str = "") -> Progress | _Callback | None:
    """What the ``progress`` argument of ``render`` asks for: something with ``update(done)``
    and ``close()``, or None.

    None: a bar when stderr is a terminal; False: nothing; True: a bar regardless; a callable
    is called as ``progress(done, total)`` after each frame.
    """
    if callable(progress):
        return _Callback(progress, total)
    if progress is False or (progress is None and not sys.stderr.isatty()):
        return None
    return Progress(total, label)
