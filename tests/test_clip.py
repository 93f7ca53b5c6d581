"""Clip slicing, time selection and resampling."""

import numpy as np
import pytest

import bvhrender
from bvhrender.errors import RenderError
from conftest import shared_params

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
    with pytest.raises(RenderError, match="past the end"):
        bvhrender.loads(SPIN).select(start)


def test_bad_time_spec():
    with pytest.raises(RenderError, match="neither a frame number nor seconds"):
        bvhrender.loads(SPIN).select("soon")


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


def test_bounds_and_up_axis():
    clip = bvhrender.loads(SPIN)
    lo, hi = clip.bounds()
    pos = clip.world_positions()
    np.testing.assert_allclose(lo, pos.min(axis=(0, 1)))
    np.testing.assert_allclose(hi, pos.max(axis=(0, 1)))
    assert clip.up_axis() in ("y", "z")


@pytest.mark.parametrize("path", shared_params())
def test_up_axis_of_real_captures(path):
    # SOURCES.md: the MakeHuman rigs and video2bvh are Z-up, every other file Y-up.
    z_up = path.name.startswith(("makehuman_", "video2bvh_"))
    assert bvhrender.load(path).up_axis() == ("z" if z_up else "y")


def test_a_skeleton_without_channels_is_one_pose_however_many_frames():
    text = "HIERARCHY\nROOT a\n{\n OFFSET 1 2 3\n CHANNELS 0\n End Site\n {\n  OFFSET 0 5 0\n }\n}\nMOTION\nFrames: 2000000000\nFrame Time: 0.04\n"
    clip = bvhrender.loads(text)
    assert len(clip) == 2_000_000_000
    np.testing.assert_allclose(clip.bounds(), [[1, 2, 3], [1, 7, 3]])  # at once, not frame by frame
    assert clip.up_axis() == "y"
