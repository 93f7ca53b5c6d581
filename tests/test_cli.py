"""The command line as users run it: a real process, its exit status and its stderr."""

import json
import subprocess
import sys

import pytest

from conftest import FIXTURES

WALK = FIXTURES / "bvhtoolbox_walk01_sci_e007.bvh"
ZOMBIE = FIXTURES / "makehuman_zombie_walk_75j.bvh"

GOOD_HEADER = """HIERARCHY
ROOT hips
{
  OFFSET 0 0 0
  CHANNELS 3 Xposition Yposition Zposition
}
MOTION
"""


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "bvhrender", *map(str, args)], capture_output=True, text=True, timeout=120)


def assert_one_line_error(result: subprocess.CompletedProcess, *fragments: str) -> None:
    assert result.returncode == 1, result.stderr
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    for fragment in fragments:
        assert fragment in lines[0]


def test_info_describes_a_real_capture():
    result = run("info", WALK)
    assert result.returncode == 0, result.stderr
    assert "joints:      19 (5 end sites" in result.stdout
    assert "101 at 24 fps" in result.stdout
    assert "up axis:     Y" in result.stdout


def test_info_json_for_machines():
    result = run("info", ZOMBIE, "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["up_axis"] == "z"
    assert summary["frames"] == 31
    assert summary["joints"] + summary["end_sites"] == len(summary["names"])
    lo, hi = summary["bounds"]["min"], summary["bounds"]["max"]
    assert all(a < b for a, b in zip(lo, hi))


@pytest.mark.parametrize(
    "body, fragments",
    [
        (GOOD_HEADER.replace("Zposition", "Wposition"), [":5:", "Wposition"]),
        (GOOD_HEADER.replace("CHANNELS 3", "CHANNELS 4"), [":5:"]),
        (GOOD_HEADER + "Frames: 2\nFrame Time: 0.1\n1 2 3\n4 5\n", ["frame"]),
        (GOOD_HEADER + "Frames: 1\nFrame Time: 0.1\n1 two 3\n", [":10:", "two"]),
        (GOOD_HEADER + "Frames: 1\nFrame Time: 0\n1 2 3\n", [":9:"]),
        (GOOD_HEADER.replace("}\nMOTION", "MOTION"), []),
        ("", []),
    ],
    ids=["channel-name", "channel-count", "missing-values", "non-numeric", "frame-time", "braces", "empty"],
)
def test_bad_files_get_one_line_naming_file_and_line(tmp_path, body, fragments):
    path = tmp_path / "clip.bvh"
    path.write_text(body)
    assert_one_line_error(run("info", path), "clip.bvh", *fragments)


def test_binary_and_missing_files(tmp_path):
    path = tmp_path / "noise.bvh"
    path.write_bytes(bytes(range(256)) * 4)
    assert_one_line_error(run("info", path), "noise.bvh")
    assert_one_line_error(run("info", tmp_path / "nothing.bvh"), "nothing.bvh")


def test_debug_shows_the_traceback(tmp_path):
    path = tmp_path / "clip.bvh"
    path.write_text("")
    result = run("info", path, "--debug")
    assert result.returncode == 1 and "Traceback" in result.stderr


def test_wrong_usage_is_exit_2():
    assert run("info").returncode == 2
    assert run(WALK, "-o", "x.mp4", "--style", "blobs").returncode == 2


CHAIN = FIXTURES / "fairmotion_sinusoidal_4j_no_endsite.bvh"


def test_comparison_video_has_the_size_and_the_longer_clips_length(tmp_path):
    import imageio_ffmpeg

    out = tmp_path / "cmp.mp4"
    # the walk is 101 frames at 24 fps (4.2 s); the chain 120 frames at 60 fps (2 s) is resampled
    # to the first clip's rate and holds its last pose to the end
    result = run(WALK, CHAIN, "-o", out, "--layout", "side", "--size", "320x120", "-q")
    assert result.returncode == 0, result.stderr
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    assert tuple(meta["size"]) == (320, 120) and meta["fps"] == pytest.approx(24, rel=1e-3)
    assert sum(1 for _ in reader) == 101


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["-o", "{out}", "--start", "200"], "past the end"),
        (["-o", "{dir}/clip.webm"], "unknown output type"),
        (["-o", "{dir}/missing/clip.mp4"], "does not exist"),
    ],
    ids=["start-past-end", "extension", "folder"],
)
def test_failed_render_leaves_the_existing_video_untouched(tmp_path, args, fragment):
    out = tmp_path / "clip.mp4"
    out.write_bytes(b"an earlier good render")
    args = [a.format(out=out, dir=tmp_path) for a in args]
    assert_one_line_error(run(WALK, *args), fragment)
    assert out.read_bytes() == b"an earlier good render"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["clip.mp4"]


def test_bad_bvh_through_the_render_command(tmp_path):
    bad = tmp_path / "bad.bvh"
    bad.write_text(GOOD_HEADER + "Frames: 1\nFrame Time: 0.1\n1 nan 3\n")
    out = tmp_path / "bad.mp4"
    assert_one_line_error(run(bad, "-o", out), "bad.bvh:10:")
    assert not out.exists() and [p.name for p in tmp_path.iterdir()] == ["bad.bvh"]


def test_output_problems_are_caught_before_any_work(tmp_path):
    assert_one_line_error(run(WALK, "-o", tmp_path / "still.png"), "is one image but the render has 101 frames")
    assert run(WALK, "-o", tmp_path / "still.png", "--start", "10", "--end", "11", "-q").returncode == 0
    assert_one_line_error(run(WALK, "-o", tmp_path / "odd.mp4", "--size", "101x100"), "even width and height")
    assert run(WALK, "-o", tmp_path / "x.mp4", "--preset", "fastest").returncode == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["still.png"]


@pytest.mark.parametrize("height, unit", [(1.7, "metres"), (17.0, "decimetres"), (68.0, "inches"),
                                          (175.0, "centimetres"), (1750.0, "millimetres"), (0.01, "unknown")])
def test_unit_guess_for_a_person(height, unit):
    from bvhrender.info import guess_units

    assert guess_units(height).startswith(unit)


def test_png_writing_commands_take_no_encoder_options(tmp_path):
    for command in ("check", "sheet"):
        result = run(command, WALK, "--golden" if command == "check" else "-o", tmp_path / "g", "--crf", "18")
        assert result.returncode == 2 and "No such option '--crf'" in result.stderr
