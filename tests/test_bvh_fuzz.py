"""Property tests of the BVH parser: for any input it returns or raises BVHError, nothing else;
its result does not depend on how the file is cut into chunks; numbers and lines are exact."""

from __future__ import annotations

import io
import re
from contextlib import contextmanager
from pathlib import Path
from unittest import mock

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from bvhrender import bvh, bvh_motion
from bvhrender.errors import BVHError

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "bvh"
# derandomize: the same examples on every run and machine, so the suite passes or fails
# deterministically; run with more examples and without it to hunt for new failures.
FUZZ = settings(max_examples=150, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow])

SEED = """\
HIERARCHY
ROOT Hips {
\tOFFSET 1 2 3
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\tJOINT Left Hip
\t{
\t\tOFFSET 0 -1e-007 .5
\t\tCHANNELS 2 Zrotation Xrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 1 0
\t\t}
\t}
\tJOINT Site { OFFSET 0 0 0 CHANNELS 0 }
}
ROOT Ball
{
\tOFFSET 0 0 0
\tCHANNELS 1 Yposition
}
MOTION
Frames: 4
Frame Time: .0083333
1 2 3 4 5 6 7 8 9
1.5e-3 -2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18
19 20 21 22 23 24 25 26 27
"""


def _small_real_files() -> list[str]:
    """Real files trimmed to a few frames, so that each example stays fast."""
    texts = []
    for name in ("fairmotion_sinusoidal_4j_no_endsite", "bvhpython_tpose_quirky_joint_site",
                 "cmu_mb_example_mostly_crlf"):
        path = SHARED / f"{name}.bvh"
        if path.is_file():
            head, _, motion = path.read_bytes().partition(b"MOTION")
            lines = re.split(rb"(?<=\n)", motion)[:6]  # MOTION, Frames, Frame Time, 3 frames
            frames = str(sum(1 for line in lines[3:] if line.strip())).encode()
            lines[1] = re.sub(rb"[0-9]+", frames, lines[1], count=1)
            texts.append((head + b"MOTION" + b"".join(lines)).decode("latin-1"))
    return texts


SEEDS = [SEED, *_small_real_files()]
WORDS = ["HIERARCHY", "ROOT", "JOINT", "End", "Site", "End Site", "OFFSET", "CHANNELS", "MOTION",
         "Frames:", "Frame", "Time:", "{", "}", "0", "1", "-2.5", "6", "3", "1e-007", "nan", "inf",
         "Xposition", "Yrotation", "Zrotation", "x", ":", "\t", "\n", "\r\n", "\r", " ", "\x00"]


def outcome(data: str | bytes, parse=bvh.parse) -> tuple:
    """What parse does with data: the arrays it returns, or the message it raises. Any other
    exception fails the test."""
    try:
        skeleton, frames, frame_time = parse(data, "fuzz.bvh")
    except BVHError as error:
        return ("error", str(error))
    assert frames.shape == (frames.shape[0], skeleton.num_channels)
    assert frames.dtype == np.float64 and frames.flags.c_contiguous
    assert np.isfinite(frames).all() and frame_time > 0
    assert len(set(skeleton.names)) == len(skeleton)
    assert all(0 <= p < i for i, p in enumerate(skeleton.parents) if p >= 0)
    return ("ok", skeleton.names, skeleton.channels, skeleton.offsets.tobytes(),
            skeleton.parents.tobytes(), frames.shape, frames.tobytes(), frame_time)


@contextmanager
def small_reads(chunk: int, header_block: int | None = None):
    with mock.patch.object(bvh_motion, "_CHUNK", chunk):
        if header_block is None:
            yield
        else:
            with mock.patch.object(bvh, "_HEADER_BLOCK", header_block):
                yield


@st.composite
def mutated(draw) -> str:
    """A seed file with a few lines or tokens deleted, duplicated, swapped, replaced or cut."""
    lines = re.split(r"(?<=\n)", draw(st.sampled_from(SEEDS)))
    for _ in range(draw(st.integers(1, 4))):
        i, j = draw(st.integers(0, len(lines) - 1)), draw(st.integers(0, len(lines) - 1))
        action = draw(st.sampled_from(["delete", "duplicate", "swap", "token", "insert", "cut"]))
        if action == "delete":
            del lines[i]
        elif action == "duplicate":
            lines.insert(j, lines[i])
        elif action == "swap":
            lines[i], lines[j] = lines[j], lines[i]
        elif action == "token":
            tokens = re.split(r"(\s+)", lines[i])
            k = draw(st.integers(0, len(tokens) - 1))
            tokens[k] = draw(st.sampled_from(WORDS) | st.text(max_size=4))
            lines[i] = "".join(tokens)
        elif action == "insert":
            k = draw(st.integers(0, len(lines[i])))
            lines[i] = lines[i][:k] + draw(st.text(max_size=6)) + lines[i][k:]
        else:
            k = draw(st.integers(0, len(lines[i])))
            lines = lines[:i] + [lines[i][:k]]
        if not lines:
            break
    return "".join(lines)


@FUZZ
@given(st.binary(max_size=400))
def test_random_bytes_raise_only_bvherror(data: bytes) -> None:
    outcome(data)
    outcome(b"HIERARCHY\nROOT a\n{" + data)


@FUZZ
@given(st.lists(st.sampled_from(WORDS), max_size=60).map(" ".join))
def test_random_bvh_words_raise_only_bvherror(text: str) -> None:
    outcome(text)
    outcome("HIERARCHY ROOT a { OFFSET 0 0 0 " + text)


@FUZZ
@given(st.text(max_size=200))
def test_random_text_raises_only_bvherror(text: str) -> None:
    outcome(text)


@FUZZ
@given(mutated(), st.integers(1, 40))
def test_mutated_files_give_the_same_outcome_through_any_chunk_size(text: str, chunk: int) -> None:
    expected = outcome(text)
    with small_reads(chunk):
        assert outcome(text) == expected
        assert outcome(text.encode()) == expected


@FUZZ
@given(mutated(), st.integers(1, 40), st.integers(1, 200))
def test_header_read_in_small_blocks_gives_the_same_outcome(text: str, chunk: int, block: int):
    assume(not re.search(r"[\x00-\x08\x0e-\x1f]", text))  # a binary check looks at the first block
    expected = outcome(text)
    with small_reads(chunk, block):
        assert outcome(text) == expected


def parse_stream(text: str, source: str):
    """Parse as a pipe is parsed: through the same blocks, with the size unknown."""
    return bvh.read_stream(io.BytesIO(text.encode("utf-8", "surrogatepass")), None, source)


@FUZZ
@given(mutated(), st.integers(1, 40), st.integers(1, 200))
def test_a_stream_gives_the_file_outcome_or_stops_at_extra_values(text: str, chunk: int,
                                                                  block: int) -> None:
    """Without a size, reading stops at the first chunk with values too many (it may never end):
    anything else comes out as it does from a file."""
    assume(not re.search(r"[\x00-\x08\x0e-\x1f]", text))  # a binary check looks at the first block
    expected = outcome(text)
    with small_reads(chunk, block):
        got = outcome(text, parse_stream)
    stopped = got[0] == "error" and "MOTION has at least" in got[1] and expected[0] == "error"
    assert got == expected or stopped


NUMBER = st.floats(-1e9, 1e9, width=64)  # BVH values beyond ±1e9 are refused
FORMATS = [repr, "{:.6f}".format, "{:.5e}".format, "{:g}".format, "{:.17g}".format,
           lambda v: re.sub(r"e([+-])(\d\d)$", r"e\g<1>0\2", f"{v:.5e}")]  # Windows e-007


@FUZZ
@given(st.lists(st.tuples(NUMBER, st.sampled_from(FORMATS)), min_size=1, max_size=60),
       st.lists(st.sampled_from([" ", "\t", "\n", "\r\n", "\r", "  \n\n", " \t\r\n"]), min_size=1),
       st.integers(1, 64))
def test_numbers_match_python_float_exactly(numbers, blanks, chunk) -> None:
    tokens = [fmt(value) for value, fmt in numbers]
    motion = "".join(token + blanks[i % len(blanks)] for i, token in enumerate(tokens))
    text = ("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n}\n"
            f"MOTION\nFrames: {len(tokens)}\nFrame Time: 1\n{motion}")
    with small_reads(chunk):
        _, frames, _ = bvh.parse(text)
    assert frames.ravel().tobytes() == np.array([float(t) for t in tokens]).tobytes()


@FUZZ
@given(st.data())
def test_error_lines_are_exact_for_any_line_ends(data) -> None:
    """A bad value anywhere in a file with random line ends is reported on its own line."""
    ends = st.sampled_from(["\n", "\r\n", "\r"])
    lines = SEED.split("\n")[:-1]
    text = "".join(line + data.draw(ends) for line in lines)
    tokens = list(re.finditer(r"\S+", text))
    first_value = text.index("Frame Time")
    candidates = [m for m in tokens if m.start() > first_value + 20]
    target = data.draw(st.sampled_from(candidates))
    bad = data.draw(st.sampled_from(["x", "nan", "1..2", "-inf", "\x00", "1e200", "-2e9"]))
    text = text[: target.start()] + bad + text[target.end() :]
    expected_line = 1 + len(re.findall(r"\r\n|\r|\n", text[: target.start()]))
    with small_reads(data.draw(st.integers(1, 50))):
        try:
            bvh.parse(text, "f.bvh")
        except BVHError as error:
            assert error.line == expected_line, str(error)
        else:
            raise AssertionError("no error")
