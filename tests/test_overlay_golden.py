"""Golden images of each overlay, drawn with the figure's own anti-aliasing.

After a deliberate change to the look, rewrite them with
``BVHRENDER_UPDATE_GOLDEN=1 pytest tests/test_overlay_golden.py`` and look at them. Each golden is
proven to hold its overlay: the same frame without it fails the comparison.
"""

from __future__ import annotations

import os
from dataclasses import replace

import imageio.v3 as iio
import numpy as np
import pytest

import bvhrender
from bvhrender import imagediff
from bvhrender.options import RenderOptions

from conftest import GOLDEN, WALK

BASE = RenderOptions(width=320, height=240, camera="follow")
CASES = {  # name: (frame, RenderOptions fields)
    "contacts": (30, dict(contacts=True)),
    "trail_root_feet": (60, dict(trail=("root", "feet"))),
    "trail_hands_all": (100, dict(trail=("hands",), trail_length="all")),
    "highlight": (30, dict(highlight=("LeftArm", "RightUpLeg"), highlight_frames="20:40")),
    "highlight_joints": (60, dict(highlight=("LeftArm", "RightUpLeg"), highlight_color="#40c0ff")),
    "targets_path": (50, dict(targets="TARGETS", targets_path=True)),
}


@pytest.fixture(scope="module")
def targets(tmp_path_factory):
    """Every twentieth root position, lowered to the floor and a step aside: a wanted path."""
    path = tmp_path_factory.mktemp("targets") / "path.npy"
    root = bvhrender.load(WALK).world_positions()[::20, 0]
    np.save(path, root * [1, 0, 1] + [40, 20, 0])
    return str(path)


def _render(renderer, frame: int, fields: dict, targets: str) -> np.ndarray:
    fields = {k: (targets if v == "TARGETS" else v) for k, v in fields.items()}
    return next(bvhrender.frames(WALK, BASE.replace(**fields), indices=[frame], renderer=renderer))


@pytest.mark.parametrize("name", sorted(CASES))
def test_overlay_golden(name, renderer, targets):
    frame, fields = CASES[name]
    image = _render(renderer, frame, fields, targets)
    golden = GOLDEN / f"overlay_{name}_{frame}.png"
    if os.environ.get("BVHRENDER_UPDATE_GOLDEN"):
        iio.imwrite(golden, image)
    stored = iio.imread(golden)
    c = imagediff.compare(stored, image)
    assert c.passed, f"score {c.score:.5f} for {golden.name}"
    plain = _render(renderer, frame, {}, targets)
    assert not imagediff.compare(stored, plain).passed, "the golden does not show its overlay"


def test_onion_golden(renderer):
    image = bvhrender.onion(WALK, count=4, trail=["root"], width=320, height=240, renderer=renderer)
    golden = GOLDEN / "overlay_onion.png"
    if os.environ.get("BVHRENDER_UPDATE_GOLDEN"):
        iio.imwrite(golden, image)
    assert imagediff.compare(iio.imread(golden), image).passed
    assert not imagediff.compare(iio.imread(golden), bvhrender.onion(WALK, count=4, width=320, height=240,
                                                                     renderer=renderer)).passed


def test_trails_are_anti_aliased_like_the_figure(renderer):
    """At 4x zoom no stair-steps: across a trail the pixels ramp through in-between levels."""
    plain = _render(renderer, 60, {}, "")
    trailed = _render(renderer, 60, dict(trail=("root",)), "")
    diff = np.abs(trailed.astype(int) - plain).max(axis=2)
    touched = diff > 0
    assert touched.sum() > 40
    partial = ((diff > 0) & (diff < 0.6 * diff.max())).sum()  # edge pixels, partly covered
    assert partial > 0.3 * touched.sum()


def test_trail_links_blend_once_where_they_meet(renderer):
    """Two translucent links meeting end to end draw as one capsule would: no bead at the join."""
    scene = bvhrender.prepare(WALK, width=320, height=240)
    frame = scene.frame(0)
    tile = frame.tiles[0]
    centre = np.asarray(tile.centre, np.float32)
    side = np.cross(np.asarray(tile.stage.up), tile.camera.target - tile.camera.eye).astype(np.float32)
    side *= 0.4 * tile.stage.size / np.linalg.norm(side)

    def draw(*links):
        rows = np.zeros((len(links), 12), np.float32)
        for row, (a, b) in zip(rows, links):
            row[0:3], row[3], row[4:7], row[8:12] = a, 0.01 * tile.stage.size, b, (0.9, 0.9, 0.9, 0.6)
        renderer.draw(replace(frame, tiles=(replace(tile, rows=rows),), labels=()))
        return renderer.rgb().astype(int)

    one = draw((centre - side, centre + side))
    two = draw((centre - side, centre), (centre, centre + side))
    assert (np.abs(one - draw()).max(axis=2) > 30).sum() > 100  # the capsule shows
    assert np.abs(one - two).max() <= 6
