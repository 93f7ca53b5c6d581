"""Clips to pixels: select and resample, frame the camera over the whole clip, then forward
kinematics in chunks of frames, one GL draw per frame, streamed to an encoder sink.

Memory stays bounded whatever the clip's length: one survey pass keeps only a box and a root
position per frame (for framing), and the drawing pass holds one chunk of world positions at a
time. Several clips share one output clock (the first clip's rate unless ``fps`` is given):
each is resampled to it and the shorter ones hold their last pose.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from typing import Callable, Iterator, Sequence

import numpy as np

from . import camera, scene
from .clip import Clip, load
from .errors import OutputError, RenderError
from .options import RenderOptions, parse_color

CHUNK = 512  # frames of world positions held at once
GIF_MAX_FPS = 50.0  # browsers play GIF delays under 2 centiseconds as 10: a faster clip would crawl
_MAX_BOXES = 4096  # per-frame boxes merged down to this many for framing
_PALETTE = ("#5aa9e6", "#f08a4b", "#7bc96f", "#c792ea", "#f2c14e", "#ef6f8e")  # overlay clips 2+
_LABEL_COLOR = (0.93, 0.93, 0.93)

ClipLike = Clip | str | os.PathLike


@dataclass(frozen=True)
class RenderStats:
    """What a render did: frames written, wall seconds, and where."""

    frames: int
    seconds: float
    output: str | None = None

    @property
    def fps(self) -> float:
        return self.frames / self.seconds if self.seconds > 0 else 0.0


def _options(options: RenderOptions | None, overrides: dict) -> RenderOptions:
    base = options or RenderOptions()
    return base.replace(**overrides) if overrides else base


class _Selection(list):
    """The clips to render (a list of Clip) and, per clip, where its selection starts on the
    capture's own clock: ``starts`` in seconds, ``frame_times`` the capture's frame time."""

    def __init__(self, clips, starts, frame_times):
        super().__init__(clips)
        self.starts = list(starts)
        self.frame_times = list(frame_times)


def _clips(clips: ClipLike | Sequence[ClipLike], options: RenderOptions, max_fps: float | None = None) -> _Selection:
    """Load paths, apply --start/--end, and resample every clip to the output rate: ``fps`` if
    given, else the first clip's, lowered to ``max_fps``. The result remembers each selection's
    start on its capture's clock, for the labels."""
    items = list(clips) if isinstance(clips, (list, tuple)) else [clips]
    if not items:
        raise ValueError("no clips to render")
    loaded = [c if isinstance(c, Clip) else load(c) for c in items]
    for c in loaded:
        if len(c) == 0:
            where = c.source if c.source != "<string>" else c.name
            raise RenderError(f"{where}: no frames to render (Frames: 0)")
    selected = [c.select(options.start, options.end) for c in loaded]
    starts = [0.0 if options.start is None else c.frame_number(options.start, name="start") * c.frame_time
              for c in loaded]
    fps = options.fps or (selected[0].fps if max_fps is None else min(selected[0].fps, max_fps))
    return _Selection([c if abs(c.fps - fps) < 1e-9 * fps else c.resample(fps) for c in selected],
                      starts, [c.frame_time for c in loaded])


def capture_time(start: float, frame_time: float, k: int, fps: float) -> tuple[int, float]:
    """Output frame ``k`` (at ``fps``) of a selection starting ``start`` seconds into a capture
    with this ``frame_time``: the capture's own frame number and time, as labels show them."""
    t = start + k / fps
    return round(t / frame_time), t


def _fit(text: str, width: int, scale: int, keep: int = 0) -> str:
    """``text`` shortened with "..." so its mask is at most ``width`` pixels wide, keeping room
    for ``keep`` more characters after it."""
    from .font import ADVANCE

    room = max(0, (width // scale + 1) // ADVANCE - keep)  # characters that fit
    if len(text) <= room:
        return text
    return text[: room - 3] + "..." if room > 3 else text[:room]


@dataclass
class _Survey:
    """One chunked FK pass over a clip: each frame's box (F, 2, 3), the root path (F, 3), pose 0."""

    boxes: np.ndarray
    roots: np.ndarray
    first: np.ndarray


# Z-up to Y-up and back: quarter turns about X, so clips with different up axes share one scene.
_TURN = {("z", "y"): np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]]),
         ("y", "z"): np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])}


def _positions(clip: Clip, frames, turn: np.ndarray | None) -> np.ndarray:
    """World positions of ``frames``, turned into the scene's up axis when the clip's differs."""
    pos = clip.world_positions(frames)
    return pos if turn is None else pos @ turn.T


def _survey(clip: Clip, turn: np.ndarray | None) -> _Survey:
    n = len(clip)
    boxes = np.empty((n, 2, 3))
    roots = np.empty((n, 3))
    root = int(clip.skeleton.roots[0])
    first = None
    for s in range(0, n, CHUNK):
        pos = _positions(clip, slice(s, s + CHUNK), turn)
        if first is None:
            first = pos[0]
        boxes[s : s + len(pos), 0] = pos.min(axis=1)
        boxes[s : s + len(pos), 1] = pos.max(axis=1)
        roots[s : s + len(pos)] = pos[:, root]
    return _Survey(boxes, roots, first)


def _merged(boxes: np.ndarray) -> np.ndarray:
    """Boxes of consecutive frames merged so at most _MAX_BOXES remain (still holding every point)."""
    group = -(-len(boxes) // _MAX_BOXES)
    if group <= 1:
        return boxes
    pad = (-len(boxes)) % group
    b = np.concatenate([boxes, np.repeat(boxes[-1:], pad, axis=0)]).reshape(-1, group, 2, 3)
    return np.stack([b[:, :, 0].min(axis=1), b[:, :, 1].max(axis=1)], axis=1)


def _label_scale(height: int) -> int:
    return max(1, round(height / 360))


class _Scene:
    """Everything fixed for a render: figures, tiles and their cameras, the floor; then, chunk by
    chunk, the per-frame instance rows, dirty rectangles and labels."""

    def __init__(self, clips: list[Clip], options: RenderOptions):
        from . import gl

        o = options
        self.gl = gl
        self.options = o
        self.clips = clips
        self.fps = clips[0].fps
        # where each selection starts on its capture's clock (a plain list of clips: at 0)
        self.starts = list(getattr(clips, "starts", [0.0] * len(clips)))
        self.frame_times = list(getattr(clips, "frame_times", [c.frame_time for c in clips]))
        self.length = max(len(c) for c in clips)
        self.up = clips[0].up_axis() if o.up == "auto" else o.up
        upv = camera.UP[self.up]
        self.upv = upv
        ups = [c.up_axis() if o.up == "auto" else o.up for c in clips]
        self.turns = [None if u == self.up else _TURN[(u, self.up)] for u in ups]
        surveys = [_survey(c, t) for c, t in zip(clips, self.turns)]
        self.surveys = surveys
        overlay = o.layout == "overlay" and len(clips) > 1
        self.overlay = overlay

        self.figures, self.colors = [], []
        sizes, grounds = [], []
        front = None
        for i, (c, s) in enumerate(zip(clips, surveys)):
            side = scene.sides(c.names, c.parents)
            color = parse_color(o.color if i == 0 or not overlay else _PALETTE[(i - 1) % len(_PALETTE)])
            size = scene.figure_size(np.median(s.boxes[:, 1] - s.boxes[:, 0], axis=0))
            fig = scene.build_figure(c.parents, c.is_end_site, np.zeros_like(side) if overlay else side,
                                     s.first, o.style, size, color)
            if front is None:
                front = camera.facing(s.first[side == scene.LEFT], s.first[side == scene.RIGHT], self.up)
            self.figures.append(fig)
            self.colors.append(color)
            sizes.append(size)
            grounds.append(scene.ground_height(float((s.boxes[:, 0] @ upv).min()), fig.max_radius))
        self.pad = max(f.max_radius for f in self.figures)

        groups = [list(range(len(clips)))] if overlay or len(clips) == 1 else [[i] for i in range(len(clips))]
        w, h = o.width, o.height
        self.tiles = []
        rigs = []
        for k, group in enumerate(groups):
            x0, x1 = k * w // len(groups), (k + 1) * w // len(groups)
            rigs.append(self._rig(group, (x1 - x0) / h, front, None))
            self.tiles.append(((x0, 0, x1 - x0, h), group))
        if len(groups) > 1 and max(sizes) < 2 * min(sizes):
            # one scale for all tiles (the farthest camera's distance), unless the figures' units
            # differ so much that one would be a speck: then each tile frames its own
            far = max(float(np.linalg.norm(r.base.eye - r.base.target)) for r in rigs)
            rigs = [self._rig(g, vp[2] / h, front, far) for vp, g in self.tiles]
        self.rigs = rigs
        self.still = all(r.still for r in rigs)
        # Each tile its own floor (under its own clips) and scale for the grid, shadows and fog.
        self.stages, self.fades = [], []
        for (_, group), rig in zip(self.tiles, rigs):
            size = max(sizes[i] for i in group)
            self.stages.append(gl.Stage(parse_color(o.background), tuple(upv), min(grounds[i] for i in group),
                                        scene.grid_spacing(size), size, min_px=0.6, bones=o.style != "points"))
            reach = max(float(np.ptp(self.surveys[i].boxes.reshape(-1, 3) @ self._floor_basis().T, axis=0).max())
                        for i in group)
            self.fades.append(max(2.2 * size, 0.6 * reach if rig.still else 0.0))
        self._layout_labels()

    def _floor_basis(self) -> np.ndarray:
        """The two world unit axes spanning the floor, as the rows of a (2, 3) array."""
        return np.eye(3)[[i for i in range(3) if self.upv[i] == 0]]

    def _rig(self, group: list[int], aspect: float, front, distance: float | None) -> camera.Rig:
        o = self.options
        boxes = [self.surveys[i].boxes for i in group]
        track = None
        if o.camera == "follow":
            lead = self._held(self.surveys[group[0]].roots)
            track = camera.smooth_track(lead, self.up, max(3, round(self.fps)))
            boxes = [self._held(b) - track[:, None, :] for b in boxes]
        pad = max(self.figures[i].max_radius for i in group)  # this tile's figures, in their units
        merged = np.concatenate([_merged(b) for b in boxes]) + np.array([[-pad], [pad]])
        return camera.make_rig(o.camera, camera.box_corners(merged), self.up, aspect,
                               azimuth=o.azimuth, elevation=o.elevation,
                               distance=o.distance if distance is None else distance,
                               view=o.view, front=front, track=track)

    def _held(self, per_frame: np.ndarray) -> np.ndarray:
        """Per-frame values extended to the output length by holding the last one."""
        extra = self.length - len(per_frame)
        return per_frame if extra <= 0 else np.concatenate([per_frame, np.repeat(per_frame[-1:], extra, axis=0)])

    # -- per frame ---------------------------------------------------------------------------
    def frames(self, indices: np.ndarray | None = None) -> Iterator[tuple[int, list, list]]:
        """(output frame number, gl tiles, gl labels) for each frame in ``indices`` (default all)."""
        gl = self.gl
        order = np.arange(self.length) if indices is None else np.asarray(indices, np.int64)
        for s in range(0, len(order), CHUNK):
            chunk = order[s : s + CHUNK]
            rows = []
            for c, f, turn in zip(self.clips, self.figures, self.turns):
                rows.append(scene.instances(f, _positions(c, np.minimum(chunk, len(c) - 1), turn)))
            per_tile = []
            for t, ((vp, group), rig) in enumerate(zip(self.tiles, self.rigs)):
                shift = np.zeros((len(chunk), 3)) if rig.still else rig.track[np.minimum(chunk, len(rig.track) - 1)]
                tile_rows = np.concatenate([rows[i] for i in group], axis=1)
                tile_rows = scene.back_to_front(tile_rows, rig.base.eye + shift)
                per_tile.append((tile_rows, self._dirty(rig, vp, tile_rows, shift, self.stages[t]), shift))
            for j, k in enumerate(chunk):
                tiles = []
                for t, ((vp, _), rig) in enumerate(zip(self.tiles, self.rigs)):
                    tile_rows, dirty, shift = per_tile[t]
                    cam = rig.base if rig.still else rig.base.shifted(shift[j])
                    stage = self.stages[t]
                    centre = cam.target - self.upv * (cam.target @ self.upv - stage.ground)
                    tiles.append(gl.Tile(vp, cam, tile_rows[j], tuple(centre), self.fades[t], stage, tuple(dirty[j])))
                yield int(k), tiles, self._labels(int(k))

    def _dirty(self, rig: camera.Rig, vp, rows: np.ndarray, shift: np.ndarray, stage) -> np.ndarray:
        """Pixel rectangles (C, 4) per frame that the figure (rows (C, M, ROW)) and its shadows may
        touch: every capsule end projected with its radius, and its shadow's reach on the floor
        (as the shadow shader draws it), a few pixels wider for the soft edges."""
        cam = rig.base
        up = self.upv
        ends = np.concatenate([rows[:, :, 0:3], rows[:, :, 4:7]], axis=1) - shift[:, None, :]
        radius = np.concatenate([rows[:, :, 3], rows[:, :, 3]], axis=1)
        height = ends @ up - stage.ground
        low = height < scene.SHADOW_HEIGHT * stage.size  # higher parts cast no shadow
        reach = scene.shadow_reach(radius, height, stage.size)
        floor = ends - np.multiply.outer(height, up)
        focal = abs(cam.projection()[1, 1]) * vp[3] / 2
        lo = np.full((len(rows), 2), np.inf)
        hi = np.full((len(rows), 2), -np.inf)
        behind = np.zeros(len(rows), bool)
        for pts, r, keep in ((ends, radius, None), (floor, reach, low)):
            px = cam.project(pts, vp[2], vp[3])
            depth = px[:, :, 2]
            extent = r * focal / np.maximum(depth - r, 1e-9) * 1.15 + 3
            if keep is not None:
                extent = np.where(keep, extent, 0.0)
                depth = np.where(keep, depth, np.inf)
            behind |= (depth - r <= cam.near).any(axis=1)
            lo = np.minimum(lo, (px[:, :, :2] - extent[:, :, None]).min(axis=1))
            hi = np.maximum(hi, (px[:, :, :2] + extent[:, :, None]).max(axis=1))
        rect = np.concatenate([lo, hi], axis=1) + (vp[0], vp[1], vp[0], vp[1])
        rect[behind] = (vp[0], vp[1], vp[0] + vp[2], vp[1] + vp[3])
        return np.floor(rect).astype(np.int64)

    def _stamp(self, i: int, k: int) -> str:
        """Output frame ``k`` named on clip ``i``'s capture clock: its own frame number and time."""
        frame, t = capture_time(self.starts[i], self.frame_times[i], k, self.fps)
        return f"frame {frame}  {t:.2f} s"

    def _layout_labels(self) -> None:
        """Each label's fixed part, fitted to its tile and rasterised once: (x, y, mask or None,
        clip whose clock stamps it or None, width it may take, colour)."""
        from .font import LINE_HEIGHT, text_mask

        o = self.options
        sc = self.label_scale = _label_scale(o.height)
        margin = 6 * sc
        self.label_parts = []
        if self.overlay:
            room = o.width - 2 * margin
            for n, (c, col) in enumerate(zip(self.clips, self.colors)):
                self.label_parts.append((margin, 5 * sc + n * LINE_HEIGHT * sc,
                                         text_mask(_fit(c.name, room, sc), sc), None, room, col))
            if o.label:
                self.label_parts.append((margin, 5 * sc + len(self.clips) * LINE_HEIGHT * sc, None, 0, room,
                                         _LABEL_COLOR))
            return
        if not (len(self.tiles) > 1 or o.label):
            return
        for vp, group in self.tiles:
            i = group[0]
            room = vp[2] - 2 * margin
            keep = len("  " + self._stamp(i, self.length - 1)) if o.label else 0  # the widest stamp
            name = _fit(self.clips[i].name, room, sc, keep)
            mask = text_mask(name + ("  " if o.label else ""), sc) if name else None
            self.label_parts.append((vp[0] + margin, vp[1] + 5 * sc, mask, i if o.label else None, room,
                                     _LABEL_COLOR))

    def _labels(self, k: int) -> list:
        from .font import text_mask

        sc, gl = self.label_scale, self.gl
        out = []
        for x, y, mask, stamped, room, col in self.label_parts:
            if stamped is not None:
                stamp = text_mask(self._stamp(stamped, k), sc)
                if mask is not None:  # one blank font column between, as in one string
                    stamp = np.concatenate([mask, np.zeros((mask.shape[0], sc), np.float32), stamp], axis=1)
                mask = stamp
            out.append(gl.Label(mask[:, : max(room, 0)], x, y, col, sc))
        return out


def _renderer(renderer, options: RenderOptions):
    from . import gl

    if renderer is None:
        return gl.Renderer(options.width, options.height, msaa=options.msaa), True
    renderer.resize(options.width, options.height, options.msaa)
    return renderer, False


def frames(
    clips: ClipLike | Sequence[ClipLike],
    options: RenderOptions | None = None,
    *,
    indices: Sequence[int] | None = None,
    renderer=None,
    **overrides,
) -> Iterator[np.ndarray]:
    """Rendered frames as (H, W, 3) uint8 arrays, top row first; each array is the caller's.

    ``indices``: output frame numbers to render, in that order (default all). ``renderer``: a
    ``gl.Renderer`` to reuse. Keyword overrides are ``RenderOptions`` fields. Bad input fails
    here, before the first frame is asked for.
    """
    opts = _options(options, overrides)
    sc = _Scene(_clips(clips, opts), opts)
    if indices is not None:
        indices = np.asarray(indices, np.int64)
        bad = indices[(indices < 0) | (indices >= sc.length)]
        if len(bad):
            raise IndexError(f"frame {bad[0]} is outside the render's {sc.length} frames")
    return _generate(sc, opts, indices, renderer)


def _generate(sc: _Scene, opts: RenderOptions, indices: np.ndarray | None, renderer) -> Iterator[np.ndarray]:
    r, own = _renderer(renderer, opts)
    try:
        for _, tiles, labels in sc.frames(indices):
            r.draw(tiles, labels)
            yield r.rgb()
    finally:
        if own:
            r.release()


def render(
    clips: ClipLike | Sequence[ClipLike],
    output: str | os.PathLike,
    options: RenderOptions | None = None,
    *,
    renderer=None,
    progress: bool | Callable[[int, int], None] | None = None,
    **overrides,
) -> RenderStats:
    """Render ``clips`` to ``output`` (.mp4, .gif, or a PNG pattern such as ``frames/%05d.png``).

    The output kind and folder are checked before any work; the file appears atomically when
    done, and on any error (Ctrl-C included) an existing target is left as it was.
    ``progress``: None shows a bar when stderr is a terminal, False none, True always, or a
    callable ``progress(done, total)``.
    """
    from . import encode
    from .progress import make as make_progress

    started = time.perf_counter()
    opts = _options(options, overrides)
    kind = encode.output_kind(output)
    encode.check_writable(output)
    encode.check_frame_size(kind, opts.width, opts.height)
    if kind == "gif" and opts.fps and opts.fps > GIF_MAX_FPS:
        raise OutputError(f"GIF plays at most {GIF_MAX_FPS:g} fps (browsers slow shorter frame delays); "
                          f"use --fps {GIF_MAX_FPS:g} or less, or .mp4")
    loaded = _clips(clips, opts, max_fps=GIF_MAX_FPS if kind == "gif" else None)
    length = max(len(c) for c in loaded)
    if kind == "png" and length > 1 and not encode.is_sequence(output):
        stem = os.path.splitext(os.fspath(output))[0]
        raise OutputError(f"{os.fspath(output)!r} is one image but the render has {length} frames: "
                          f"use a pattern such as {stem}_%05d.png, or one frame with --start N --end N+1")
    r, own = _renderer(renderer, opts)
    # yuv420p made on the GPU is the cheapest to pipe; otherwise the RGBA readback as it is
    fmt = "yuv420p" if kind == "mp4" and r.yuv_ok else "rgba"
    try:
        with encode.open_sink(output, opts.width, opts.height, loaded[0].fps, crf=opts.crf,
                              preset=opts.preset, input_format=fmt) as sink:
            sc = _Scene(loaded, opts)
            bar = make_progress(progress, sc.length, os.path.basename(os.fspath(output)))
            try:
                for n, (_, tiles, labels) in enumerate(sc.frames(), 1):
                    r.draw(tiles, labels)
                    sink.write(r.yuv420p() if fmt == "yuv420p" else r.rgba())
                    if bar:
                        bar.update(n)
            finally:
                if bar:
                    bar.close()
    finally:
        if own:
            r.release()
    return RenderStats(sc.length, time.perf_counter() - started, os.fspath(output))
