"""Clip slicing, time selection and resampling."""

import numpy as np
import pytest

import bvhrender
from bvhrender.errors import BVHRenderError, OptionError

from conftest import WALK, shared_params

SPIN = """HIERARCHY
ROOT root
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT arm
  {
    OFFSET 10 0 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 5 0 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.5
0 0 0 170 0 0 0 0 0
2 0 0 -170 0 0 0 40 0
4 0 0 -150 0 0 0 80 0
"""


def test_slicing_and_selection_keep_frames_and_time():
    clip = bvhrender.loads(SPIN)
    assert len(clip) == 3 and clip.duration == pytest.approx(1.5) and clip.fps == pytest.approx(2)
    part = clip[1:]
    np.testing.assert_array_equal(part.frames, clip.frames[1:])
    assert part.frame_time == clip.frame_time
    assert clip[::2].frame_time == pytest.approx(1.0)
    assert len(clip.select(1)) == 2
    assert len(clip.select("0.5s", "1.0s")) == 1  # frame 1 at t=0.5 only: end is exclusive
    assert len(clip.select(0.4)) == 2  # first frame at or after 0.4 s
    assert len(clip.select(end="2")) == 2


@pytest.mark.parametrize("start", [3, "3", "2.0s", 1.6])
def test_start_past_the_end_is_a_clear_error(start):
    with pytest.raises(OptionError, match="past the end") as info:
        bvhrender.loads(SPIN).select(start)
    assert info.value.field == "start"
    assert "(3 frames; the last, frame 2, at 1.000 s)" in str(info.value)  # the latest start there is


@pytest.mark.parametrize("start", ["soon", "-1", float("nan"), "infs", True, [3]])
def test_bad_time_spec(start):
    with pytest.raises(OptionError) as info:
        bvhrender.loads(SPIN).select(start, "2")
    assert info.value.field == "start" and "\n" not in str(info.value)


def test_resample_slerps_the_short_way_round():
    clip = bvhrender.loads(SPIN)
    fine = clip.resample(4.0)  # 0, 0.25, ..., 1.0 s
    assert len(fine) == 5 and fine.frame_time == pytest.approx(0.25)
    pos = fine.world_positions()
    np.testing.assert_allclose(pos[::2], clip.world_positions(), atol=1e-9)  # the original times
    # Between 170 and -170 degrees the rotation passes 180, not 0: the arm points along -X
    # from the root, which has moved linearly to x=1.
    np.testing.assert_allclose(pos[1, 1], [-9, 0, 0], atol=1e-9)
    assert pos[1, 0, 0] == pytest.approx(1.0)  # positions interpolate linearly


def test_resample_to_the_same_rate_changes_nothing():
    clip = bvhrender.loads(SPIN)
    np.testing.assert_array_equal(clip.resample(2.0).frames, clip.frames)
    # the rate a frame time written to 6 digits stands for: 0.0333333 s is 30 fps, all 201 frames kept
    thirty = bvhrender.loads(SPIN.replace("Frame Time: 0.5", "Frame Time: 0.0333333"))
    many = thirty._derive(np.repeat(thirty.frames[:1], 201, axis=0), thirty.frame_time)
    assert len(many.resample(30)) == 201 and np.array_equal(many.resample(30).frames, many.frames)


def test_resample_matches_its_definition_on_a_real_capture():
    """Positions linear, three-axis rotations slerped: every joint of an upsampled walk lies
    between its poses at the neighbouring frames, and lands on them at the original times."""
    clip = bvhrender.load(WALK)
    fine = clip.resample(clip.fps * 3)
    assert len(fine) == 3 * (len(clip) - 1) + 1
    np.testing.assert_allclose(fine.world_positions()[::3], clip.world_positions(), atol=1e-6 * 200)
    mid = fine.world_positions(slice(1, None, 3))[:5]
    before, after = clip.world_positions(slice(0, 5)), clip.world_positions(slice(1, 6))
    step = np.linalg.norm(after - before, axis=2)
    assert (np.linalg.norm(mid - before, axis=2) <= step + 1e-6).all()


@pytest.mark.parametrize("fps, frames", [(24, 48), (30, 60), (60, 120), (10, 20), (23, 46)])
def test_a_resampled_range_lasts_as_long_as_the_range(fps, frames):
    """Two seconds of the 24 fps walk are as many frames as two seconds at the output rate; the
    last ones blend towards the frame just after the range, which the file has. Its frame time,
    0.0416667, puts that frame a hair after 3 s at 30 fps: still not in the range."""
    clip = bvhrender.load(WALK)
    scene = bvhrender.prepare(clip, bvhrender.RenderOptions(start="1s", end="3s", fps=fps, width=64, height=48))
    assert scene.length == frames
    before, weight = scene.timelines[0].sources(np.arange(frames))
    assert before.min() == 24 and before.max() + (weight[-1] > 0) <= 72 and (weight <= 1).all()


def test_a_resampled_range_at_the_captures_end_stops_at_its_last_frame():
    clip = bvhrender.load(WALK)  # 101 frames at 24 fps: from 1 s to the last, at 4.1667 s, 96 frames of 30 fps
    scene = bvhrender.prepare(clip, bvhrender.RenderOptions(start="1s", fps=30, width=64, height=48))
    before, weight = scene.timelines[0].sources(np.arange(scene.length))
    assert scene.length == 96 and before[-1] + weight[-1] == pytest.approx(100, abs=1e-3)


@pytest.mark.parametrize("fps", [0, -1, float("inf"), float("nan"), "30", 1e9])
def test_resample_refuses_rates_that_cannot_be_held(fps):
    with pytest.raises(OptionError) as info:
        bvhrender.loads(SPIN).resample(fps)
    assert info.value.field == "fps"


def test_resample_refuses_an_absurd_count_up_front():
    """1e9 fps over a capture would be billions of frames: refused before anything is allocated."""
    with pytest.raises(OptionError, match="fps"):
        bvhrender.load(WALK).resample(1000.0 * 1000)


def test_bounds_and_up_axis():
    clip = bvhrender.loads(SPIN)
    lo, hi = clip.bounds()
    pos = clip.world_positions()
    np.testing.assert_allclose(lo, pos.min(axis=(0, 1)))
    np.testing.assert_allclose(hi, pos.max(axis=(0, 1)))
    assert clip.up_axis() == "y"  # the arm swings about Z in the X-Y plane: X is longest, then Y


@pytest.mark.parametrize("path", shared_params())
def test_up_axis_of_real_captures(path):
    # SOURCES.md: the MakeHuman rigs and video2bvh are Z-up, every other file Y-up.
    z_up = path.name.startswith(("makehuman_", "video2bvh_"))
    assert bvhrender.load(path).up_axis() == ("z" if z_up else "y")


def test_a_skeleton_without_channels_is_one_pose_however_many_frames():
    text = ("HIERARCHY\nROOT a\n{\n OFFSET 1 2 3\n CHANNELS 0\n End Site\n {\n  OFFSET 0 5 0\n }\n}\n"
            "MOTION\nFrames: 2000000000\nFrame Time: 0.04\n")
    clip = bvhrender.loads(text)
    assert len(clip) == 2_000_000_000
    np.testing.assert_allclose(clip.bounds(), [[1, 2, 3], [1, 7, 3]])  # at once, not frame by frame
    assert clip.up_axis() == "y"


@pytest.mark.parametrize("call", [
    lambda: bvhrender.load(WALK, positions="xx"),
    lambda: bvhrender.load(WALK, postions="add"),
    lambda: bvhrender.load(WALK.read_bytes()),
    lambda: bvhrender.loads(SPIN)[3],
    lambda: bvhrender.loads(SPIN)[::-1],
    lambda: bvhrender.loads(12),
])
def test_api_misuse_is_a_bvhrender_error(call):
    """The README's promise: every error the library raises on purpose is a BVHRenderError."""
    with pytest.raises(BVHRenderError) as info:
        call()
    assert "\n" not in str(info.value)


def test_load_of_bytes_says_to_use_loads():
    with pytest.raises(OptionError, match="loads"):
        bvhrender.load(SPIN.encode())
    assert len(bvhrender.loads(SPIN.encode())) == 3


def test_frames_asked_for_outside_the_clip_are_an_option_error():
    clip = bvhrender.loads(SPIN)
    assert clip.world_positions([0, -1]).shape[0] == 2 and clip.world_positions([]).shape[0] == 0
    for frames, fragment in (([500], "frame 500 is outside the clip's 3 frames"), ([-4], "frame -4"),
                             (2, "not int"), ([0.5], "frame indices")):
        with pytest.raises(OptionError, match=fragment):
            clip.world_positions(frames)
