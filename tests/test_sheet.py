"""``sheet``: key-frame choice, captions and layout as functions, impossible sheets refused before
any work, then real sheets in-process (EGL on llvmpipe)."""

from __future__ import annotations

import os

import imageio.v3 as iio
import numpy as np
import pytest

from bvhrender import sheet, timeline
from bvhrender.errors import OptionError, OutputError
from bvhrender.options import RenderOptions, Time

from bvh_synth import write_bvh
from conftest import assert_one_line_error, run_bvhrender

W, H = 96, 72
SMALL = RenderOptions(width=W, height=H, style="sticks")


def panel_boxes(image: np.ndarray) -> tuple[list[tuple[int, int]], list[tuple[int, int]]]:
    """(column spans, row spans) of non-white content, split at all-white gutters."""
    def spans(busy: np.ndarray) -> list[tuple[int, int]]:
        edges = np.flatnonzero(np.diff(np.r_[0, busy.astype(np.int8), 0]))
        return list(zip(edges[::2], edges[1::2]))

    ink = (image < 250).any(axis=2)
    return spans(ink.any(axis=0)), spans(ink.any(axis=1))


def panel_count(path) -> int:
    """Panels in a one-row sheet."""
    return len(panel_boxes(iio.imread(path))[0])


# -- as functions --------------------------------------------------------------------------------
def test_captions_wrap_to_fit():
    assert sheet.caption_text(["frame 12", "0.40 s"], 400) == "frame 12  0.40 s"
    assert sheet.caption_text(["points", "frame 1200", "40.00 s"], 96) == "points\nframe 1200\n40.00 s"


def test_captions_name_the_captures_frame_and_time():
    clock = timeline.select(100, 1 / 30, start=Time.parse(10))
    assert sheet.captions(clock, [0, 5]) == [["frame 10", "0.33 s"], ["frame 15", "0.50 s"]]
    half = timeline.select(100, 1 / 30, fps=15.0)  # an output frame is two capture frames
    assert sheet.captions(half, [3], "points") == [["points", "frame 6", "0.20 s"]]


def test_layout_geometry():
    panel = np.zeros((H, W, 3), np.uint8)
    layout = sheet.Layout.of(W, H, [[["frame 1", "0.03 s"]] * 3, [["a"], ["a very long caption that cannot fit"]]])
    band = sheet.caption_height(1, W)  # the long caption is one part: clipped, not wrapped
    assert layout.size == (sheet.GAP + 3 * (W + sheet.GAP), sheet.GAP + 2 * (H + band + sheet.GAP))
    image = layout.paper()
    for r, row in enumerate(layout.texts):
        for c in range(len(row)):
            layout.paste(image, r, c, panel)
    assert image.shape == layout.size[::-1] + (3,)
    columns, _ = panel_boxes(image)
    assert [b - a for a, b in columns] == [W] * 3
    assert image[-sheet.GAP - band - H:, -sheet.GAP - W:].min() == 255  # the missing sixth panel


@pytest.mark.parametrize("length, fps, kw, picks", [
    (100, 30.0, {}, [0, 33, 66, 99]),  # four by default
    (3, 30.0, {"count": 8}, [0, 1, 2]),
    (60, 30.0, {"every": Time.parse(15)}, [0, 15, 30, 45]),  # frames
    (61, 30.0, {"every": Time.parse("0.5s")}, [0, 15, 30, 45, 60]),  # seconds
    (10, 1.0, {"every": Time.parse("2.5s")}, [0, 2, 5, 8]),
    (5, 30.0, {"every": Time.parse("1e-300s")}, [0, 1, 2, 3, 4]),  # under one frame: every frame
    (60, 30.0, {"frames": [40, 0], "every": Time.parse(1)}, [40, 0]),  # a list wins, in its order
])
def test_keyframes(length, fps, kw, picks):
    assert sheet.keyframes(length, fps, **kw) == picks


@pytest.mark.parametrize("kw, field, fragment", [
    ({"frames": [0, 1000]}, "frames", "frame 1000 is past the end of the render (1000 frames)"),
    ({"frames": []}, "frames", "no key frames"),
    ({"frames": [-1]}, "frames", "-1"),
    ({"every": Time.parse(0)}, "every", "positive"),
    ({"every": "-1s"}, "every", "negative"),
    ({"count": 0}, "count", "a whole number, at least 1, got 0"),
    ({"count": 300, "styles": 2}, "count", "300 key frames x 2 style(s)"),
    ({"frames": list(range(60)) * 9}, "frames", "more than the 500 panels"),
])
def test_keyframes_refused_naming_the_field(kw, field, fragment):
    with pytest.raises(OptionError) as e:
        sheet.keyframes(1000, 30.0, **kw)
    assert e.value.field == field and fragment in str(e.value)


def test_a_tiny_interval_over_the_longest_render_is_refused_at_once():
    with pytest.raises(OptionError, match="more than the 500 panels") as e:
        sheet.keyframes(timeline.MAX_FRAMES, 1000.0, every=Time.parse("1e-300s"))  # no list of millions first
    assert e.value.field == "every"


# -- real sheets ---------------------------------------------------------------------------------
@pytest.fixture
def clip(tmp_path):
    return write_bvh(tmp_path / "walk.bvh", 60)  # 2 s at 30 fps


def test_a_sheet_of_four_in_a_row(clip, tmp_path):
    out = tmp_path / "sheet.png"
    assert sheet.write_sheet(clip, out, SMALL, count=4) == (sheet.GAP + 4 * (W + sheet.GAP), iio.imread(out).shape[0])
    image = iio.imread(out)
    columns, rows = panel_boxes(image)
    assert [b - a for a, b in columns] == [W] * 4
    assert len(rows) == 2 and rows[0][1] - rows[0][0] == H  # the panels, then their captions
    panels = [image[rows[0][0] : rows[0][1], a:b] for a, b in columns]
    assert all(np.abs(p.astype(int) - panels[0]).max() > 40 for p in panels[1:])  # the pose changes
    assert sorted(os.listdir(tmp_path)) == ["sheet.png", "walk.bvh"]  # no temporaries


@pytest.mark.parametrize("count, shape", [(8, (1, 8)), (12, (2, 6)), (17, (3, 6)), (500, (8, 8))])
def test_many_panels_wrap_into_rows_filled_alike(tmp_path, count, shape):
    """Without --columns up to 8 panels are one row; more wrap (a count past the clip's 60
    frames takes each frame once: 60 panels, 8 rows of 8), never an image thousands wide."""
    clip = write_bvh(tmp_path / "walk.bvh", 60)
    sheet.write_sheet(clip, tmp_path / "s.png", SMALL, count=count)
    columns, rows = panel_boxes(iio.imread(tmp_path / "s.png"))
    assert (len([r for r in rows if r[1] - r[0] == H]), len(columns)) == shape
    assert sheet.default_columns(4) == 4 and sheet.default_columns(9) == 5


def test_styles_as_rows_in_a_grid_every_half_second(clip, tmp_path):
    out = tmp_path / "grid.png"
    sheet.write_sheet(clip, out, SMALL, every=Time.parse("0.5s"), columns=2, styles=["points", "sticks"])
    columns, rows = panel_boxes(iio.imread(out))  # key frames 0, 15, 30, 45
    assert [b - a for a, b in columns] == [W] * 2
    assert [b - a for a, b in rows if b - a > 30] == [H] * 4  # 2 styles x 2 rows; the rest is captions


@pytest.mark.parametrize("every, panels", [(Time.parse(30), 2), (Time.parse("0.5s"), 4), (Time.parse("1e-300s"), 6)])
def test_every_in_frames_seconds_and_under_one_frame(tmp_path, every, panels):
    short = write_bvh(tmp_path / "walk.bvh", 60 if panels < 6 else 6)
    sheet.write_sheet(short, tmp_path / "s.png", SMALL, every=every)
    assert panel_count(tmp_path / "s.png") == panels


def test_captions_as_the_capture_numbers_them(clip, tmp_path):
    out = tmp_path / "sheet.png"
    sheet.write_sheet(clip, out, SMALL.replace(start=Time.parse(10)), frames=[0, 5])
    expected = sheet.Layout.of(W, H, [[["frame 10", "0.33 s"], ["frame 15", "0.50 s"]]])
    image, paper = iio.imread(out), expected.paper()
    assert image.shape == paper.shape
    for c in range(2):  # everything but the panels is the paper with those captions
        y, x = expected.place(0, c)
        image[y : y + H, x : x + W] = paper[y : y + H, x : x + W] = 0
    assert np.array_equal(image, paper) and (paper < 250).any()


@pytest.mark.parametrize("kw, field", [
    ({"every": Time.parse("1e-300s")}, "every"),  # 20,000 output frames at 1000 fps: every one
    ({"count": 10**9}, "count"),
    ({"frames": list(range(300)), "styles": ["points", "sticks"]}, "frames"),
])
def test_too_many_panels_are_refused_before_any_work(clip, tmp_path, kw, field):
    with pytest.raises(OptionError) as e:
        sheet.write_sheet(clip, tmp_path / "s.png", SMALL.replace(fps=1000.0), **kw)
    assert e.value.field == field and "500 panels" in str(e.value)
    assert sorted(os.listdir(tmp_path)) == ["walk.bvh"]


def test_a_sheet_too_large_is_refused_before_any_work(clip, tmp_path):
    with pytest.raises(OptionError, match="megapixels") as e:
        sheet.write_sheet(clip, tmp_path / "s.png", SMALL.replace(width=8192, height=8192), count=4)
    assert e.value.field == "size" and sorted(os.listdir(tmp_path)) == ["walk.bvh"]


def test_a_frame_past_the_end_is_refused(clip, tmp_path):
    with pytest.raises(OptionError, match="frame 60 is past the end") as e:
        sheet.write_sheet(clip, tmp_path / "s.png", SMALL, frames=[0, 60])
    assert e.value.field == "frames" and sorted(os.listdir(tmp_path)) == ["walk.bvh"]


def test_the_input_as_output_is_refused(clip, tmp_path):
    named_png = tmp_path / "walk.png"
    named_png.write_bytes(clip.read_bytes())
    os.link(clip, tmp_path / "link.png")
    for source, output in ((named_png, named_png), (clip, tmp_path / "link.png")):
        with pytest.raises(OutputError, match="would overwrite the input"):
            sheet.write_sheet(source, output, SMALL)
    assert named_png.read_bytes() == clip.read_bytes() == (tmp_path / "link.png").read_bytes()
    assert sorted(os.listdir(tmp_path)) == ["link.png", "walk.bvh", "walk.png"]


@pytest.mark.parametrize("name", ["sheet.mp4", "sheet.gif", "frames_%03d.png", "sheet"])
def test_a_sheet_is_one_png(clip, tmp_path, name):
    with pytest.raises(OutputError, match="one PNG"):
        sheet.write_sheet(clip, tmp_path / name, SMALL)
    assert sorted(os.listdir(tmp_path)) == ["walk.bvh"]


@pytest.mark.parametrize("kw, field", [({"styles": ["sticks", "wire"]}, "styles"), ({"styles": []}, "styles"),
                                       ({"columns": 0}, "columns")])
def test_bad_styles_and_columns_are_refused_naming_the_field(clip, tmp_path, kw, field):
    with pytest.raises(OptionError) as e:
        sheet.write_sheet(clip, tmp_path / "s.png", SMALL, **kw)
    assert e.value.field == field and sorted(os.listdir(tmp_path)) == ["walk.bvh"]


# -- the command line ----------------------------------------------------------------------------
@pytest.mark.parametrize("args, fragments", [
    (["--every", "1e-300s", "--fps", "1000"], ["--every", "500 panels"]),
    (["--frames", "0,60"], ["--frames", "frame 60 is past the end"]),
    (["--styles", "points,wire"], ["--styles"]),
])
def test_command_line_refuses_an_impossible_sheet_before_any_work(clip, tmp_path, args, fragments):
    result = run_bvhrender("sheet", clip, "-o", tmp_path / "s.png", "--size", f"{W}x{H}", *args)
    assert_one_line_error(result, *fragments, status=2)
    assert sorted(os.listdir(tmp_path)) == ["walk.bvh"]


def test_command_line_sheet(clip, tmp_path):
    result = run_bvhrender("sheet", clip, "-o", tmp_path / "s.png", "--size", f"{W}x{H}", "--every", "15")
    assert result.returncode == 0, result.stderr
    assert panel_count(tmp_path / "s.png") == 4
