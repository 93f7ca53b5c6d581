"""The middle of the pipeline, public: a ``Scene`` is one render's clips, clock, cameras, figures
and layout, made once; it yields ``frame.Frame`` descriptions (pure data) for any output frames.

``render``, ``frames``, ``check``, ``sheet`` and ``batch`` are all built on it, and so can anything
else: ``prepare(clips, options)`` makes one, ``scene.length`` says how many frames it has and
``scene.frames(indices)`` describes them, for a ``gl.Renderer`` to draw.

Memory stays bounded whatever the length: one survey pass keeps a box and a root position per
output frame (for framing), and drawing holds one chunk of world positions at a time. Several
clips share one clock (the first clip's rate unless ``fps`` is given): each is resampled to it
as it is drawn, and the shorter ones hold their last pose. Positions are turned into one up axis
and moved near the origin (by a whole number of grid cells) before anything is drawn in float32.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from . import bounds, camera, figure, floor, overlays, timeline, units
from .errors import OptionError, RenderError
from .frame import BodyPose, Frame, Label, Stage, Tile
from .labels import Labels
from .motion import Motion
from .options import MAX_FPS, MIN_FPS, ReadOptions, RenderOptions, build, parse_color
from .readers import Samples, load

CHUNK = 512  # output frames of world positions held at once
_MAX_BOXES = 4096  # per-frame boxes merged down to this many for framing
_PALETTE = ("#5aa9e6", "#f08a4b", "#7bc96f", "#c792ea", "#f2c14e", "#ef6f8e")  # overlay clips 2+
_DISTANCE = (1e-3, 1e3)  # a fixed camera's distance, in figure sizes: nearer is inside it, farther a dot

ClipLike = Motion | str | os.PathLike

# Z-up to Y-up and back: quarter turns about X, so clips with different up axes share one scene.
_TURN = {("z", "y"): np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]]),
         ("y", "z"): np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])}
_UPRIGHT = np.diag([1.0, -1.0, -1.0])  # half a turn about X: a figure upside down in Y or Z, upright


@dataclass(frozen=True)
class View:
    """One tile of the layout: where it sits (x, y from the top, width, height), the clips it
    shows, its camera rig, its floor and scale, its fog's radius and the view it takes."""

    viewport: tuple[int, int, int, int]
    clips: tuple[int, ...]
    rig: camera.Rig
    stage: Stage
    fade: float
    angle: str | None = None  # the view it is seen from (``camera.VIEW_ANGLES``); None: the default


class _TileSpec(NamedTuple):
    """A tile before its camera: where it sits, the clips it shows, the view it takes."""

    viewport: tuple[int, int, int, int]
    group: tuple[int, ...]
    angle: str | None


class _Survey(NamedTuple):
    """What framing needs of every clip: per-frame boxes, root paths, figure sizes, and the
    direction the first figure faces (None: unknown)."""

    boxes: list
    roots: list
    sizes: list
    front: np.ndarray | None


def _merged(boxes: np.ndarray) -> np.ndarray:
    """Boxes of consecutive frames merged so at most _MAX_BOXES remain (still holding every point)."""
    group = -(-len(boxes) // _MAX_BOXES)
    if group <= 1:
        return boxes
    pad = (-len(boxes)) % group
    b = np.concatenate([boxes, np.repeat(boxes[-1:], pad, axis=0)]).reshape(-1, group, 2, 3)
    return np.stack([b[:, :, 0].min(axis=1), b[:, :, 1].max(axis=1)], axis=1)


def _origin(centre: np.ndarray, spacing: float) -> np.ndarray:
    """``centre`` rounded to a whole number of the coarsest grid step's decade: moving the scene
    by it keeps every grid line where it was, and float32 precision where the figure is."""
    unit = 10.0 ** (math.floor(math.log10(spacing)) + 1)
    return np.round(centre / unit) * unit


class Scene:
    """Everything fixed for one render of ``clips`` with ``options`` (see the module).

    ``max_fps`` lowers the output rate when ``options.fps`` is not given (GIF plays at most 50).
    Bad options or clips fail here, before any frame is asked for. ``scales``: each clip's
    factor to the first clip's units (``units``). ``camera_mode`` is the
    camera used (``auto`` resolved to ``fit`` or ``follow``); ``notes`` say, in words, what was
    decided for the user (the summary line prints them).
    """

    def __init__(self, clips: Motion | Sequence[Motion], options: RenderOptions | None = None, *,
                 max_fps: float | None = None):
        o = self.options = options or RenderOptions()
        # a file of samples alone lays out as it was made: a row per repetition
        self._file_columns = clips.columns if isinstance(clips, Samples) else None
        self.clips = [clips] if isinstance(clips, Motion) else list(clips)
        self._clock(max_fps)
        _check_titles(o.title, self.clips[0])
        self.up = self.clips[0].up_axis() if o.up == "auto" else o.up.lstrip("-")
        self.upv = camera.UP[self.up]
        self._turns = [self._turn(c) for c in self.clips]
        self._origin = np.zeros(3)
        self.notes: list[str] = []  # what was decided for the user, for the summary line
        self.notes += [f"{_where(c)}: {c.doubt}" for c in self.clips if c.doubt]
        self._rescale()
        boxes, roots, first, lowest = zip(*(self._survey(i) for i in range(len(self.clips))))
        sizes = [figure.figure_size(np.median(b[:, 1] - b[:, 0], axis=0)) for b in boxes]
        lo = np.min([b[:, 0].min(axis=0) for b in boxes], axis=0)
        hi = np.max([b[:, 1].max(axis=0) for b in boxes], axis=0)
        self._origin = _origin((lo + hi) / 2, max(figure.grid_spacing(s) for s in sizes))
        boxes = [b - self._origin for b in boxes]
        roots = [r - self._origin for r in roots]
        first = [p - self._origin for p in first]
        self.overlay = o.layout == "overlay" and len(self.clips) > 1
        self._figures(first, sizes)
        _check_distance(o.distance, sizes[0])
        side = figure.sides(self.clips[0].names, self.clips[0].parents)
        front = camera.facing(first[0][side == figure.LEFT], first[0][side == figure.RIGHT], self.up)
        self.views = self._layout(boxes, roots, sizes, front, self._grounds(lowest, sizes))
        self.additions = overlays.Overlays(self) if overlays.wanted(o) else None  # trails, contacts, ...
        self._labels = Labels([c.name for c in self.clips], self.colors, self.timelines,
                              [(v.viewport, v.clips, v.angle if o.views else None) for v in self.views],
                              o.width, o.height, overlay=self.overlay, stamped=o.label, length=self.length,
                              captions=[c.caption for c in self.clips], title=o.title,
                              background=parse_color(o.background))

    def _clock(self, max_fps: float | None) -> None:
        """Every clip's timeline on one output rate: asked for, else the first clip's, within
        what the output can play (``max_fps``, then ``MAX_FPS``)."""
        o = self.options
        if not self.clips:
            raise OptionError("clips", "no clips to render")
        for c in self.clips:
            if len(c) == 0:
                raise RenderError(f"{_where(c)}: no frames to render (Frames: 0)")
        fps = o.fps or min(max(self.clips[0].fps, MIN_FPS), max_fps or MAX_FPS, MAX_FPS)
        self.timelines = [timeline.select(len(c), c.frame_time, o.start, o.end, fps, _where(c)) for c in self.clips]
        self.fps = self.timelines[0].fps
        self.length = max(t.length for t in self.timelines)

    def _file_up(self, clip: Motion) -> np.ndarray:
        """The clip's up, in its own axes: the axis ``up`` gives (``auto``: its own), pointing
        from its feet to its head (``Motion.up_vector``) where that is the axis it has, or down
        it for ``-y`` and ``-z`` (a figure whose names do not show its head and feet)."""
        up = self.options.up
        if up.startswith("-"):
            return -camera.UP[up[1:]]
        axis = clip.up_axis() if up == "auto" else up
        return clip.up_vector() if axis == clip.up_axis() else camera.UP[axis]

    def _turn(self, clip: Motion) -> np.ndarray | None:
        """The rotation from ``clip``'s axes to the scene's (None: none): its up axis to the
        scene's, a figure upside down (``Motion.upside_down``) half a turn upright first."""
        up = self._file_up(clip)
        axis = "yz"[int(abs(up[2]) > 0)]
        turn = None if axis == self.up else _TURN[(axis, self.up)]
        if up.sum() < 0:
            turn = _UPRIGHT if turn is None else turn @ _UPRIGHT
        return turn

    def _rescale(self) -> None:
        """``scales``: each clip's factor to the first clip's units (``units.factor``; all 1 with
        ``rescale`` off), said in ``notes`` where one is not 1."""
        self.scales = [1.0] * len(self.clips)
        if not self.options.rescale:
            return
        first = self.clips[0].figure_height()
        scaled = []
        for i, c in enumerate(self.clips[1:], 1):
            self.scales[i], how = units.factor(first, c.figure_height())
            if how is not None:
                scaled.append(f"{c.name} x{self.scales[i]:.4g} ({how})")
        if scaled:
            self.notes.append(f"scale: {', '.join(scaled)}; --no-rescale keeps file units")

    def _figures(self, first: list[np.ndarray], sizes: list[float]) -> None:
        """Each clip's capsules, sized by its figure: left and right tinted, or overlaid in the
        palette's colours (the first clip in ``color``)."""
        o = self.options
        self.figures, self.colors, self.bodies = [], [], []
        if o.texture and o.style != "body":  # a sheet's other rows drop it (sheet._styled)
            raise OptionError("texture", f"wraps an image around the body: it needs style 'body', not {o.style!r}")
        if o.style == "body":
            from . import body  # on demand: its import is a few tens of ms of start-up

            texture = body.load_texture(o.texture) if o.texture else None
        for i, c in enumerate(self.clips):
            side = figure.sides(c.names, c.parents)
            side = np.zeros_like(side) if self.overlay else side
            color = parse_color(o.color if i == 0 or not self.overlay else _PALETTE[(i - 1) % len(_PALETTE)])
            if o.style == "body":
                up = self._file_up(c)  # in the file's axes, as the mesh is
                self.bodies.append(body.for_clip(c, self._to_scene(i), up, side, color, texture, height=o.height))
                self.figures.append(self.bodies[-1].figure)
            else:
                self.figures.append(figure.build_figure(c.parents, c.is_end_site, side, first[i], o.style,
                                                        sizes[i], color))
            self.colors.append(color)
        # each body joint's capsule whose overlay colour it takes (``overlays.tints``)
        self._carriers = [overlays.carriers(np.asarray(c.parents), f.a) for c, f in zip(self.clips, self.figures)
                          ] if self.bodies else []

    def _to_scene(self, i: int) -> np.ndarray:
        """(4, 4): clip ``i``'s file axes to the scene's (its up-axis turn, then the origin shift)."""
        m = np.eye(4)
        if self._turns[i] is not None:
            m[:3, :3] = self._turns[i]
        m[:3, 3] = -self._origin
        return m

    # -- made once -----------------------------------------------------------------------------
    def _raw_positions(self, i: int, k: np.ndarray) -> np.ndarray:
        clip, clock, turn = self.clips[i], self.timelines[i], self._turns[i]
        before, weight = clock.sources(k)
        pos = clip.world_positions(before) if not clock.resampled else clip.positions_from(clip.blend(before, weight))
        pos = pos if turn is None else pos @ turn.T
        return pos if self.scales[i] == 1 else pos * self.scales[i]

    def bones(self, i: int, k: Sequence[int] | np.ndarray) -> np.ndarray:
        """Clip ``i``'s body's bone transforms (K, N, 8) at output frames ``k`` (``body.Body.bones``)."""
        from .body import transforms

        clock = self.timelines[i]
        return self.bodies[i].bones(transforms(self.clips[i], *clock.sources(np.asarray(k, np.int64)),
                                               clock.resampled))

    def tints(self, i: int, rows: np.ndarray) -> np.ndarray | None:
        """Clip ``i``'s body's joint tints (C, N, 4) from its figure rows (C, M, ROW) as the
        overlays recoloured them (``overlays.tints``); None where they changed no colour."""
        return overlays.tints(self.figures[i], rows, self._carriers[i])

    def positions(self, i: int, k: Sequence[int] | np.ndarray) -> np.ndarray:
        """World positions (K, N, 3) of clip ``i`` at output frames ``k``, in the scene's axes
        (its up axis, moved by the scene's origin, in the first clip's units): where the frames
        draw them."""
        return self._raw_positions(i, np.asarray(k, np.int64)) - self._origin

    def place(self, i: int, points: np.ndarray) -> np.ndarray:
        """Points (..., 3) in clip ``i``'s file axes and units (targets, say) in the scene's."""
        turn, scale = self._turns[i], self.scales[i]
        points = points if scale == 1 else np.asarray(points) * scale
        return (points if turn is None else points @ turn.T) - self._origin

    def _survey(self, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One chunked pass over clip ``i``'s output frames: each frame's box (F, 2, 3), the root
        path (F, 3), the first pose (N, 3) and each frame's lowest point (F, 2: its height
        and how far it moved, ``floor.lowest_points``)."""
        n = self.timelines[i].length
        boxes, roots, lowest = np.empty((n, 2, 3)), np.empty((n, 3)), np.empty((n, 2))
        root = int(self.clips[i].skeleton.roots[0])
        first = last = None
        for s in range(0, n, CHUNK):
            pos = self._raw_positions(i, np.arange(s, min(s + CHUNK, n)))
            if not np.isfinite(pos).all():
                raise RenderError(f"{_where(self.clips[i])}: joint positions overflow "
                                  "(the file's numbers are too large)")
            first = pos[0] if first is None else first
            boxes[s : s + len(pos), 0] = pos.min(axis=1)
            boxes[s : s + len(pos), 1] = pos.max(axis=1)
            roots[s : s + len(pos)] = pos[:, root]
            lowest[s : s + len(pos)] = floor.lowest_points(pos, self.upv, last)
            last = pos[-1]
        return boxes, roots, first, lowest

    def _grounds(self, lowest: list[np.ndarray], sizes: list[float]) -> list[float]:
        """Each clip's floor height in the scene (``--floor``): under its lowest point, at the
        level its feet stand on, or the height given (in the first clip's units), less the
        drawn radius there so feet rest on it rather than in it."""
        rule = self.options.floor
        if not isinstance(rule, str):
            return [rule - float(self._origin @ self.upv)] * len(self.clips)
        return [figure.ground_height(floor.level(low, size, self.fps, rule) - float(self._origin @ self.upv),
                                     f.max_radius) for low, size, f in zip(lowest, sizes, self.figures)]

    def _layout(self, boxes, roots, sizes, front, grounds) -> list[View]:
        """The tiles: one per clip side by side (or one for all when overlaid); with ``views``,
        a row per clip and a column per view. Each has its rig: one scale for all unless the
        figures' units differ so much that one would be a speck."""
        o, n = self.options, len(self.clips)
        groups = [tuple(range(n))] if self.overlay or n == 1 else [(i,) for i in range(n)]
        angles = o.views or (o.view,)
        cells = [(g, a) for g in groups for a in angles]  # a row per group, a column per view
        ports = _grid(len(cells), o.width, o.height, len(angles) if o.views else self._columns(len(groups)))
        tiles = [_TileSpec(vp, g, a) for vp, (g, a) in zip(ports, cells)]
        survey = _Survey(boxes, roots, sizes, front)
        self.camera_mode = "fit" if o.camera == "auto" else o.camera
        rigs = self._rigs(self.camera_mode, tiles, survey)
        if o.camera == "auto":
            fill = min(float(camera.screen_heights(rigs[k].base, boxes[i]).min())
                       for k in _judged(tiles, o.elevation) for i in tiles[k].group)
            if fill < camera.MIN_FILL:
                self.camera_mode = "follow"
                rigs = self._auto_follow(tiles, survey)
            why = "stays" if self.camera_mode == "fit" else "would shrink to"
            self.notes.append(f"camera: {self.camera_mode} (auto: in the fitted view the figure {why} "
                              f"{fill:.0%} of the frame's height)")
        views = []
        floor = np.eye(3)[[a for a in range(3) if self.upv[a] == 0]]  # the floor's two axes
        for t, rig in zip(tiles, rigs):
            size = max(sizes[i] for i in t.group)
            stage = Stage(parse_color(o.background), tuple(self.upv), min(grounds[i] for i in t.group),
                          figure.grid_spacing(size), size, min_px=0.6, bones=o.style != "points", grid=o.grid)
            reach = max(float(np.ptp(boxes[i].reshape(-1, 3) @ floor.T, axis=0).max()) for i in t.group)
            views.append(View(t.viewport, t.group, rig, stage, max(2.2 * size, 0.6 * reach if rig.still else 0.0),
                              t.angle))
        return views

    def _rigs(self, kind: str, tiles: list[_TileSpec], survey: _Survey, margin: float = camera.MARGIN,
              distances: list[float] | None = None) -> list[camera.Rig]:
        """One ``kind`` rig per tile, at ``distances`` if given; several tiles at one distance
        (the farthest any needs) when the figures are of one scale."""
        far = distances or [None] * len(tiles)
        rigs = [self._rig(kind, t, d, survey, margin) for t, d in zip(tiles, far)]
        if len(tiles) > 1 and max(survey.sizes) < 2 * min(survey.sizes):
            far = max(float(np.linalg.norm(r.base.eye - r.base.target)) for r in rigs)
            rigs = [self._rig(kind, t, far, survey, margin) for t in tiles]
        return rigs

    def _auto_follow(self, tiles: list[_TileSpec], survey: _Survey) -> list[camera.Rig]:
        """Follow rigs for ``--camera auto``: as close as keeps every frame inside, then moved
        back until the figure's typical (median) height is ``camera.FOLLOW_FILL`` of the frame
        in the tiles it is judged in (``_judged``)."""
        rigs = self._rigs("follow", tiles, survey, camera.EDGE)
        if self.options.distance is not None:
            return rigs
        judged = _judged(tiles, self.options.elevation)
        distances = []
        for k, (rig, t) in enumerate(zip(rigs, tiles)):
            typical = max(float(np.median(camera.screen_heights(rig.base, b, rig.track[: len(b)])))
                          for b in (survey.boxes[i] for i in t.group)) if k in judged else 0.0
            near = float(np.linalg.norm(rig.base.eye - rig.base.target))
            distances.append(near * max(1.0, typical / camera.FOLLOW_FILL))
        return self._rigs("follow", tiles, survey, camera.EDGE, distances)

    def _columns(self, tiles: int) -> int:
        """Tiles per row: all in one row, or for ``grid`` the asked columns, else a lone file of
        samples' own (``Samples.columns``), else about square."""
        if self.options.layout != "grid":
            return tiles
        return min(tiles, self.options.columns or self._file_columns or math.ceil(math.sqrt(tiles)))

    def _rig(self, kind: str, tile: _TileSpec, distance: float | None, survey: _Survey, margin: float) -> camera.Rig:
        o = self.options
        held = [self._held(survey.boxes[i]) for i in tile.group]
        track = None
        if kind == "follow":
            first = tile.group[0]
            track = camera.follow_track(self._held(survey.roots[first]), self.up, max(3, round(self.fps)),
                                        camera.LAG * survey.sizes[first])
            held = [b - track[:, None, :] for b in held]
        pad = max(self.figures[i].max_radius for i in tile.group)  # this tile's figures, in their units
        merged = np.concatenate([_merged(b) for b in held]) + np.array([[-pad], [pad]])
        return camera.make_rig(kind, camera.box_corners(merged), self.up, tile.viewport[2] / tile.viewport[3],
                               azimuth=o.azimuth, elevation=o.elevation,
                               distance=o.distance if distance is None else distance,
                               view=tile.angle, front=survey.front, track=track, margin=margin)

    def _held(self, per_frame: np.ndarray) -> np.ndarray:
        """Per-frame values extended to the output length by holding the last one."""
        extra = self.length - len(per_frame)
        return per_frame if extra <= 0 else np.concatenate([per_frame, np.repeat(per_frame[-1:], extra, axis=0)])

    # -- per frame -----------------------------------------------------------------------------
    def frames(self, indices: Sequence[int] | np.ndarray | None = None) -> Iterator[Frame]:
        """The ``Frame`` of each output frame in ``indices`` (default all, in order)."""
        order = np.arange(self.length) if indices is None else self.check_indices(indices)
        o = self.options
        for s in range(0, len(order), CHUNK):
            chunk = order[s : s + CHUNK]
            rows = [figure.instances(f, self.positions(i, chunk)) for i, f in enumerate(self.figures)]
            bones = [self.bones(i, chunk) for i in range(len(self.bodies))]
            tints = [None] * len(self.bodies)
            if self.additions is not None:
                rows = self.additions.add(chunk, rows)
                tints = [self.tints(i, rows[i]) for i in range(len(self.bodies))]
            per_view = []
            for v in self.views:
                track = v.rig.track
                shift = np.zeros((len(chunk), 3)) if track is None else track[np.minimum(chunk, len(track) - 1)]
                view_rows = np.concatenate([rows[i] for i in v.clips], axis=1)
                eyes = v.rig.base.eye + shift
                found = [bounds.footprints(rows[i], eyes, v.rig.base, v.stage, v.viewport) for i in v.clips]
                per_view.append((figure.back_to_front(view_rows, eyes), shift,
                                 [tuple(r for r in rects if r is not None) for rects in zip(*found)]))
            shown = (lambda r: r) if self.additions is None else overlays.visible
            for j, k in enumerate(chunk):
                tiles = []
                for v, (view_rows, shift, rects) in zip(self.views, per_view):
                    cam = v.rig.base if v.rig.still else v.rig.base.shifted(shift[j])
                    centre = cam.target - self.upv * (cam.target @ self.upv - v.stage.ground)
                    poses = tuple(BodyPose(self.bodies[i].mesh, bones[i], j, tints[i])
                                  for i in v.clips) if bones else ()
                    apart = tuple(shown(rows[i][j]) for i in v.clips) if len(v.clips) > 1 else ()
                    tiles.append(Tile(v.viewport, cam, shown(view_rows[j]), tuple(centre), v.fade, v.stage, poses,
                                      apart).with_bounds(rects[j]))
                yield Frame(int(k), o.width, o.height, o.msaa, tuple(tiles), self.labels(int(k)))

    def labels(self, index: int) -> tuple[Label, ...]:
        """The labels of output frame ``index``: names, views, title, the stamp with ``label``."""
        return self._labels.at(index)

    def frame(self, index: int) -> Frame:
        """The ``Frame`` of output frame ``index``."""
        return next(self.frames([index]))

    def check_indices(self, indices: Sequence[int] | np.ndarray) -> np.ndarray:
        """``indices`` as an int64 array; ``OptionError`` for one outside the render."""
        order = np.asarray(indices, np.int64).reshape(-1)
        bad = order[(order < 0) | (order >= self.length)]
        if len(bad):
            raise OptionError("indices", f"frame {bad[0]} is outside the render's {self.length} frames")
        return order


def _grid(tiles: int, width: int, height: int, columns: int) -> list[tuple[int, int, int, int]]:
    """Viewports (x, y from the top, width, height) of ``tiles`` in rows of ``columns``, filling
    the frame with no pixel between or left over."""
    rows = -(-tiles // columns)
    xs = [c * width // columns for c in range(columns + 1)]
    ys = [r * height // rows for r in range(rows + 1)]
    return [(xs[k % columns], ys[k // columns], xs[k % columns + 1] - xs[k % columns],
             ys[k // columns + 1] - ys[k // columns]) for k in range(tiles)]


def _judged(tiles: list[_TileSpec], elevation: float | None) -> list[int]:
    """The tiles ``--camera auto`` judges the figure's height in: those where it stands up the
    picture, not a ``top`` view looking straight down (its box's height on screen is the
    footprint's); all of them where every tile looks down."""
    return [k for k, t in enumerate(tiles) if t.angle != "top" or elevation is not None] or list(range(len(tiles)))


def _check_distance(distance: float | None, size: float) -> None:
    """``OptionError`` for a fixed camera distance inside the figure or so far it is a dot."""
    if distance is not None and not _DISTANCE[0] * size <= distance <= _DISTANCE[1] * size:
        lo, hi = (f * size for f in _DISTANCE)
        raise OptionError("distance", f"{distance:g} is out of reach of a figure {size:.3g} units across "
                                      f"(use {lo:.3g} to {hi:.3g})")


def _check_titles(title: str | tuple[str, ...] | None, clip: Motion) -> None:
    """``OptionError`` for titles per frame that are not one for each frame of the first clip."""
    if title is not None and not isinstance(title, str) and len(title) != len(clip):
        raise OptionError("title", f"{len(title)} title{'s' if len(title) != 1 else ''} for the {len(clip)} frames of "
                                   f"{_where(clip)}: give one per frame")


def _where(clip: Motion) -> str:
    return clip.source if clip.source != "<string>" else clip.name


def load_all(clips: ClipLike | Sequence[ClipLike], read: ReadOptions) -> list[Motion]:
    """Clips as given, paths loaded with ``read``: a file of several samples gives them all, and
    alone its ``Samples`` (which keep the file's columns for a grid)."""
    if isinstance(clips, Samples):
        return clips
    found = [c if isinstance(c, Motion) else load(c, read)
             for c in (list(clips) if isinstance(clips, (list, tuple)) else [clips])]
    if len(found) == 1 and isinstance(found[0], Samples):
        return found[0]
    return [m for f in found for m in (f if isinstance(f, list) else [f])]


def prepare(clips: ClipLike | Sequence[ClipLike], options: RenderOptions | None = None, *,
            read: ReadOptions | None = None, max_fps: float | None = None, **fields: Any) -> Scene:
    """A ``Scene`` for ``clips`` (Clips or paths, loaded with ``read``). ``fields``: any
    ``RenderOptions`` or ``ReadOptions`` field as a keyword, over ``options``/``read``."""
    options, read = build(options, read, fields)
    return Scene(load_all(clips, read), options, max_fps=max_fps)
