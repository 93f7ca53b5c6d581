"""Camera choice, views and scale (issue 11): ``--camera auto`` keeps a wandering figure tall,
``--views`` shows one clip from several angles, mixed units are brought to one scale."""

import json
import re

import numpy as np
import pytest

import bvhrender
from bvhrender import camera
from bvhrender.clip import Clip
from bvhrender.options import RenderOptions
from bvhrender.scene import Scene

from conftest import SHARED_BVH, WALK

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


@needs_corpus
def test_auto_follows_a_wandering_walk_keeping_it_a_third_of_the_frame_tall(renderer):
    clip = stretched(bvhrender.load(CORPUS_WALK), 6.0)
    fitted = Scene(clip, SMALL.replace(camera="fit"))
    assert heights(fitted).min() < camera.MIN_FILL  # the old default: a speck at times
    scene = Scene(clip, SMALL)
    assert scene.camera_mode == "follow" and "camera: follow" in scene.notes[0]
    tall = heights(scene)
    assert tall.min() >= camera.MIN_FILL
    assert 0.5 < np.median(tall) < 0.8  # about two thirds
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
    info = cli("info", WALK)
    assert "render:      camera: fit (auto: " in info.stdout
    assert json.loads(cli("info", WALK, "--json").stdout)["camera"] == "fit"
