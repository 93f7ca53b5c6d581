"""Foot contacts and skating on real captures: planted feet found, none mid-swing, and a foot made
to slide measured as sliding."""

from __future__ import annotations

import json

import numpy as np
import pytest

import bvhrender
from bvhrender import contacts

from conftest import CHAIN, SHARED_BVH, WALK, ZOMBIE

# Real walks of the corpus and a few frames of each: (foot, frame, planted?). Mid-stance frames
# are planted; mid-swing ones (the foot highest between two contacts) are not.
WALKS = {
    "bvhtoolbox_walk01_sci_e007": [(0, 30, True), (0, 18, False), (1, 45, True), (1, 30, False), (0, 56, True)],
    "pymo_emotional_walk_120fps_xyz": [(0, 140, True), (0, 70, False), (1, 200, True), (1, 160, False)],
    "cmu_mb_12_03_motionbuilder": [(0, 90, True), (0, 170, False), (1, 160, True), (1, 250, False)],
    "cmu_3dsmax_131_01_scaled_meters": [(0, 60, True), (0, 110, False), (1, 260, True), (1, 180, False)],
}


def _walk(name: str) -> bvhrender.Clip:
    path = SHARED_BVH / f"{name}.bvh"
    if not path.exists():
        pytest.skip(f"no real-world corpus at {SHARED_BVH}")
    return bvhrender.load(path)


def test_a_walk_whose_feet_drift_up_still_finds_every_later_step():
    """The fixture walk, its positions lifted by 4 cm over the take (as drifting mocap does):
    each foot's steps are the same as without the drift, where a rest height from the whole
    clip lost the later ones to it."""
    clip = bvhrender.load(WALK)
    pos, up = clip.world_positions(), clip.up_vector()
    drift = np.linspace(0.0, 4.0, len(pos))[:, None, None] * up  # centimetres, as the file's units
    names, parents, h = clip.names, clip.parents, clip.figure_height()
    still, drifting = (contacts.of_positions(p, names, parents, up, clip.fps, h) for p in (pos, pos + drift))
    later = slice(len(pos) // 2, None)
    assert still.contact[later].sum() > 20
    assert (drifting.contact[later] == still.contact[later]).mean() > 0.95


@pytest.mark.parametrize("name", sorted(WALKS))
def test_planted_feet_are_found_on_real_walks_and_none_mid_swing(name):
    clip = _walk(name)
    found = contacts.of_clip(clip)
    assert [f.side for f in found.feet] == [1, -1]
    for foot, frame, planted in WALKS[name]:
        assert found.planted[frame, foot] == planted, (foot, frame)
    # Independently of the pins: wherever the ankle is clearly up (a tenth of the figure's height
    # over its resting height) the foot is not in contact; wherever it rests on the floor and
    # barely moves, it is planted.
    h = clip.figure_height()
    up = found.height > 0.1 * h
    resting = (found.height < 0.005 * h) & (found.speed < 0.03 * h)
    assert up.any() and resting.any()
    assert not found.contact[up].any()
    assert found.planted[resting].all()
    # a walk: each foot is planted for a good part of it, in several separate steps
    assert 0.25 < found.planted.mean() < 0.75
    assert all(len(found.intervals(k, found.planted)) >= 2 for k in range(2))


def _slid(clip: bvhrender.Clip, per_frame: float) -> np.ndarray:
    """The clip's positions with each foot pushed ``per_frame`` file units sideways on every
    frame it is in contact: the feet skate as generated motion's do."""
    pos = clip.world_positions()
    found = contacts.of_clip(clip)
    for k, foot in enumerate(found.feet):
        pos[:, list(foot.points), 0] += (np.cumsum(found.contact[:, k]) * per_frame)[:, None]
    return pos


@pytest.mark.parametrize("name", ["bvhtoolbox_walk01_sci_e007", "pymo_emotional_walk_120fps_xyz",
                                  "cmu_mb_12_03_motionbuilder"])
def test_feet_made_to_slide_5cm_a_frame_skate_at_least_ten_times_more(name):
    clip = _walk(name)
    up = clip.up_vector()
    limits = contacts.thresholds(clip.figure_height())
    five_cm = limits.contact  # the contact height is 5 cm in these files' units
    assert limits.units is not None or name.startswith("cmu_mb")
    if limits.units is None:  # unknown units: 5 cm of a 1.7 m figure
        five_cm = 0.05 / 1.7 * clip.figure_height()
    args = (clip.names, clip.parents, up, clip.fps, clip.figure_height())
    before = contacts.of_positions(clip.world_positions(), *args).summary()
    after = contacts.of_positions(_slid(clip, five_cm), *args).summary()
    assert after["skate_speed"] >= 10 * before["skate_speed"] > 0
    assert after["skating_share"] > 0.95 > 0.2 > before["skating_share"]
    assert after["skate_speed_heights"] == pytest.approx(after["skate_speed"] / clip.figure_height())


def test_a_faster_capture_with_marker_jitter_skates_as_the_same_walk_does():
    """The fixture walk (24 fps) at 120 fps, with ±3 mm of jitter on every point: speeds are
    taken over 1/20 s, the span the threshold is stated at, so a planted foot's jitter does not
    read as a slide (between neighbouring frames it more than doubled the skate speed)."""
    clip = bvhrender.load(WALK)
    pos, h = clip.world_positions(), clip.figure_height()
    t, fine = np.arange(len(pos)), np.linspace(0, len(pos) - 1, (len(pos) - 1) * 5 + 1)
    faster = np.stack([np.interp(fine, t, pos[:, j, a]) for j in range(pos.shape[1]) for a in range(3)], axis=1)
    jitter = np.random.default_rng(0).uniform(-0.3, 0.3, (len(fine), pos.shape[1], 3))  # the file is in cm
    faster = faster.reshape(len(fine), -1, 3) + jitter
    args = (clip.names, clip.parents, clip.up_vector())
    slow = contacts.of_positions(pos, *args, clip.fps, h).summary()
    fast = contacts.of_positions(faster, *args, clip.fps * 5, h).summary()
    assert fast["skate_speed_heights"] < 1.5 * slow["skate_speed_heights"]
    assert fast["skating_share"] < 0.045 and abs(fast["contact_frames"] / 5 - slow["contact_frames"]) < 10


def test_thresholds_are_5cm_in_known_units_else_a_share_of_the_height():
    assert contacts.thresholds(1.7).contact == pytest.approx(0.05)
    assert contacts.thresholds(170.0).contact == pytest.approx(5.0)
    assert contacts.thresholds(1700.0).skate == pytest.approx(500.0)
    unknown = contacts.thresholds(20.0)
    assert unknown.units is None and unknown.contact == pytest.approx(contacts.CONTACT_H * 20)


def test_feet_without_foot_names_are_the_lowest_leaves_of_each_side():
    names = ["Hips", "LeftHip", "LeftKnee", "LeftEnd", "RightHip", "RightKnee", "RightEnd"]
    parents = np.array([-1, 0, 1, 2, 0, 4, 5])
    pose = np.array([[0, 1, 0], [0.1, 1, 0], [0.1, 0.5, 0], [0.1, 0, 0], [-0.1, 1, 0], [-0.1, 0.5, 0], [-0.1, 0, 0]])
    feet = contacts.find_feet(names, parents, pose[None], np.array([0.0, 1.0, 0.0]))
    assert [f.points for f in feet] == [(2, 3), (5, 6)]
    assert contacts.find_feet(names[:4], parents[:4], pose[None, :4], np.array([0.0, 1.0, 0.0])) == ()


def test_intervals_are_half_open():
    assert contacts.intervals(np.array([1, 1, 0, 1, 0, 0, 1], bool)).tolist() == [[0, 2], [3, 4], [6, 7]]
    assert contacts.intervals(np.zeros(3, bool)).shape == (0, 2)


def test_info_contacts_prints_the_measures(cli):
    text = cli("info", "--contacts", WALK)
    assert text.exit_code == 0, text.output
    assert "LeftFoot:" in text.stdout and "RightFoot:" in text.stdout and "figure heights/s" in text.stdout
    doc = json.loads(cli("info", "--contacts", "--json", ZOMBIE).stdout)["contacts"]
    assert [f["foot"] for f in doc["feet"]] == ["Foot_L", "Foot_R"]
    assert doc["threshold_units"].startswith("file units")  # decimetre-ish: units unknown
    assert all(isinstance(a, int) for f in doc["feet"] for span in f["contacts"] for a in span)
    chain = json.loads(cli("info", "--contacts", "--json", CHAIN).stdout)["contacts"]
    assert chain["feet"] == [] and chain["contact_frames"] == 0
    assert "no feet found" in cli("info", "--contacts", CHAIN).stdout
