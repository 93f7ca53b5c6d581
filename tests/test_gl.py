"""The GL package on its own: frames in, pixels out, through real EGL (llvmpipe here)."""

import dataclasses

import numpy as np
import pytest

import bvhrender
from bvhrender import gl, yuv
from bvhrender.errors import OptionError, RenderError
from bvhrender.gl import background, platform
from bvhrender.gl.background import footprints
from bvhrender.options import RenderOptions

from conftest import WALK, ZOMBIE

SMALL = RenderOptions(width=160, height=120)
SMALL_SIZE = (SMALL.width, SMALL.height)


@pytest.mark.parametrize("camera, layout, count, grid", [
    ("fit", "side", 1, True), ("follow", "side", 1, True), ("follow", "side", 1, False), ("fit", "side", 2, True),
    ("follow", "overlay", 2, True), ("fit", "overlay", 2, True)])
def test_gpu_yuv_matches_the_reference_conversion_frame_after_frame(camera, layout, count, grid, renderer):
    """Every frame of a sequence, converted only where it changed, is the reference conversion
    of the whole frame: the MP4's pixels, with labels, floors that scroll (or, without grid
    lines, slide unchanged under the camera), several clips (two tiles: rectangles far apart,
    converted apiece), and one renderer going on to the next render (as a batch worker's does)."""
    for path in (WALK, ZOMBIE):
        clips = [path] * count
        scene = bvhrender.prepare(clips, width=96, height=72, label=True, camera=camera, layout=layout, end=30,
                                  grid=grid)
        for frame in scene.frames():
            renderer.draw(frame)
            got = renderer.yuv420p().astype(int)
            assert np.abs(got - yuv.from_rgb(renderer.rgba())).max() <= 1, (path.name, frame.index)


@pytest.mark.parametrize("bg", ["#16181d", "#e8e8e8"])
def test_grid_lines_change_no_pixel_past_their_reach(walk, renderer, monkeypatch, bg):
    """The grid is drawn only over the rows up to GRID_REACH fog radii, where its lines have
    faded to nothing: drawn over all rows, under a moving camera, every frame is the same."""
    scene = bvhrender.prepare(walk, width=480, height=360, camera="follow", background=bg, end=12)
    shown = []
    for frame in scene.frames():
        renderer.draw(frame)
        shown.append(renderer.rgb())
    monkeypatch.setattr(background, "GRID_REACH", 50.0)
    with gl.Renderer(480, 360) as everywhere:
        for frame, seen in zip(scene.frames(), shown):
            everywhere.draw(frame)
            np.testing.assert_array_equal(everywhere.rgb(), seen)


@pytest.mark.parametrize("width, height", [(100, 74), (52, 38)])
def test_gpu_yuv_takes_widths_of_four_modulo_eight(width, height, renderer):
    """The conversion works in 4x2 blocks, so a width of 4 modulo 8 is converted on the GPU too
    (half blocks of chroma texels at the right edge are where it would go wrong)."""
    scene = bvhrender.prepare(WALK, width=width, height=height, camera="follow", end=20)
    for frame in scene.frames():
        renderer.draw(frame)
        assert renderer.yuv_ok
        got = renderer.yuv420p().astype(int)
        assert np.abs(got - yuv.from_rgb(renderer.rgba())).max() <= 1, frame.index


@pytest.mark.parametrize("path, camera", [(WALK, "fit"), (ZOMBIE, "fit"), (WALK, "follow")])
def test_everything_drawn_lies_in_the_footprint(path, camera, renderer):
    """The footprint (the rectangle restored and converted each frame) holds every pixel the
    figure and its shadows change: the Python bound and the shaders' reach agree."""
    scene = bvhrender.prepare(path, SMALL, camera=camera)
    for k in (0, scene.length // 2, scene.length - 1):
        frame = scene.frame(k)
        renderer.draw(frame)
        with_figure = renderer.rgb().astype(int)
        empty = dataclasses.replace(frame.tiles[0], rows=frame.tiles[0].rows[:0])
        renderer.draw(dataclasses.replace(frame, tiles=(empty,)))
        changed = np.abs(with_figure - renderer.rgb()).max(axis=2) > 0
        (x0, y0, x1, y1), = footprints(frame.tiles[0])
        inside = np.zeros_like(changed)
        inside[y0:y1, x0:x1] = True
        assert changed.any() and not (changed & ~inside).any(), k
        assert (x1 - x0) * (y1 - y0) < 0.8 * changed.size  # and it is a bound, not the frame


def test_a_floor_without_grid_lines_is_the_same_under_a_moving_camera(renderer):
    """--no-grid: what a follow camera slides over looks the same from every frame (so a frame
    changes only where its figure is); with grid lines the floor moves."""
    for grid in (True, False):
        scene = bvhrender.prepare(WALK, SMALL, camera="follow", grid=grid)
        floors = []
        for k in (10, scene.length - 10):
            frame = scene.frame(k)
            assert frame.tiles[0].camera.eye.tolist() != scene.frame(10).tiles[0].camera.eye.tolist() or k == 10
            empty = dataclasses.replace(frame.tiles[0], rows=frame.tiles[0].rows[:0])
            renderer.draw(dataclasses.replace(frame, tiles=(empty,)))
            floors.append(renderer.rgb().astype(int))
        moved = np.abs(floors[0] - floors[1]).max()
        assert (moved > 4) if grid else (moved == 0), grid


def test_a_floor_without_grid_lines_still_stands_out_from_the_sky(renderer):
    """Without its lines the floor is a larger step from the sky, so that where the fog is
    thinnest, under the figure, it reads as the ground (it was once the 11 levels the floor
    between lines is, a floor one hardly saw)."""
    frame = bvhrender.prepare(WALK, SMALL, camera="fit", grid=False).frame(0)
    t = frame.tiles[0]
    renderer.draw(dataclasses.replace(frame, tiles=(dataclasses.replace(t, rows=t.rows[:0]),)))
    image = renderer.rgb().astype(int).sum(axis=2) / 3
    x, y, _ = t.camera.project(np.asarray(t.centre)[None], *t.viewport[2:])[0]
    assert image[int(y) - 2 : int(y) + 3, int(x) - 2 : int(x) + 3].mean() - image[0].mean() > 25


def test_two_clips_in_one_view_are_bounded_apart(renderer):
    """Two figures in one view (--layout overlay) get a rectangle each, and each holds every
    pixel its own figure and shadows change: what lies between them is not restored and
    converted for nothing."""
    frame = bvhrender.prepare([WALK, ZOMBIE], SMALL, layout="overlay").frame(20)
    t = frame.tiles[0]
    rects = footprints(t)
    assert len(rects) == 2 and len(t.apart) == 2
    renderer.draw(dataclasses.replace(frame, tiles=(dataclasses.replace(t, rows=t.rows[:0], apart=()),)))
    empty = renderer.rgb().astype(int)
    for rows, (x0, y0, x1, y1) in zip(t.apart, rects):
        renderer.draw(dataclasses.replace(frame, tiles=(dataclasses.replace(t, rows=rows, apart=()),)))
        changed = np.abs(renderer.rgb() - empty).max(axis=2) > 0
        inside = np.zeros_like(changed)
        inside[y0:y1, x0:x1] = True
        assert changed.any() and not (changed & ~inside).any()


@pytest.mark.parametrize("clips, options", [
    ([WALK], dict(camera="follow")), ([WALK, ZOMBIE], dict(layout="overlay")),
    ([WALK, ZOMBIE], dict(layout="side", camera="follow")), ([WALK], dict(style="body", camera="fit")),
    ([WALK], dict(trail=("root", "feet"), contacts=True, camera="follow"))])
def test_the_scenes_bounds_for_a_chunk_are_each_frames_own(clips, options):
    """The footprints a scene works out for a whole chunk of frames at once are those of each
    frame's tile on its own (the renderer's, for a tile made or copied by hand, which carries
    none): per clip, sliding cameras, a body's shadow casters, overlays whose undrawn rows are
    left out."""
    scene = bvhrender.prepare(clips, SMALL, **options)
    for frame in scene.frames(range(0, scene.length, 5)):
        for t in frame.tiles:
            copy = dataclasses.replace(t)
            assert t.bounds is not None and len(t.bounds) == len(t.apart or (t.rows,)) and copy.bounds is None
            assert footprints(t) == footprints(copy), frame.index


@pytest.mark.parametrize("clips, options, share", [
    # four columns of samples: the figures come over their captions
    (["samples"], dict(layout="grid", columns=4, width=640, height=480, camera="follow"), 0.8),
    ([WALK, ZOMBIE], dict(layout="side", label=True, title="a title over both tiles", width=320, height=240), 0.1)])
def test_fixed_labels_kept_in_the_background_look_as_drawn_each_frame(tmp_path, clips, options, share, renderer,
                                                                      monkeypatch):
    """Names and captions, the same every frame, are kept in the cached background and drawn
    only where a figure comes over them (taken off first, so they never blend over themselves):
    every frame is the frame with all its labels drawn afresh, and fewer are drawn."""
    from bvhrender.gl.background import Background

    from motion_synth import mdm_results

    if clips == ["samples"]:
        clips = [tmp_path / "results.npy"]
        np.save(clips[0], mdm_results(samples=5, repetitions=2, frames=40))
    scene = bvhrender.prepare(clips, SMALL.replace(**options))
    drawn, taken_off = [], []
    label, unlabel = renderer._passes.label, Background.unlabel
    monkeypatch.setattr(renderer._passes, "label", lambda lab, rect: (drawn.append(lab.fixed), label(lab, rect)))
    monkeypatch.setattr(Background, "unlabel", lambda self, target, rects: (taken_off.extend(rects),
                                                                            unlabel(self, target, rects)))
    with gl.Renderer(*SMALL_SIZE) as each:
        for frame in scene.frames():
            renderer.draw(frame)
            afresh = tuple(dataclasses.replace(lab, fixed=False) for lab in frame.labels)
            each.draw(dataclasses.replace(frame, labels=afresh))
            np.testing.assert_array_equal(renderer.rgb(), each.rgb())
    fixed = sum(lab.fixed for lab in frame.labels) * scene.length
    assert fixed > 0 and sum(drawn) < share * fixed, (sum(drawn), fixed)
    assert taken_off or share < 0.5  # the grid's figures do come over their captions


@pytest.mark.parametrize("camera", ["fit", "follow"])
def test_a_title_that_changes_partway_costs_what_one_title_does(renderer, monkeypatch, camera):
    """A title per frame, while it stays the same, costs what one title does (kept in the cached
    background where that one is); where it changes the base is made anew (the floor drawn
    again) once. Every frame looks as drawn afresh."""
    passes = renderer._passes
    ground, label = passes.ground, passes.label
    counts = {"ground": 0, "label": 0}
    monkeypatch.setattr(passes, "ground", lambda t: (counts.update(ground=counts["ground"] + 1), ground(t)))
    monkeypatch.setattr(passes, "label", lambda lab, rect: (counts.update(label=counts["label"] + 1),
                                                            label(lab, rect)))

    def cost(title) -> tuple[int, int]:
        counts.update(ground=0, label=0)
        options = SMALL.replace(width=320, height=240, title=title, end=20, camera=camera)  # clear of the figure
        with gl.Renderer(320, 240) as each:
            for frame in bvhrender.prepare(WALK, options).frames():
                renderer.draw(frame)
                each.draw(dataclasses.replace(frame, labels=tuple(dataclasses.replace(lab, fixed=False)
                                                                  for lab in frame.labels)))
                np.testing.assert_array_equal(renderer.rgb(), each.rgb())
        return counts["ground"], counts["label"]

    one = cost("a person walks")
    partway = cost(("a person walks",) * 10 + ("then waves",) * (len(bvhrender.load(WALK)) - 10))
    assert one[1] < 5 and partway == (one[0] + 1, one[1] + 1), (one, partway)  # kept, not drawn every frame


def test_shadows_reach_as_far_as_the_bound_says(walk, renderer):
    """With the bound shrunk to the capsules alone, shadow pixels fall outside it: the shadow
    part of the footprint is needed, so the test above would catch a shader reaching further."""
    frame = bvhrender.prepare(walk, SMALL, floor="lowest").frame(50)  # the floor under every foot: room below
    t = frame.tiles[0]
    renderer.draw(frame)
    with_figure = renderer.rgb().astype(int)
    renderer.draw(dataclasses.replace(frame, tiles=(dataclasses.replace(t, rows=t.rows[:0]),)))
    changed = np.abs(with_figure - renderer.rgb()).max(axis=2) > 0
    px = t.camera.project(np.concatenate([t.rows[:, 0:3], t.rows[:, 4:7]]), 160, 120)
    below = changed[int(px[:, 1].max()) + 3 :]  # rows under the lowest capsule end: shadow only
    assert below.any()


def test_missing_egl_is_one_line_naming_the_packages(monkeypatch):
    monkeypatch.setattr(platform, "LIBEGL", "libEGL-not-here.so.1")
    with pytest.raises(RenderError) as info:
        gl.Renderer(64, 48)
    message = str(info.value)
    assert "libEGL-not-here.so.1" in message and "libegl1 libegl-mesa0 libgl1-mesa-dri" in message
    assert "\n" not in message


def test_devices_are_listed_and_chosen():
    count = platform.device_count()
    assert count >= 1  # llvmpipe is a device of its own
    with gl.Renderer(64, 48, device=count - 1) as r:
        assert r.device == count - 1 and r.max_samples >= 1
    with pytest.raises(OptionError, match="no EGL device") as info:
        gl.Renderer(64, 48, device=count)
    assert info.value.field == "device"


@pytest.mark.parametrize("value, ok", [("0", True), ("", True), (" 0 ", True), ("gpu", False), ("-1", False)])
def test_the_device_variable(monkeypatch, value, ok):
    monkeypatch.setenv(platform.DEVICE_VARIABLE, value)
    if ok:
        with gl.Renderer(64, 48) as r:
            assert r.device == (None if not value.strip() else int(value))
    else:
        with pytest.raises(OptionError, match=platform.DEVICE_VARIABLE):
            gl.Renderer(64, 48)


def test_a_renderer_draws_frames_of_any_size(walk, renderer):
    for w, h in ((96, 64), (160, 120), (96, 64)):
        renderer.draw(bvhrender.prepare(walk, width=w, height=h).frame(3))
        assert renderer.rgb().shape == (h, w, 3)


def test_a_capsules_ends_are_the_spheres_there(walk, renderer):
    """The impostors' ray cast: each end of a capsule lying across the view and away from it
    shades as the sphere of its radius there does (its caps are those spheres), and its middle
    is drawn too."""
    from bvhrender.frame import ROW

    frame = bvhrender.prepare(walk, SMALL, camera="fit").frame(0)
    tile = frame.tiles[0]
    cam, size = tile.camera, tile.stage.size
    right, radius = cam.view()[0, :3], 0.15 * size
    across = (right + 0.2 * cam.view()[2, :3]) * 0.25 * size  # to the right and a little away
    ends = cam.target - across, cam.target + across

    def shot(a, b, alpha=1.0):
        row = np.zeros((1, ROW), np.float32)
        row[0, 0:3], row[0, 3], row[0, 4:7], row[0, 8:12] = a, radius, b, (0.9, 0.9, 0.9, alpha)
        renderer.draw(dataclasses.replace(frame, tiles=(dataclasses.replace(tile, rows=row),)))
        return renderer.rgb().astype(int)

    capsule, empty = shot(*ends), shot(*ends, alpha=0.0)
    for end, outward in zip(ends, (-1, 1)):
        sphere = shot(end, end)
        x, y = cam.project(end, *SMALL_SIZE)[:2]
        reach = cam.project(end + outward * radius * right, *SMALL_SIZE)[0] - x  # the sphere's radius in pixels
        near, far = sorted(int(round(x + f * reach)) for f in (0.3, 0.7))  # past the axis's end, inside the rim
        cap = (slice(int(round(y)) - 1, int(round(y)) + 2), slice(near, far + 1))
        assert np.abs(sphere[cap] - empty[cap]).max() > 40  # the sphere is there
        assert np.abs(sphere[cap] - capsule[cap]).max() <= 2  # and the capsule's end is it
    x, y = (int(round(v)) for v in cam.project(cam.target, *SMALL_SIZE)[:2])
    assert np.abs(capsule[y, x] - empty[y, x]).max() > 40


def test_tiles_taking_turns_draw_as_each_one_drawn_first(walk):
    """Side-by-side tiles alternate their cameras every frame, and what their uniforms share
    with a camera's base (a follow camera's shifts share one) is kept for the last few: a tile
    whose camera comes back with another viewport or stage must get its own, and a follow
    camera where it has moved, so every frame looks as it does drawn first by a fresh renderer."""
    scene = bvhrender.prepare([walk, ZOMBIE], width=160, height=60, layout="side", camera="fit")
    first, second = scene.frame(10).tiles
    moved = dataclasses.replace(second, camera=first.camera)  # the first tile's camera, the second's place
    thinner = dataclasses.replace(first, stage=dataclasses.replace(first.stage, min_px=4.0))
    frames = [scene.frame(k) for k in (10, 20, 30)]
    frames += [dataclasses.replace(frames[0], tiles=(first, moved)), dataclasses.replace(frames[0], tiles=(thinner,))]
    following = bvhrender.prepare([walk, ZOMBIE], width=160, height=60, layout="side", camera="follow")
    frames += [following.frame(k) for k in (10, 40, 70)]
    assert frames[-1].tiles[0].camera.base is frames[-2].tiles[0].camera.base
    with gl.Renderer(16, 16) as kept:
        seen = []
        for frame in frames:
            kept.draw(frame)
            seen.append(kept.rgb())
    for frame, image in zip(frames, seen):
        with gl.Renderer(16, 16) as fresh:
            fresh.draw(frame)
            np.testing.assert_array_equal(image, fresh.rgb())
    assert np.abs(seen[3].astype(int) - seen[0]).max() > 40  # the moved tile shows its own view
    assert np.abs(seen[4].astype(int) - seen[0]).max() > 40  # and thicker sticks show
    assert np.abs(seen[7].astype(int) - seen[6]).max() > 40  # the follow camera moved on


def test_renderers_sharing_a_thread_each_draw_their_own_frames(walk, renderer):
    """A render that makes (and releases) its own context, or a second Renderer, must not leave
    the first one drawing into a context that is no longer current."""
    frame = bvhrender.prepare(walk, SMALL).frame(20)
    renderer.draw(frame)
    before = renderer.rgb()
    with gl.Renderer(96, 64) as other:
        other.draw(bvhrender.prepare(walk, width=96, height=64).frame(20))
        renderer.draw(frame)
        assert other.rgb().shape == (64, 96, 3)
    np.testing.assert_array_equal(renderer.rgb(), before)
    renderer.draw(frame)
    np.testing.assert_array_equal(renderer.rgb(), before)


@pytest.mark.parametrize("views", [None, ("front", "top")])
def test_a_moving_grid_converted_line_by_line_gives_the_frames_yuv(walk, renderer, views):
    """A follow camera redraws and converts only its grid lines: every frame's yuv420p bytes
    must still be the whole frame's (against the CPU conversion of its pixels, every frame;
    byte for byte against a renderer that converts the frame whole)."""
    scene = bvhrender.prepare(walk, SMALL, camera="follow", views=views)
    with gl.Renderer(*SMALL_SIZE) as fresh:
        for frame in scene.frames():
            renderer.draw(frame)
            got = renderer.yuv420p().copy()
            expected = yuv.from_rgb(renderer.rgb())
            assert np.abs(got.astype(int) - expected).max() <= 2, frame.index
            if frame.index % 40 == 7:
                fresh.resize(SMALL_SIZE[0] + 8, SMALL_SIZE[1])  # a new size: every cache and byte made anew
                fresh.resize(*SMALL_SIZE)
                fresh.draw(frame)
                np.testing.assert_array_equal(fresh.yuv420p(), got)
                np.testing.assert_array_equal(fresh.rgb(), renderer.rgb())


def test_calls_given_no_renderer_share_one_per_thread_and_free_large_frames(walk, tmp_path):
    """render, frames, sheet and onion without a renderer draw with the thread's kept one (a
    context made per call leaked ~0.1 MB in the driver), which frees a large frame's buffers after
    each call; another thread gets its own; a released renderer says so."""
    import threading

    from bvhrender.sheet import write_sheet

    kept = gl.shared()
    first = next(bvhrender.frames(walk[:3], width=64, height=48))
    bvhrender.render(walk[:3], tmp_path / "a.gif", width=64, height=48)
    write_sheet(walk, tmp_path / "s.png", RenderOptions(width=64, height=48), count=2)
    bvhrender.onion(walk, width=2400, height=1800, count=2)
    assert gl.shared() is kept and kept.ctx is not None and kept.width * kept.height <= 16 * 16
    with gl.Renderer(64, 48) as own:  # a renderer of the caller's keeps its frame, to be read
        bvhrender.onion(walk, width=2400, height=1800, count=2, renderer=own)
        assert (own.width, own.height) == (2400, 1800) and own.rgb().shape == (1800, 2400, 3)
    assert np.array_equal(next(bvhrender.frames(walk[:3], width=64, height=48)), first)
    other = []
    thread = threading.Thread(target=lambda: other.append(gl.shared()))
    thread.start()
    thread.join()
    assert other[0] is not kept
    other[0].release()
    with pytest.raises(RenderError, match="released"):
        other[0].draw(bvhrender.prepare(walk, width=64, height=48).frame(0))
