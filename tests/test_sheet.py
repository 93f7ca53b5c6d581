"""``bvhrender sheet``: key-frame choice and layout as functions, then real sheets (EGL)."""

from __future__ import annotations

import subprocess
import sys

import imageio.v3 as iio
import numpy as np
import pytest

from bvhrender import sheet
from bvhrender.errors import RenderError
from bvh_synth import write_bvh

W, H = 96, 72


def bvhrender(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "bvhrender", *args], capture_output=True, text=True)


def panel_boxes(image: np.ndarray) -> tuple[list[tuple[int, int]], list[tuple[int, int]]]:
    """(column spans, row spans) of non-white content, split at all-white gutters."""
    def spans(busy: np.ndarray) -> list[tuple[int, int]]:
        edges = np.flatnonzero(np.diff(np.r_[0, busy.astype(np.int8), 0]))
        return list(zip(edges[::2], edges[1::2]))

    ink = (image < 250).any(axis=2)
    return spans(ink.any(axis=0)), spans(ink.any(axis=1))


def test_captions_wrap_to_fit():
    assert sheet.caption_text(["frame 12", "0.40 s"], 400) == "frame 12  0.40 s"
    assert sheet.caption_text(["points", "frame 1200", "40.00 s"], 96) == "points\nframe 1200\n40.00 s"


def test_keyframes():
    assert sheet.keyframes(100, count=4) == [0, 33, 66, 99]
    assert sheet.keyframes(3, count=8) == [0, 1, 2]
    assert sheet.keyframes(60, every=15) == [0, 15, 30, 45]
    assert sheet.keyframes(61, every=15) == [0, 15, 30, 45, 60]
    assert sheet.keyframes(10, every=2.5) == [0, 2, 5, 8]
    with pytest.raises(RenderError):
        sheet.keyframes(0, count=4)


def test_parse_choices():
    assert sheet.parse_every("0.5s", 30.0) == 15.0
    assert sheet.parse_every("12", 30.0) == 12.0
    assert sheet.parse_frame_choice("4") == (4, None)
    assert sheet.parse_frame_choice("0,40,80") == (None, [0, 40, 80])
    for bad in ("0s", "-1", "x"):
        with pytest.raises(RenderError, match="--every"):
            sheet.parse_every(bad, 30.0)
    for bad in ("0", "four", "1,x"):
        with pytest.raises(RenderError, match="--frames"):
            sheet.parse_frame_choice(bad)


def test_compose_grid_geometry():
    panel = np.zeros((H, W, 3), np.uint8)
    rows = [[panel] * 3, [panel] * 2]
    image = sheet.compose(rows, [[["frame 1", "0.03 s"]] * 3, [["a"], ["a very long caption that cannot fit"]]])
    band = sheet.caption_height(1, W)  # the long caption is one part: clipped, not wrapped
    assert image.shape == (sheet.GAP + 2 * (H + band + sheet.GAP), sheet.GAP + 3 * (W + sheet.GAP), 3)
    columns, _ = panel_boxes(image)
    assert [b - a for a, b in columns] == [W] * 3
    assert image[-sheet.GAP - band - H:, -sheet.GAP - W:].min() == 255  # the missing sixth panel


def test_sheet_of_four_in_a_row(tmp_path):
    clip = write_bvh(tmp_path / "walk.bvh", 60)
    out = tmp_path / "sheet.png"
    result = bvhrender("sheet", str(clip), "-o", str(out), "--frames", "4", "--size", f"{W}x{H}", "--style", "sticks")
    assert result.returncode == 0, result.stderr
    image = iio.imread(out)
    columns, rows = panel_boxes(image)
    assert [b - a for a, b in columns] == [W] * 4
    assert len(rows) == 2 and rows[0][1] - rows[0][0] == H  # the panels, then their captions
    assert image.shape[1] == sheet.GAP + 4 * (W + sheet.GAP)
    panels = [image[rows[0][0] : rows[0][1], a:b] for a, b in columns]
    assert all(np.abs(p.astype(int) - panels[0]).max() > 40 for p in panels[1:])  # the pose changes
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sheet.png", "walk.bvh"]  # no temporaries


def test_styles_as_rows_in_a_grid_every_half_second(tmp_path):
    clip = write_bvh(tmp_path / "walk.bvh", 60)  # 2 s at 30 fps: key frames 0, 15, 30, 45
    out = tmp_path / "grid.png"
    result = bvhrender("sheet", str(clip), "-o", str(out), "--every", "0.5s", "--columns", "2",
                       "--styles", "points,sticks", "--size", f"{W}x{H}")
    assert result.returncode == 0, result.stderr
    columns, rows = panel_boxes(iio.imread(out))
    assert [b - a for a, b in columns] == [W] * 2
    assert [b - a for a, b in rows if b - a > 30] == [H] * 4  # 2 styles x 2 rows; the rest is captions


def test_sheet_refuses_a_video_name_before_any_work(tmp_path):
    clip = write_bvh(tmp_path / "walk.bvh", 5)
    result = bvhrender("sheet", str(clip), "-o", str(tmp_path / "sheet.mp4"))
    assert result.returncode == 1 and "one PNG" in result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["walk.bvh"]


@pytest.mark.parametrize("frames", ["4", "0,2"])
def test_frames_and_every_are_mutually_exclusive(tmp_path, frames):
    clip = write_bvh(tmp_path / "walk.bvh", 5)
    result = bvhrender("sheet", str(clip), "-o", str(tmp_path / "sheet.png"), "--frames", frames, "--every", "1s")
    assert result.returncode == 2, result.stderr
    assert [line for line in result.stderr.splitlines() if line.startswith("Error:")] == [
        "Error: --frames and --every are mutually exclusive: give one or the other"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["walk.bvh"]
