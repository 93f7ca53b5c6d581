"""Figures: sides from joint names, which instances a style draws, radii from the figure's size."""

import numpy as np
import pytest

from bvhrender import figure, load
from bvhrender.figure import CENTRE, LEFT, RIGHT

from conftest import FIXTURES, shared_params


@pytest.mark.parametrize("name, side", [
    ("LeftArm", LEFT), ("RightHand", RIGHT), ("mixamorig:LeftForeArm", LEFT), ("L_Hip", LEFT),
    ("hip_R", RIGHT), ("thigh.L", LEFT), ("upperarm.r", RIGHT), ("lShldr", LEFT), ("rThigh", RIGHT),
    ("LHipJoint", LEFT), ("RKnee", RIGHT), ("Character1_LeftUpLeg", LEFT), ("finger1-2.R", RIGHT),
    ("Root", CENTRE), ("LowerBack", CENTRE), ("lowerback", CENTRE), ("Hips", CENTRE), ("Ribs", CENTRE),
    ("Spine1", CENTRE), ("joint_Root", CENTRE), ("Head_end", CENTRE), ("rotator", CENTRE),
])
def test_side_of(name, side):
    assert figure.side_of(name) == side


# Names as the corpus's exporters write them (Bandai, Daz/Poser, MakeHuman old and new rigs,
# Mixamo via bvh-python, CMU MotionBuilder and Biovision, PyMO, Axis Neuron).
REAL_RIG_SIDES = [
    ("Shoulder_L", LEFT), ("UpperLeg_R", RIGHT), ("Toes_L_end", LEFT), ("joint_Root", CENTRE),
    ("lShldr", LEFT), ("rButtock", RIGHT), ("leftEye", LEFT), ("rightEye", RIGHT), ("abdomen", CENTRE),
    ("thigh.L", LEFT), ("f_pinky.03.R", RIGHT), ("lip_lower_mid", CENTRE), ("head_jaw", CENTRE),
    ("upperleg01.R", RIGHT), ("toe1-1.L", LEFT), ("oris06.L", LEFT), ("special04", CENTRE),
    ("__Eye_L", LEFT), ("__Thumb1_R", RIGHT), ("UpArm_L", LEFT), ("Root", CENTRE),
    ("Beta:LeftHandThumb1", LEFT), ("Beta:RightToeBase", RIGHT), ("Beta:Hips", CENTRE),
    ("LHipJoint", LEFT), ("RThumb", RIGHT), ("LowerBack", CENTRE), ("Neck1", CENTRE),
    ("CS_BVH", CENTRE), ("RightCollar", RIGHT), ("LeftHand_End", LEFT), ("RightInHandPinky", RIGHT),
    ("Bip01 L Thigh", LEFT), ("Bip01 R Finger0", RIGHT), ("Bip01 Spine1", CENTRE),  # 3ds Max Biped
]


@pytest.mark.parametrize("name, side", REAL_RIG_SIDES)
def test_side_of_real_rig_names(name, side):
    assert figure.side_of(name) == side


def test_sides_inherit_from_the_parent():
    names = ["Hips", "lHand", "Thumb1", "Thumb1_end", "Neck"]
    parents = np.array([-1, 0, 1, 2, 0])
    assert figure.sides(names, parents).tolist() == [CENTRE, LEFT, LEFT, LEFT, CENTRE]


def _chain():
    # root, a zero-length child, a real bone, an End Site
    parents = np.array([-1, 0, 1, 2])
    ends = np.array([False, False, False, True])
    rest = np.array([[0, 0, 0], [0, 0, 0], [0, 50, 0], [0, 100, 0.0]])
    return parents, ends, np.zeros(4, np.int64), rest


def test_bones_skip_zero_length_and_put_balls_on_joints_only():
    fig = figure.build_figure(*_chain(), "bones", 100.0, (1, 1, 1))
    bones = [(a, b) for a, b in zip(fig.a, fig.b) if a != b]
    balls = [a for a, b in zip(fig.a, fig.b) if a == b]
    assert sorted(bones) == [(1, 2), (2, 3)]
    assert sorted(balls) == [0, 2]  # none on the End Site, one where root and child coincide


def test_points_are_every_point_and_sticks_have_no_balls():
    pts = figure.build_figure(*_chain(), "points", 100.0, (1, 1, 1))
    assert (pts.a == pts.b).all() and sorted(pts.a) == [0, 2, 3]
    sticks = figure.build_figure(*_chain(), "sticks", 100.0, (1, 1, 1))
    assert (sticks.a != sticks.b).all()


def test_radii_follow_the_figure_size():
    parents, ends, side, rest = _chain()
    small = figure.build_figure(parents, ends, side, rest, "bones", 100.0, (1, 1, 1))
    big = figure.build_figure(parents, ends, side, rest * 1000, "bones", 100000.0, (1, 1, 1))
    np.testing.assert_allclose(big.static[:, 3], small.static[:, 3] * 1000, rtol=1e-5)


def test_instances_and_back_to_front():
    fig = figure.build_figure(*_chain(), "bones", 100.0, (1, 1, 1))
    pos = np.array([[[0, 0, 0], [0, 0, 0], [0, 50, 0], [0, 100, 0.0]]])
    rows = figure.back_to_front(figure.instances(fig, pos), np.array([0, 500.0, 0]))
    mid = 0.5 * (rows[0, :, 0:3] + rows[0, :, 4:7])
    dist = np.linalg.norm(mid - [0, 500, 0], axis=1)
    assert (np.diff(dist) <= 1e-6).all()


def test_floor_and_grid():
    assert figure.ground_height(3.0, 1.0) == 2.0
    assert figure.grid_spacing(180.0) == 50.0
    assert figure.grid_spacing(1.8) == pytest.approx(0.5)


def _face():
    """A head (1) on a neck (0) with eight face points a few mm apart and two coincident
    helpers, one per side, as MakeHuman rigs have (``__Eye_L``/``__Eye_R``)."""
    face = [[x, 170.0, 10] for x in np.linspace(-3, 3, 8)]
    rest = np.array([[0, 150.0, 0], [0, 165, 0]] + face + [[0, 180, 0], [0, 180, 0]])
    parents = np.array([-1, 0] + [1] * 10)
    side = np.array([CENTRE, CENTRE] + [CENTRE] * 8 + [LEFT, RIGHT])
    return parents, np.zeros(12, bool), side, rest


@pytest.mark.parametrize("style", ["bones", "points", "points+sticks"])
def test_crowded_face_points_get_small_balls_that_do_not_overlap(style):
    parents, ends, side, rest = _face()
    fig = figure.build_figure(parents, ends, side, rest, style, 200.0, (1, 1, 1))
    balls = {int(a): r for a, b, r in zip(fig.a, fig.b, fig.static[:, 3]) if a == b}
    gap = 6 / 7
    for j in range(2, 10):
        assert balls[j] <= gap / 2 + 1e-6  # not the figure-sized 3-4 unit ball
    assert balls[0] == pytest.approx(figure.RADII[style][0] * 200.0)  # uncrowded: full size


def test_coincident_helpers_draw_once_and_neutral():
    parents, ends, side, rest = _face()
    fig = figure.build_figure(parents, ends, side, rest, "bones", 200.0, (1, 1, 1))
    at_helper = [k for k, (a, b) in enumerate(zip(fig.a, fig.b)) if b in (10, 11)]
    assert len(at_helper) == 2  # one bone from the head, one ball: not two of each
    centre = figure.tints((1, 1, 1))[CENTRE]
    for k in at_helper:
        np.testing.assert_allclose(fig.static[k, 8:11], centre, rtol=1e-6)


def test_fanned_sibling_bones_are_no_fatter_than_their_spacing():
    parents, ends, side, rest = _face()
    fig = figure.build_figure(parents, ends, side, rest, "bones", 200.0, (1, 1, 1))
    face_bones = [r for a, b, r in zip(fig.a, fig.b, fig.static[:, 3]) if a != b and 2 <= b < 10]
    assert len(face_bones) == 8 and max(face_bones) <= 0.5 * 6 / 7 + 1e-6


def _tied_overlaps(fig, parents, pos):
    """Pairs of balls on tied points (parent and child, or siblings) that overlap."""
    balls = {int(a): float(r) for a, b, r in zip(fig.a, fig.b, fig.static[:, 3]) if a == b}
    bad = []
    for i in balls:
        for j in balls:
            tied = parents[j] == i or (i < j and parents[i] == parents[j] >= 0)
            if tied and np.linalg.norm(pos[i] - pos[j]) < balls[i] + balls[j] - 1e-6:
                bad.append((i, j))
    return bad


@pytest.mark.parametrize("path", [FIXTURES / "makehuman_zombie_walk_75j.bvh", *shared_params()])
def test_real_rigs_balls_never_overlap(path):
    clip = load(path)
    pos = clip.world_positions(slice(0, 1))[0]
    size = figure.figure_size(np.ptp(pos, axis=0))
    side = figure.sides(clip.names, clip.parents)
    for style in ("bones", "points"):
        fig = figure.build_figure(clip.parents, clip.is_end_site, side, pos, style, size, (1, 1, 1))
        assert not _tied_overlaps(fig, clip.parents, pos), (path.name, style)


def test_crowding_memory_stays_linear_in_a_sibling_group():
    """A root with 5,000 children (a point cloud written as a rig): the pairwise distances are
    taken in blocks, so the peak stays near the group's size, not its square."""
    import tracemalloc

    n = 5_001
    parents = np.zeros(n, np.int64)
    parents[0] = -1
    rest = np.random.default_rng(0).normal(size=(n, 3))
    tracemalloc.start()
    try:
        same, near, sib = figure.crowding(parents, rest, 1.0)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 100e6, f"{peak / 1e6:.0f} MB"  # the whole matrix at once: 600 MB
    # the answers are those of the whole distance matrix, for a sample of points
    k = np.arange(1, n, 499)
    d = np.linalg.norm(rest[k][:, None] - rest[None], axis=2)
    d[np.arange(len(k)), k] = np.inf
    np.testing.assert_allclose(near[k], d.min(axis=1))
    np.testing.assert_allclose(sib[k], d[:, 1:].min(axis=1))
    assert (same == np.arange(n)).all()
