"""Scene data: sides from joint names, which instances a style draws, radii from the figure's size."""

import numpy as np
import pytest

from bvhrender import scene
from bvhrender.scene import CENTRE, LEFT, RIGHT


@pytest.mark.parametrize("name, side", [
    ("LeftArm", LEFT), ("RightHand", RIGHT), ("mixamorig:LeftForeArm", LEFT), ("L_Hip", LEFT),
    ("hip_R", RIGHT), ("thigh.L", LEFT), ("upperarm.r", RIGHT), ("lShldr", LEFT), ("rThigh", RIGHT),
    ("LHipJoint", LEFT), ("RKnee", RIGHT), ("Character1_LeftUpLeg", LEFT), ("finger1-2.R", RIGHT),
    ("Root", CENTRE), ("LowerBack", CENTRE), ("lowerback", CENTRE), ("Hips", CENTRE), ("Ribs", CENTRE),
    ("Spine1", CENTRE), ("joint_Root", CENTRE), ("Head_end", CENTRE), ("rotator", CENTRE),
])
def test_side_of(name, side):
    assert scene.side_of(name) == side


def test_sides_inherit_from_the_parent():
    names = ["Hips", "lHand", "Thumb1", "Thumb1_end", "Neck"]
    parents = np.array([-1, 0, 1, 2, 0])
    assert scene.sides(names, parents).tolist() == [CENTRE, LEFT, LEFT, LEFT, CENTRE]


def _chain():
    # root, a zero-length child, a real bone, an End Site
    parents = np.array([-1, 0, 1, 2])
    ends = np.array([False, False, False, True])
    rest = np.array([[0, 0, 0], [0, 0, 0], [0, 50, 0], [0, 100, 0.0]])
    return parents, ends, np.zeros(4, np.int64), rest


def test_bones_skip_zero_length_and_put_balls_on_joints_only():
    fig = scene.build_figure(*_chain(), "bones", 100.0, (1, 1, 1))
    bones = [(a, b) for a, b in zip(fig.a, fig.b) if a != b]
    balls = [a for a, b in zip(fig.a, fig.b) if a == b]
    assert sorted(bones) == [(1, 2), (2, 3)]
    assert sorted(balls) == [0, 1, 2]  # no ball on the End Site


def test_points_are_every_point_and_sticks_have_no_balls():
    pts = scene.build_figure(*_chain(), "points", 100.0, (1, 1, 1))
    assert (pts.a == pts.b).all() and sorted(pts.a) == [0, 1, 2, 3]
    sticks = scene.build_figure(*_chain(), "sticks", 100.0, (1, 1, 1))
    assert (sticks.a != sticks.b).all()


def test_radii_follow_the_figure_size():
    parents, ends, side, rest = _chain()
    small = scene.build_figure(parents, ends, side, rest, "bones", 100.0, (1, 1, 1))
    big = scene.build_figure(parents, ends, side, rest * 1000, "bones", 100000.0, (1, 1, 1))
    np.testing.assert_allclose(big.static[:, 3], small.static[:, 3] * 1000, rtol=1e-5)


def test_instances_and_back_to_front():
    fig = scene.build_figure(*_chain(), "bones", 100.0, (1, 1, 1))
    pos = np.array([[[0, 0, 0], [0, 0, 0], [0, 50, 0], [0, 100, 0.0]]])
    rows = scene.back_to_front(scene.instances(fig, pos), np.array([0, 500.0, 0]))
    mid = 0.5 * (rows[0, :, 0:3] + rows[0, :, 4:7])
    dist = np.linalg.norm(mid - [0, 500, 0], axis=1)
    assert (np.diff(dist) <= 1e-6).all()


def test_floor_and_grid():
    assert scene.ground_height(3.0, 1.0) == 2.0
    assert scene.grid_spacing(180.0) == 50.0
    assert scene.grid_spacing(1.8) == pytest.approx(0.5)
