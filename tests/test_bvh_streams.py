"""The BVH reader's input side: the header read in blocks and tokenised once, pipes, devices and
streams that never end (each run in a child process with its memory capped)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import threading
from contextlib import suppress
from pathlib import Path

import numpy as np
import pytest
from test_bvh import HEAD_OFFSET, MINI, mini, same_parse, with_eol

from bvhrender import bvh, bvh_motion, load
from bvhrender.bvh import parse, parse_file
from bvhrender.errors import BVHError

# --- reading in blocks, and from pipes, devices and streams that never end -----------------

needs_fifo = pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs named pipes")
needs_stdin = pytest.mark.skipif(not Path("/dev/stdin").exists(), reason="needs /dev/stdin")
HEAD = MINI[: MINI.index("1 2 3")]  # the header: the values start on line 19


def long_clip(eol: str = "\r\n") -> str:
    """300 joints and 600 values: a header and motion over many small blocks."""
    joints = "".join(f"JOINT j{i} {{ OFFSET 0 0 1 CHANNELS 1 Xrotation }}\n" for i in range(300))
    text = f"HIERARCHY\nROOT r {{\nOFFSET 0 0 0\n{joints}}}\nMOTION\nFrames: 2\nFrame Time: 1\n"
    return with_eol(text + " ".join(["1.5"] * 600) + "\n", eol)


def test_long_header_read_in_tiny_blocks(monkeypatch) -> None:
    text = long_clip()
    expected = parse(text)
    monkeypatch.setattr(bvh, "_HEADER_BLOCK", 7)
    monkeypatch.setattr(bvh_motion, "_CHUNK", 11)
    assert same_parse(parse(text), expected)
    assert expected[1].shape == (2, 300)


@pytest.mark.parametrize("eol", ["\r\n", "\r", "mixed"])
def test_header_split_across_blocks_parses_identically(eol: str, tmp_path, monkeypatch) -> None:
    """Each block size ends some block inside a line, or between a CRLF's CR and LF (which must
    stay one line end): the result and the lines of later errors are the same for all."""
    paths = []
    for name, text in [("good", MINI), ("header", mini("Frames: 2", "Frames: -2")),
                       ("motion", mini("6 7 8 9 10", "6 7 x 9 10"))]:
        paths.append(tmp_path / f"{name}.bvh")
        paths[-1].write_text(with_eol(text, eol), newline="")
    good, *bad = paths
    for block in range(1, 48):
        monkeypatch.setattr(bvh, "_HEADER_BLOCK", block)
        assert same_parse(parse_file(good), parse(MINI)), block
        for path, line in zip(bad, (17, 20)):
            with pytest.raises(BVHError) as caught:
                parse_file(path)
            assert caught.value.line == line, (block, str(caught.value))


class CountingPattern:
    """A compiled pattern that counts its searches: the work of tokenising."""

    def __init__(self, pattern: re.Pattern[str]):
        self.pattern = pattern
        self.searches = 0

    def search(self, *args: object) -> re.Match[str] | None:
        self.searches += 1
        return self.pattern.search(*args)


def test_header_is_tokenised_once_whatever_the_block_size(tmp_path, monkeypatch) -> None:
    """Read in 7-byte blocks, the header is searched for tokens as often as read in one block:
    nothing is tokenised again when more of the header arrives."""
    path = tmp_path / "long.bvh"
    path.write_text(long_clip(), newline="")
    searches = []
    for block in (7, 1 << 20):
        counting = CountingPattern(bvh._TOKEN)
        with monkeypatch.context() as patch:
            patch.setattr(bvh, "_TOKEN", counting)
            patch.setattr(bvh, "_HEADER_BLOCK", block)
            parse_file(path)
        searches.append(counting.searches)
    assert searches[0] == searches[1] > 1200  # 300 joints of 4 tokens each, at least


def feed(fifo: Path, data: bytes, piece: int) -> threading.Thread:
    """A thread writing `data` into the named pipe `piece` bytes at a time."""

    def write() -> None:
        with suppress(BrokenPipeError), open(fifo, "wb", buffering=0) as pipe:
            for start in range(0, len(data), piece):
                pipe.write(data[start : start + piece])

    writer = threading.Thread(target=write)
    writer.start()
    return writer


@needs_fifo
@pytest.mark.parametrize("text", [MINI, long_clip()], ids=["mini", "long"])
def test_parse_file_reads_a_pipe(text: str, tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr(bvh, "_HEADER_BLOCK", 64)
    monkeypatch.setattr(bvh_motion, "_CHUNK", 100)
    fifo = tmp_path / "pipe.bvh"
    os.mkfifo(fifo)
    writer = feed(fifo, text.encode(), 13)
    result = parse_file(fifo)
    writer.join()
    assert same_parse(result, parse(text))


@needs_fifo
def test_load_reads_a_pipe_without_an_extension_whole(tmp_path: Path) -> None:
    """``<(cat walk.bvh)`` or ``/dev/stdin``: no suffix says BVH, and sniffing a pipe's first
    bytes would take them from the reader."""
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    writer = feed(fifo, MINI.encode(), 13)
    result = load(fifo)
    writer.join()
    assert np.array_equal(result.frames, parse(MINI)[1])


@needs_fifo
@pytest.mark.parametrize(
    ("old", "new", "line", "message"),
    [("6 7 8 9 10", "6 7 x 9 10", 20, "'x' is not a number"),
     ("6 7 8 9 10", "6 7 8 9", 20, "frame 2 of 2 has 4 of 5 values"),
     ("6 7 8 9 10", "6 7 8 9\n10 11 12", 21, "MOTION has at least 2 values more than 2 frames")],
)
def test_pipe_errors_name_their_line(old, new, line, message, tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(bvh_motion, "_CHUNK", 5)
    fifo = tmp_path / "pipe.bvh"
    os.mkfifo(fifo)
    writer = feed(fifo, mini(old, new).encode(), 7)
    with pytest.raises(BVHError) as caught:
        parse_file(fifo)
    writer.join()
    assert (caught.value.line, caught.value.source) == (line, str(fifo))
    assert message in caught.value.reason


CHILD = """
import resource, sys
from bvhrender.bvh import parse_file
from bvhrender.errors import BVHError
resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))
try:
    parse_file(sys.argv[1])
except BVHError as error:
    print(error)
"""


def parse_in_child(path: str, head: bytes = b"", endless: bytes = b"") -> str:
    """What parse_file(path) prints in a child process with 1 GiB of memory and `head` then
    `endless` repeated forever on its stdin: a parser that reads without bound runs out of
    memory there (a traceback), and one that hangs is stopped after a generous two minutes."""
    child = subprocess.Popen([sys.executable, "-c", CHILD, path], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, bufsize=0,
                             cwd=Path(__file__).resolve().parents[1])

    def write() -> None:
        with suppress(BrokenPipeError), child.stdin:  # the child stopped reading: good
            child.stdin.write(head)
            while endless:
                child.stdin.write(endless)

    threading.Thread(target=write, daemon=True).start()
    try:
        child.wait(timeout=120)
    except subprocess.TimeoutExpired:
        child.kill()
        pytest.fail(f"parse_file({path}) still reading after two minutes")
    return child.stdout.read().decode()


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="needs /dev/zero")
def test_dev_zero_is_refused_at_once() -> None:
    assert parse_in_child("/dev/zero") == "/dev/zero:1: not a BVH text file\n"


@needs_stdin
@pytest.mark.parametrize(
    ("head", "endless", "expected"),
    [(HEAD, b"1 2 3 4 5\n" * 4096, r"21: MOTION has at least \d+ values more than 2 frames x 5.*"),
     (HEAD, b"\x00" * 4096, "19: not a BVH text file"),
     (HEAD, b"1" * 4096, r"19: '1{30}\.\.\.' is not a number \(it runs past 1 MiB\)"),
     (MINI, b"\n" * 4096, r"\d+: no value in over 64 MiB of text"),
     ("HIERARCHY\nROOT ", b"a" * 4096, "2: the header is over 64 MiB long"),
     ("HIERARCHY\n", b"  \r\n" * 4096, r"\d+: the header is over 1000000 lines long")],
    ids=["values", "zeros", "one token", "blank lines", "one header line", "blank header"],
)
def test_an_endless_stream_is_refused(head: str, endless: bytes, expected: str) -> None:
    output = parse_in_child("/dev/stdin", head.encode(), endless)
    assert re.fullmatch(f"/dev/stdin:{expected}\n", output), output


@needs_stdin
def test_a_stream_allocates_for_the_values_that_came_not_for_frames() -> None:
    """2e9 frames x 5 channels would be 80 GB: a stream's array grows as its values arrive."""
    output = parse_in_child("/dev/stdin", mini("Frames: 2", "Frames: 2000000000").encode())
    assert output == "/dev/stdin:20: MOTION has only 2 of 2000000000 frames\n"


def test_a_sparse_file_too_big_for_memory_is_an_error(tmp_path: Path) -> None:
    """A 1 GiB file (sparse: a valid start, blanks past the first block, then zeros) that claims
    2**31 - 1 frames: room for its values is asked for before they are read, and refused."""
    path = tmp_path / "sparse.bvh"
    path.write_text(mini("Frames: 2", "Frames: 2147483647") + " " * (1 << 17))
    os.truncate(path, 1 << 30)
    expected = f"{path}:18: 2147483647 frames x 5 channels do not fit in memory\n"
    assert parse_in_child(str(path)) == expected


def test_long_bad_numbers_take_linear_time(tmp_path: Path) -> None:
    """A million digits and an `x`: an ambiguous number pattern backtracks for hours on it."""
    digits = "1" * 1_000_000 + "x"
    for old, new, expected in [
        (HEAD_OFFSET, f"OFFSET 0 1 {digits}\n    CHANNELS", "8: expected 3 numbers after OFFSET"),
        ("6 7 8 9 10", f"6 7 {digits[500_000:]} 9 10", "20: '1111111111111"),
    ]:
        path = tmp_path / "long.bvh"
        path.write_text(mini(old, new))
        assert parse_in_child(str(path)).startswith(f"{path}:{expected}")
