"""The golden-image measure on synthetic pictures (the rendered side is in test_render.py)."""

import numpy as np

from bvhrender.imagediff import compare


def _disc(cx, cy, r=4.0, size=(120, 160)):
    yy, xx = np.mgrid[: size[0], : size[1]]
    img = np.full(size + (3,), 30, np.uint8)
    cover = np.clip(r + 0.5 - np.hypot(xx - cx, yy - cy), 0, 1)[..., None]
    return (img + cover * (230 - 30)).astype(np.uint8)


def test_identical_and_sub_pixel_differences_pass():
    g = _disc(80, 60)
    assert compare(g, g).score == 0 and compare(g, g).passed
    assert compare(g, _disc(80.6, 60.3)).passed  # an edge a fraction of a pixel off
    assert compare(g, np.roll(g, 1, axis=1)).passed  # a whole pixel off
    noisy = np.clip(g.astype(int) + np.random.default_rng(0).integers(-12, 13, g.shape), 0, 255).astype(np.uint8)
    assert compare(g, noisy).passed  # shading a few levels off


def test_a_moved_dot_fails():
    g = _disc(80, 60)
    c = compare(g, _disc(83, 60))
    assert not c.passed and c.score > 0
    assert c.diff_image.shape == (120, 160, 3) and (c.diff_image == (255, 0, 0)).all(axis=2).any()


def test_size_mismatch_fails():
    assert not compare(_disc(80, 60), _disc(40, 30, size=(60, 80))).passed
