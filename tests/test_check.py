"""``bvhrender check``: settings precedence and JUnit as functions, then real golden-image runs
(EGL on llvmpipe): an unchanged clip passes, one joint turned a few degrees fails and leaves its
difference images, a folder of clips writes a JUnit report."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import imageio.v3 as iio
import pytest

from bvhrender import check
from bvhrender.check import ClipResult, FrameResult, Settings
from bvhrender.errors import OutputError, RenderError
from bvhrender.options import RenderOptions
from bvh_synth import column, motion, write_bvh

SIZE = "160x120"
FRAMES = 40  # walking in place, so the figure fills the frame


def in_place(joint: str | None = None, degrees: float = 0.0) -> list[list[float]]:
    rows = motion(FRAMES, stride=0.0)
    for row in rows:
        if joint:
            row[column(joint, "Z")] += degrees
    return rows


def bvhrender(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "bvhrender", *args], capture_output=True, text=True, cwd=cwd)


def turned(path: Path, joint: str = "LeftUpLeg", degrees: float = 4.0) -> Path:
    """The capture with one joint turned sideways by ``degrees`` in every frame (at 160x120 the
    foot moves a few pixels)."""
    return write_bvh(path, rows=in_place(joint, degrees))


# -- pure parts -----------------------------------------------------------------------------------
def test_frame_choices():
    assert check.evenly_spaced(100) == [0, 33, 66, 99]
    assert check.evenly_spaced(2) == [0, 1]
    assert check.evenly_spaced(0) == []
    assert check.parse_frames("100, 0,50,50") == [0, 50, 100]
    for bad in ("", "a", "-1,2"):
        with pytest.raises(RenderError, match="--frames"):
            check.parse_frames(bad)


def test_stored_settings_yield_only_to_explicit_options(tmp_path):
    stored = Settings(RenderOptions(style="points", width=320, height=240), "add", (0, 10), 0.01)
    stored.write(tmp_path)
    assert Settings.read(tmp_path) == stored
    given = Settings(RenderOptions(style="sticks", width=64, height=48), "auto", None, 0.5)
    assert Settings.read(tmp_path).merged(given, set()) == stored
    merged = stored.merged(given, {"style", "positions", "tolerance"})
    assert merged == Settings(RenderOptions(style="sticks", width=320, height=240), "auto", (0, 10), 0.5)
    assert stored.merged(Settings(RenderOptions(), frames=(5,)), set()).frames == (5,)
    assert Settings.read(tmp_path / "nowhere") is None
    (tmp_path / check.OPTIONS_FILE).write_text("{")
    with pytest.raises(OutputError, match="--update"):
        Settings.read(tmp_path)


def test_junit_parses(tmp_path):
    results = [
        ClipResult("walks/a", "a.bvh", [FrameResult(0, True, 0.0, 0.01), FrameResult(9, False, 0.5, 0.01, "see x")],
                   seconds=1.0),
        ClipResult("b", "b.bvh", error="b.bvh:3: bad & <broken>"),
    ]
    path = tmp_path / "report.xml"
    check.write_junit(path, results)
    suite = ET.parse(path).getroot().find("testsuite")
    assert (suite.get("tests"), suite.get("failures"), suite.get("errors")) == ("3", "1", "1")
    cases = suite.findall("testcase")
    assert [(c.get("classname"), c.get("name")) for c in cases] == [
        ("walks/a", "frame 0"), ("walks/a", "frame 9"), ("b", "render")]
    assert cases[1].find("failure").get("message").startswith("FAIL  walks/a frame 9")
    assert cases[2].find("error").get("message") == "b.bvh:3: bad & <broken>"


# -- real runs ------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def golden(tmp_path_factory) -> tuple[Path, Path]:
    """A clip and its golden set, written once by ``--update`` with non-default options."""
    root = tmp_path_factory.mktemp("golden")
    clip = write_bvh(root / "walk.bvh", rows=in_place())
    result = bvhrender("check", str(clip), "--golden", str(root / "g"), "--update", "--size", SIZE, "--bg", "#303840")
    assert result.returncode == 0, result.stdout + result.stderr
    return clip, root / "g"


def test_update_writes_pngs_and_options(golden):
    _, gdir = golden
    assert sorted(p.name for p in gdir.iterdir()) == [
        "frame_00000.png", "frame_00013.png", "frame_00026.png", "frame_00039.png", "options.json"]
    stored = json.loads((gdir / "options.json").read_text())
    assert stored["frames"] == [0, 13, 26, 39]
    options = stored["options"]
    assert (options["background"], options["width"], options["height"]) == ("#303840", 160, 120)
    assert iio.imread(gdir / "frame_00013.png").shape[:2] == (120, 160)


def test_unchanged_clip_passes_with_the_stored_options(golden, tmp_path):
    clip, gdir = golden
    result = bvhrender("check", str(clip), "--golden", str(gdir), "--out", str(tmp_path / "f"))  # no --size: stored
    assert result.returncode == 0, result.stdout + result.stderr
    lines = result.stdout.splitlines()
    assert len(lines) == 4 and all(line.startswith("ok") and "of pixels differ" in line for line in lines)
    assert not (tmp_path / "f").exists()


def test_explicit_option_overrides_the_stored_one(golden, tmp_path):
    clip, gdir = golden
    result = bvhrender("check", str(clip), "--golden", str(gdir), "--style", "points", "--out", str(tmp_path / "f"))
    assert result.returncode == 1


def test_a_joint_turned_a_few_degrees_fails_with_difference_images(golden, tmp_path):
    _, gdir = golden
    moved = turned(tmp_path / "walk.bvh")
    result = bvhrender("check", str(moved), "--golden", str(gdir), "--out", str(tmp_path / "failures"))
    assert result.returncode == 1, result.stdout
    failed = [line for line in result.stdout.splitlines() if line.startswith("FAIL")]
    assert failed, result.stdout
    frame = int(re.search(r" frame (\d+):", failed[0]).group(1))
    stem = tmp_path / "failures" / "walk" / f"frame_{frame:05d}"
    rendered = iio.imread(f"{stem}.rendered.png")
    assert rendered.shape[:2] == (120, 160)
    assert iio.imread(f"{stem}.diff.png").shape[:2] == (120, 160)
    assert iio.imread(f"{stem}.strip.png").shape[1] > 3 * 160
    again = bvhrender("check", str(golden[0]), "--golden", str(gdir), "--out", str(tmp_path / "failures"))
    assert again.returncode == 0 and not list((tmp_path / "failures").rglob("*.png"))  # stale evidence gone


def test_tolerance_given_on_the_command_line(golden, tmp_path):
    _, gdir = golden
    moved = turned(tmp_path / "walk.bvh")
    result = bvhrender("check", str(moved), "--golden", str(gdir), "--tolerance", "0.05", "--out", str(tmp_path / "f"))
    assert result.returncode == 0, result.stdout
    assert "(limit 5.000%)" in result.stdout


def test_folder_of_clips_with_junit(golden, tmp_path):
    clip, gdir = golden
    src = tmp_path / "clips"
    (src / "nested").mkdir(parents=True)
    shutil.copy(clip, src / "nested" / "a.bvh")
    shutil.copy(clip, src / "b.bvh")
    first = bvhrender("check", str(src), "--golden", str(tmp_path / "g"), "--update", "--size", SIZE,
                      "--frames", "0,26")
    assert first.returncode == 0, first.stdout + first.stderr
    assert (tmp_path / "g" / "nested" / "a" / "frame_00026.png").is_file()
    turned(src / "b.bvh")
    (src / "broken.bvh").write_text("HIERARCHY\nROOT x\n{\n")
    junit = tmp_path / "report.xml"
    result = bvhrender("check", str(src), "--golden", str(tmp_path / "g"), "--junit", str(junit),
                       "--out", str(tmp_path / "failures"))
    assert result.returncode == 1
    suite = ET.parse(junit).getroot().find("testsuite")
    cases = {(c.get("classname"), c.get("name")): c for c in suite.findall("testcase")}
    assert set(cases) == {("b", "frame 0"), ("b", "frame 26"), ("nested/a", "frame 0"), ("nested/a", "frame 26"),
                          ("broken", "render")}
    assert cases[("nested/a", "frame 26")].find("failure") is None
    assert cases[("b", "frame 26")].find("failure") is not None
    assert "broken.bvh:" in cases[("broken", "render")].find("error").get("message")


def test_unreadable_or_resized_golden_image_fails_only_its_frame(golden, tmp_path):
    clip, gdir = golden
    src = tmp_path / "clips"
    src.mkdir()
    for name in ("a", "b"):
        shutil.copy(clip, src / f"{name}.bvh")
        shutil.copytree(gdir, tmp_path / "g" / name)
    truncated = tmp_path / "g" / "a" / "frame_00013.png"
    truncated.write_bytes(truncated.read_bytes()[:200])
    resized = tmp_path / "g" / "a" / "frame_00026.png"
    iio.imwrite(resized, iio.imread(resized)[:60, :80])
    junit = tmp_path / "report.xml"
    result = bvhrender("check", str(src), "--golden", str(tmp_path / "g"), "--junit", str(junit),
                       "--out", str(tmp_path / "failures"))
    assert result.returncode == 1, result.stdout + result.stderr
    failed = [line for line in result.stdout.splitlines() if line.startswith("FAIL")]
    assert len(failed) == 2, result.stdout
    assert f"golden image {truncated} unreadable: " in failed[0]
    assert "sizes differ" in failed[1] and "80x60" in failed[1] and "160x120" in failed[1]
    suite = ET.parse(junit).getroot().find("testsuite")
    cases = {(c.get("classname"), c.get("name")): c for c in suite.findall("testcase")}
    assert len(cases) == 8  # both clips, every frame
    assert [k for k, c in cases.items() if c.find("failure") is not None] == [("a", "frame 13"), ("a", "frame 26")]
    assert not any(c.find("error") is not None for c in cases.values())
