"""The BVH parser: real exporters' files, every grammar quirk, every error with its line."""

from __future__ import annotations

import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from bvhrender import bvh, bvh_motion
from bvhrender.bvh import parse, parse_file
from bvhrender.errors import BVHError

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "bvh"
REAL = sorted(SHARED.glob("*.bvh")) if SHARED.is_dir() else []
needs_real = pytest.mark.skipif(not REAL, reason=f"no real BVH corpus at {SHARED}")

# Line numbers matter: the error table below refers to them.
MINI = """\
HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 3 Xposition Yposition Zposition
  JOINT Head
  {
    OFFSET 0 1 0
    CHANNELS 2 Zrotation Xrotation
    End Site
    {
      OFFSET 0 1 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.5
1 2 3 4 5
6 7 8 9 10
"""


def mini(old: str, new: str) -> str:
    assert MINI.count(old) == 1, old
    return MINI.replace(old, new)


def with_eol(text: str, eol: str) -> str:
    """Rewrite the line ends; "mixed" cycles through CRLF, LF and CR."""
    lines = text.split("\n")
    if eol != "mixed":
        return eol.join(lines)
    ends = ["\r\n", "\n", "\r"]
    return "".join(line + ends[i % 3] for i, line in enumerate(lines[:-1])) + lines[-1]


def error_of(data: str | bytes, source: str = "clip.bvh") -> BVHError:
    with pytest.raises(BVHError) as caught:
        parse(data, source)
    return caught.value


def same_parse(a: tuple, b: tuple) -> bool:
    (sa, fa, ta), (sb, fb, tb) = a, b
    return (
        sa.names == sb.names
        and np.array_equal(sa.parents, sb.parents)
        and np.array_equal(sa.offsets, sb.offsets)
        and np.array_equal(sa.is_end_site, sb.is_end_site)
        and sa.channels == sb.channels
        and np.array_equal(sa.channel_index, sb.channel_index)
        and fa.shape == fb.shape
        and np.array_equal(fa, fb)
        and ta == tb
    )


# --- real exporters' files -----------------------------------------------------------------


@needs_real
@pytest.mark.parametrize("path", REAL, ids=lambda p: p.stem)
def test_real_file_matches_expected(path: Path) -> None:
    skeleton, frames, frame_time = parse_file(path)
    expected = np.load(path.parent / "expected" / f"{path.stem}.npz")
    assert list(skeleton.names) == [str(n) for n in expected["names"]]
    assert np.array_equal(skeleton.parents, expected["parents"])
    assert np.array_equal(skeleton.is_end_site, expected["is_end_site"])
    assert frames.shape == (int(expected["num_frames"]), skeleton.num_channels)
    assert frame_time == float(expected["frame_time"])
    assert frames.dtype == np.float64 and frames.flags.c_contiguous


@needs_real
@pytest.mark.parametrize("path", REAL, ids=lambda p: p.stem)
def test_real_file_numbers_are_exactly_pythons_floats(path: Path, monkeypatch) -> None:
    data = path.read_bytes()
    _, frames, _ = parse(data)
    motion = data[data.index(b"Frame Time") :].split(b"\n", 1)[1]
    assert np.array_equal(frames.ravel(), [float(token) for token in motion.split()])
    # Tiny header reads and chunks: every boundary case of the streaming path, same result.
    monkeypatch.setattr(bvh, "_HEADER_BLOCK", 100)
    monkeypatch.setattr(bvh_motion, "_CHUNK", 997)
    assert same_parse(parse_file(path), parse(data))


# --- the structure it builds ---------------------------------------------------------------

TREE = """\
HIERARCHY
ROOT Hips
{
  OFFSET 1 2 3
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Chest
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
  JOINT Leg
  {
    OFFSET 4 0 0
    CHANNELS 1 Xrotation
    End Site
    {
      OFFSET 0 -5 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0333333
0 1 2 3 4 5 6 7 8 9
10 11 12 13 14 15 16 17 18 19
"""


def test_tree_as_flat_arrays() -> None:
    skeleton, frames, frame_time = parse(TREE)
    assert skeleton.names == ("Hips", "Chest", "Chest_end", "Leg", "Leg_end")
    assert skeleton.parents.tolist() == [-1, 0, 1, 0, 3]
    assert skeleton.parents.dtype == np.int64
    assert skeleton.is_end_site.tolist() == [False, False, True, False, True]
    assert skeleton.offsets.tolist() == [[1, 2, 3], [0, 10, 0], [0, 5, 0], [4, 0, 0], [0, -5, 0]]
    assert skeleton.channels == (
        ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"),
        ("Zrotation", "Xrotation", "Yrotation"),
        (),
        ("Xrotation",),
        (),
    )
    assert skeleton.channel_index.tolist() == [0, 6, 9, 9, 10]
    assert skeleton.num_channels == 10
    assert frames.tolist() == [list(range(10)), list(range(10, 20))]
    assert frames.dtype == np.float64 and frames.flags.c_contiguous
    assert frame_time == 0.0333333


def test_str_and_bytes_and_file_agree(tmp_path: Path) -> None:
    path = tmp_path / "tree.bvh"
    path.write_text(TREE)
    assert same_parse(parse(TREE), parse(TREE.encode()))
    assert same_parse(parse(TREE), parse_file(path))
    assert same_parse(parse(TREE), parse_file(str(path)))


# --- grammar quirks ------------------------------------------------------------------------


@pytest.mark.parametrize("eol", ["\n", "\r\n", "\r", "mixed"])
def test_line_endings(eol: str) -> None:
    assert same_parse(parse(with_eol(MINI, eol)), parse(MINI))


def test_messy_layout() -> None:
    messy = (
        "\n\nHIERARCHY  \r\n"
        "ROOT\tHips\t \n"
        "\t\t{\n"
        "OFFSET\t0 \t0   0   \n"
        "        CHANNELS 3 Xposition\tYposition Zposition \r\n"
        "\n"
        " JOINT Head\r"
        "{ OFFSET 0 1 0 CHANNELS 2 Zrotation Xrotation\n"
        "End Site { OFFSET 0 1 0 } } }\n"
        "\n"
        "MOTION\n"
        "Frames:\t2\n"
        "Frame Time:\t0.5  \n"
        "1\n2\t3 \n 4\r\n5 6 7\n\n8 9 10"  # wrapped frames, no newline at the end
    )
    assert same_parse(parse(messy), parse(MINI))


def test_colon_glued_to_its_value() -> None:
    text = mini("Frames: 2", "Frames:2").replace("Frame Time: 0.5", "Frame Time:0.5")
    assert same_parse(parse(text), parse(MINI))


def test_braces_on_the_name_line() -> None:
    text = mini("ROOT Hips\n{", "ROOT Hips {")
    text = text.replace("JOINT Head\n  {", "JOINT Head{")
    text = text.replace("End Site\n    {", "End Site   {  ")
    assert same_parse(parse(text), parse(MINI))


def test_closing_braces_followed_by_tokens() -> None:
    two_children = TREE.replace("    }\n  }\n  JOINT Leg", "    } }   JOINT Leg")
    assert same_parse(parse(two_children), parse(TREE))


def test_no_newline_at_the_end_counts_the_last_frame() -> None:
    _, frames, _ = parse(MINI.rstrip("\n"))
    assert frames[-1].tolist() == [6, 7, 8, 9, 10]


def test_one_number_per_line_or_all_on_one() -> None:
    head, _ = MINI.split("1 2 3")
    for layout in ("\n".join("12345678910"[:9]) + "\n10", "1 2 3 4 5 6 7 8 9 10"):
        _, frames, _ = parse(head + layout)
        assert frames.ravel().tolist() == list(range(1, 11))


@pytest.mark.parametrize(
    "token",
    ["1e-007", "-9.23872e-007", ".0083333", "-5.35001e-15", "5.1072e-06", "0.016666666666666666",
     "1.987846675914698e-16", "-0.0000", "+5", "5.", "1E+2", "-.5e-3", "123456789.0123456789012"],
)
def test_numbers_read_as_python_floats(token: str) -> None:
    _, frames, _ = parse(mini("1 2 3 4 5", f"{token} 2 3 4 5"))
    assert frames[0, 0] == float(token)
    assert str(frames[0, 0]) == str(float(token))  # the sign of -0.0 too
    if 1e-6 <= float(positive := token.lstrip("-")) <= 3600:  # others are refused: see ERRORS
        assert parse(mini("0.5", positive))[2] == float(positive)


def test_tiny_numbers_underflow_like_python() -> None:
    _, frames, _ = parse(mini("1 2 3 4 5", "1e-400 2 3 4 5"))
    assert frames[0, 0] == 0.0


@pytest.mark.parametrize(
    "name", ["mixamorig:Hips", "thigh.L", "Left Hip", "Left  Hip", "Épaule", "腰"]
)
def test_a_name_is_the_rest_of_its_line(name: str) -> None:
    skeleton, _, _ = parse(mini("ROOT Hips\n{", f"ROOT   {name} \t\n{{"))
    assert skeleton.names == (name, "Head", "Head_end")
    skeleton, _, _ = parse(mini("ROOT Hips\n{", f"ROOT {name}{{"))
    assert skeleton.names[0] == name


def test_latin1_names_when_not_utf8() -> None:
    skeleton, _, _ = parse(mini("Head", "T\xeate").encode("latin-1"))
    assert skeleton.names[1:] == ("Tête", "Tête_end")


def test_utf8_bom_is_ignored() -> None:
    assert same_parse(parse(b"\xef\xbb\xbf" + MINI.encode()), parse(MINI))


def test_repeated_names_get_blender_suffixes() -> None:
    joints = "".join(f"JOINT {name} {{ OFFSET 0 0 0 CHANNELS 0 }}\n" for name in
                     ["Site", "Site", "A.001", "A", "A", "Site"])
    text = f"HIERARCHY\nROOT Site\n{{ OFFSET 0 0 0\n{joints}}}\nMOTION\nFrames: 0\nFrame Time: 1\n"
    skeleton, _, _ = parse(text)
    assert skeleton.names == ("Site", "Site.001", "Site.002", "A.001", "A", "A.002", "Site.003")
    assert not skeleton.is_end_site.any()


def test_end_site_names() -> None:
    ends = "End Site { OFFSET 0 0 1 }\n" * 3
    text = (
        "HIERARCHY\nROOT Hips\n{ OFFSET 0 0 0\nJOINT Hips_end { OFFSET 0 0 0 }\n"
        f"{ends}JOINT Arm {{ OFFSET 1 0 0\n{ends}}}\n}}\nMOTION\nFrames: 1\nFrame Time: 1\n"
    )
    skeleton, frames, _ = parse(text)
    assert skeleton.names == (
        "Hips", "Hips_end", "Hips_end.001", "Hips_end1", "Hips_end2",
        "Arm", "Arm_end", "Arm_end1", "Arm_end2",
    )
    assert skeleton.parents.tolist() == [-1, 0, 0, 0, 0, 0, 5, 5, 5]
    assert skeleton.is_end_site.tolist() == [0, 0, 1, 1, 1, 0, 1, 1, 1]
    assert frames.shape == (1, 0)


def test_several_roots_and_a_top_level_joint() -> None:
    more = "JOINT Ball\n{\n OFFSET 5 0 0\n CHANNELS 2 Xposition Zposition\n}\n"
    more += "ROOT Stick { OFFSET 0 0 0 }"
    text = MINI.replace("MOTION", f"{more}\nMOTION").replace("ROOT Hips", "JOINT Hips")
    text = text.replace("4 5\n", "4 5 0.5 0.25\n").replace("9 10", "9 10 -1 -2")
    skeleton, frames, _ = parse(text)
    assert skeleton.names == ("Hips", "Head", "Head_end", "Ball", "Stick")
    assert skeleton.parents.tolist() == [-1, 0, 1, -1, -1]
    assert skeleton.roots.tolist() == [0, 3, 4]
    assert skeleton.channels[3:] == (("Xposition", "Zposition"), ())
    assert skeleton.channel_index.tolist() == [0, 3, 5, 5, 7]
    assert frames[:, 5:].tolist() == [[0.5, 0.25], [-1, -2]]


@pytest.mark.parametrize("count", range(7))
def test_zero_to_six_channels_in_any_order_on_any_joint(count: int) -> None:
    names = ["Yrotation", "Zposition", "Xrotation", "Xposition", "Zrotation", "Yposition"][:count]
    text = mini("CHANNELS 2 Zrotation Xrotation", f"CHANNELS {count} {' '.join(names)}")
    values = " ".join(str(v) for v in range(3 + count))
    text = text.split("1 2 3")[0] + values + "\n" + values
    skeleton, frames, _ = parse(text)
    assert skeleton.channels[1] == tuple(names)
    assert frames.shape == (2, 3 + count)
    assert skeleton.channel_index.tolist() == [0, 3, 3 + count]


def test_joint_without_channels_line() -> None:
    text = mini("    CHANNELS 2 Zrotation Xrotation\n", "").replace(" 4 5", "").replace(" 9 10", "")
    skeleton, frames, _ = parse(text)
    assert skeleton.channels[1] == ()
    assert frames.tolist() == [[1, 2, 3], [6, 7, 8]]


def test_keywords_and_channel_names_in_any_case() -> None:
    shouting = (
        MINI.replace("HIERARCHY", "hierarchy").replace("ROOT", "Root").replace("JOINT", "joint")
        .replace("End Site", "END site").replace("OFFSET", "Offset").replace("CHANNELS", "channels")
        .replace("Xposition", "XPOSITION").replace("Zrotation", "zrotation")
        .replace("MOTION", "motion")
        .replace("Frames:", "FRAMES:").replace("Frame Time:", "frame time:")
    )
    assert same_parse(parse(shouting), parse(MINI))


def test_frames_zero_is_an_empty_clip() -> None:
    skeleton, frames, _ = parse(MINI.split("Frames")[0] + "Frames: 0\nFrame Time: 0.5\n")
    assert frames.shape == (0, 5) and frames.dtype == np.float64
    assert len(skeleton) == 3


def test_skeleton_without_channels_has_empty_frames() -> None:
    text = "HIERARCHY\nROOT a { OFFSET 0 0 0 }\nMOTION\nFrames: 3\nFrame Time: 1\n\n\n"
    _, frames, _ = parse(text)
    assert frames.shape == (3, 0)


# --- errors, each with its line, under every kind of line end ------------------------------

HEAD_OFFSET = "OFFSET 0 1 0\n    CHANNELS"
END_OFFSET = "      OFFSET 0 1 0\n"
ERRORS = [
    # (old, new, line, message)
    ("Zrotation Xrotation", "Zrotation Wrotation", 9, "unknown channel name 'Wrotation'"),
    ("CHANNELS 2 Zrotation", "CHANNELS 3 Zrotation", 9, "CHANNELS 3 lists 2 channel names"),
    ("CHANNELS 2 Zrotation", "CHANNELS 1 Zrotation", 9, "CHANNELS 1 lists 2 channel names"),
    ("CHANNELS 2 Zrotation Xrotation", "CHANNELS 2 Zrotation\n", 9, "CHANNELS 2 lists 1"),
    ("Zrotation Xrotation", "Zrotation Zrotation", 9, "channel Zrotation listed twice"),
    ("CHANNELS 2 Z", "CHANNELS two Z", 9, "expected the number of channels after CHANNELS, got"),
    ("CHANNELS 2 Z", f"CHANNELS {'9' * 5000} Z", 9, "CHANNELS 999999999999999999999999999999..."),
    (HEAD_OFFSET, "OFFSET 0 1\n    CHANNELS", 8, "expected 3 numbers after OFFSET, got 2"),
    (HEAD_OFFSET, "OFFSET 0 1 0 0\n    CHANNELS", 8, "expected 3 numbers after OFFSET, got 4"),
    (HEAD_OFFSET, "OFFSET\n 0 1 x\n    CHANNELS", 8, "expected 3 numbers after OFFSET, got 2, then 'x'"),
    (HEAD_OFFSET, "OFFSET zz 1 0\n    CHANNELS", 8, "expected 3 numbers after OFFSET, got 0, then 'zz'"),
    (HEAD_OFFSET, "OFFSET 0 nan 0\n    CHANNELS", 8, "OFFSET values must be finite"),
    (HEAD_OFFSET, "OFFSET 0 1e200 0\n    CHANNELS", 8, "1e+200 is out of range (BVH values must"),
    (HEAD_OFFSET, "OFFSET 0 1\n -2e9\n    CHANNELS", 9, "-2000000000.0 is out of range"),
    ("    OFFSET 0 1 0\n    CHANNELS", "    CHANNELS", 8, "expected OFFSET, got 'CHANNELS'"),
    ("JOINT Head\n  {\n", "JOINT Head\n", 7, "expected '{' after JOINT 'Head', got 'OFFSET'"),
    ("  }\n}\n", "}\n", 15, "missing '}' to close ROOT 'Hips' from line 2"),
    ("}\nMOTION", "}\n}\nMOTION", 16, "unmatched '}'"),
    (END_OFFSET, END_OFFSET + " CHANNELS 1 Xrotation\n", 13, "End Site cannot have CHANNELS"),
    (END_OFFSET, END_OFFSET + " JOINT Nose\n", 13, "End Site cannot have children"),
    (END_OFFSET, "      OFFSET 0 1 0 OFFSET\n", 12, "expected '}' to close End Site, got 'OFFSET'"),
    ("End Site", "End Sight", 10, "expected 'Site' after 'End'"),
    ("JOINT Head", "JOINT", 6, "missing name after JOINT"),
    ("JOINT Head", "JOINT {", 6, "missing name after JOINT"),
    ("JOINT Head", "BONE Head", 6, "unexpected 'BONE' in ROOT 'Hips'"),
    ("JOINT Head", "ROOT Head", 6, "unexpected 'ROOT' in ROOT 'Hips'"),
    ("ROOT Hips", "HIPS", 2, "expected ROOT, got 'HIPS'"),
    ("HIERARCHY\n", "", 1, "expected HIERARCHY, got 'ROOT'"),
    ("}\nMOTION", "}\nMOTON", 16, "expected MOTION, got 'MOTON'"),
    ("Frames: 2\n", "", 17, "expected 'Frames:', got 'Frame'"),
    ("Frames: 2", "Frames 2", 17, "expected 'Frames:', got 'Frames'"),
    ("Frame Time: 0.5\n", "", 18, "expected 'Frame Time:', got '1'"),
    ("Frames: 2", "Frames: -2", 17, "Frames must not be negative, got -2"),
    ("Frames: 2", "Frames: 2.5", 17, "expected a whole number after 'Frames:', got '2.5'"),
    ("Frames: 2", "Frames: 9999999999", 17, "Frames 9999999999 is more than any clip could have"),
    ("Frames: 2", f"Frames: {'9' * 5000}", 17, "Frames 999999999999999999999999999999... is more"),
    ("Frames: 2", f"Frames: -{'9' * 5000}", 17, "Frames must not be negative, got -99999999999999"),
    ("Frame Time: 0.5", "Frame Time: 0", 18, "Frame Time must be a positive number, got 0"),
    ("Frame Time: 0.5", "Frame Time: -0.1", 18, "Frame Time must be a positive number"),
    ("Frame Time: 0.5", "Frame Time: nan", 18, "Frame Time must be a positive number"),
    ("Frame Time: 0.5", "Frame Time: inf", 18, "Frame Time must be a positive number"),
    ("Frame Time: 0.5", "Frame Time: fast", 18, "a number after 'Frame Time:', got 'fast'"),
    ("Frame Time: 0.5", "Frame Time: 5e-324", 18,
     "Frame Time 5e-324 is out of range (1e-06 to 3600 s)"),
    ("Frame Time: 0.5", "Frame Time: 1e300", 18,
     "Frame Time 1e+300 is out of range (1e-06 to 3600 s)"),
    ("Frame Time: 0.5", "Frame Time: 9.9e-7", 18, "Frame Time 9.9e-07 is out of range"),
    ("Frame Time: 0.5", "Frame Time: 3600.5", 18, "Frame Time 3600.5 is out of range"),
    ("Frame Time: 0.5", "Frame Time: 0.5 1", 18, "unexpected '1' after Frame Time"),
    ("6 7 8 9 10", "6 7 8 9", 20, "frame 2 of 2 has 4 of 5 values"),
    ("6 7 8 9 10", "6\n7\n8\n", 22, "frame 2 of 2 has 3 of 5 values"),
    ("6 7 8 9 10", "", 19, "MOTION has only 1 of 2 frames"),
    ("1 2 3 4 5\n6 7 8 9 10\n", "\n\n", 18, "MOTION has only 0 of 2 frames"),
    ("6 7 8 9 10", "6 7 8 9 10 11\n12", 20, "MOTION has 2 values more than 2 frames x 5 channels"),
    ("6 7 8 9 10", "6 7 8 9\n10 11", 21, "MOTION has 1 value more than 2 frames x 5 channels"),
    ("6 7 8 9 10", "6 7 eight 9 10", 20, "'eight' is not a number"),
    ("6 7 8 9 10", "6 7 8,9 10", 20, "'8,9' is not a number (a decimal comma: BVH numbers take a point)"),
    ("Frame Time: 0.5", "Frame Time: 0,5", 18, "got '0,5' (a decimal comma: BVH numbers take a point)"),
    (HEAD_OFFSET, "OFFSET 0 1,5 0\n    CHANNELS", 8, "got 1, then '1,5' (a decimal comma: BVH numbers take a point)"),
    ("6 7 8 9 10", "6 7 0x10 9 10", 20, "'0x10' is not a number"),
    ("6 7 8 9 10", "6 7 8 9 1_0", 20, "'1_0' is not a number"),
    ("6 7 8 9 10", "6 7 8 9 10 x", 20, "'x' is not a number"),
    ("6 7 8 9 10", "6 7 inf 9 10", 20, "'inf' is not a finite number"),
    ("6 7 8 9 10", "6 7 8 -NaN 10", 20, "'-NaN' is not a finite number"),
    ("6 7 8 9 10", "6 7 8 1e999 10", 20, "'1e999' is not a finite number"),
    ("6 7 8 9 10", "6 7 8 nan x", 20, "'nan' is not a finite number"),
    ("6 7 8 9 10", "6 7 8\x009 10", 20, "not a BVH text file"),
    ("6 7 8 9 10", "6 7 1e200 9 10", 20,
     "1e+200 is out of range (BVH values must be within ±1e9)"),
    ("6 7 8 9 10", "6 7 8 9 -1e308", 20, "-1e+308 is out of range"),
    ("6 7 8 9 10", "6 7 8 9 1000000000.5", 20, "1000000000.5 is out of range"),
    ("6 7 8 9 10", "6 7 1e200 9 x", 20, "1e+200 is out of range"),  # the first bad value wins
    ("6 7 8 9 10", "6 7 1e999 9 x", 20, "'1e999' is not a finite number"),
]
MOTION_ERRORS = [error for error in ERRORS if error[0] in ("6 7 8 9 10", "1 2 3 4 5\n6 7 8 9 10\n")]


@pytest.mark.parametrize("eol", ["\n", "\r\n", "\r", "mixed"])
@pytest.mark.parametrize(("old", "new", "line", "message"), ERRORS, ids=lambda v: repr(v)[:40])
def test_error_names_line_and_problem(old: str, new: str, line: int, message: str, eol: str):
    error = error_of(with_eol(mini(old, new), eol))
    assert (error.line, error.source) == (line, "clip.bvh")
    assert message in error.reason
    assert str(error).startswith(f"clip.bvh:{line}: ")


@pytest.mark.parametrize("old,new,line,message", MOTION_ERRORS, ids=lambda v: repr(v)[:40])
def test_motion_errors_the_same_through_small_chunks(old, new, line, message, tmp_path,
                                                     monkeypatch) -> None:
    path = tmp_path / "clip.bvh"
    path.write_text(mini(old, new), newline="")
    for chunk in (1, 2, 3, 5, 64):
        monkeypatch.setattr(bvh_motion, "_CHUNK", chunk)
        with pytest.raises(BVHError) as caught:
            parse_file(path)
        assert caught.value.line == line and message in caught.value.reason
        assert caught.value.source == str(path)


def test_truncated_header() -> None:
    error = error_of(MINI[: MINI.index("MOTION")])
    assert (error.line, error.reason) == (15, "missing MOTION")
    error = error_of(MINI[: MINI.index("Frame Time")])
    assert (error.line, error.reason) == (17, "missing 'Frame Time:'")
    error = error_of(MINI[: MINI.index("    End Site")])
    assert (error.line, error.reason) == (9, "missing '}' to close JOINT 'Head' from line 6")
    assert error_of("HIERARCHY\n").reason == "missing ROOT"
    assert error_of("HIERARCHY\nMOTION\n").reason == "expected ROOT, got 'MOTION'"


@pytest.mark.parametrize("data", ["", b"", "   \n\t\r\n  ", "\ufeff"])
def test_empty_file(data: str | bytes) -> None:
    error = error_of(data)
    assert (error.line, str(error)) == (None, "clip.bvh: empty file")


@pytest.mark.parametrize(
    ("data", "line"),
    [(bytes(range(256)), 1), (b"\x00" * 8, 1), (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", 2),
     (b"HIERARCHY\nROOT a\x00", 2), ("HIERARCHY".encode("utf-16"), 1)],
)
def test_binary_file(data: bytes, line: int) -> None:
    error = error_of(data)
    assert (error.line, error.reason) == (line, "not a BVH text file")


def test_huge_frame_count_fails_without_allocating() -> None:
    """2e9 values would be 16 GB: the array is sized by the bytes there are, not by Frames."""
    tracemalloc.start()
    try:
        error = error_of(mini("Frames: 2", "Frames: 400000000"))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert (error.line, error.reason) == (20, "MOTION has only 2 of 400000000 frames")
    assert peak < 10e6


def test_deep_nesting_is_an_error_not_a_crash() -> None:
    depth = 2000
    joints = "JOINT j { OFFSET 0 0 0\n" * depth + "}\n" * depth
    text = f"HIERARCHY\n{joints}MOTION\nFrames: 0\nFrame Time: 1\n"
    error = error_of(text)
    assert "nested more than" in error.reason and error.line == 2 + bvh._MAX_DEPTH + 1


def test_missing_file_and_directory(tmp_path: Path) -> None:
    for path in (tmp_path / "nope.bvh", tmp_path):
        with pytest.raises(BVHError) as caught:
            parse_file(path)
        assert caught.value.source == str(path)
        assert caught.value.reason.startswith("cannot read the file")


def test_frame_time_and_value_limits_are_accepted() -> None:
    for seconds in ("1e-6", "3600"):
        assert parse(mini("0.5", seconds))[2] == float(seconds)
    text = mini("1 2 3 4 5", "1e9 -1e9 3 4 5").replace(HEAD_OFFSET, "OFFSET 0 -1e9 0\n    CHANNELS")
    skeleton, frames, _ = parse(text)
    assert frames[0, :2].tolist() == [1e9, -1e9] and skeleton.offsets[1, 1] == -1e9


def test_a_file_that_grew_after_its_size_was_taken_still_parses(tmp_path: Path) -> None:
    """parse_file takes the size from fstat; a file still being written holds more by the time
    its numbers are read, so the size may bound the first allocation but not the result."""
    path = tmp_path / "growing.bvh"
    path.write_text(MINI)
    for size in (len(MINI) - 12, 10):  # before the last frame was written; mid-header
        with open(path, "rb") as file:
            assert same_parse(bvh.read_stream(file, size, str(path)), parse(MINI))
