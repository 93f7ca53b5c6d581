"""Overlays drawn over the figure: contacts, trails, highlights, targets; their options and errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

import bvhrender
from bvhrender import batch, contacts, figure, overlays
from bvhrender.errors import OptionError
from bvhrender.options import RenderOptions, parse_color

from conftest import WALK, assert_one_line_error, run_bvhrender, shared_params

SMALL = RenderOptions(width=96, height=72)


def test_batch_report_has_the_skate_measures_with_contacts(tmp_path):
    src = tmp_path / "in"
    src.mkdir()
    (src / "walk.bvh").write_bytes(WALK.read_bytes())
    for on in (True, False):
        report = tmp_path / f"report{on}.json"
        batch.run(src, tmp_path / f"out{on}", SMALL.replace(contacts=on, end=10), report=report, jobs=1)
        record = json.loads(report.read_text())["files"][0]
        assert record["status"] == "rendered"
        if on:
            assert [f["foot"] for f in record["contacts"]["feet"]] == ["LeftFoot", "RightFoot"]
            assert all(b <= 10 for f in record["contacts"]["feet"] for _, b in f["contacts"])  # the rendered span
        else:
            assert "contacts" not in record


def slid(clip: bvhrender.Clip, per_frame: float) -> bvhrender.Clip:
    """``clip`` with its root pushed ``per_frame`` file units along X every frame: planted feet skate."""
    frames = clip.frames.copy()
    frames[:, clip.skeleton.channels[0].index("Xposition")] += per_frame * np.arange(len(frames))
    return bvhrender.Clip(clip.skeleton, frames, clip.frame_time, source=clip.source)


def hue_pixels(image: np.ndarray) -> dict[str, int]:
    """How many pixels are planted green and how many skating red (by channel ratios, whatever
    the shading)."""
    r, g, b = (image[:, :, c].astype(float) + 1 for c in range(3))
    return {"green": int(((g > 2 * r) & (g > 1.5 * b) & (g > 60)).sum()),
            "red": int(((r > 2.4 * g) & (r > 2.4 * b) & (r > 60)).sum())}


def test_contacts_colour_planted_feet_green_and_sliding_ones_red(walk):
    # frame 30: the left foot planted, the right one mid-swing (see test_contacts)
    plain, planted, moved = (next(bvhrender.frames(c, indices=[30], width=320, height=240, camera="follow",
                                                   contacts=on))
                             for c, on in ((walk, False), (walk, True), (slid(walk, 5.0), True)))
    assert hue_pixels(plain) == {"green": 0, "red": 0}
    assert hue_pixels(planted)["green"] > 40 and hue_pixels(planted)["red"] == 0
    assert hue_pixels(moved)["red"] > 40 and hue_pixels(moved)["green"] == 0
    # only the foot and its floor mark change: the rest of the frame is the plain render's
    changed = np.abs(planted.astype(int) - plain).max(axis=2) > 8
    ys, xs = np.nonzero(changed)
    assert 0 < len(ys) < 0.01 * changed.size and ys.min() > 0.6 * changed.shape[0]


def test_only_the_planted_foot_is_coloured_and_marked(walk):
    scene = bvhrender.prepare(walk, width=160, height=120, contacts=True)
    pos = scene.positions(0, [18, 30])
    left, right = (walk.names.index(n) for n in ("LeftFoot", "RightFoot"))
    for j, (planted, swinging) in enumerate(((right, left), (left, right))):  # frame 18, then 30
        rows = scene.frame([18, 30][j]).tiles[0].rows
        green = rows[np.all(np.isclose(rows[:, 8:11], overlays.PLANTED), axis=1)]
        on_floor = np.isclose(green[:, 1], scene.views[0].stage.ground + overlays.LIFT * scene.views[0].stage.size)
        bones, marks = green[~on_floor], green[on_floor]
        assert len(bones) and np.isclose(bones[:, 0:3], pos[j, planted], atol=1e-3).all(axis=1).any()
        assert not np.isclose(green[:, 0:3], pos[j, swinging], atol=1e-3).all(axis=1).any()
        assert len(marks) == 1  # one mark, on the floor under the planted heel
        assert np.linalg.norm((marks[0, 0:3] - pos[j, planted]) * [1, 0, 1]) < 0.02 * scene.views[0].stage.size
        assert marks[0, 1] < pos[j, planted, 1] and abs(marks[0, 1] - scene.views[0].stage.ground) < 1


def trail_rows(scene: bvhrender.Scene, k: int) -> np.ndarray:
    rows = scene.frame(k).tiles[0].rows
    return rows[rows[:, 11] < 1]


def test_trails_fade_with_age_and_reach_back_as_long_as_asked(walk):
    scene = bvhrender.prepare(walk, width=160, height=120, trail=["root"], trail_length="12")
    ground, size = scene.views[0].stage.ground, scene.views[0].stage.size
    root = scene.positions(0, np.arange(len(walk)))[:, 0]
    assert len(trail_rows(scene, 0)) == 0  # nothing behind the first frame
    assert len(trail_rows(scene, 5)) == 5  # one capsule per frame so far
    rows = trail_rows(scene, 60)
    assert len(rows) == 12  # a 12-frame trail: 12 capsules, the oldest faded to almost nothing
    assert np.allclose(rows[:, 1], ground + overlays.LIFT * size, atol=1e-4)  # on the floor
    # each capsule joins two consecutive root positions of the last 12 frames, older ones fainter
    dist = np.linalg.norm(rows[:, None, [0, 2]] - root[None, :, [0, 2]], axis=2)
    older = dist.argmin(axis=1)
    assert np.allclose(dist.min(axis=1), 0, atol=1e-3)
    assert sorted(older) == list(range(48, 60))
    by_age = rows[np.argsort(older), 11]
    assert (np.diff(by_age) > 0).all()
    assert by_age.max() <= overlays.TRAIL_ALPHA and by_age.min() < 0.1


def test_long_trails_sample_every_few_frames_and_all_keeps_the_whole_path(walk):
    scene = bvhrender.prepare(walk, width=160, height=120, trail=["feet", "LeftHand"], trail_length="all")
    rows = trail_rows(scene, 100)
    assert len(rows) <= 3 * overlays.SEGMENTS  # three points, each at most SEGMENTS capsules
    assert len(rows) >= 3 * (overlays.SEGMENTS - 10)
    assert rows[:, 11].min() >= overlays.TRAIL_ALL_FLOOR * overlays.TRAIL_ALPHA - 0.02
    assert not np.isclose(rows[:, 1], scene.views[0].stage.ground, atol=0.5).all()  # in 3-D


def test_a_trail_changes_pixels_behind_the_figure_only(walk):
    plain, trailed = (next(bvhrender.frames(walk, indices=[60], width=320, height=240, camera="follow", trail=t))
                      for t in ((), ("root", "feet")))
    changed = np.abs(trailed.astype(int) - plain).max(axis=2) > 12
    assert 50 < changed.sum() < 0.05 * changed.size


def colours(scene: bvhrender.Scene, k: int) -> np.ndarray:
    rows = scene.frame(k).tiles[0].rows
    return rows[rows[:, 11] == 1]


def test_highlighted_joints_and_frames_take_the_highlight_colour(walk):
    yellow = parse_color("#f2c14e")
    scene = bvhrender.prepare(walk, width=160, height=120, highlight=["LeftArm", "3"], highlight_frames="0.5s:1s,60:61")
    left_arm, fore_arm, three = walk.names.index("LeftArm"), walk.names.index("LeftForeArm"), 3
    pos = scene.positions(0, [5])[0]
    rows = colours(scene, 5)
    hl = rows[np.isclose(rows[:, 8:11], yellow, atol=1e-3).all(axis=1)]
    # the upper arm's bone (LeftArm to LeftForeArm), point 3's bones, and both their balls
    assert np.isclose(hl[:, 0:3], pos[left_arm], atol=1e-3).all(axis=1).sum() == 2
    assert np.isclose(hl[:, 0:3], pos[three], atol=1e-3).all(axis=1).sum() >= 2
    assert not np.isclose(hl[:, 0:3], pos[fore_arm], atol=1e-3).all(axis=1).any()
    assert len(hl) < len(rows) / 3
    # 0.5 s to 1 s at 24 fps is frames 12 to 23; frame 60 alone too: the whole figure tinted
    allowed = np.array([*figure.tints(yellow).values(), yellow])
    for k, on in ((11, False), (12, True), (23, True), (24, False), (60, True), (61, False)):
        drawn = colours(scene, k)[:, 8:11]
        assert (np.abs(drawn[:, None] - allowed[None]).max(axis=2).min(axis=1) < 1e-3).all() == on, k


USAGE_ERRORS = [  # (flags, the flag named): judged before the file is read, exit 2
    (["--trail", "a,,b"], "--trail"), (["--trail-length", "0"], "--trail-length"),
    (["--trail-length", "soon"], "--trail-length"),
    (["--highlight-frames", "5:2"], "--highlight-frames"), (["--highlight-frames", "0:1,7"], "--highlight-frames"),
    (["--highlight-frames", "a:b"], "--highlight-frames"), (["--highlight-color", "bright"], "--highlight-color"),
    (["--highlight", "LeftArm,"], "--highlight"),
    (["--targets", "TMP/bad.npy"], "--targets"), (["--targets", "TMP/missing.npy"], "--targets"),
    (["--targets", "TMP/pickled.npy"], "--targets"), (["--targets", "TMP/text.npy"], "--targets"),
]
FILE_ERRORS = [  # (flags, a fragment): this skeleton's problem, exit 1 naming the file
    (["--trail", "Nope"], "no joint named 'Nope'"), (["--trail", "99"], "no point 99"),
    (["--highlight", "Head,Nope"], "--highlight: no joint named 'Nope'"),
    (["--highlight-frames", "0:20,90:102"], "90:102 is past its end (101 frames"),
    (["--highlight-frames", "0s:5s"], "past its end"),
    (["--targets", "TMP/short.npy"], "have 5 frames, the clip 101"),
]


def _with_files(folder, flags: list[str]) -> list[str]:
    """``flags`` with TMP/ pointing into ``folder``, where the targets files of the cases are."""
    np.save(folder / "bad.npy", np.zeros((4, 2)))
    np.save(folder / "short.npy", np.zeros((5, 2, 3)))
    np.save(folder / "pickled.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    (folder / "text.npy").write_text("not an array")
    return [f.replace("TMP", str(folder)) for f in flags]


@pytest.mark.parametrize("flags,flag", USAGE_ERRORS, ids=lambda v: " ".join(v) if isinstance(v, list) else None)
def test_a_bad_overlay_value_is_a_usage_error_before_any_work(tmp_path, flags, flag):
    out = tmp_path / "out" / "out.mp4"
    out.parent.mkdir()
    assert_one_line_error(run_bvhrender(WALK, "-o", out, "--size", "96x72", *_with_files(tmp_path, flags)),
                          flag, status=2)
    assert list(out.parent.iterdir()) == []


def test_a_trail_length_that_is_no_time_says_all_is_one_too(tmp_path):
    for value in ("soon", " x "):  # the command line and the API say the same
        with pytest.raises(OptionError, match=r"is neither a frame number, seconds nor 'all' \(e.g. 30, 1s or all\)$"):
            bvhrender.prepare(WALK, width=96, height=72, trail=["root"], trail_length=value)
    out = tmp_path / "x.mp4"
    assert_one_line_error(run_bvhrender(WALK, "-o", out, "--trail-length", "soon"), "nor 'all'", status=2)
    assert not out.exists()


@pytest.mark.parametrize("flags,fragment", FILE_ERRORS, ids=lambda v: " ".join(v) if isinstance(v, list) else None)
def test_an_overlay_this_file_cannot_take_is_its_error(tmp_path, flags, fragment):
    out = tmp_path / "out" / "out.mp4"
    out.parent.mkdir()
    assert_one_line_error(run_bvhrender(WALK, "-o", out, "--size", "96x72", *_with_files(tmp_path, flags)),
                          str(WALK), fragment)
    assert list(out.parent.iterdir()) == []


def test_targets_are_markers_where_given_and_a_path_joins_them(walk, tmp_path):
    root = walk.world_positions()[:, 0]
    fixed = tmp_path / "fixed.npy"
    np.save(fixed, root[::20])  # 6 points along the root's path
    scene = bvhrender.prepare(walk, width=160, height=120, targets=str(fixed), targets_path=True)
    rows = scene.frame(50).tiles[0].rows
    magenta = rows[np.isclose(rows[:, 8:11], overlays.TARGET, atol=1e-3).all(axis=1)]
    balls = magenta[(magenta[:, 0:3] == magenta[:, 4:7]).all(axis=1)]
    assert len(balls) == 6 and len(magenta) == 11  # 6 markers, 5 capsules between them
    wanted = scene.place(0, root[::20])
    assert np.abs(np.sort(balls[:, 0]) - np.sort(wanted[:, 0])).max() < 1e-3
    per_frame = tmp_path / "per_frame.npy"
    moving = np.repeat(root[None, :3], len(walk), axis=0)
    moving[:30] = np.nan  # no targets before frame 30
    np.save(per_frame, moving)
    scene = bvhrender.prepare(walk, width=160, height=120, targets=str(per_frame))
    assert len(scene.frame(10).tiles[0].rows) == len(scene.figures[0])
    assert len(scene.frame(40).tiles[0].rows) == len(scene.figures[0]) + 3
    moving[60, 1] = np.inf  # target 1 has no place: refused, where NaN would be no target
    np.save(per_frame, moving)
    with pytest.raises(bvhrender.RenderError, match="target 1 of frame 60 is infinite"):
        bvhrender.prepare(walk, width=160, height=120, targets=str(per_frame))
    np.save(fixed, np.array([[0.0, 0.0, 0.0], [1.0, np.inf, 0.0]]))
    with pytest.raises(bvhrender.RenderError, match=r"fixed.npy: target 1 is infinite"):
        bvhrender.prepare(walk, width=160, height=120, targets=str(fixed))
    for command in ((), ("sheet",), ("onion",)):
        result = run_bvhrender(*command, WALK, "-o", tmp_path / ("t.png" if command else "t.mp4"), "--targets-path")
        assert_one_line_error(result, "--targets-path", "give --targets too", status=2)


def test_targets_given_in_memory_draw_as_a_files_do(walk, tmp_path):
    """The API takes the points themselves (a copy, read-only) and draws them as it draws the
    file's; a bad shape is refused at once, and a golden set, whose options are stored as text,
    refuses them with what to do instead."""
    from bvhrender.golden import Settings

    points = walk.world_positions()[::20, 0]
    path = tmp_path / "points.npy"
    np.save(path, points)
    size = dict(width=160, height=120, targets_path=True)
    from_file = bvhrender.prepare(walk, targets=str(path), **size).frame(50).tiles[0].rows
    options = bvhrender.RenderOptions(targets=points, **size)
    points[:] = 0.0  # the caller's array changes after: the options hold their own copy
    assert not options.targets.flags.writeable
    np.testing.assert_array_equal(bvhrender.prepare(walk, options).frame(50).tiles[0].rows, from_file)
    # options compare and hash by value, the points' too (NumPy's == would be ambiguous)
    same = bvhrender.RenderOptions(targets=walk.world_positions()[::20, 0], **size)
    assert same == options and hash(same) == hash(options) and len({same, options}) == 1
    assert options != options.replace(targets=options.targets + 1.0) and options != options.replace(targets=str(path))
    with pytest.raises(bvhrender.OptionError, match=r"targets: the points given: expected points .* shape \(4,\)"):
        bvhrender.RenderOptions(targets=np.zeros(4))
    with pytest.raises(bvhrender.OptionError, match="targets: the points given are no array of numbers"):
        bvhrender.RenderOptions(targets=[[0.0, 0.0, 0.0], [1.0, 2.0]])  # ragged
    with pytest.raises(bvhrender.OptionError, match="save them with np.save and give the file"):
        Settings(options)


def test_batch_takes_targets_per_capture_and_a_bad_one_fails_that_file_alone(tmp_path):
    src, aims = tmp_path / "in", tmp_path / "aims"
    (src / "a").mkdir(parents=True)
    (aims / "a").mkdir(parents=True)
    for name in ("a/good.bvh", "a/bad.bvh", "none.bvh"):
        (src / name).write_bytes(WALK.read_bytes())
    np.save(aims / "a" / "good.npy", np.zeros((3, 3)))
    np.save(aims / "a" / "bad.npy", np.zeros((3, 2)))
    report = tmp_path / "report.json"
    batch.run(src, tmp_path / "out", SMALL.replace(end=3), report=report, jobs=1, targets_dir=aims)
    status = {r["input"]: (r["status"], r["error"]) for r in json.loads(report.read_text())["files"]}
    assert status[str(src / "a" / "good.bvh")] == ("rendered", None)
    assert status[str(src / "none.bvh")] == ("rendered", None)
    state, error = status[str(src / "a" / "bad.bvh")]
    assert state == "failed" and "(3, 2)" in error and error.startswith(str(src / "a" / "bad.bvh"))


def test_overlays_work_on_joint_arrays(walk):
    from motion_synth import t2m_walk

    joints = bvhrender.from_joints(t2m_walk(), skeleton="t2m", fps=24)
    found = contacts.of_clip(joints)
    assert [f.name for f in found.feet] == ["left_ankle", "right_ankle"]
    assert found.limits.units == "metres"
    # the same walk's BVH: the same planted frames (the ankles are the same points)
    assert (found.planted == contacts.of_clip(walk).planted).mean() > 0.95
    scene = bvhrender.prepare(joints, width=160, height=120, contacts=True, trail=["root", "feet", "hands"],
                              highlight=["left_knee"], highlight_frames="0:10")
    rows = scene.frame(30).tiles[0].rows
    assert len(rows[rows[:, 11] < 1]) > 20  # trails and the floor mark
    image = bvhrender.onion(joints, count=3, trail=["root"], width=96, height=72)
    assert image.shape == (72, 96, 3)


@pytest.mark.parametrize("path", shared_params())
def test_every_overlay_on_every_corpus_file(path):
    clip = bvhrender.load(path)
    scene = bvhrender.prepare(clip, width=96, height=72, contacts=True, trail=["root", str(len(clip.names) - 1)],
                              highlight=["0"], highlight_frames="0:1")
    for k in {0, scene.length // 2, scene.length - 1}:
        rows = scene.frame(k).tiles[0].rows
        assert np.isfinite(rows).all() and (rows[:, 11] > 0).all()
        assert len(rows) >= len(scene.figures[0])
