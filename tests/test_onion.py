"""Onion-skin stills: poses of one clip in one image, one camera, older ones fading."""

from __future__ import annotations

import imageio.v3 as iio
import numpy as np
import pytest

import bvhrender

from conftest import WALK, assert_one_line_error, run_bvhrender

SIZE = dict(width=240, height=180)


def test_the_poses_are_each_frames_figure_under_one_camera(walk):
    first, last = bvhrender.frames(walk, indices=[0, 100], **SIZE)
    still = bvhrender.onion(walk, frames=[0, 100], fade="none", **SIZE)
    assert still.shape == (180, 240, 3) and still.dtype == np.uint8
    moved = np.abs(first.astype(int) - last).max(axis=2) > 30  # one pose's figure or the other's
    near = np.minimum(np.abs(still.astype(int) - first).max(axis=2), np.abs(still.astype(int) - last).max(axis=2))
    assert moved.sum() > 200 and (near[moved] < 16).mean() > 0.9
    # fading: the first pose blends towards the background, the last stays itself
    faded = bvhrender.onion(walk, frames=[0, 100], **SIZE)
    only_first = moved & (np.abs(still.astype(int) - first).max(axis=2) < 8)
    only_last = moved & (np.abs(still.astype(int) - last).max(axis=2) < 8)
    change = np.abs(faded.astype(int) - still).max(axis=2)
    assert np.median(change[only_first]) > 20 and np.median(change[only_last]) < 4


def test_onion_writes_the_png_it_returns_and_counts_poses(tmp_path, walk):
    out = tmp_path / "teaser.png"
    image = bvhrender.onion(walk, out, count=4, trail=["root"], **SIZE)
    assert np.array_equal(iio.imread(out)[:, :, :3], image)
    fewer = bvhrender.onion(walk, count=2, **SIZE)
    figure_pixels = [(np.abs(im.astype(int) - im[0, 0]).max(axis=2) > 40).sum() for im in (fewer, image)]
    assert figure_pixels[1] > 1.5 * figure_pixels[0]


def test_onion_command(tmp_path):
    out = tmp_path / "teaser.png"
    done = run_bvhrender("onion", WALK, "-o", out, "--size", "160x120", "--every", "1s", "--trail", "root",
                         "--contacts")
    assert done.returncode == 0, done.stderr
    assert iio.imread(out).shape[:2] == (120, 160)
    assert_one_line_error(run_bvhrender("onion", WALK, "-o", tmp_path / "x.png", "--frames", "3", "--every", "1s"),
                          "mutually exclusive", status=2)
    assert_one_line_error(run_bvhrender("onion", WALK, "-o", tmp_path / "x.png", "--frames", "0,500"),
                          "--frames", "past the end", status=2)
    assert_one_line_error(run_bvhrender("onion", WALK, "-o", tmp_path / "x.mp4"), "one PNG image")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["teaser.png"]


def test_onion_refuses_a_bad_fade_before_any_work(walk):
    with pytest.raises(bvhrender.OptionError, match="fade"):
        bvhrender.onion(walk, fade="exponential")


def test_of_a_file_of_samples_onion_takes_the_one_sample_chosen(tmp_path):
    from motion_synth import mdm_results

    np.save(tmp_path / "results.npy", mdm_results(samples=2, repetitions=1, frames=12))
    assert_one_line_error(run_bvhrender("onion", tmp_path / "results.npy", "-o", tmp_path / "o.png"),
                          "results.npy", "2 samples", "--sample")
    done = run_bvhrender("onion", tmp_path / "results.npy", "-o", tmp_path / "o.png", "--sample", "1",
                         "--size", "96x72")
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o.png", "results.npy"]


def test_under_the_default_camera_every_pose_of_a_walk_is_in_the_picture(walk):
    """Seen from the side the walk crosses the frame: ``auto`` would follow it and cut off the
    poses far from the start, so an onion still frames them all as ``fit`` does."""
    side = dict(view="side", frames=[0, 50, 100], fade="none", **SIZE)
    assert np.array_equal(bvhrender.onion(walk, **side), bvhrender.onion(walk, camera="fit", **side))


def test_every_view_is_a_tile_and_the_title_and_labels_are_drawn(walk):
    """``--views front,side``: a tile per view, as a render makes; ``--title`` and ``--label``
    are drawn as on a render's frame (the stamp is the last pose's)."""
    bare = bvhrender.onion(walk, views=("front", "side"), count=3, **SIZE)
    right = bare[:, SIZE["width"] // 2 :].astype(int)
    assert (np.abs(right - right[0, 0]).max(axis=2) > 40).sum() > 200  # the side tile is not left blank
    titled = bvhrender.onion(walk, views=("front", "side"), count=3, title="a walk", label=True, **SIZE)
    assert (np.abs(titled[:20].astype(int) - bare[:20]).max(axis=2) > 100).sum() > 50
