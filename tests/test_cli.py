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
