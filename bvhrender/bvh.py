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

The header is read token by token by a recursive descent that mirrors this grammar; names
are the rest of their line, so `JOINT Left Hip {` is called "Left Hip". The numbers may be
hundreds of megabytes, so they are read as bytes in chunks of a few megabytes, each converted
by one NumPy call into a preallocated array; only when NumPy refuses a chunk does a slow path
look at its tokens one by one, to name the offending value and its line.

Lines end with LF, CRLF or a lone CR, even mixed in one file, and are counted from 1 the way
an editor shows them. Every malformed input raises `BVHError` with the file and line.
"""

from __future__ import annotations

import codecs
import io
import os
import re
import stat
import warnings
from collections.abc import Iterator
from itertools import islice
from typing import BinaryIO, NoReturn

import numpy as np

from .errors import BVHError
from .skeleton import CHANNEL_NAMES, Skeleton

_HEADER_BLOCK = 1 << 16  # first read; doubled until the whole header is in
_CHUNK = 1 << 23  # motion bytes per NumPy call: big enough to amortise it, small next to the array
_MAX_DEPTH = 256  # joints nested deeper than this are surely broken (and would exhaust the stack)
_MAX_FRAMES = 2**31 - 1  # so that even (F, 0) for a skeleton without channels fits NumPy

_LINE = re.compile(rb"[^\r\n]*(?:\r\n|\r|\n)|[^\r\n]+")
# Braces are tokens even when glued to a word, and a colon ends one: `Frames:10`, `Time:0.04`.
# (Names are not tokens but the rest of their line, so `mixamorig:Hips` is untouched.)
_TOKEN = re.compile(r"[{}]|[^ \t\n\r\x0b\x0c{}:]*:|[^ \t\n\r\x0b\x0c{}:]+")
_DATA_TOKEN = re.compile(rb"\r\n|[\r\n]|[^ \t\n\r\x0b\x0c]+")  # line ends too, to count lines
_DECIMAL = r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
_NONFINITE = r"[+-]?(?:inf(?:inity)?|nan)"
_NUMBER = re.compile(f"{_DECIMAL}|{_NONFINITE}", re.IGNORECASE)  # what float() reads
_DATA_DECIMAL = re.compile(_DECIMAL.encode())
_DATA_NONFINITE = re.compile(_NONFINITE.encode(), re.IGNORECASE)
_INTEGER = re.compile(r"[+-]?[0-9]+")
_BINARY = re.compile(rb"[\x00-\x08\x0e-\x1f]")  # control bytes no text editor writes
_CANONICAL_CHANNEL = {name.lower(): name for name in CHANNEL_NAMES}
_STRUCTURE = {"{", "}", "ROOT", "JOINT", "END", "OFFSET", "CHANNELS", "MOTION"}


def parse(data: str | bytes, source: str = "<string>") -> tuple[Skeleton, np.ndarray, float]:
    """Parse BVH text: (skeleton, frames (F, C) float64, frame time in seconds).

    Bytes are decoded as UTF-8, or Latin-1 where that fails, line by line.
    """
    if isinstance(data, str):
        data = data.encode("utf-8", "surrogatepass")
    return _read(io.BytesIO(data), len(data), source)


def parse_file(path: str | os.PathLike) -> tuple[Skeleton, np.ndarray, float]:
    """`parse` a file, streaming its numbers so memory stays near the size of the result."""
    source = str(path)
    try:
        with open(path, "rb") as file:
            info = os.fstat(file.fileno())
            if not stat.S_ISREG(info.st_mode):  # a pipe: short reads, size unknown
                return parse(file.read(), source)
            return _read(file, info.st_size, source)
    except OSError as error:
        raise BVHError(f"cannot read the file: {error.strerror or error}", source) from None


def _read(stream: BinaryIO, size: int, source: str) -> tuple[Skeleton, np.ndarray, float]:
    """Read the header from a growing prefix of the stream, then stream the numbers after it."""
    prefix = b""
    while True:
        want = max(_HEADER_BLOCK, len(prefix))
        block = stream.read(want)
        if not prefix and (binary := _BINARY.search(block)):
            raise BVHError("not a BVH text file", source, 1 + _line_ends(block[: binary.start()]))
        prefix += block
        at_eof = len(block) < want
        complete = prefix if at_eof else prefix[: _complete_lines(prefix)]
        try:
            header = _Header(_Cursor(complete, at_eof), source)
            skeleton, num_frames, frame_time = header.parse()
            break
        except _NeedMore:
            continue
    cursor = header.cursor
    chunks = _chunks(prefix[cursor.end :], stream)
    values = _read_motion(
        chunks, num_frames, skeleton.num_channels, cursor.line + 1, size - cursor.end, source
    )
    return skeleton, values, frame_time


def _complete_lines(prefix: bytes) -> int:
    """Length of the prefix up to its last line end (a CR at the very end may be half a CRLF)."""
    return max(prefix.rfind(b"\n") + 1, prefix.rfind(b"\r", 0, len(prefix) - 1) + 1)


def _line_ends(text: bytes) -> int:
    return text.count(b"\n") + text.count(b"\r") - text.count(b"\r\n")


def _quote(token: str | bytes) -> str:
    text = token.decode("latin-1") if isinstance(token, bytes) else token
    return repr(text if len(text) <= 30 else text[:30] + "...")


# --- the header --------------------------------------------------------------------------


class _NeedMore(Exception):
    """The header runs past the bytes read so far: read more and start again."""


class _Cursor:
    """The header's tokens in file order; `line` is the line of the last one looked at."""

    def __init__(self, text: bytes, complete: bool):
        self._lines = _LINE.finditer(text)
        self._complete = complete  # False: the text is only a prefix of the file
        self._text = ""  # the current line, decoded
        self._pos = 0
        self._match: re.Match[str] | None = None
        self.line = 0
        self.end = 0  # byte offset just past the current line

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
        match = next(self._lines, None)
        if match is None:
            if not self._complete:
                raise _NeedMore
            return False
        raw = match.group().rstrip(b"\r\n")
        if self.line == 0 and raw.startswith(codecs.BOM_UTF8):
            raw = raw[len(codecs.BOM_UTF8) :]
        try:
            self._text = raw.decode("utf-8")
        except UnicodeDecodeError:
            self._text = raw.decode("latin-1")
        self._pos, self.line, self.end = 0, self.line + 1, match.end()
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
                self._fail(f"unexpected {_quote(self.cursor.peek())} in {what}")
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
            self._fail(f"expected '}}' to close End Site, got {_quote(self.cursor.peek())}")
        self.cursor.take()

    def _offset(self, index: int) -> None:
        if self._peek_word() != "OFFSET":
            self._expected("OFFSET")
        self.cursor.take()
        line = self.cursor.line
        values = []
        while (token := self.cursor.peek()) is not None and _NUMBER.fullmatch(token):
            values.append(float(token))
            self.cursor.take()
        if len(values) != 3:
            self._fail(f"expected 3 numbers after OFFSET, got {len(values)}", line)
        if not np.isfinite(values).all():
            self._fail("OFFSET values must be finite", line)
        self.offsets[index] = values

    def _channels(self, index: int) -> None:
        self.cursor.take()
        line = self.cursor.line
        count = self.cursor.peek()
        if count is None or not _INTEGER.fullmatch(count):
            self._expected("the number of channels", " after CHANNELS")
        self.cursor.take()
        names: list[str] = []
        while (name := _CANONICAL_CHANNEL.get((self.cursor.peek() or "").lower())) is not None:
            if name in names:
                self._fail(f"channel {name} listed twice")
            names.append(name)
            self.cursor.take()
        token = self.cursor.peek()
        if len(names) < int(count) and token is not None and token.upper() not in _STRUCTURE:
            self._fail(f"unknown channel name {_quote(token)}")
        if int(count) != len(names):
            self._fail(f"CHANNELS {count} lists {len(names)} channel names", line)
        self.channels[index] = tuple(names)
        self.num_channels += len(names)

    def _frames(self) -> int:
        self._keyword("FRAMES:", "'Frames:'")
        token = self.cursor.peek()
        if token is None or not _INTEGER.fullmatch(token):
            self._expected("a whole number", " after 'Frames:'")
        self.cursor.take()
        count = int(token)
        if count < 0:
            self._fail(f"Frames must not be negative, got {count}")
        if count > _MAX_FRAMES:
            self._fail(f"Frames {count} is more than any clip could have")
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
            self._fail(f"Frame Time must be a positive number, got {token}")
        if (extra := self.cursor.next_on_line()) is not None:
            self._fail(f"unexpected {_quote(extra)} after Frame Time")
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
        self._fail(f"expected {what}{where}, got {_quote(token)}")

    def _fail(self, message: str, line: int | None = None) -> NoReturn:
        raise BVHError(message, self.source, line or self.cursor.line)


# --- the motion numbers ------------------------------------------------------------------


def _chunks(head: bytes, stream: BinaryIO) -> Iterator[bytes]:
    """The motion text in pieces of about _CHUNK bytes, each cut at whitespace so that no
    number is split, and after a LF where there is one so that no CRLF is split either."""
    tail = head
    while block := stream.read(_CHUNK):
        text = tail + block if tail else block
        cut = text.rfind(b"\n") + 1 or max(text.rfind(blank) for blank in b" \t\r\v\f")
        if cut <= 0:  # no place to cut yet: one very long token
            tail = text
            continue
        yield text[:cut]
        tail = text[cut:]
    if tail:
        yield tail


def _numbers(chunk: bytes) -> np.ndarray:
    """The chunk's numbers in one NumPy call; ValueError at a token NumPy cannot read (before
    NumPy 2.3 it stopped there with a DeprecationWarning instead of raising)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        try:
            return np.fromstring(chunk, sep=" ")
        except DeprecationWarning as e:
            raise ValueError(str(e)) from None


def _read_motion(
    chunks: Iterator[bytes], num_frames: int, num_channels: int, line: int, size: int, source: str
) -> np.ndarray:
    """Fill the (F * C,) array chunk by chunk; `line` is where the chunks start, `size` their
    total bytes, which bounds the numbers they can hold (so a bogus Frames allocates nothing).

    Every token is checked, even past the expected count, so the error reported is the first
    bad value in the file whatever the chunk size; a wrong count is reported after that."""
    needed = num_frames * num_channels
    values = np.empty(min(needed, (size + 1) // 2))  # each number takes a byte and a separator
    count = 0
    last = None  # (chunk, its first line, its count) for the last chunk with numbers
    extra_line = None  # line of the first number past the expected count
    header_line = line - 1
    for chunk in chunks:
        if not chunk.isspace():  # NumPy reads a blank string as [-1.0]
            try:
                got = _numbers(chunk)
            except ValueError:
                got = _convert_slowly(chunk, line, source)
            finite = np.isfinite(got)
            if not finite.all():
                token, at = _token_at(chunk, line, int(finite.argmin()))
                raise BVHError(f"{_quote(token)} is not a finite number", source, at)
            if count + got.size <= values.size:
                values[count : count + got.size] = got
            elif extra_line is None:
                extra_line = _token_at(chunk, line, values.size - count)[1]
            count += got.size
            last = chunk, line, got.size
        line += _line_ends(chunk)
    if count > needed:
        extra = count - needed
        noun = "value" if extra == 1 else "values"
        message = f"MOTION has {extra} {noun} more than {num_frames} frames x {num_channels}"
        raise BVHError(f"{message} channels", source, extra_line)
    if count < needed:
        at = _token_at(last[0], last[1], last[2] - 1)[1] if last else header_line
        frame, have = divmod(count, num_channels)
        if have:
            message = f"frame {frame + 1} of {num_frames} has {have} of {num_channels} values"
        else:
            message = f"MOTION has only {frame} of {num_frames} frames"
        raise BVHError(message, source, at)
    return values.reshape(num_frames, num_channels)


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
    """Convert a chunk NumPy refused, token by token, to name the token that is not a number."""
    values = []
    for token, at in _tokens(chunk, line):
        if not _DATA_DECIMAL.fullmatch(token):
            if _BINARY.search(token):
                raise BVHError("not a BVH text file", source, at)
            kind = "a finite number" if _DATA_NONFINITE.fullmatch(token) else "a number"
            raise BVHError(f"{_quote(token)} is not {kind}", source, at)
        values.append(float(token))
    return np.array(values, dtype=np.float64)
