"""Onion-skin stills: several poses of one clip in one scene and one image, older ones fading
into the background, under one camera framing them all (the teaser figure papers show).

The poses are the figure's rows at the chosen output frames, drawn together in one impostor
pass, sorted back to front; a pose fades by blending its colours towards the background, so
it stays opaque (no pose shows through another, each still casts its shadow). Overlays come
with the poses: highlights and contacts on each, trails (``--trail root``) on the last, reaching
back to the first pose.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from . import figure, files
from .errors import OptionError
from .frame import BodyPose, Frame, Tile
from .gl import Renderer, lent
from .motion import Motion
from .options import ReadOptions, RenderOptions, Time, build, parse_color
from .readers import load_one
from .scene import ClipLike, Scene
from .sheet import keyframes, png_target

FADES = ("linear", "none")
OLDEST = 0.75  # with fading, the first pose is this far from its colour to the background's
POSES = 6  # poses when none are chosen


def onion(
    clip: ClipLike,
    output: str | os.PathLike | None = None,
    options: RenderOptions | None = None,
    *,
    read: ReadOptions | None = None,
    count: int | None = None,
    frames: Sequence[int] | None = None,
    every: Time | str | float | None = None,
    fade: str = "linear",
    renderer: Renderer | None = None,
    device: int | None = None,
    **fields: Any,
) -> np.ndarray:
    """The onion-skin image of ``clip`` (a clip of any kind, or a path) as (H, W, 3) uint8, also written to
    ``output`` (one PNG, atomically) when given. Poses at output frames ``frames``, else one
    ``every`` interval, else ``count`` (default ``POSES``) spread evenly (see
    ``sheet.keyframes``); ``fade``: ``linear`` (older poses fade) or ``none``. ``fields``: any
    ``RenderOptions`` or ``ReadOptions`` field. Everything is checked before anything is drawn."""
    if fade not in FADES:
        raise OptionError("fade", f"unknown value {fade!r}; choose from {', '.join(FADES)}")
    options, read = build(options, read, fields)
    target = png_target(output, clip if isinstance(clip, Motion) else os.fspath(clip), "an onion-skin still") \
        if output is not None else None
    if options.camera != "fixed":  # one camera framing every pose: auto would follow a figure that travels
        options = options.replace(camera="fit")
    if isinstance(clip, (list, tuple)):
        raise OptionError("clip", f"an onion-skin still shows one clip, got {len(clip)}")
    loaded = [clip if isinstance(clip, Motion) else load_one(clip, read)]  # of a file of samples: --sample
    probe = Scene(loaded, options.replace(trail=()))
    picks = keyframes(probe.length, probe.fps, count=count if count is not None or frames or every else POSES,
                      frames=frames, every=every)
    # trails reach from the last pose back to the first
    scene = Scene(loaded, options.replace(trail_length=Time(max(1, picks[-1] - picks[0]), False)))
    image = _draw(scene, picks, fade, renderer, device)
    if target is not None:
        files.write_png(target.path, image)
    return image


def _fading(count: int) -> np.ndarray:
    """How far each of ``count`` poses is faded towards the background, oldest first (float32):
    ``OLDEST`` down to 0, the last pose itself."""
    return (OLDEST * (1 - np.arange(count) / (count - 1))).astype(np.float32)


def _bodies(scene: Scene, chunk: np.ndarray, fade: str, rows: np.ndarray) -> tuple[BodyPose, ...]:
    """With ``--style body``, a body in each pose, faded as the capsules are (a copy of the mesh
    in each pose's colours), with the tints the overlays gave its figure ``rows``, faded alike."""
    if not scene.bodies:
        return ()
    mesh, bones = scene.bodies[0].mesh, scene.bones(0, chunk)
    tints = scene.tints(0, rows) if scene.additions is not None else None
    if fade == "none" or len(chunk) < 2:
        return tuple(BodyPose(mesh, bones, j, tints) for j in range(len(chunk)))
    bg = np.asarray(parse_color(scene.options.background, "background"), np.float32)
    weight = _fading(len(chunk))
    if tints is not None:
        tints[..., :3] += weight[:, None, None] * tints[..., 3:] * (bg - tints[..., :3])
    return tuple(BodyPose(dataclasses.replace(mesh, colors=mesh.colors + w * (bg - mesh.colors)), bones, j, tints)
                 for j, w in enumerate(weight))


def _draw(scene: Scene, picks: list[int], fade: str, renderer: Renderer | None, device: int | None) -> np.ndarray:
    o = scene.options
    fig = scene.figures[0]
    chunk = np.asarray(picks, np.int64)
    rows = figure.instances(fig, scene.positions(0, chunk))
    if scene.additions is not None:
        rows = scene.additions.add(chunk, [rows])[0]
    bodies = _bodies(scene, chunk, fade, rows)
    poses = rows[:, : len(fig)]
    if fade != "none" and len(picks) > 1:
        bg = np.asarray(parse_color(o.background, "background"), np.float32)
        poses[:, :, 8:11] += _fading(len(picks))[:, None, None] * (bg - poses[:, :, 8:11])
    drawn = np.concatenate([poses.reshape(-1, rows.shape[2]), rows[-1, len(fig):]])
    tiles = []
    for view in scene.views:  # each of --views a tile, as in a render
        cam = view.rig.base
        in_view = figure.back_to_front(drawn[None], cam.eye)[0]
        in_view = in_view[in_view[:, 11] != 0]  # a body's shadow casters (alpha below 0) stay
        centre = cam.target - scene.upv * (cam.target @ scene.upv - view.stage.ground)
        tiles.append(Tile(view.viewport, cam, in_view, tuple(centre), view.fade, view.stage, bodies))
    frame = Frame(picks[-1], o.width, o.height, o.msaa, tuple(tiles), scene.labels(picks[-1]))
    with lent(renderer, device) as r:
        r.draw(frame)
        return r.rgb()
