"""Rendering end to end through real EGL (llvmpipe here) and the real ffmpeg, at small sizes:
``bvhrender.render`` and ``bvhrender.frames`` as users call them.

Golden images live in fixtures/golden/; after a deliberate change to the look, rewrite them with
``BVHRENDER_UPDATE_GOLDEN=1 pytest tests/test_render.py -k golden`` and look at them.
"""

import dataclasses
import os
import re
import subprocess

import imageio.v3 as iio
import imageio_ffmpeg
import numpy as np
import pytest

import bvhrender
from bvhrender import imagediff
from bvhrender.errors import BVHRenderError, OptionError, OutputError, RenderError
from bvhrender.options import STYLES, RenderOptions, parse_color

from conftest import GOLDEN, WALK, ZOMBIE, decode

W, H = 160, 120
SMALL = RenderOptions(width=W, height=H)
GOLDEN_OPTIONS = RenderOptions(width=320, height=240)  # big enough that a foot is more than a line
GOLDEN_CASES = [(WALK, 50), (ZOMBIE, 20)]


def draw(renderer, frame) -> np.ndarray:
    renderer.draw(frame)
    return renderer.rgb()


def without_figures(frame, tiles=None):
    """The frame with the figures of ``tiles`` (default all) left out: floor, grid and labels."""
    keep = [dataclasses.replace(t, rows=t.rows[:0]) if tiles is None or i in tiles else t
            for i, t in enumerate(frame.tiles)]
    return dataclasses.replace(frame, tiles=tuple(keep))


def figure_mask(image, background, threshold=40):
    return np.abs(image.astype(np.int16) - background).max(axis=2) > threshold


def test_mp4_is_what_was_asked_for(tmp_path, walk, renderer):
    out = tmp_path / "walk.mp4"
    stats = bvhrender.render(walk, out, SMALL, renderer=renderer)
    meta, frames = decode(out)
    assert stats.frames == len(frames) == round(walk.duration * walk.fps) == 101
    assert tuple(meta["size"]) == (W, H)
    assert meta["fps"] == pytest.approx(walk.fps, rel=1e-3)
    scene = bvhrender.prepare(walk, SMALL)
    bg = draw(renderer, without_figures(scene.frame(0))).astype(np.int16)
    for f in frames:
        m = figure_mask(f, bg)
        assert m[4:-4, 4:-4].sum() > 20  # the skeleton is there...
        border = np.ones_like(m)
        border[3:-3, 3:-3] = False
        assert not (m & border).any()  # ...and inside the frame
    assert all(np.abs(a.astype(int) - b).mean() > 0.05 for a, b in zip(frames, frames[1:]))


def test_progress_is_reported_frame_by_frame(tmp_path, walk, renderer):
    calls = []
    bvhrender.render(walk[:7], tmp_path / "a.mp4", SMALL, renderer=renderer, progress=lambda d, t: calls.append((d, t)))
    assert calls == [(n, 7) for n in range(1, 8)]


def test_cached_background_matches_a_full_redraw(walk, renderer):
    """Restoring only the touched rectangle must leave exactly the pixels a fresh frame has."""
    seq = list(bvhrender.frames(walk, SMALL, renderer=renderer, label=True))
    for k in (0, 37, 100):
        alone = next(bvhrender.frames(walk, SMALL, indices=[k], renderer=renderer, label=True))
        np.testing.assert_array_equal(seq[k], alone)


def test_each_style_draws_something_different(walk, renderer):
    images = {s: next(bvhrender.frames(walk, SMALL, style=s, indices=[50], renderer=renderer)) for s in STYLES}
    for i, a in enumerate(STYLES):
        for b in STYLES[i + 1 :]:
            assert np.abs(images[a].astype(int) - images[b]).max(axis=2).astype(bool).sum() > 30, (a, b)


@pytest.mark.parametrize("style", STYLES)
@pytest.mark.parametrize("path, frame", GOLDEN_CASES, ids=["walk", "zombie"])
def test_golden(path, frame, style, renderer):
    image = next(bvhrender.frames(path, GOLDEN_OPTIONS, style=style, indices=[frame], renderer=renderer))
    golden = GOLDEN / f"{path.stem}_{style.replace('+', '_')}_{frame}.png"
    if os.environ.get("BVHRENDER_UPDATE_GOLDEN"):
        iio.imwrite(golden, image)
    c = imagediff.compare(iio.imread(golden), image)
    assert c.passed, f"score {c.score:.5f} for {golden.name}"


def _camera_step(cam, point, pixels, height):
    """A world-space step that moves ``point`` sideways on screen by ``pixels``."""
    right = np.cross(cam.target - cam.eye, cam.up)
    right /= np.linalg.norm(right)
    return right * pixels * np.linalg.norm(point - cam.eye) * 2 * np.tan(np.radians(cam.fov_y) / 2) / height


def _moved_joint_frame(path, frame, joint, pixels, renderer):
    """The golden frame with one joint's drawing shifted sideways on screen by ``pixels``."""
    scene = bvhrender.prepare(path, GOLDEN_OPTIONS)
    f = scene.frame(frame)
    t = f.tiles[0]
    p = scene.positions(0, [frame])[0, scene.clips[0].skeleton.index(joint)]
    step = _camera_step(t.camera, p, pixels, GOLDEN_OPTIONS.height)
    rows = t.rows.copy()
    for ends in (slice(0, 3), slice(4, 7)):  # every ball and bone end at that joint
        hit = np.all(np.abs(rows[:, ends] - p) < 1e-3 * t.stage.size, axis=1)
        rows[hit, ends] += step.astype(np.float32)
    return draw(renderer, dataclasses.replace(f, tiles=(dataclasses.replace(t, rows=rows),)))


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
    f = bvhrender.prepare(path, GOLDEN_OPTIONS).frame(frame)
    cam = f.tiles[0].camera
    half_pixel = _camera_step(cam, cam.target, 0.5, GOLDEN_OPTIONS.height)
    moved = dataclasses.replace(f.tiles[0], camera=cam.shifted(half_pixel))
    shifted = draw(renderer, dataclasses.replace(f, tiles=(moved,)))
    assert np.abs(shifted.astype(int) - golden).max() > 20
    noise = np.random.default_rng(0).integers(-6, 7, shifted.shape)
    assert imagediff.compare(golden, np.clip(shifted + noise, 0, 255).astype(np.uint8)).passed
    image = next(bvhrender.frames(path, GOLDEN_OPTIONS, indices=[frame], renderer=renderer, msaa=4))
    assert imagediff.compare(golden, image).passed


def test_follow_camera_keeps_the_figure_in_view(walk, renderer):
    opts = SMALL.replace(camera="follow")
    scene = bvhrender.prepare(walk, opts)
    positions = scene.positions(0, range(scene.length))
    for frame in scene.frames():
        px = frame.tiles[0].camera.project(positions[frame.index], W, H)
        assert (px[:, 0] > 0).all() and (px[:, 0] < W).all() and (px[:, 1] > 0).all() and (px[:, 1] < H).all()
    first, last = (next(bvhrender.frames(walk, opts, indices=[k], renderer=renderer)) for k in (0, 100))
    # the camera rides along: the figure stays near the middle while the floor scrolls under it
    assert np.abs(last.astype(np.int16) - first)[H // 2 :].max() > 20


def test_follow_camera_scrolls_the_floor_and_caches_it_exactly(walk, renderer):
    """Under a follow camera the grid moves with the world; the incrementally drawn frames (base
    reused, grid and touched rectangles redrawn) equal frames drawn on their own."""
    opts = SMALL.replace(camera="follow")
    seq = list(bvhrender.frames(walk, opts, renderer=renderer))
    for k in (3, 50, 100):
        alone = next(bvhrender.frames(walk, opts, indices=[k], renderer=renderer))
        np.testing.assert_array_equal(seq[k], alone)
    scene = bvhrender.prepare(walk, opts)
    floors = [draw(renderer, without_figures(scene.frame(k))).astype(np.int16) for k in (0, 100)]
    assert np.abs(floors[0] - floors[1]).max() > 20


def test_side_by_side_draws_every_tiles_figure(walk, renderer):
    """Each tile holds its own clip's figure: leaving one tile's figure out changes that tile,
    and only that tile (a layout that dropped a clip fails here)."""
    zombie = bvhrender.load(ZOMBIE)
    frame = bvhrender.prepare([walk, zombie], RenderOptions(width=320, height=120)).frame(10)
    assert len(frame.tiles) == 2
    full = draw(renderer, frame)
    for i, t in enumerate(frame.tiles):
        x, y, w, h = t.viewport
        gone = figure_mask(full, draw(renderer, without_figures(frame, tiles={i})).astype(np.int16))
        inside = gone[:, x : x + w].sum()
        assert inside > 100, (i, inside)
        assert gone.sum() == inside  # the other tile is untouched


def test_overlay_draws_every_clip_where_its_joints_are(walk, renderer):
    """Two clips in one scene (the walk, and the walk 40 frames on), the second in the palette's
    first colour: its capsules cover the pixels around its projected joints, so an overlay that
    drew only its first clip fails."""
    scene = bvhrender.prepare([walk, walk[40:]], RenderOptions(width=240, height=180, layout="overlay"))
    frame = scene.frame(20)
    (t,) = frame.tiles
    second = np.all(np.isclose(t.rows[:, 8:11], parse_color("#5aa9e6"), atol=1e-6), axis=1)
    assert second.sum() == len(scene.figures[1])
    full = draw(renderer, frame)
    alone = draw(renderer, dataclasses.replace(frame, tiles=(dataclasses.replace(t, rows=t.rows[~second]),)))
    ys, xs = np.nonzero(figure_mask(full, alone.astype(np.int16)))
    assert len(ys) > 50
    px = t.camera.project(scene.positions(1, [20])[0], 240, 180)
    assert (px[:, 0] >= xs.min() - 3).all() and (px[:, 0] <= xs.max() + 3).all()
    assert (px[:, 1] >= ys.min() - 3).all() and (px[:, 1] <= ys.max() + 3).all()


def test_gif_and_png_sequence(tmp_path, walk, renderer):
    short = walk[:6]
    bvhrender.render(short, tmp_path / "a.gif", SMALL, renderer=renderer)
    assert iio.imread(tmp_path / "a.gif", index=None).shape[0] == 6
    bvhrender.render(short, tmp_path / "f%03d.png", SMALL, renderer=renderer)
    assert sorted(p.name for p in tmp_path.glob("f*.png")) == [f"f{i:03d}.png" for i in range(6)]


def test_a_shorter_rerender_replaces_the_whole_sequence(tmp_path, walk, renderer):
    """The frames the pattern names are the target: a re-render replaces them all, a shorter one
    too, and files the pattern does not name are left alone."""
    (tmp_path / "notes.txt").write_text("mine")
    (tmp_path / "f0001.png.bak").write_text("mine too")
    bvhrender.render(walk[:8], tmp_path / "f%04d.png", SMALL, renderer=renderer)
    bvhrender.render(walk[:3], tmp_path / "f%04d.png", SMALL, renderer=renderer)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f0000.png", "f0001.png", "f0001.png.bak", "f0002.png",
                                                          "notes.txt"]


def test_a_still_with_start_alone_is_that_frame(tmp_path, walk, renderer):
    out = tmp_path / "still.png"
    bvhrender.render(walk, out, SMALL, renderer=renderer, start=40)
    expected = next(bvhrender.frames(walk, SMALL, start=40, indices=[0], renderer=renderer))  # the video's first
    np.testing.assert_array_equal(iio.imread(out)[..., :3], expected)
    with pytest.raises(OutputError, match="one image"):
        bvhrender.render(walk, out, SMALL, renderer=renderer)


def test_label_changes_only_the_corner(walk, renderer):
    plain = next(bvhrender.frames(walk, SMALL, indices=[5], renderer=renderer))
    labelled = next(bvhrender.frames(walk, SMALL, indices=[5], renderer=renderer, label=True))
    diff = np.abs(plain.astype(int) - labelled).max(axis=2) > 0
    assert diff[:20].any() and not diff[30:].any()


@pytest.mark.parametrize("background, dark_text", [("#202328", False), ("white", True), ("#d8d8d0", True)])
def test_labels_are_dark_on_a_light_background_and_light_on_a_dark_one(walk, renderer, background, dark_text):
    """On --bg white the light text with its dark shadow read faintly: there it is dark, with no
    shadow to thicken it, and the frame shows it."""
    from bvhrender.labels import DARK_TEXT, TEXT_COLOR

    frame = bvhrender.prepare(walk, SMALL, label=True, title="a title", background=background).frame(5)
    assert {(lab.color, lab.shadow) for lab in frame.labels} == ({(DARK_TEXT, 0)} if dark_text else {(TEXT_COLOR, 1)})
    options = dict(indices=[5], renderer=renderer, background=background)
    plain = next(bvhrender.frames(walk, SMALL, **options)).astype(int)
    text = next(bvhrender.frames(walk, SMALL, label=True, **options)).astype(int)
    assert (np.abs(plain - text).max(axis=2)[:20] > 100).sum() > 30


@pytest.mark.parametrize("output, options, error", [
    ("out.avi", {}, OutputError),
    ("missing/out.mp4", {}, OutputError),
    ("out.mp4", {"start": 5000}, OptionError),
    ("out.mp4", {"width": 162, "height": 121}, OptionError),
    ("out.gif", {"fps": 60}, OptionError),
    ("fr%300d.png", {}, OutputError),
    ("fr%99999999999d.png", {}, OutputError),
    ("out.mp4", {"distance": 1e-300, "camera": "fixed"}, OptionError),
    ("out.mp4", {"distance": 1e300, "camera": "fixed"}, OptionError),
])
def test_errors_leave_the_target_untouched(tmp_path, walk, renderer, output, options, error):
    target = tmp_path / output
    if target.parent.is_dir() and "%" not in output:
        target.write_bytes(b"an earlier good video")
    with pytest.raises(error) as info:
        bvhrender.render(walk, target, SMALL.replace(**options), renderer=renderer)
    assert isinstance(info.value, BVHRenderError) and "\n" not in str(info.value)
    if target.parent.is_dir() and "%" not in output:
        assert target.read_bytes() == b"an earlier good video"
        assert sorted(p.name for p in tmp_path.iterdir()) == [target.name]
    elif target.parent.is_dir():
        assert list(tmp_path.iterdir()) == []


def test_an_output_that_is_an_input_is_refused(tmp_path):
    clip = tmp_path / "in.mp4"
    clip.write_bytes(WALK.read_bytes())  # a BVH file with an unlucky name
    with pytest.raises(OutputError, match="overwrite the input"):
        bvhrender.render(clip, clip, SMALL)
    assert clip.read_bytes() == WALK.read_bytes()
    (tmp_path / "00003.png").write_bytes(WALK.read_bytes())
    with pytest.raises(OutputError, match="overwrite the input"):
        bvhrender.render(tmp_path / "00003.png", tmp_path / "%05d.png", SMALL)


def test_msaa_beyond_the_device_is_refused_before_any_work(tmp_path, walk, renderer):
    if renderer.max_samples >= 8:
        pytest.skip(f"{renderer.renderer} supports 8 samples")
    out = tmp_path / "a.mp4"
    with pytest.raises(OptionError, match="at most") as info:
        bvhrender.render(walk, out, SMALL, msaa=8)
    assert info.value.field == "msaa" and not out.exists()


def test_an_open_frames_iterator_keeps_its_size(walk, renderer):
    """Frames of one render keep their size while another render uses the same renderer."""
    it = bvhrender.frames(walk, SMALL, renderer=renderer, indices=[0, 1, 2])
    first = next(it)
    next(bvhrender.frames(walk, SMALL.replace(width=96, height=64), renderer=renderer, indices=[0]))
    rest = list(it)
    assert first.shape == rest[0].shape == rest[1].shape == (H, W, 3)
    np.testing.assert_array_equal(rest[0], next(bvhrender.frames(walk, SMALL, renderer=renderer, indices=[1])))


def test_clips_with_different_up_axes_stand_up_side_by_side(renderer):
    """The Z-up zombie beside the Y-up walk: each tile frames its own figure upright."""
    scene = bvhrender.prepare([WALK, ZOMBIE], SMALL)
    assert scene.up == "y"
    pose = scene.positions(1, [20])[0]
    extent = np.ptp(pose, axis=0)
    assert extent[1] == extent.max()  # tall along the scene's Y
    assert draw(renderer, scene.frame(20)).shape == (H, W, 3)


def test_far_from_the_origin_renders_as_at_the_origin(renderer):
    """A capture a hundred million units from the origin: float32 would smear it, so the scene
    moves it near the origin first; the picture is the one of the same capture at the origin."""
    lines = WALK.read_text().splitlines()
    at = next(i for i, ln in enumerate(lines) if ln.strip().startswith("OFFSET"))  # the root's
    x, y, z = (float(v) for v in lines[at].split()[1:4])
    lines[at] = f"OFFSET {x + 1e8} {y} {z + 3e7}"
    far = bvhrender.loads("\n".join(lines) + "\n", positions="add")
    near = next(bvhrender.frames(WALK, SMALL, indices=[30], renderer=renderer, positions="add"))
    away = next(bvhrender.frames(far, SMALL, indices=[30], renderer=renderer))
    assert imagediff.compare(near, away).passed


def test_frames_rejects_bad_input_before_the_first_frame(walk):
    with pytest.raises(OptionError):
        bvhrender.frames(walk, SMALL, start=5000)  # not iterated: the error is eager
    with pytest.raises(OptionError) as info:
        bvhrender.frames(walk, SMALL, indices=[101])
    assert info.value.field == "indices"
    with pytest.raises(OptionError, match="did you mean 'width'"):
        bvhrender.frames(walk, SMALL, wdth=3)


def test_zero_frame_clip_is_a_clear_error(tmp_path):
    text = WALK.read_text()
    head = text[: text.index("Frames:")]
    path = tmp_path / "clip.bvh"
    path.write_text(head + "Frames: 0\nFrame Time: 0.0333333\n")
    out = tmp_path / "clip.mp4"
    with pytest.raises(RenderError, match=r"clip\.bvh: no frames to render \(Frames: 0\)"):
        bvhrender.render(path, out, SMALL)
    with pytest.raises(RenderError, match="no frames to render"):
        bvhrender.frames(path, SMALL)
    assert not out.exists()


@pytest.mark.parametrize("fps, expected", [(None, 50), (50, 50), (25, 25)])
def test_gif_of_a_120fps_clip_plays_in_real_time(tmp_path, walk, renderer, fps, expected):
    """Browsers slow GIF delays under 2 cs to 10 cs: unasked, a fast clip goes out at 50 fps."""
    clip = walk[:25].resample(120.0)  # one second
    out = tmp_path / "fast.gif"
    bvhrender.render(clip, out, SMALL.replace(width=64, height=48, fps=fps), renderer=renderer)
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(out))
    assert frames == pytest.approx(expected, abs=2)
    assert seconds == pytest.approx(1.0, abs=0.05)


def test_a_clip_faster_than_any_output_plays_at_the_highest_rate(tmp_path, renderer):
    """Frame Time 1e-5 (100,000 fps): rendered at 1000 fps, the most an MP4 here holds, over the
    capture's own span (not as 0 fps, or one frame per capture frame)."""
    text = WALK.read_text()
    head = text[: text.index("Frame Time:")]
    body = text[text.index("Frame Time:") :].split("\n", 1)[1]
    fast = bvhrender.loads(head + "Frame Time: 0.00001\n" + body)
    out = tmp_path / "fast.mp4"
    stats = bvhrender.render(fast, out, SMALL, renderer=renderer)
    ffmpeg = imageio_ffmpeg.get_ffmpeg_exe()
    probe = subprocess.run([ffmpeg, "-hide_banner", "-i", str(out)], capture_output=True, text=True)
    assert re.search(r"Video: h264 .* 1k fps", probe.stderr)  # ffmpeg's way of writing 1000
    assert stats.frames == len(decode(out)[1]) == int((len(fast) - 1) * 1e-5 * 1000) + 1


def test_gif_faster_than_browsers_play_is_refused_before_any_work(tmp_path):
    out = tmp_path / "fast.gif"
    # a clip that does not exist: the refusal must come before anything is loaded
    with pytest.raises(OptionError, match=r"GIF plays at most 50 fps") as info:
        bvhrender.render(tmp_path / "missing.bvh", out, SMALL.replace(fps=51))
    assert info.value.field == "fps" and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("camera", ["fit", "follow"])
def test_the_mp4_shows_the_frames_rendered(tmp_path, walk, renderer, camera):
    """Decoded, the MP4 (yuv420p made on the GPU, converted only where frames change) is the
    rendered frames: at most a few levels of compression off, with no stale colour anywhere."""
    opts = SMALL.replace(camera=camera, crf=0, label=True, end=40)
    bvhrender.render(walk, tmp_path / "a.mp4", opts, renderer=renderer)
    _, decoded = decode(tmp_path / "a.mp4")
    for image, shown in zip(bvhrender.frames(walk, opts, renderer=renderer), decoded):
        off = np.abs(image.astype(int) - shown).max(axis=2)
        assert (off > 48).mean() < 0.002, (off > 48).mean()
