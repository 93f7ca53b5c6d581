"""BVH reader: text to a `Skeleton` and the (frames, channels) motion array.

A BVH file is a small header followed by a large block of numbers:

    HIERARCHY
    ROOT Hips {                      (or JOINT at the top level; more than one root may follow)
      OFFSET x y z
      CHANNELS n name...             (0 to 6 of X/Y/Z position/rotation, in any order)
      JOINT name { ... }             (children, recursively)
      End Site { OFFSET x y z }      (a leaf point with no channels)
    }
    MOTION
    Frames: F
    Frame Time: seconds
    F x C numbers, wrapped across lines in any way

The header is read in blocks, split into lines and tokens once, by a recursive descent that
mirrors this grammar; names are the rest of their line, so `JOINT Left Hip {` is called "Left
Hip". A pipe or device is read the same way, and may never end: a header over _MAX_HEADER bytes
or _MAX_LINES lines is refused. The numbers after it are read by `bvh_motion`.

Lines end with LF, CRLF or a lone CR, even mixed in one file, and are counted from 1 the way
an editor shows them. Every malformed input raises `BVHError` with the file and line.
"""

from __future__ import annotations

import codecs
import io
import os
import re
import stat
from typing import BinaryIO, NoReturn

import numpy as np

from .bvh_motion import (
    BINARY,
    DECIMAL,
    MAX_VALUE,
    NONFINITE,
    comma_hint,
    line_ends,
    out_of_range,
    quote,
    read_motion,
    short,
)
from .errors import BVHError
from .skeleton import CHANNEL_NAMES, Skeleton

_HEADER_BLOCK = 1 << 16  # header bytes per read
_MAX_HEADER, _MAX_LINES = 1 << 26, 10**6  # no header is near as long: a stream past it never ends
_MAX_DEPTH = 256  # joints nested deeper than this are surely broken (and would exhaust the stack)
_MAX_FRAMES = 2**31 - 1  # so that even (F, 0) for a skeleton without channels fits NumPy
_MIN_FRAME_TIME, _MAX_FRAME_TIME = 1e-6, 3600.0  # a megahertz to an hour a frame

_LINE_END = re.compile(rb"\r\n|\r|\n")
# Braces are tokens even when glued to a word, and a colon ends one: `Frames:10`, `Time:0.04`.
# (Names are not tokens but the rest of their line, so `mixamorig:Hips` is untouched.)
_TOKEN = re.compile(r"[{}]|[^ \t\n\r\x0b\x0c{}:]*:|[^ \t\n\r\x0b\x0c{}:]+")
_NUMBER = re.compile(f"{DECIMAL}|{NONFINITE}", re.IGNORECASE)  # what float() reads
_INTEGER = re.compile(r"[+-]?[0-9]+")
_CANONICAL_CHANNEL = {name.lower(): name for name in CHANNEL_NAMES}
_STRUCTURE = {"{", "}", "ROOT", "JOINT", "END", "OFFSET", "CHANNELS", "MOTION"}


def parse(data: str | bytes, source: str = "<string>") -> tuple[Skeleton, np.ndarray, float]:
    """Parse BVH text: (skeleton, frames (F, C) float64, frame time in seconds).

    Bytes are decoded as UTF-8, or Latin-1 where that fails, line by line.
    """
    if isinstance(data, str):
        data = data.encode("utf-8", "surrogatepass")
    return read_stream(io.BytesIO(data), len(data), source)


def parse_file(path: str | os.PathLike) -> tuple[Skeleton, np.ndarray, float]:
    """`parse` a file, streaming its numbers so memory stays near the size of the result."""
    source = str(path)
    try:
        with open(path, "rb") as file:
            info = os.fstat(file.fileno())
            size = info.st_size if stat.S_ISREG(info.st_mode) else None  # a pipe may never end
            return read_stream(file, size, source)
    except OSError as error:
        raise BVHError(f"cannot read the file: {error.strerror or error}", source) from None


def read_stream(stream: BinaryIO, size: int | None, source: str) -> tuple[Skeleton, np.ndarray, float]:
    """`parse` a binary stream, reading the header line by line, then streaming the numbers
    after it; `size` is its length in bytes, None where that is unknown (a pipe, which may
    never end); `source` names it in errors."""
    lines = _Lines(stream, source)
    skeleton, num_frames, frame_time = _Header(_Cursor(lines), source).parse()
    head = lines.rest()
    left = None if size is None else size - lines.read + len(head)
    shape = num_frames, skeleton.num_channels
    values = read_motion(head, stream, shape, lines.line + 1, left, source)
    return skeleton, values, frame_time


class _Lines:
    """The stream's lines, read in blocks and each split off once (a CR that ends a block waits
    for the next one, which may start with its LF); `line` counts the lines handed out."""

    def __init__(self, stream: BinaryIO, source: str):
        self._stream = stream
        self._source = source
        self._buffer = bytearray()
        self._start = 0  # where the next line starts in the buffer
        self._scan = 0  # where to look for its end: the bytes before hold none
        self._eof = False
        self.line = 0
        self.read = 0  # bytes read from the stream

    def next(self) -> bytes | None:
        """The next line without its end, or None at the end of the stream."""
        while (match := self._line_end()) is None:
            if self._eof:
                end = len(self._buffer)
                return self._cut(end, end) if self._start < end else None
            self._fill()
        return self._cut(match.start(), match.end())

    def rest(self) -> bytes:
        """The bytes read past the last line handed out."""
        return bytes(self._buffer[self._start :])

    def _line_end(self) -> re.Match[bytes] | None:
        match = _LINE_END.search(self._buffer, self._scan)
        if match and match.end() == len(self._buffer) and match.group() == b"\r" and not self._eof:
            return None  # perhaps half a CRLF
        return match

    def _cut(self, end: int, after: int) -> bytes:
        line = bytes(self._buffer[self._start : end])
        self._start = self._scan = after
        self.line += 1
        return line

    def _fill(self) -> None:
        """Read a block, first dropping the lines handed out from the buffer."""
        if self.read >= _MAX_HEADER or self.line >= _MAX_LINES:  # (lines cost the most time)
            size = f"{_MAX_HEADER >> 20} MiB" if self.read >= _MAX_HEADER else f"{_MAX_LINES} lines"
            raise BVHError(f"the header is over {size} long", self._source, self.line + 1)
        del self._buffer[: self._start]
        self._scan = len(self._buffer) - self._buffer.endswith(b"\r")
        self._start = 0
        block = self._stream.read(_HEADER_BLOCK)
        if not self.read and (binary := BINARY.search(block)):
            line = 1 + line_ends(block[: binary.start()])
            raise BVHError("not a BVH text file", self._source, line)
        self.read += len(block)
        self._eof = not block
        self._buffer += block


class _Cursor:
    """The header's tokens in file order; `line` is the line of the last one looked at."""

    def __init__(self, lines: _Lines):
        self._lines = lines
        self._text = ""  # the current line, decoded
        self._pos = 0
        self._match: re.Match[str] | None = None

    @property
    def line(self) -> int:
        return self._lines.line

    def peek(self) -> str | None:
        """The next token, or None at the end of the file."""
        while not (match := _TOKEN.search(self._text, self._pos)):
            if not self._next_line():
                return None
        self._match = match
        return match.group()

    def take(self) -> str | None:
        token = self.peek()
        if self._match is not None:
            self._pos = self._match.end()
            self._match = None
        return token

    def rest_of_line(self) -> str:
        """The rest of the current line up to a `{`: a name, as in `JOINT Left Hip {`."""
        brace = self._text.find("{", self._pos)
        end = len(self._text) if brace < 0 else brace
        rest, self._pos, self._match = self._text[self._pos : end], end, None
        return rest

    def next_on_line(self) -> str | None:
        match = _TOKEN.search(self._text, self._pos)
        return match and match.group()

    def _next_line(self) -> bool:
        raw = self._lines.next()
        if raw is None:
            return False
        if self.line == 1 and raw.startswith(codecs.BOM_UTF8):
            raw = raw[len(codecs.BOM_UTF8) :]
        try:
            self._text = raw.decode("utf-8")
        except UnicodeDecodeError:
            self._text = raw.decode("latin-1")
        self._pos = 0
        return True


class _Header:
    """Recursive descent over the header, collecting the points as flat lists."""

    def __init__(self, cursor: _Cursor, source: str):
        self.cursor = cursor
        self.source = source
        self.names: list[str] = []
        self.parents: list[int] = []
        self.offsets: list[list[float]] = []
        self.is_end_site: list[bool] = []
        self.channels: list[tuple[str, ...]] = []
        self.channel_index: list[int] = []
        self.num_channels = 0
        self.taken: set[str] = set()
        self.suffixes: dict[str, int] = {}  # name -> last .NNN given to a repeat of it
        self.end_sites: dict[int, int] = {}  # parent -> End Sites under it so far

    def parse(self) -> tuple[Skeleton, int, float]:
        """HIERARCHY root+ MOTION Frames: F Frame Time: t"""
        if self.cursor.peek() is None:
            raise BVHError("empty file", self.source)
        self._keyword("HIERARCHY")
        while self._peek_word() in ("ROOT", "JOINT"):
            self._joint(-1, 0)
        if self._peek_word() == "}":
            self._fail("unmatched '}'")
        self._keyword("MOTION" if self.names else "ROOT")
        num_frames = self._frames()
        frame_time = self._frame_time()
        skeleton = Skeleton(
            names=tuple(self.names),
            parents=np.array(self.parents, dtype=np.int64),
            offsets=np.array(self.offsets, dtype=np.float64).reshape(-1, 3),
            is_end_site=np.array(self.is_end_site, dtype=bool),
            channels=tuple(self.channels),
            channel_index=np.array(self.channel_index, dtype=np.int64),
        )
        return skeleton, num_frames, frame_time

    def _joint(self, parent: int, depth: int) -> None:
        """(ROOT | JOINT) name { OFFSET x y z [CHANNELS n names] (JOINT ... | End Site ...)* }"""
        keyword, line = self.cursor.take(), self.cursor.line
        if depth > _MAX_DEPTH:
            self._fail(f"joints nested more than {_MAX_DEPTH} deep")
        name = self.cursor.rest_of_line().strip()
        if not name:
            self._fail(f"missing name after {keyword}")
        what = f"{keyword} {name!r}"
        index = self._add(name, parent, end_site=False)
        self._open(what)
        self._offset(index)
        if self._peek_word() == "CHANNELS":
            self._channels(index)
        while (token := self._peek_word()) != "}":
            if token == "JOINT":
                self._joint(index, depth + 1)
            elif token == "END":
                self._end_site(index)
            elif token in (None, "MOTION"):
                self._fail(f"missing '}}' to close {what} from line {line}")
            else:
                self._fail(f"unexpected {quote(self.cursor.peek())} in {what}")
        self.cursor.take()

    def _end_site(self, parent: int) -> None:
        """End Site { OFFSET x y z }: a point named after its parent, with no channels."""
        self.cursor.take()
        line = self.cursor.line
        if self.cursor.rest_of_line().strip().upper() != "SITE":
            self._fail("expected 'Site' after 'End'", line)
        count = self.end_sites.get(parent, 0)
        self.end_sites[parent] = count + 1
        index = self._add(f"{self.names[parent]}_end{count or ''}", parent, end_site=True)
        self._open("End Site")
        self._offset(index)
        token = self._peek_word()
        if token == "CHANNELS":
            self._fail("End Site cannot have CHANNELS")
        if token in ("JOINT", "END"):
            self._fail("End Site cannot have children")
        if token in (None, "MOTION"):
            self._fail(f"missing '}}' to close End Site from line {line}")
        if token != "}":
            self._fail(f"expected '}}' to close End Site, got {quote(self.cursor.peek())}")
        self.cursor.take()

    def _offset(self, index: int) -> None:
        if self._peek_word() != "OFFSET":
            self._expected("OFFSET")
        self.cursor.take()
        line = self.cursor.line
        values, lines = [], []
        while (token := self.cursor.peek()) is not None and _NUMBER.fullmatch(token):
            values.append(float(token))
            lines.append(self.cursor.line)
            self.cursor.take()
        if len(values) != 3:
            stop = f", then {quote(token)}{comma_hint(token)}" if len(values) < 3 and token is not None else ""
            self._fail(f"expected 3 numbers after OFFSET, got {len(values)}{stop}", line)
        if not np.isfinite(values).all():
            self._fail("OFFSET values must be finite", line)
        for value, at in zip(values, lines):
            if abs(value) > MAX_VALUE:
                self._fail(out_of_range(value), at)
        self.offsets[index] = values

    def _channels(self, index: int) -> None:
        self.cursor.take()
        line = self.cursor.line
        count, wanted = self._whole("the number of channels", " after CHANNELS")
        names: list[str] = []
        while (name := _CANONICAL_CHANNEL.get((self.cursor.peek() or "").lower())) is not None:
            if name in names:
                self._fail(f"channel {name} listed twice")
            names.append(name)
            self.cursor.take()
        token = self.cursor.peek()
        if len(names) < wanted and token is not None and token.upper() not in _STRUCTURE:
            self._fail(f"unknown channel name {quote(token)}")
        if wanted != len(names):
            self._fail(f"CHANNELS {short(count)} lists {len(names)} channel names", line)
        self.channels[index] = tuple(names)
        self.num_channels += len(names)

    def _frames(self) -> int:
        self._keyword("FRAMES:", "'Frames:'")
        token, count = self._whole("a whole number", " after 'Frames:'")
        if count < 0:
            self._fail(f"Frames must not be negative, got {short(token)}")
        if count > _MAX_FRAMES:
            self._fail(f"Frames {short(token)} is more than any clip could have")
        return count

    def _frame_time(self) -> float:
        self._keyword("FRAME", "'Frame Time:'")
        self._keyword("TIME:", "'Frame Time:'")
        token = self.cursor.peek()
        if token is None or not _NUMBER.fullmatch(token):
            self._expected("a number", " after 'Frame Time:'")
        self.cursor.take()
        seconds = float(token)
        if not 0 < seconds < float("inf"):
            self._fail(f"Frame Time must be a positive number, got {short(token)}")
        if not _MIN_FRAME_TIME <= seconds <= _MAX_FRAME_TIME:
            span = f"{_MIN_FRAME_TIME:g} to {_MAX_FRAME_TIME:g} s"
            self._fail(f"Frame Time {seconds!r} is out of range ({span})")
        if (extra := self.cursor.next_on_line()) is not None:
            self._fail(f"unexpected {quote(extra)} after Frame Time")
        return seconds

    def _add(self, name: str, parent: int, end_site: bool) -> int:
        """Append a point; a repeated name gets .001, .002, ... as Blender does."""
        unique, suffix = name, self.suffixes.get(name, 0)
        while unique in self.taken:
            suffix += 1
            unique = f"{name}.{suffix:03d}"
        self.suffixes[name] = suffix
        self.taken.add(unique)
        self.names.append(unique)
        self.parents.append(parent)
        self.offsets.append([0.0, 0.0, 0.0])
        self.is_end_site.append(end_site)
        self.channels.append(())
        self.channel_index.append(self.num_channels)
        return len(self.names) - 1

    def _whole(self, what: str, where: str) -> tuple[str, int]:
        """A whole number: its token and value. int() refuses over 4300 digits and no count has
        30, so a longer one becomes ±10**30, beyond every limit."""
        token = self.cursor.peek()
        if token is None or not _INTEGER.fullmatch(token):
            self._expected(what, where)
        self.cursor.take()
        if len(token.lstrip("+-").lstrip("0")) <= 30:
            return token, int(token)
        return token, -(10**30) if token.startswith("-") else 10**30

    def _open(self, what: str) -> None:
        if self.cursor.peek() != "{":
            self._expected("'{'", f" after {what}")
        self.cursor.take()

    def _keyword(self, word: str, spelled: str | None = None) -> None:
        if self._peek_word() != word:
            self._expected(spelled or word)
        self.cursor.take()

    def _peek_word(self) -> str | None:
        token = self.cursor.peek()
        return None if token is None else token.upper()

    def _expected(self, what: str, where: str = "") -> NoReturn:
        token = self.cursor.peek()
        if token is None:
            self._fail(f"missing {what}{where}")
        self._fail(f"expected {what}{where}, got {quote(token)}{comma_hint(token)}")

    def _fail(self, message: str, line: int | None = None) -> NoReturn:
        raise BVHError(message, self.source, line or self.cursor.line)
