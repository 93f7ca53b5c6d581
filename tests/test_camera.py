"""Camera framing: everything inside the picture, tightly, in any units; follow glides without lag."""

import dataclasses

import numpy as np
import pytest

from bvhrender import camera


def _pixels(cam, points, w=160, h=120):
    return cam.project(points, w, h)


@pytest.mark.parametrize("view", [None, "front", "side", "top"])
@pytest.mark.parametrize("up", ["y", "z"])
def test_fit_keeps_every_point_inside_and_uses_the_frame(view, up):
    rng = np.random.default_rng(1)
    pts = rng.normal(size=(400, 3)) * [30, 90, 200] + [5, 80, -40]
    rig = camera.make_rig("fit", pts, up, 4 / 3, view=view)
    px = _pixels(rig.base, pts)
    assert (px[:, 2] > rig.base.near).all()
    assert (px[:, 0] >= 0).all() and (px[:, 0] <= 160).all()
    assert (px[:, 1] >= 0).all() and (px[:, 1] <= 120).all()
    # tight: the subject spans most of the frame in at least one direction
    span = np.ptp(px[:, :2], axis=0) / [160, 120]
    assert span.max() > 0.8


def test_units_never_matter():
    pts = np.random.default_rng(2).normal(size=(50, 3)) * [20, 80, 20]
    a = camera.make_rig("fit", pts, "y", 1.5).base
    b = camera.make_rig("fit", pts * 1000, "y", 1.5).base
    np.testing.assert_allclose(_pixels(a, pts)[:, :2], _pixels(b, pts * 1000)[:, :2], atol=1e-6)


def test_projection_puts_up_at_the_top_of_the_picture():
    pts = np.array([[0, 0, 0], [0, 100, 0.0]])
    cam = camera.make_rig("fit", pts, "y", 1.0, view="front").base
    foot, head = _pixels(cam, pts)
    assert head[1] < foot[1]


def test_fixed_distance_is_honoured_and_top_view_is_defined():
    pts = np.array([[0, 0, 0], [10, 10, 10.0]])
    cam = camera.make_rig("fixed", pts, "z", 1.0, distance=123.0, azimuth=10, elevation=90).base
    assert np.linalg.norm(cam.eye - cam.target) == pytest.approx(123.0)
    assert np.isfinite(cam.view()).all()


def test_facing_from_left_and_right_joints():
    left, right = np.array([[10.0, 90, 0]]), np.array([[-10.0, 90, 0]])
    np.testing.assert_allclose(camera.facing(left, right, "y"), [0, 0, 1], atol=1e-12)
    assert camera.facing(left[:0], right, "y") is None


def test_follow_track_has_no_lag_and_smooths_sway():
    t = np.arange(300.0)
    root = np.stack([t, 90 + 3 * np.sin(t), 5 * np.sin(t * 0.9)], axis=1)
    track = camera.smooth_track(root, "y", 60)
    assert np.abs(track[:, 1]).max() == 0  # the camera keeps its height
    mid = slice(60, 240)
    np.testing.assert_allclose(track[mid, 0], t[mid], atol=1e-9)  # a straight walk: no lag
    np.testing.assert_allclose(track[:, 0], t, atol=1.5)  # not at the ends either
    assert np.abs(track[mid, 2]).max() < 0.5  # the sway is averaged out


@pytest.mark.parametrize("up", ["y", "z"])
def test_top_view_lays_a_long_path_along_the_wide_side(up):
    # a figure walking forward along the ground's first axis: seen from above with no turn, its
    # facing direction would point up the picture, along the short side
    walk = np.zeros((200, 3))
    walk[:, 0] = np.linspace(0, 500, 200)
    walk[:, 2 if up == "y" else 1] = np.sin(np.linspace(0, 20, 200)) * 10
    rig = camera.make_rig("fit", walk, up, 16 / 9, view="top", front=np.array([1.0, 0.0, 0.0]))
    span = np.ptp(_pixels(rig.base, walk, 320, 180)[:, :2], axis=0)
    assert span[0] > 0.8 * 320 > span[1]


def test_projection_puts_the_pictures_top_in_row_0():
    rig = camera.make_rig("fit", np.array([[0.0, 0, 0], [0, 2, 0]]), "y", 4 / 3)
    cam = rig.base
    assert cam.projection()[1, 1] < 0  # y flipped: world up is screen up, row 0 at the top
    above, below = cam.project(np.array([cam.target + [0, 1, 0], cam.target - [0, 1, 0]]), 160, 120)
    assert above[1] < 60 < below[1]
    shifted = cam.shifted(np.array([1.0, 0, 0]))  # a follow camera moves eye and target together
    np.testing.assert_allclose(shifted.project(cam.target + [1.0, 0, 0], 160, 120), cam.project(cam.target, 160, 120))


def test_a_shifted_camera_keeps_its_base_and_all_but_where_it_is():
    """``shifted`` keeps rotation and projection bit for bit and the camera it came from as its
    ``base``, however often it is shifted; a camera made any other way is its own base."""
    cam = camera.make_rig("fit", np.array([[0.0, 0, 0], [0, 2, 0]]), "y", 4 / 3).base
    once = cam.shifted(np.array([1.0, 0, 0]))
    twice = once.shifted(np.array([0, 0, 2.0]))
    assert cam.base is cam and once.base is cam and twice.base is cam
    np.testing.assert_array_equal(twice.view()[:3, :3], cam.view()[:3, :3])
    np.testing.assert_array_equal(twice.projection(), cam.projection())
    np.testing.assert_allclose(twice.eye - cam.eye, [1.0, 0, 2.0])
    remade = dataclasses.replace(twice, fov_y=30.0)
    assert remade.base is remade


def test_follow_track_keeps_a_fast_root_within_reach_and_glides():
    fps, reach = 60, 0.5  # in figure sizes
    t = np.arange(900) / fps
    # a figure 1 size across walking at 1 size/s, then at 30 (a take stretched across a room),
    # surging with each step and swaying: a 1 s window strays far from such a path
    speed = 1 + 29 * np.clip(t - 6, 0, 1)
    x = np.cumsum(speed * (1 + 0.5 * np.sin(4 * np.pi * t))) / fps
    root = np.stack([x, 0.9 + 0.03 * np.sin(4 * np.pi * t), 0.05 * np.sin(2 * np.pi * t)], axis=1)
    ground = root * [1, 0, 1]
    smooth = camera.smooth_track(root, "y", fps)
    assert np.linalg.norm(smooth - ground, axis=1).max() > 2 * reach
    track = camera.follow_track(root, "y", fps, reach)
    assert np.abs(track[:, 1]).max() == 0
    assert np.linalg.norm(track - ground, axis=1).max() <= reach
    np.testing.assert_array_equal(track[: 4 * fps], smooth[: 4 * fps])  # slow: the 1 s glide, exactly
    # no jolts of its own: its velocity changes from frame to frame by no more than the root's
    # (moving from one window to another included: a switch would jump by the windows' difference)
    jolt = lambda path: np.linalg.norm(np.diff(path, 2, axis=0), axis=1).max()  # noqa: E731
    assert jolt(track) < jolt(ground)
