"""Camera choice, views and scale (issue 11): ``--camera auto`` keeps a wandering figure tall,
``--views`` shows one clip from several angles, mixed units are brought to one scale."""

import dataclasses
import json
import re

import imageio.v3 as iio
import numpy as np
import pytest

import bvhrender
from bvhrender import camera
from bvhrender.clip import Clip
from bvhrender.options import RenderOptions
from bvhrender.scene import Scene

from conftest import SHARED_BVH, WALK, assert_one_line_error, run_bvhrender

W, H = 160, 120
SMALL = RenderOptions(width=W, height=H)
CORPUS_WALK = SHARED_BVH / "cmu_daz_02_02_walk.bvh"
needs_corpus = pytest.mark.skipif(not CORPUS_WALK.is_file(), reason=f"no real-world corpus at {SHARED_BVH}")


def stretched(clip: Clip, factor: float) -> Clip:
    """``clip`` with its root's ground-plane travel multiplied by ``factor``: the same steps
    over a far longer path, as in a take crossing a room."""
    sk = clip.skeleton
    root = int(sk.roots[0])
    up = clip.up_axis()
    frames = clip.frames.copy()
    for k, name in enumerate(sk.channels[root]):
        if name.endswith("position") and name[0].lower() != up:
            col = sk.channel_index[root] + k
            frames[:, col] = frames[0, col] + (frames[:, col] - frames[0, col]) * factor
    return Clip(sk, frames, clip.frame_time, source=clip.source)


def heights(scene: Scene) -> np.ndarray:
    """The figure's on-screen height, as a share of the frame's, in every output frame."""
    out = []
    for frame in scene.frames():
        (tile,) = frame.tiles
        ends = tile.rows[:, [0, 1, 2, 4, 5, 6]].reshape(-1, 3)
        y = tile.camera.project(ends, W, H)[:, 1]
        out.append(np.ptp(y) / H)
    return np.array(out)


def jolt(scene: Scene, path: np.ndarray) -> float:
    """The most a ground ``path`` (F, 3)'s velocity across the first tile's picture changes from
    one frame to the next (a follow camera's track slides the ground across it at one distance)."""
    return float(np.abs(np.diff(path @ scene.views[0].rig.base.view()[:2, :3].T, 2, axis=0)).max())


@needs_corpus
@pytest.mark.parametrize("name, factor", [
    ("cmu_daz_02_02_walk", 6.0),
    # fast roots: a 1 s track strays so far from them that keeping every frame's offset in view
    # once pushed the camera back until the figure was under a third of the frame tall throughout
    ("pymo_emotional_walk_120fps_xyz", 20.0), ("pymo_emotional_walk_120fps_xyz", 40.0),
    ("cmu_10_01_biovision19j_30fps", 20.0), ("cmu_10_01_biovision19j_30fps", 40.0)])
def test_auto_follows_a_wandering_walk_keeping_it_a_third_of_the_frame_tall(name, factor, renderer):
    clip = stretched(bvhrender.load(SHARED_BVH / f"{name}.bvh"), factor)
    fitted = Scene(clip, SMALL.replace(camera="fit"))
    assert heights(fitted).min() < camera.MIN_FILL  # the old default: a speck at times
    scene = Scene(clip, SMALL)
    assert scene.camera_mode == "follow" and "camera: follow" in scene.notes[0]
    tall = heights(scene)
    assert tall.min() >= camera.MIN_FILL
    assert 0.5 < np.median(tall) < 0.8  # about two thirds
    # and it glides: the ground's velocity on screen changes from frame to frame by under half what
    # a camera locked on the root would see
    root = scene.positions(0, np.arange(scene.length))[:, int(clip.skeleton.roots[0])]
    assert jolt(scene, scene.views[0].rig.track) < 0.5 * jolt(scene, root - np.outer(root @ scene.upv, scene.upv))
    # and in the pixels: the figure (drawn red on black) spans a third of the rows
    for k in (0, scene.length // 2, scene.length - 1):
        renderer.draw(Scene(clip, SMALL.replace(color="red", background="black")).frame(k))
        image = renderer.rgb().astype(int)
        rows = np.flatnonzero(((image[..., 0] > 120) & (image[..., 0] > image[..., 1] + 60)).any(axis=1))
        assert np.ptp(rows) >= H / 3, k


def test_auto_keeps_the_fitted_view_when_the_figure_stays_tall():
    scene = Scene(bvhrender.load(WALK), SMALL)
    assert scene.camera_mode == "fit" and all(v.rig.still for v in scene.views)
    assert scene.notes == ["camera: fit (auto: in the fitted view the figure stays 38% of the frame's height)"]
    assert Scene(bvhrender.load(WALK), SMALL.replace(camera="follow")).camera_mode == "follow"


def test_the_summary_line_and_info_say_which_camera_auto_chose(cli, tmp_path):
    result = cli("render", WALK, "-o", tmp_path / "a.mp4", "--size", "160x120", "--fps", "2")
    assert result.exit_code == 0, result.output
    assert re.search(r": 9 frames in [\d.]+ s; camera: fit \(auto: in the fitted view the figure stays \d+% of the "
                     r"frame's height\)$", result.stderr.strip()), result.stderr
    # info says the frame size it judged at, which decides: this walk is under a third of a square frame's height
    assert "render:      at 1280x720, camera: fit (auto: " in cli("info", WALK).stdout
    assert "render:      at 160x160, camera: follow (auto: " in cli("info", WALK, "--size", "160x160").stdout
    summary = json.loads(cli("info", WALK, "--json", "--size", "160x160").stdout)
    assert (summary["camera"], summary["camera_size"]) == ("follow", [160, 160])
    assert_one_line_error(run_bvhrender("info", WALK, "--size", "8x8"), "--size", status=2)


def test_auto_judges_by_the_views_where_height_is_up_the_picture():
    still = stretched(bvhrender.load(WALK), 0.0)  # stepping on the spot
    options = SMALL.replace(width=480, height=160)
    upright = Scene(still, options.replace(views=("front", "side")))
    assert upright.camera_mode == "fit"
    # from above the box's height on screen is the footprint's, a fraction of the figure's
    scene = Scene(still, options.replace(views=("front", "side", "top")))
    assert scene.camera_mode == "fit" and scene.notes == upright.notes
    assert Scene(still, options.replace(view="top")).camera_mode == "fit"  # seen only from above: the footprint
    walk = Scene(bvhrender.load(WALK), SMALL.replace(width=480, views=("front", "side", "top")))
    pos = walk.positions(0, np.arange(walk.length))
    boxes = np.stack([pos.min(axis=1), pos.max(axis=1)], axis=1)
    typical = [float(np.median(camera.screen_heights(v.rig.base, boxes, v.rig.track))) for v in walk.views]
    assert walk.camera_mode == "follow" and all(0.5 < t < 0.8 for t in typical[:2])  # about two thirds upright


def rest_pose(clip: Clip) -> Clip:
    """One frame of ``clip``'s skeleton with every channel at zero: the T-pose its OFFSETs describe."""
    return Clip(clip.skeleton, np.zeros((1, clip.skeleton.num_channels)), clip.frame_time, source="tpose")


def silhouette(image: np.ndarray) -> tuple[int, int]:
    """Width and height in pixels of the coloured figure on a black, grey-floored background."""
    figure = (image.max(axis=2).astype(int) - image.min(axis=2)) > 30
    cols, rows = np.flatnonzero(figure.any(axis=0)), np.flatnonzero(figure.any(axis=1))
    return (int(np.ptp(cols)), int(np.ptp(rows))) if len(cols) else (0, 0)


@pytest.mark.parametrize("source", [WALK, SHARED_BVH / "bvhpython_tpose_quirky_joint_site.bvh"], ids=["rest", "tpose"])
def test_views_show_a_t_pose_wide_from_the_front_and_narrow_from_the_side(source, renderer):
    if not source.is_file():
        pytest.skip(f"no real-world corpus at {SHARED_BVH}")
    clip = bvhrender.load(source)
    clip = rest_pose(clip) if source == WALK else clip
    views = ("front", "side", "top", "back", "left", "right", "three-quarter")
    image = next(bvhrender.frames(clip, width=7 * 96, height=128, views=views, color="red", background="black",
                                  renderer=renderer))
    size = {v: silhouette(image[:, k * 96 : (k + 1) * 96]) for k, v in enumerate(views)}
    height = size["front"][1]
    assert size["front"][0] > 0.7 * height and size["side"][0] < 0.2 * height  # arms across, arms edge-on
    assert size["back"][0] > 0.7 * height and max(size["left"][0], size["right"][0]) < 0.2 * height
    assert min(size["top"]) < 0.2 * max(size["top"])  # from above: the arms' span, hardly any depth
    assert size["side"] == size["left"]  # side is the view from the left
    assert all(abs(size[v][1] - height) <= 3 for v in ("side", "back", "left", "right"))  # one scale


def test_several_clips_and_views_make_a_row_per_clip_and_a_column_per_view():
    walk = bvhrender.load(WALK)
    scene = Scene([walk, walk[10:]], SMALL.replace(width=240, views=("front", "side", "top")))
    assert [(v.viewport, v.clips, v.angle) for v in scene.views] == [
        ((x, y, 80, 60), (i,), a) for i, y in ((0, 0), (1, 60)) for x, a in ((0, "front"), (80, "side"), (160, "top"))]
    distances = {round(float(np.linalg.norm(v.rig.base.eye - v.rig.base.target)), 6) for v in scene.views}
    assert len(distances) == 1  # one scale
    labels = scene.frame(0).labels
    assert len(labels) == 6 and [lab.x for lab in labels[:3]] == [6, 86, 166]


def test_view_and_views_together_are_a_usage_error(tmp_path):
    result = run_bvhrender(WALK, "-o", tmp_path / "a.mp4", "--view", "side", "--views", "front,top")
    assert_one_line_error(result, "--views", "not both", status=2)
    for views, fragment in (("front,bottom", "bottom"), ("front,", "choose views"), ("front,,side", "choose views"),
                            ("FRONT,side", "choose views"), ("front,side,front", "front given twice")):
        assert_one_line_error(run_bvhrender(WALK, "-o", tmp_path / "a.mp4", "--views", views),
                              "--views", fragment, status=2)
    assert not any(tmp_path.iterdir())


def test_sheet_and_check_take_views(cli, tmp_path):
    result = cli("sheet", WALK, "-o", tmp_path / "s.png", "--size", "160x60", "--views", "front,side", "--frames", "2")
    assert result.exit_code == 0, result.output
    assert cli("sheet", WALK, "-o", tmp_path / "one.png", "--size", "160x60", "--frames", "2").exit_code == 0
    views, one = iio.imread(tmp_path / "s.png"), iio.imread(tmp_path / "one.png")
    assert views.shape == one.shape and np.abs(views.astype(int) - one).max(axis=2).astype(bool).mean() > 0.05
    result = cli("check", WALK, "--golden", tmp_path / "g", "--update", "--size", "160x60", "--views", "front,top",
                 "--frames", "0")
    assert result.exit_code == 0, result.output
    assert json.loads((tmp_path / "g" / "options.json").read_text())["options"]["views"] == ["front", "top"]
    assert cli("check", WALK, "--golden", tmp_path / "g", "--frames", "0").exit_code == 0
    for switch in (("--view", "side"), ("--views", "front,side")):  # either replaces the stored other
        result = cli("check", WALK, "--golden", tmp_path / "g", "--update", *switch)
        assert result.exit_code == 0, result.output
    stored = json.loads((tmp_path / "g" / "options.json").read_text())["options"]
    assert (stored["view"], stored["views"]) == (None, ["front", "side"])


def drifting(clip: Clip, sink: float, share: float = 0.15) -> Clip:
    """``clip`` with its root lowered by ``sink`` over the last ``share`` of its frames: the feet
    sink through the floor there, as in a capture whose calibration drifts."""
    sk = clip.skeleton
    root = int(sk.roots[0])
    col = sk.channel_index[root] + list(sk.channels[root]).index(f"{clip.up_axis().upper()}position")
    frames = clip.frames.copy()
    n = len(frames)
    start = round(n * (1 - share))
    frames[start:, col] -= np.linspace(0, sink, n - start)
    return Clip(sk, frames, clip.frame_time, source=clip.source)


def floating(scene: Scene) -> np.ndarray:
    """How far the lowest joint is above the floor in each frame, in figure sizes."""
    view = scene.views[0]
    low = (scene.positions(0, np.arange(scene.length)) @ scene.upv).min(axis=1)
    return (low - view.stage.ground) / view.stage.size


def test_floor_auto_stands_on_the_planted_feet_where_lowest_sinks_under_a_drift():
    walk = bvhrender.load(WALK)
    before = np.median(floating(Scene(walk, SMALL.replace(floor="lowest"))))  # feet on the floor: the radius
    assert abs(np.median(floating(Scene(walk, SMALL))) - before) < 0.01  # with no drift the rules agree
    clip = drifting(walk, sink=30.0)  # 30 units: 15% of the 200-unit figure
    auto, lowest = floating(Scene(clip, SMALL)), floating(Scene(clip, SMALL.replace(floor="lowest")))
    assert abs(np.median(auto) - before) < 0.01  # the feet still rest on the floor in most frames...
    assert np.median(lowest) > before + 0.1  # ...where under the lowest rule they float above it
    assert lowest.min() >= 0 and (auto < 0).mean() < 0.2  # only the drifted frames go through it


def test_floor_at_a_given_height_in_the_first_clips_units(cli, tmp_path):
    walk = bvhrender.load(WALK)
    a, b = Scene(walk, SMALL.replace(floor=0)), Scene(walk, SMALL.replace(floor="-12.5"))
    assert a.views[0].stage.ground - b.views[0].stage.ground == pytest.approx(12.5)
    lowest = float((walk.world_positions() @ a.upv).min())  # file coordinates
    assert floating(a).min() * a.views[0].stage.size == pytest.approx(lowest)
    result = run_bvhrender(WALK, "-o", tmp_path / "a.mp4", "--floor", "sideways")
    assert_one_line_error(result, "--floor", "auto, lowest or a height", status=2)


def scaled(clip: Clip, factor: float, name: str) -> Clip:
    """``clip`` in other units: every OFFSET and position channel times ``factor``."""
    sk = dataclasses.replace(clip.skeleton, offsets=clip.skeleton.offsets * factor)
    frames = clip.frames.copy()
    for j, names in enumerate(sk.channels):
        for k, channel in enumerate(names):
            if channel.endswith("position"):
                frames[:, sk.channel_index[j] + k] *= factor
    return Clip(sk, frames, clip.frame_time, source=f"{name}.bvh")


def drawn_heights(scene: Scene) -> list[float]:
    return [float(np.ptp(scene.positions(i, [0])[0] @ scene.upv)) for i in range(len(scene.clips))]


@pytest.mark.parametrize("layout", ["overlay", "side"])
def test_clips_in_other_units_are_brought_to_the_first_clips_scale(layout):
    walk = bvhrender.load(WALK)  # a 200-unit figure: centimetres
    metres, odd = scaled(walk, 0.01, "metres"), scaled(walk, 1 / 7.3, "odd")  # odd: 27 units, no known unit
    scene = Scene([walk, metres, odd], SMALL.replace(layout=layout, width=480))
    assert scene.scales == pytest.approx([1.0, 100.0, 7.3])
    assert drawn_heights(scene) == pytest.approx([drawn_heights(scene)[0]] * 3)
    assert scene.notes[0] == ("scale: metres x100 (metres to centimetres), odd x7.3 (by figure height); "
                              "--no-rescale keeps file units")
    if layout == "side":  # one scale: every tile at one distance
        assert len({round(float(np.linalg.norm(v.rig.base.eye - v.rig.base.target)), 6) for v in scene.views}) == 1
    kept = Scene([walk, metres], SMALL.replace(layout=layout, rescale=False))
    assert kept.scales == [1.0, 1.0] and drawn_heights(kept)[0] == pytest.approx(100 * drawn_heights(kept)[1])
    assert not any(n.startswith("scale:") for n in kept.notes)


def test_clips_in_one_unit_are_not_rescaled_and_distances_are_the_first_clips():
    walk = bvhrender.load(WALK)
    child = scaled(walk, 0.6, "child")  # 120 units: centimetres still
    assert Scene([walk, child], SMALL).scales == [1.0, 1.0]
    metres = scaled(walk, 0.01, "metres")
    a = Scene([metres, walk], SMALL.replace(layout="overlay", floor=0.0, distance=8.0))  # metres: the first clip's
    assert a.scales == [1.0, 0.01]
    assert float(np.linalg.norm(a.views[0].rig.base.eye - a.views[0].rig.base.target)) == pytest.approx(8.0)
    b = Scene([metres, walk], SMALL.replace(layout="overlay", floor=0.5, distance=8.0))
    assert b.views[0].stage.ground - a.views[0].stage.ground == pytest.approx(0.5)  # half a metre


def test_a_narrow_tiles_label_drops_the_clip_name_before_cutting_the_view():
    from bvhrender.font import ADVANCE
    from bvhrender.labels import tile_names

    def width(chars: int) -> int:
        return chars * ADVANCE - 1

    def tile_name(name, view, w, scale, keep=0):
        return tile_names([name], [view], [w], scale, [keep])[0]

    assert tile_name("walk01", "side", width(40), 1) == "walk01: side"
    assert tile_name("walk01_sci_e007", "side", width(15), 1) == "walk01...: side"
    assert tile_name("walk01_sci_e007", "side", width(10), 1) == "side"
    assert tile_name("walk01_sci_e007", "three-quarter", width(8), 1) == "three..."
    assert tile_name("walk01_sci_e007", None, width(8), 1) == "walk0..."
    for chars in range(1, 30):  # never a bare ": view", never wider than the tile
        label = tile_name("bvhtoolbox_walk", "three-quarter", width(chars), 1, keep=2)
        assert not label.startswith(":") and len(label) <= max(chars - 2, 0)
    # tiles of one render read alike: a name is shortened alike in all its tiles, and where one
    # has no room for it, none shows it
    views = ["front", "three-quarter"]
    assert tile_names(["walk01_sci_e007"] * 2, views, [width(22)] * 2, 1, [0, 0]) == [
        "walk...: front", "walk...: three-quarter"]
    two = ["walk01_sci_e007", "run"] * 2
    assert tile_names(two, [v for v in views for _ in "ab"], [width(22)] * 4, 1, [0] * 4) == [
        "walk...: front", "run: front", "walk...: three-quarter", "run: three-quarter"]
    assert tile_name("walk01_sci_e007", "front", width(20), 1) == "walk01_sci...: front"  # alone, it fits
    assert tile_names(["walk01_sci_e007"] * 2, views, [width(20)] * 2, 1, [0, 0]) == views



def test_tiles_too_narrow_for_any_name_render_without_one(cli, tmp_path):
    # 16 pixels a tile: not one letter of a view's name fits, with or without the stamp
    for extra in ([], ["--label"]):
        out = tmp_path / f"narrow{len(extra)}.png"
        result = cli(WALK, "-o", out, "--size", "32x32", "--views", "front,side", "--start", "3", "-q", *extra)
        assert result.exit_code == 0, result.output
        assert iio.imread(out).shape == (32, 32, 3)

def test_a_figure_upside_down_is_drawn_upright(tmp_path):
    """A pose estimator's camera coordinates (Y down, Z forward: half a turn about X from Y up)
    draw the very image of the figure upright; its contacts are the same, and info says so."""
    from bvhrender import contacts

    from motion_synth import t2m_walk

    walk = t2m_walk(30)
    upright, flipped = (bvhrender.from_joints(p, skeleton="t2m", fps=20) for p in (walk, walk * [1.0, -1.0, -1.0]))
    assert (upright.upside_down(), flipped.upside_down(), flipped.up_axis()) == (False, True, "y")
    assert np.allclose(flipped.up_vector(), [0.0, -1.0, 0.0])
    a, b = (next(bvhrender.frames(c, indices=[20], width=160, height=120)) for c in (upright, flipped))
    assert np.array_equal(a, b)
    given = next(bvhrender.frames(flipped, indices=[20], width=160, height=120, up="y"))  # the axis it has: upright
    assert np.array_equal(given, a)
    assert contacts.of_clip(flipped).summary() == contacts.of_clip(upright).summary()
    np.save(tmp_path / "down.npy", walk * [1.0, -1.0, -1.0])
    result = run_bvhrender("info", tmp_path / "down.npy")
    assert result.returncode == 0 and "up axis:     Y, head downwards (drawn upright)" in result.stdout, result.stderr


def test_up_minus_y_turns_upright_a_figure_whose_names_show_no_head(tmp_path):
    """A rig of plain joint names gives no head or feet to find down in Y: ``--up -y`` says so,
    and the figure is drawn as the same motion upright is; the reading is kept by ``check``."""
    from bvhrender.skeletons import PRESETS

    from motion_synth import t2m_walk

    walk = t2m_walk(30)
    rig = tmp_path / "rig.json"
    rig.write_text(json.dumps({"names": [f"j{i}" for i in range(22)], "parents": list(PRESETS["t2m"].parents)}))
    np.save(tmp_path / "up.npy", walk)
    np.save(tmp_path / "down.npy", walk * [1.0, -1.0, -1.0])
    down = bvhrender.load(tmp_path / "down.npy", skeleton=rig)
    assert not down.upside_down()  # nothing to tell it by
    for name, up in (("up", "auto"), ("down", "-y")):
        result = run_bvhrender(tmp_path / f"{name}.npy", "--skeleton", rig, "--up", up, "--start", "1",
                               "-o", tmp_path / f"{name}.png", "--size", "160x120")
        assert result.returncode == 0, result.stderr
    upright, turned = (iio.imread(tmp_path / f"{name}.png") for name in ("up", "down"))
    assert np.array_equal(upright, turned)
    flipped = next(bvhrender.frames(down, indices=[20], width=160, height=120))  # auto: as stored, head down
    assert not np.array_equal(flipped, next(bvhrender.frames(down, indices=[20], width=160, height=120, up="-y")))


def test_a_stamp_that_would_cut_the_tiles_names_goes_on_a_line_of_its_own():
    """--label in narrow tiles: each tile's name and view as they fit alone (fixed labels, kept
    in the cached background), the frame stamp on the line below, where beside them it left
    only "f..." of the view; where all fits on one line, one line."""
    from bvhrender.font import ADVANCE, text_mask
    from bvhrender.labels import label_scale, tile_names

    for size, lines in (((240, 120), 2), ((1280, 240), 1)):
        frame = bvhrender.prepare(WALK, width=size[0], height=size[1], views=("front", "top"), label=True).frame(99)
        names = [lab for lab in frame.labels if lab.fixed]
        stamps = [lab for lab in frame.labels if not lab.fixed]
        assert len(stamps) == 2
        if lines == 1:
            assert not names  # name, view and stamp: one changing label a tile
            continue
        sc, room = label_scale(size[1]), 120 - 12
        alone = tile_names(["bvhtoolbox_walk01_sci_e007"] * 2, ["front", "top"], [room] * 2, sc, [0, 0])
        assert alone[0].endswith(": front") and alone[1].endswith(": top")
        assert [n.mask.shape for n in names] == [text_mask(t, sc).shape for t in alone]
        assert all(s.y > n.y for s, n in zip(stamps, names))
        stamp_chars = len("  frame 100  4.17 s")
        beside = tile_names(["bvhtoolbox_walk01_sci_e007"] * 2, ["front", "top"], [room] * 2, sc, [stamp_chars] * 2)
        assert len(beside[0]) < len("front") + 2 < len(alone[0]), (beside, room // ADVANCE)
