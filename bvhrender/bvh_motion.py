"""The MOTION numbers of a BVH file: F x C values, often hundreds of megabytes of text.

They are read as bytes in chunks of a few megabytes, each cut at a blank so that no number is
split and converted by one NumPy call; one cheap max() over the chunk then finds any value that
is not finite or out of range. Only a chunk that fails either way is looked at token by token,
to name its first bad value and that value's line, so the error is the first bad value in the
file whatever the chunk size.

A regular file's size bounds the numbers it can hold, so its array is allocated up front, every
token is checked and a wrong count is reported after them. A pipe or device has no size and may
never end: its array grows as values arrive, and reading stops at the first value too many or
after _MAX_BLANK bytes without one. Either way a token that fills a whole chunk and runs past
_MAX_TOKEN bytes is refused, not gathered.
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Iterator
from itertools import islice
from typing import BinaryIO, NoReturn

import numpy as np

from .errors import BVHError

_CHUNK = 1 << 23  # motion bytes per NumPy call: big enough to amortise it, small next to the array
_MAX_TOKEN = 1 << 20  # a run of text this long without a blank cannot be a number
_MAX_BLANK = 1 << 26  # a stream sending this much blank text in a row has stopped sending values
MAX_VALUE = 1e9  # centimetres or degrees: anything bigger is corrupt, and its squares overflow

# One way to match each number (no `[0-9]+\.?[0-9]*`), so a long bad token costs linear time.
DECIMAL = r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
NONFINITE = r"[+-]?(?:inf(?:inity)?|nan)"
BINARY = re.compile(rb"[\x00-\x08\x0e-\x1f]")  # control bytes no text editor writes
_DATA_TOKEN = re.compile(rb"\r\n|[\r\n]|[^ \t\n\r\x0b\x0c]+")  # line ends too, to count lines
_DATA_DECIMAL = re.compile(DECIMAL.encode())
_DATA_NONFINITE = re.compile(NONFINITE.encode(), re.IGNORECASE)


def line_ends(text: bytes) -> int:
    return text.count(b"\n") + text.count(b"\r") - text.count(b"\r\n")


def short(token: str | bytes) -> str:
    """The token as text, cut to 30 characters so that a message stays one readable line."""
    text = token.decode("latin-1") if isinstance(token, bytes) else token
    return text if len(text) <= 30 else text[:30] + "..."


def quote(token: str | bytes) -> str:
    return repr(short(token))


_DECIMAL_COMMA = re.compile(r"[+-]?\d+,\d+")


def comma_hint(token: str | bytes) -> str:
    """What to add to a message about a token that is a number with a decimal comma (an
    exporter writing its locale's numbers), else nothing."""
    text = token.decode("latin-1") if isinstance(token, bytes) else token
    return " (a decimal comma: BVH numbers take a point)" if _DECIMAL_COMMA.fullmatch(text) else ""


def out_of_range(value: float) -> str:
    return f"{value!r} is out of range (BVH values must be within ±1e9)"


def read_motion(
    head: bytes, stream: BinaryIO, shape: tuple[int, int], line: int, size: int | None,
    source: str,
) -> np.ndarray:
    """The (F, C) float64 values: `head` (the bytes the header read past its end, from `line`)
    then the rest of the stream; `size` is the bytes left in a regular file, None for a stream."""
    motion = _Motion(shape, line, size, source)
    try:
        for chunk in _chunks(head, stream):
            motion.add(chunk)
    except _LongToken as long:
        motion.fail_long(long.text)
    return motion.result()


class _LongToken(Exception):
    """A chunk's worth of text without a blank: one token too long to be a number."""

    def __init__(self, text: bytes):
        super().__init__()
        self.text = text


def _chunks(head: bytes, stream: BinaryIO) -> Iterator[bytes]:
    """The motion text in pieces of about _CHUNK bytes, each cut at whitespace so that no
    number is split, and after a LF where there is one so that no CRLF is split either."""
    tail = head
    while block := stream.read(_CHUNK):
        text = tail + block if tail else block
        cut = text.rfind(b"\n") + 1 or max(text.rfind(blank) for blank in b" \t\r\v\f")
        if cut <= 0:  # no place to cut yet: one very long token
            if len(text) > _MAX_TOKEN:
                raise _LongToken(text)
            tail = text
            continue
        yield text[:cut]
        tail = text[cut:]
    if tail:
        yield tail


class _Motion:
    """The values so far, checked and stored chunk by chunk; `line` is the next chunk's line."""

    def __init__(self, shape: tuple[int, int], line: int, size: int | None, source: str):
        self.num_frames, self.num_channels = shape
        self.needed = self.num_frames * self.num_channels
        self.line = line
        self.header_line = line - 1
        self.streaming = size is None
        self.source = source
        # Each number takes a byte and a separator, so a bogus Frames allocates nothing.
        self.values = self._empty(0 if size is None else min(self.needed, max(size + 1, 0) // 2))
        self.count = 0
        self.blank = 0  # bytes since the last chunk with values
        self.last: tuple[bytes, int, int] | None = None  # chunk, line, count: the last with values
        self.extra_line: int | None = None  # line of the first value past the expected count

    def add(self, chunk: bytes) -> None:
        if chunk.isspace():  # (NumPy reads a blank string as [-1.0])
            self._pause(len(chunk))
        else:
            got = self._convert(chunk)
            self._store(chunk, got)
            self.last, self.blank = (chunk, self.line, got.size), 0
        self.line += line_ends(chunk)

    def result(self) -> np.ndarray:
        if self.count > self.needed:
            self._fail_extra()
        if self.count < self.needed:
            self._fail_short()
        return self.values.reshape(self.num_frames, self.num_channels)

    def fail_long(self, text: bytes) -> NoReturn:
        token, at = _token_at(text, self.line, 0)
        if BINARY.search(token):
            raise BVHError("not a BVH text file", self.source, at)
        message = f"{quote(token)} is not a number (it runs past {_MAX_TOKEN >> 20} MiB)"
        raise BVHError(message, self.source, at)

    def _convert(self, chunk: bytes) -> np.ndarray:
        try:
            got = _numbers(chunk)
        except ValueError:
            return _convert_slowly(chunk, self.line, self.source)
        magnitude = np.abs(got)
        if not magnitude.max() <= MAX_VALUE:  # a NaN fails this too
            index = int(np.argmin(magnitude <= MAX_VALUE))
            token, at = _token_at(chunk, self.line, index)
            raise BVHError(_refused(token, float(got[index])), self.source, at)
        return got

    def _store(self, chunk: bytes, got: np.ndarray) -> None:
        end = self.count + got.size
        if end <= self.needed:
            if end > self.values.size:
                self._grow(end)
            self.values[self.count : end] = got
        elif self.extra_line is None:
            self.extra_line = _token_at(chunk, self.line, self.needed - self.count)[1]
        self.count = end
        if self.streaming and self.extra_line is not None:
            self._fail_extra()  # now: a stream may never end

    def _grow(self, end: int) -> None:
        """Make room for `end` values, doubling so that a stream's values are copied O(1) times."""
        bigger = self._empty(min(self.needed, max(end, 2 * self.values.size)))
        bigger[: self.count] = self.values[: self.count]
        self.values = bigger

    def _empty(self, size: int) -> np.ndarray:
        try:
            return np.empty(size)
        except MemoryError:
            message = f"{self._shape} do not fit in memory"
            raise BVHError(message, self.source, self.header_line) from None

    def _pause(self, size: int) -> None:
        self.blank += size
        if self.streaming and self.blank > _MAX_BLANK:
            message = f"no value in over {_MAX_BLANK >> 20} MiB of text"
            raise BVHError(message, self.source, self.line)

    def _fail_extra(self) -> NoReturn:
        extra = self.count - self.needed
        least = "at least " if self.streaming else ""  # a stream stops at the first chunk too many
        noun = "value" if extra == 1 else "values"
        message = f"MOTION has {least}{extra} {noun} more than {self._shape}"
        raise BVHError(message, self.source, self.extra_line)

    def _fail_short(self) -> NoReturn:
        at = self.header_line
        if self.last is not None:
            chunk, line, count = self.last
            at = _token_at(chunk, line, count - 1)[1]
        frames, channels = self.num_frames, self.num_channels
        frame, have = divmod(self.count, channels)
        message = (f"frame {frame + 1} of {frames} has {have} of {channels} values" if have
                   else f"MOTION has only {frame} of {frames} frames")
        raise BVHError(message, self.source, at)

    @property
    def _shape(self) -> str:
        return f"{self.num_frames} frames x {self.num_channels} channels"


def _numbers(chunk: bytes) -> np.ndarray:
    """The chunk's numbers in one NumPy call; ValueError at a token NumPy cannot read (before
    NumPy 2.3 it stopped there with a DeprecationWarning instead of raising)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        try:
            return np.fromstring(chunk, sep=" ")
        except DeprecationWarning as e:
            raise ValueError(str(e)) from None


def _refused(token: bytes, value: float) -> str:
    """Why a value that parsed is refused: the same words on the fast and the slow path."""
    if math.isfinite(value):
        return out_of_range(value)
    return f"{quote(token)} is not a finite number"


def _tokens(chunk: bytes, line: int) -> Iterator[tuple[bytes, int]]:
    """The chunk's whitespace-separated tokens with their lines (the slow path, for errors)."""
    for match in _DATA_TOKEN.finditer(chunk):
        token = match.group()
        if token[0] in b"\r\n":
            line += 1
        else:
            yield token, line


def _token_at(chunk: bytes, line: int, index: int) -> tuple[bytes, int]:
    return next(islice(_tokens(chunk, line), index, None))


def _convert_slowly(chunk: bytes, line: int, source: str) -> np.ndarray:
    """Convert a chunk NumPy refused, token by token, to name its first bad value."""
    values = []
    for token, at in _tokens(chunk, line):
        if not _DATA_DECIMAL.fullmatch(token):
            if BINARY.search(token):
                raise BVHError("not a BVH text file", source, at)
            kind = "a finite number" if _DATA_NONFINITE.fullmatch(token) else "a number"
            raise BVHError(f"{quote(token)} is not {kind}{comma_hint(token)}", source, at)
        value = float(token)
        if not abs(value) <= MAX_VALUE:
            raise BVHError(_refused(token, value), source, at)
        values.append(value)
    return np.array(values, dtype=np.float64)
