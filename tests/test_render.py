"""Rendering end to end through real EGL (llvmpipe here) and the real ffmpeg, at small sizes.

Golden images live in fixtures/golden/; after a deliberate change to the look, rewrite them with
``BVHRENDER_UPDATE_GOLDEN=1 pytest tests/test_render.py -k golden`` and look at them.
"""

import importlib
import os
from pathlib import Path

import imageio.v3 as iio
import imageio_ffmpeg
import numpy as np
import pytest

from bvhrender import encode, gl, imagediff
from bvhrender.clip import load
from bvhrender.errors import BVHRenderError, OutputError, RenderError
from bvhrender.options import STYLES, RenderOptions

# The module, not the package's ``render`` function of the same name.
render = importlib.import_module("bvhrender.render")

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
GOLDEN = FIXTURES / "golden"
WALK = FIXTURES / "bvhtoolbox_walk01_sci_e007.bvh"  # 101 frames, 24 fps, Y up
ZOMBIE = FIXTURES / "makehuman_zombie_walk_75j.bvh"  # 31 frames, 75 joints, Z up
CHAIN = FIXTURES / "fairmotion_sinusoidal_4j_no_endsite.bvh"  # 120 frames, not a human
W, H = 160, 120
SMALL = RenderOptions(width=W, height=H)
GOLDEN_OPTIONS = RenderOptions(width=320, height=240)  # big enough that a foot is more than a line
GOLDEN_CASES = [(WALK, 50), (ZOMBIE, 20)]


@pytest.fixture(scope="module")
def renderer():
    with gl.Renderer(W, H) as r:
        yield r


@pytest.fixture(scope="module")
def walk():
    return load(WALK)


def _decode(path):
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    w, h = meta["size"]
    return meta, [np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in reader]


def _background(clip, options, renderer):
    """The frame with the figure left out: the floor, grid and background only."""
    sc = render._Scene(render._clips(clip, options), options)
    _, tiles, _ = next(sc.frames(np.array([0])))
    for t in tiles:
        t.rows = t.rows[:0]
        t.dirty = None
    renderer.resize(options.width, options.height)
    renderer.draw(tiles)
    return renderer.rgb().astype(np.int16)


def _figure_mask(frame, background, threshold=40):
    return (np.abs(frame.astype(np.int16) - background).max(axis=2) > threshold)


def test_mp4_is_what_was_asked_for(tmp_path, walk, renderer):
    out = tmp_path / "walk.mp4"
    stats = render.render(walk, out, SMALL, renderer=renderer, progress=False)
    meta, frames = _decode(out)
    assert stats.frames == len(frames) == round(walk.duration * walk.fps) == 101
    assert tuple(meta["size"]) == (W, H)
    assert meta["fps"] == pytest.approx(walk.fps, rel=1e-3)
    bg = _background(walk, SMALL, renderer)
    for f in frames:
        m = _figure_mask(f, bg)
        assert m[4:-4, 4:-4].sum() > 20  # the skeleton is there...
        border = np.ones_like(m)
        border[3:-3, 3:-3] = False
        assert not (m & border).any()  # ...and inside the frame
    assert all(np.abs(a.astype(int) - b).mean() > 0.05 for a, b in zip(frames, frames[1:]))


def test_cached_background_matches_a_full_redraw(walk, renderer):
    """Restoring only the touched rectangle must leave exactly the pixels a fresh frame has."""
    seq = list(render.frames(walk, SMALL, renderer=renderer, label=True))
    for k in (0, 37, 100):
        alone = next(render.frames(walk, SMALL, indices=[k], renderer=renderer, label=True))
        np.testing.assert_array_equal(seq[k], alone)


def test_gpu_yuv_matches_the_reference_conversion(walk, renderer):
    sc = render._Scene(render._clips(walk, SMALL), SMALL)
    renderer.resize(W, H)
    for _, tiles, labels in sc.frames(np.array([0, 10, 60])):
        renderer.draw(tiles, labels)
        yuv = renderer.yuv420p().astype(int)
        ref = encode.rgb_to_yuv420p(renderer.rgba()).astype(int)
        assert np.abs(yuv - ref).max() <= 1


def test_each_style_draws_something_different(walk, renderer):
    images = {s: next(render.frames(walk, SMALL, style=s, indices=[50], renderer=renderer)) for s in STYLES}
    for i, a in enumerate(STYLES):
        for b in STYLES[i + 1 :]:
            assert np.abs(images[a].astype(int) - images[b]).max(axis=2).astype(bool).sum() > 30, (a, b)


@pytest.mark.parametrize("style", STYLES)
@pytest.mark.parametrize("path, frame", GOLDEN_CASES, ids=["walk", "zombie"])
def test_golden(path, frame, style, renderer):
    image = next(render.frames(path, GOLDEN_OPTIONS, style=style, indices=[frame], renderer=renderer))
    golden = GOLDEN / f"{path.stem}_{style.replace('+', '_')}_{frame}.png"
    if os.environ.get("BVHRENDER_UPDATE_GOLDEN"):
        GOLDEN.mkdir(exist_ok=True)
        iio.imwrite(golden, image)
    c = imagediff.compare(iio.imread(golden), image)
    assert c.passed, f"score {c.score:.5f} for {golden.name}"


def _moved_joint_frame(path, frame, joint, pixels, renderer):
    """The golden frame with one joint's drawing shifted sideways on screen by ``pixels``."""
    opts = GOLDEN_OPTIONS
    sc = render._Scene(render._clips(path, opts), opts)
    _, tiles, labels = next(sc.frames(np.array([frame])))
    t = tiles[0]
    cam = t.camera
    right = np.cross(cam.target - cam.eye, cam.up)
    right /= np.linalg.norm(right)
    p = sc.clips[0].world_positions(np.array([frame]))[0, sc.clips[0].skeleton.index(joint)]
    step = right * pixels * np.linalg.norm(p - cam.eye) * 2 * np.tan(np.radians(cam.fov_y) / 2) / opts.height
    rows = t.rows.copy()
    for ends in (slice(0, 3), slice(4, 7)):  # every ball and bone end at that joint
        hit = np.all(np.abs(rows[:, ends] - p) < 1e-3 * sc.stages[0].size, axis=1)
        rows[hit, ends] += step.astype(np.float32)
    t.rows = rows
    t.dirty = None
    renderer.resize(opts.width, opts.height)
    renderer.draw(tiles, labels)
    return renderer.rgb()


@pytest.mark.parametrize("path, frame, joints", [
    (WALK, 50, ("LeftHand", "RightFoot", "Head")), (ZOMBIE, 20, ("LoArm_L", "Foot_R", "Head"))],
    ids=["walk", "zombie"])
def test_golden_tolerance_fails_when_a_joint_moves_a_few_pixels(path, frame, joints, renderer):
    golden = iio.imread(GOLDEN / f"{path.stem}_bones_{frame}.png")
    assert imagediff.compare(golden, _moved_joint_frame(path, frame, joints[0], 0.0, renderer)).passed
    for joint in joints:
        moved = _moved_joint_frame(path, frame, joint, 3.0, renderer)
        assert not imagediff.compare(golden, moved).passed, joint


def test_golden_tolerance_survives_another_rasteriser(renderer):
    """Edges half a pixel off, shading a few levels off, or multisampled: what another GPU or
    Mesa version may do to the same scene."""
    path, frame = GOLDEN_CASES[0]
    golden = iio.imread(GOLDEN / f"{path.stem}_bones_{frame}.png")
    opts = GOLDEN_OPTIONS
    sc = render._Scene(render._clips(path, opts), opts)
    _, tiles, labels = next(sc.frames(np.array([frame])))
    cam = tiles[0].camera
    right = np.cross(cam.target - cam.eye, cam.up)
    half_pixel = right / np.linalg.norm(right) * 0.5 * np.linalg.norm(cam.target - cam.eye) \
        * 2 * np.tan(np.radians(cam.fov_y) / 2) / opts.height
    tiles[0].camera = cam.shifted(half_pixel)
    tiles[0].dirty = None
    renderer.resize(opts.width, opts.height)
    renderer.draw(tiles, labels)
    shifted = renderer.rgb()
    assert np.abs(shifted.astype(int) - golden).max() > 20
    noise = np.random.default_rng(0).integers(-6, 7, shifted.shape)
    assert imagediff.compare(golden, np.clip(shifted + noise, 0, 255).astype(np.uint8)).passed
    with gl.Renderer(opts.width, opts.height, msaa=4) as r:
        image = next(render.frames(path, opts, indices=[frame], renderer=r, msaa=4))
    assert imagediff.compare(golden, image).passed


def test_follow_camera_keeps_the_figure_in_view(walk, renderer):
    opts = SMALL.replace(camera="follow")
    sc = render._Scene(render._clips(walk, opts), opts)
    positions = walk.world_positions()
    for k, tiles, _ in sc.frames():
        px = tiles[0].camera.project(positions[k], W, H)
        assert (px[:, 0] > 0).all() and (px[:, 0] < W).all() and (px[:, 1] > 0).all() and (px[:, 1] < H).all()
    first, last = (next(render.frames(walk, opts, indices=[k], renderer=renderer)) for k in (0, 100))
    # the camera rides along: the figure stays near the middle while the floor scrolls under it
    assert np.abs(last.astype(np.int16) - first)[H // 2 :].max() > 20


def test_two_clips_side_by_side_and_overlaid(walk, renderer):
    chain = load(CHAIN)
    for layout in ("side", "overlay"):
        seq = list(render.frames([walk, chain], SMALL, layout=layout, fps=24, renderer=renderer,
                                 indices=[0, 99, 100]))
        assert len(seq) == 3 and all(s.shape == (H, W, 3) for s in seq)
    # the 2 s chain, resampled to 24 fps, is shorter than the walk: it holds its last pose
    sc = render._Scene(render._clips([walk, chain], SMALL.replace(fps=24)), SMALL.replace(fps=24))
    assert sc.length == len(walk) > len(sc.clips[1]) == 48


def test_gif_and_png_sequence(tmp_path, walk, renderer):
    short = walk[:6]
    render.render(short, tmp_path / "a.gif", SMALL, renderer=renderer, progress=False)
    assert iio.imread(tmp_path / "a.gif", index=None).shape[0] == 6
    render.render(short, tmp_path / "f%03d.png", SMALL, renderer=renderer, progress=False)
    assert sorted(p.name for p in tmp_path.glob("f*.png")) == [f"f{i:03d}.png" for i in range(6)]


def test_label_changes_only_the_corner(walk, renderer):
    plain = next(render.frames(walk, SMALL, indices=[5], renderer=renderer))
    labelled = next(render.frames(walk, SMALL, indices=[5], renderer=renderer, label=True))
    diff = np.abs(plain.astype(int) - labelled).max(axis=2) > 0
    assert diff[:20].any() and not diff[30:].any()


@pytest.mark.parametrize("output, options, error", [
    ("out.avi", {}, OutputError),
    ("missing/out.mp4", {}, OutputError),
    ("out.mp4", {"start": 5000}, RenderError),
    ("out.mp4", {"width": 161}, OutputError),
])
def test_errors_leave_the_target_untouched(tmp_path, walk, renderer, output, options, error):
    target = tmp_path / output
    if target.parent.is_dir():
        target.write_bytes(b"an earlier good video")
    with pytest.raises(error) as info:
        render.render(walk, target, SMALL.replace(**options), renderer=renderer, progress=False)
    assert isinstance(info.value, BVHRenderError) and "\n" not in str(info.value)
    if target.parent.is_dir():
        assert target.read_bytes() == b"an earlier good video"
        assert sorted(p.name for p in tmp_path.iterdir()) == [target.name]


def test_missing_egl_is_one_line_naming_the_packages(monkeypatch):
    monkeypatch.setattr(gl, "_LIBS", ("libEGL-not-here.so.1",))
    with pytest.raises(RenderError) as info:
        gl.Renderer(W, H)
    message = str(info.value)
    assert "libEGL-not-here.so.1" in message and "libegl1 libegl-mesa0 libgl1-mesa-dri" in message
    assert "\n" not in message


def test_clips_with_different_up_axes_stand_up_side_by_side(renderer):
    """The Z-up zombie beside the Y-up walk: each tile frames its own figure upright."""
    image = next(render.frames([WALK, ZOMBIE], SMALL, indices=[20], renderer=renderer))
    sc = render._Scene(render._clips([WALK, ZOMBIE], SMALL), SMALL)
    assert sc.up == "y" and sc.turns[1] is not None
    zombie_box = sc.surveys[1].boxes[20]
    extent = zombie_box[1] - zombie_box[0]
    assert extent[1] == extent.max()  # tall along the scene's Y
    assert image.shape == (H, W, 3)


def test_frames_rejects_bad_input_before_the_first_frame(walk):
    with pytest.raises(RenderError):
        render.frames(walk, SMALL, start=5000)  # not iterated: the error is eager
    with pytest.raises(IndexError):
        render.frames(walk, SMALL, indices=[101])


def test_follow_camera_scrolls_the_floor_and_caches_it_exactly(walk, renderer):
    """Under a follow camera the grid moves with the world; the incrementally drawn frames (base
    reused, grid and touched rectangles redrawn) equal frames drawn on their own."""
    opts = SMALL.replace(camera="follow")
    seq = list(render.frames(walk, opts, renderer=renderer))
    for k in (3, 50, 100):
        alone = next(render.frames(walk, opts, indices=[k], renderer=renderer))
        np.testing.assert_array_equal(seq[k], alone)
    bg = [_background(walk, opts.replace(start=k, end=k + 1), renderer) for k in (0, 100)]
    assert np.abs(bg[0] - bg[1]).max() > 20


def test_zero_frame_clip_is_a_clear_error(tmp_path):
    text = WALK.read_text()
    head = text[: text.index("Frames:")]
    path = tmp_path / "clip.bvh"
    path.write_text(head + "Frames: 0\nFrame Time: 0.0333333\n")
    out = tmp_path / "clip.mp4"
    with pytest.raises(RenderError, match=r"clip\.bvh: no frames to render \(Frames: 0\)"):
        render.render(path, out, SMALL, progress=False)
    with pytest.raises(RenderError, match="no frames to render"):
        render.frames(path, SMALL)
    assert not out.exists()


@pytest.mark.parametrize("fps, expected", [(None, 50), (50, 50), (25, 25)])
def test_gif_of_a_120fps_clip_plays_in_real_time(tmp_path, walk, renderer, fps, expected):
    """Browsers slow GIF delays under 2 cs to 10 cs: unasked, a fast clip goes out at 50 fps."""
    clip = walk[:25].resample(120.0)  # one second
    out = tmp_path / "fast.gif"
    render.render(clip, out, SMALL.replace(width=64, height=48, fps=fps), renderer=renderer, progress=False)
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(out))
    assert frames == pytest.approx(expected, abs=2)
    assert seconds == pytest.approx(1.0, abs=0.05)


@pytest.mark.parametrize("fps", [51, 120])
def test_gif_faster_than_browsers_play_is_refused_before_any_work(tmp_path, fps):
    out = tmp_path / "fast.gif"
    # a clip that does not exist: the refusal must come before anything is loaded
    with pytest.raises(OutputError, match=r"GIF plays at most 50 fps .*--fps 50 or less, or \.mp4"):
        render.render(tmp_path / "missing.bvh", out, SMALL.replace(fps=fps), progress=False)
    assert list(tmp_path.iterdir()) == []


def _label_texts(sc, k):
    """The masks of frame ``k``'s labels."""
    return [lab.mask for lab in sc._labels(k)]


@pytest.mark.parametrize("start, fps, k, text", [
    (50, None, 0, "frame 50  2.08 s"),
    (50, None, 1, "frame 51  2.13 s"),
    ("2.5s", None, 0, "frame 60  2.50 s"),  # the first frame at or after 2.5 s
    (50, 12, 1, "frame 52  2.17 s"),  # resampled: the capture's own frame at that time
    (None, None, 7, "frame 7  0.29 s"),
])
def test_label_names_the_captures_own_frame_and_time(walk, start, fps, k, text):
    from bvhrender.font import text_mask

    opts = SMALL.replace(width=480, height=240, start=start, end=70, fps=fps, label=True)
    sc = render._Scene(render._clips(walk, opts), opts)
    (mask,) = _label_texts(sc, k)
    assert np.array_equal(mask, text_mask(f"{walk.name}  {text}", render._label_scale(240)))


def test_side_by_side_labels_stay_inside_their_tiles(walk, monkeypatch):
    from bvhrender import font

    zombie = load(ZOMBIE)
    opts = RenderOptions(width=480, height=240, layout="side", label=True, start=10, end=40)
    sc = render._Scene(render._clips([walk, zombie], opts), opts)
    calls = []
    real = font.text_mask
    monkeypatch.setattr(font, "text_mask", lambda text, scale=1: calls.append(text) or real(text, scale))
    for k in range(len(sc.clips[0])):
        labels = sc._labels(k)
        for lab, (vp, _) in zip(labels, sc.tiles):
            assert vp[0] <= lab.x and lab.x + lab.mask.shape[1] + lab.shadow <= vp[0] + vp[2]
    # the names were shortened with an ellipsis, the stamp kept whole
    assert np.array_equal(sc._labels(0)[0].mask, real("bvhtoolbox_walk01...  frame 10  0.42 s", 1))
    # only the stamps are rasterised per frame; the names were once, when the scene was made
    assert calls and not any(walk.name[:10] in c or zombie.name[:10] in c for c in calls)


def test_a_label_too_long_for_its_tile_is_cut_at_the_tile(walk):
    opts = RenderOptions(width=96, height=120, layout="side", label=True, start=10, end=12)
    sc = render._Scene(render._clips([walk, walk], opts), opts)
    for lab, (vp, _) in zip(sc._labels(1), sc.tiles):
        assert lab.x + lab.mask.shape[1] + lab.shadow <= vp[0] + vp[2]


def test_overlay_names_fit_the_frame(walk):
    zombie = load(ZOMBIE)
    opts = RenderOptions(width=160, height=120, layout="overlay", label=True, end=3)
    sc = render._Scene(render._clips([walk, zombie], opts), opts)
    labels = sc._labels(2)
    assert len(labels) == 3
    assert all(lab.x + lab.mask.shape[1] <= 160 - lab.x for lab in labels)


@pytest.mark.parametrize("path", [WALK, ZOMBIE])
def test_floor_basis_spans_the_floor(path):
    opts = SMALL
    sc = render._Scene(render._clips(path, opts), opts)
    basis = sc._floor_basis()
    assert basis.shape == (2, 3)
    assert np.allclose(basis @ sc.upv, 0) and np.allclose(basis @ basis.T, np.eye(2))
