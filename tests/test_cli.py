"""The command line as users run it: in-process through click's CliRunner for what it says and
its exit status, and as a real process where signals, the terminal and imports matter."""

from __future__ import annotations

import json
import os
import pty
import re
import select
import signal
import subprocess
import sys
import time

import pytest

from conftest import CHAIN, WALK, ZOMBIE, assert_one_line_error, decode, run_bvhrender

GOOD_HEADER = """HIERARCHY
ROOT hips
{
  OFFSET 0 0 0
  CHANNELS 3 Xposition Yposition Zposition
}
MOTION
"""


def one_line(result, status: int, *fragments: str) -> str:
    """An in-process run that failed with ``status`` and said so in one line on stderr."""
    assert result.exit_code == status, (result.exit_code, result.stderr, result.exception)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    return lines[0]


def test_info_describes_a_real_capture(cli):
    result = cli("info", WALK)
    assert result.exit_code == 0, result.stderr
    assert "joints:      19 (5 end sites" in result.stdout
    assert "101 at 24 fps" in result.stdout
    assert "up axis:     Y" in result.stdout


def test_info_json_for_machines(cli):
    result = cli("info", ZOMBIE, "--json")
    assert result.exit_code == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["up_axis"] == "z" and summary["frames"] == 31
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
def test_bad_files_get_one_line_naming_file_and_line(cli, tmp_path, body, fragments):
    path = tmp_path / "clip.bvh"
    path.write_text(body)
    one_line(cli("info", path), 1, "clip.bvh", *fragments)


def test_binary_and_missing_files(cli, tmp_path):
    path = tmp_path / "noise.bvh"
    path.write_bytes(bytes(range(256)) * 4)
    one_line(cli("info", path), 1, "noise.bvh")
    one_line(cli("info", tmp_path / "nothing.bvh"), 1, "nothing.bvh")


@pytest.mark.parametrize("args, flag", [
    (["render", WALK, "-o", "x.mp4", "--start", "abc"], "--start"),
    (["render", WALK, "-o", "x.mp4", "--end", "infs"], "--end"),
    (["render", WALK, "-o", "x.mp4", "--fps", "inf"], "--fps"),
    (["render", WALK, "-o", "x.mp4", "--distance", "0"], "--distance"),
    (["render", WALK, "-o", "x.mp4", "--azimuth", "nan"], "--azimuth"),
    (["render", WALK, "-o", "x.mp4", "--size", "8x8"], "--size"),
    (["render", WALK, "-o", "x.mp4", "--style", "blobs"], "--style"),
    (["render", WALK, "-o", "x.mp4", "--bg", "transparent"], "--bg"),
    (["render", WALK, "-o", "x.mp4", "--device", "gpu"], "--device"),
    (["render", WALK, "-o", "x.mp4", "--wdth", "3"], "--wdth"),
    (["render", WALK], "--output"),
    (["sheet", WALK, "-o", "s.png", "--frames", "four"], "--frames"),
    (["sheet", WALK, "-o", "s.png", "--styles", "points,blobs"], "--styles"),
    (["sheet", WALK, "-o", "s.png", "--every", "infs"], "--every"),
    (["sheet", WALK, "-o", "s.png", "--every", "30", "--frames", "3"], "--every"),
    (["check", WALK, "--golden", "g", "--frames", "x"], "--frames"),
    (["check", WALK, "--golden", "g", "--start", "abc"], "--start"),
    (["batch", FIXTURE_DIR := str(WALK.parent), "-o", "out", "--start", "abc"], "--start"),
    (["batch", str(WALK.parent), "-o", "out", "--shard", "3/2"], "--shard"),
    (["batch", str(WALK.parent), "-o", "out", "--device", "two"], "--device"),
    (["ifno", WALK], "ifno"),
    ([str(WALK.parent), "-o", "x.mp4"], f"is a folder; to render every capture in it: bvhrender batch {WALK.parent}"),
])
def test_usage_errors_are_one_line_and_exit_2_before_any_work(cli, tmp_path, monkeypatch, args, flag):
    monkeypatch.chdir(tmp_path)
    line = one_line(cli(*args), 2, flag)
    assert line.startswith("bvhrender")
    assert os.listdir(tmp_path) == []


def test_an_option_that_does_not_fit_the_input_names_its_flag(cli, tmp_path):
    one_line(cli(WALK, "-o", tmp_path / "x.mp4", "--start", "200"), 2, "--start", "past the end", "101 frames")
    one_line(cli(WALK, "-o", tmp_path / "x.gif", "--fps", "60"), 2, "--fps", "GIF plays at most 50")
    one_line(cli(WALK, "-o", tmp_path / "x.mp4", "--size", "101x100"), 2, "--size", "even width and height")
    assert os.listdir(tmp_path) == []


def test_every_command_takes_the_common_flags(cli):
    for command in ("render", "batch", "check", "sheet", "onion"):
        text = cli(command, "--help").stdout
        assert all(flag in text for flag in ("-q, --quiet", "--device", "--positions")), command
        assert text.count("#rgb") == 3, command  # --bg, --color, --highlight-color take it as the README says
    assert "--positions" in cli("info", "--help").stdout


def test_png_writing_commands_take_no_encoder_options(cli, tmp_path):
    for command in ("check", "sheet"):
        result = cli(command, WALK, "--golden" if command == "check" else "-o", tmp_path / "g", "--crf", "18")
        one_line(result, 2, "No such option '--crf'")


def test_comparison_video_has_the_size_and_the_longer_clips_length(cli, tmp_path):
    out = tmp_path / "cmp.mp4"
    # the walk is 101 frames at 24 fps (4.2 s); the chain 120 frames at 60 fps (2 s) is resampled
    # to the first clip's rate and holds its last pose to the end
    result = cli(WALK, CHAIN, "-o", out, "--layout", "side", "--size", "320x120", "-q")
    assert result.exit_code == 0, result.stderr
    meta, frames = decode(out)
    assert tuple(meta["size"]) == (320, 120) and meta["fps"] == pytest.approx(24, rel=1e-3)
    assert len(frames) == 101


@pytest.mark.parametrize("args, fragment, status", [
    (["-o", "{out}", "--start", "200"], "past the end", 2),
    (["-o", "{dir}/clip.webm"], "unknown output type", 1),
    (["-o", "{dir}/missing/clip.mp4"], "does not exist", 1),
    (["-o", "{dir}/fr%300d.png"], "use at most 10", 1),
], ids=["start-past-end", "extension", "folder", "pattern"])
def test_failed_render_leaves_the_existing_video_untouched(cli, tmp_path, args, fragment, status):
    out = tmp_path / "clip.mp4"
    out.write_bytes(b"an earlier good render")
    one_line(cli(WALK, *[a.format(out=out, dir=tmp_path) for a in args]), status, fragment)
    assert out.read_bytes() == b"an earlier good render"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["clip.mp4"]


def test_bad_bvh_through_the_render_command(cli, tmp_path):
    bad = tmp_path / "bad.bvh"
    bad.write_text(GOOD_HEADER + "Frames: 1\nFrame Time: 0.1\n1 nan 3\n")
    one_line(cli(bad, "-o", tmp_path / "bad.mp4"), 1, "bad.bvh:10:")
    assert [p.name for p in tmp_path.iterdir()] == ["bad.bvh"]


def test_stills_and_the_input_as_output(cli, tmp_path):
    one_line(cli(WALK, "-o", tmp_path / "still.png"), 1, "is one image but the render has 101 frames")
    assert cli(WALK, "-o", tmp_path / "still.png", "--start", "10", "-q").exit_code == 0
    clip = tmp_path / "in.mp4"
    clip.write_bytes(WALK.read_bytes())
    one_line(cli(clip, "-o", clip), 1, "overwrite the input")
    assert clip.read_bytes() == WALK.read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.mp4", "still.png"]


@pytest.mark.parametrize("height, unit", [(1.7, "metres"), (17.0, "decimetres"), (68.0, "inches"),
                                          (175.0, "centimetres"), (1750.0, "millimetres"), (0.01, "unknown")])
def test_unit_guess_for_a_person(height, unit):
    from bvhrender.info import guess_units

    assert guess_units(height).startswith(unit)


# -- a real process ----------------------------------------------------------------------------
def test_debug_shows_the_traceback(tmp_path):
    path = tmp_path / "clip.bvh"
    path.write_text("")
    result = run_bvhrender("info", path, "--debug")
    assert result.returncode == 1 and "Traceback" in result.stderr


def test_console_script_and_module_agree(tmp_path):
    result = run_bvhrender("info", WALK, "--json")
    assert result.returncode == 0 and json.loads(result.stdout)["frames"] == 101
    assert_one_line_error(run_bvhrender("info", tmp_path / "none.bvh"), "none.bvh")


def _render_on_a_terminal(args: list, frames_before_signal: int, signum: int):
    """Run a render with stderr on a pseudo-terminal (so the progress bar is drawn), wait until
    the bar reports ``frames_before_signal`` frames, then send ``signum``. Returns the exit
    status and everything written to the terminal."""
    leader, follower = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "bvhrender", *map(str, args)], stderr=follower,
                            stdout=subprocess.DEVNULL)
    os.close(follower)
    seen, sent, deadline = b"", False, time.monotonic() + 120
    while time.monotonic() < deadline:
        if select.select([leader], [], [], 0.1)[0]:
            try:
                seen += os.read(leader, 4096)
            except OSError:  # the process closed the terminal
                break
        done = [int(n) for n in re.findall(rb"\] (\d+)/\d+ frames", seen)]
        if not sent and done and max(done) >= frames_before_signal:
            proc.send_signal(signum)
            sent = True
        if proc.poll() is not None and not select.select([leader], [], [], 0.1)[0]:
            break
    os.close(leader)
    assert sent, seen.decode(errors="replace")
    return proc.wait(timeout=60), seen.decode(errors="replace")


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP], ids=["INT", "TERM", "HUP"])
def test_a_render_stopped_after_some_frames_leaves_the_target_as_it_was(tmp_path, signum):
    out = tmp_path / "long.mp4"
    out.write_bytes(b"the render from yesterday")
    status, text = _render_on_a_terminal([WALK, "-o", out, "--size", "96x72", "--fps", "1000"], 50, signum)
    assert status == 130
    assert "interrupted" in text and "Traceback" not in text
    assert out.read_bytes() == b"the render from yesterday"
    assert os.listdir(tmp_path) == ["long.mp4"]


@pytest.mark.parametrize("delay", [0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5, 0.6])
def test_a_stop_signal_at_any_moment_of_start_up_is_exit_130_and_one_line(tmp_path, delay):
    """During imports, the GL context's creation or the shaders' compilation (where a signal
    once crashed the driver): whatever the moment, 130 and "interrupted", or a finished render
    (the first ~40 ms are the interpreter's own start-up, before any of bvhrender runs)."""
    out = tmp_path / "x.png"
    proc = subprocess.Popen([sys.executable, "-m", "bvhrender", WALK, "-o", out, "--start", "3", "-q"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(delay)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert (proc.returncode, err.strip()) in ((130, "interrupted"), (0, "")), (proc.returncode, err)
    assert sorted(os.listdir(tmp_path)) in ([], ["x.png"])
