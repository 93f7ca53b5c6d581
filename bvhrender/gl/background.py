"""The background cache: what makes a still camera cost almost nothing but the figure.

Two cached images of the frame: the *base* (sky and fogged floor), redrawn only when a camera
turns or a floor changes (a follow camera only slides along the floor, taking its fog with it,
so it never does), and the *background* (the base with its grid lines), redrawn only when a
camera moves. Each frame then copies back only the rectangle the figure touched last frame or
touches now: its *footprint* (``bounds.py``: every capsule end projected with its radius and
its shadow's reach on the floor). When a camera slides along the floor (only the grid moves),
the frame takes the whole base and its grid lines drawn straight into it, then the background
is made the same: two whole-frame copies (memory copies, far cheaper than scissored ones on a
CPU rasteriser). A floor without grid lines (``Stage.grid`` off) looks the same from wherever
it slides to, so there nothing moves.

Labels that are the same every frame (names, captions) and clear of every floor are drawn into
the base when it is made, so they come back with every copy; one is drawn again only where a
figure comes over it, over the base as it was before its labels (kept for that). Where they
change (a title that changes partway), the base is made anew, once.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .. import bounds
from ..bounds import Rect, clip_rect
from ..frame import Frame, Label, Tile
from .passes import Passes, box, floor_axes

# A restore larger than this share of the frame copies the whole frame: on llvmpipe a scissored
# copy or clear costs ~10 ns a pixel, an unscissored one about what 4% of the frame scissored does.
_WHOLE = 0.04
# Fog radii from the centre past which grid lines change no pixel: a line adds at most 0.85 of the
# 0.125 step from floor to line colour (grid.frag.glsl, floor_colours) times the fog, exp(-r^2),
# under half a level of 255 beyond r = 2.0; 2.1 leaves room for the 8-bit alpha's rounding.
GRID_REACH = 2.1


def union(a: Rect | None, b: Rect | None) -> Rect | None:
    if a is None:
        return b
    if b is None:
        return a
    return (min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3]))


def intersect(a: Rect, b: Rect) -> Rect | None:
    """Where two rectangles overlap; None where they do not."""
    out = (max(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), min(a[3], b[3]))
    return out if out[0] < out[2] and out[1] < out[3] else None


def _overlaps(rects: list[Rect], others: list[Rect]) -> list[bool]:
    """For each of ``rects``, whether it overlaps any of ``others`` (twenty labels against ten
    figures a frame in a grid of samples: one NumPy test)."""
    if not rects or not others:
        return [False] * len(rects)
    a, b = np.asarray(rects)[:, None, :], np.asarray(others)[None, :, :]
    return ((a[..., 0] < b[..., 2]) & (b[..., 0] < a[..., 2]) & (a[..., 1] < b[..., 3])
            & (b[..., 1] < a[..., 3])).any(axis=1).tolist()


def union_all(rects) -> Rect | None:
    """The rectangle around all of ``rects`` (None entries allowed), None for none."""
    out = None
    for rect in rects:
        out = union(out, rect)
    return out


def clear_depth(target, viewport: tuple[int, int, int, int]) -> None:
    """Depth reset inside ``viewport`` and colour left alone: the copy that follows writes it,
    and a CPU rasteriser's clear of both costs about twice one of depth alone."""
    target.color_mask = (False,) * 4
    target.clear(depth=1.0, viewport=viewport)
    target.color_mask = (True,) * 4
    target.use()  # moderngl hands a mask to GL when a framebuffer is cleared or used, not when set


def footprints(t: Tile) -> list[Rect]:
    """The frame pixels the tile's figures and their shadows may touch (``bounds``): a
    rectangle for each clip it shows (``Tile.apart``), none for one with nothing drawn."""
    if t.bounds is not None:
        return list(t.bounds)
    found = (bounds.footprints(rows[None], t.camera.eye[None], t.camera, t.stage, t.viewport)[0]
             for rows in (t.apart or (t.rows,)))
    return [rect for rect in found if rect is not None]


def _same_base(a, b) -> bool:
    """Whether two frames' base keys match; a camera shifted along the floor gets a rotation and
    an offset from the centre a few ulps off, which must not redraw the base."""
    return b is not None and len(a) == len(b) and all(
        x[:3] == y[:3] and float(np.abs(x[3] - y[3]).max()) <= 1e-9 for x, y in zip(a, b))


@dataclass(frozen=True)
class Plan:
    """What a frame does: ``Background.texture`` back over ``restore`` (the footprints), or
    with ``lines``, a moving grid: the tiles' lines drawn anew over the base
    (``Background.redraw_floor``); then the labels kept in the base taken off where a figure
    comes over them (``unlabel``), to be drawn again over it with the others (``labels``).
    ``changed``: where the frame may come to differ from the last one besides what it draws
    over the background (``drawn``): what the yuv readback must convert again."""

    restore: Rect | None
    lines: tuple[Tile, ...] = ()
    changed: tuple[Rect, ...] = ()
    labels: tuple[tuple[Label, Rect], ...] = ()
    unlabel: tuple[Rect, ...] = ()
    drawn: tuple[Rect, ...] = ()


class Background:
    """The two cached images of one frame size, and what of them each frame must restore."""

    def __init__(self, ctx, passes: Passes, width: int, height: int):
        self.ctx, self.passes = ctx, passes
        self.width, self.height = width, height
        # Each image comes with a depth buffer at the far plane, never drawn into: a frame's
        # whole-frame copy from it resets the frame's depth too, for less than a clear costs.
        self._base_tex = ctx.texture((width, height), 4)
        self._base_depth = ctx.depth_renderbuffer((width, height))
        self._base_fbo = ctx.framebuffer([self._base_tex], self._base_depth)
        self.texture = ctx.texture((width, height), 4)  # what frames are restored from
        self._depth = ctx.depth_renderbuffer((width, height))
        self._fbo = ctx.framebuffer([self.texture], self._depth)
        self._colour_fbo = ctx.framebuffer([self.texture])  # for scissored copies: colour alone
        self._bare_tex = ctx.texture((width, height), 4)  # the base before its labels
        self._bare_fbo = ctx.framebuffer([self._bare_tex])
        for fbo in (self._base_fbo, self._fbo):
            fbo.clear(depth=1.0)
        self._base_key = self._grid_key = None
        self._labels: tuple[Label, ...] = ()  # the fixed labels of the base's frame (held: compared by identity)
        self._kept: set[int] = set()  # the ids of those drawn into the base
        self._floor_rects: list[Rect | None] = []  # each tile's floor rows, where grid lines may lie
        self._last: list[Rect] = []  # what the last frame drew over the background
        self._views: list | None = None  # the last frame's cameras and floors

    def release(self) -> None:
        for obj in (self._base_fbo, self._fbo, self._colour_fbo, self._bare_fbo, self._base_tex, self._base_depth,
                    self.texture, self._depth, self._bare_tex):
            obj.release()

    def update(self, frame: Frame, figures: list[Rect], labels: list[tuple[Label, Rect]],
               direct: bool = False) -> Plan:
        """Bring the caches up to date for ``frame``, whose figures will cover the rectangles
        ``figures`` and whose labels lie in theirs; what the frame must restore and draw.
        ``direct``: a grid that only moved (a camera sliding along the floor) is drawn into the
        frame itself over the base (``redraw_floor``), and fixed labels clear of every floor are
        kept in the base (neither for multisampled frames, which cannot take a copy of a
        single-sample image)."""
        keep = labels if direct else []
        fixed = tuple(lab for lab, _ in keep if lab.fixed)
        relabel = len(fixed) != len(self._labels) or any(a is not b for a, b in zip(fixed, self._labels))
        plan = self._cameras(frame, keep, relabel, direct)
        shown, unlabel = [], []
        for (lab, rect), hit in zip(labels, _overlaps([r for _, r in labels], figures)):
            if id(lab) not in self._kept:
                shown.append((lab, rect))
            elif hit:  # kept, but a figure comes over it
                shown.append((lab, rect))
                unlabel.append(rect)
        drawn = tuple(figures) + tuple(rect for _, rect in shown)
        self._last = list(drawn)
        return replace(plan, labels=tuple(shown), unlabel=tuple(unlabel), drawn=drawn)

    def _cameras(self, frame: Frame, labels: list[tuple[Label, Rect]], relabel: bool, direct: bool) -> Plan:
        """``update``'s part for the cameras and floors, and the base made anew for new cameras
        or, ``relabel``, new fixed labels, which it keeps where clear of every floor and label."""
        tiles = frame.tiles
        views = [(t.camera, t.stage, t.viewport, t.fade, t.centre) for t in tiles]
        if not relabel and self._views is not None and len(views) == len(self._views) and all(
                a[0] is b[0] and a[1:] == b[1:] for a, b in zip(views, self._views)):
            return Plan(union_all(self._last), (), tuple(self._last))  # the very cameras: caches hold
        self._views = views
        base_key = [(t.stage, t.viewport, t.fade, np.concatenate([
            t.camera.view()[:3, :3].ravel(), t.camera.projection().ravel(),
            (t.camera.eye - np.asarray(t.centre)) / t.fade])) for t in tiles]
        grid_key = [tuple(t.centre) if t.stage.grid else None for t in tiles]  # no lines: nothing moves
        last = tuple(self._last)
        restore = union_all(last)
        full = (0, 0, self.width, self.height)
        plan = None
        if relabel or not _same_base(base_key, self._base_key):
            self.ctx.enable_only(0)
            self._base_fbo.use()
            self.ctx.scissor = None
            if tiles:  # a grid's empty places (ten samples in twelve) show the background colour
                self._base_fbo.clear(*tiles[0].stage.background, 0.0, depth=1.0)
            for t in tiles:
                self.passes.ground(t)
            self._base_key, self._grid_key = base_key, None
            self._floor_rects = [self._floor_rows(t) for t in tiles]
            self._keep(labels)
            restore, last = full, (full,)
        if self._grid_key != grid_key:
            if direct and restore != full:  # only the grid moved: drawn in the frame
                plan = Plan(None, tiles, last + self._floors())
            else:
                self._refresh(tiles)
                restore = union(restore, union_all(self._floor_rects))
                last += self._floors()
            self._grid_key = grid_key
        return plan or Plan(restore, (), last)

    def _keep(self, labels: list[tuple[Label, Rect]]) -> None:
        """The fixed ``labels`` clear of every floor and of each other drawn into the base just
        made, which is kept without them too (``unlabel`` takes one off under a figure)."""
        self._labels = tuple(lab for lab, _ in labels if lab.fixed)
        others = [rect for _, rect in labels]
        kept = [(lab, rect) for lab, rect in labels if lab.fixed
                and not any(f is not None and intersect(rect, f) for f in self._floor_rects)
                and sum(intersect(rect, r) is not None for r in others) == 1]
        self._kept = {id(lab) for lab, _ in kept}
        if not kept:
            return
        self.ctx.copy_framebuffer(self._bare_fbo, self._base_fbo)
        self._base_fbo.use()
        self.ctx.viewport = (0, 0, self.width, self.height)
        for lab, rect in kept:
            self.passes.label(lab, rect)

    def unlabel(self, target, rects: tuple[Rect, ...]) -> None:
        """The base without its labels back over ``rects`` of ``target`` (kept labels a figure
        will come over: drawn again over it, they must not blend over themselves)."""
        self.ctx.viewport = (0, 0, self.width, self.height)
        for rect in rects:  # a far-plane triangle reading it: for a few thousand pixels, cheaper than a blit
            self.ctx.scissor = box(rect)
            self.passes.restore(self._bare_tex)
        self.ctx.scissor = None

    def _floors(self) -> tuple[Rect, ...]:
        return tuple(r for r in self._floor_rects if r is not None)

    def _grid(self, tiles) -> None:
        """The tiles' grid lines, over their floor rows in the bound framebuffer (which holds the
        base)."""
        self.ctx.enable_only(0)
        for t, rows in zip(tiles, self._floor_rects):
            if rows is not None and t.stage.grid:
                self.passes.grid(t, rows)

    def _refresh(self, tiles) -> None:
        """``texture`` made anew: the base with the tiles' grid lines (a whole-frame copy: see
        ``_WHOLE``; outside the floor's rows the two are the same anyway)."""
        self._fbo.use()
        self.ctx.scissor = None
        self.ctx.copy_framebuffer(self._fbo, self._base_fbo)
        self._grid(tiles)

    def redraw_floor(self, target, plan: Plan) -> None:
        """A moving grid (``plan.lines``) drawn into ``target`` over the whole base, then
        ``texture`` made the same (the shadows read it); depth reset. Whole-frame copies: on a
        CPU rasteriser a scissored one costs ~10 ns a pixel, an unscissored one a memory copy.
        (Nothing here tests or writes depth, so the far plane copied in stays.)"""
        self.ctx.scissor = None
        self.ctx.copy_framebuffer(target, self._base_fbo)
        self._grid(plan.lines)
        self.ctx.copy_framebuffer(self._colour_fbo, target)
        target.use()

    def restore(self, target, rect: Rect | None, multisampled: bool) -> None:
        """The background back over ``rect`` of ``target``, depth reset: a blit (a memory copy,
        ~8x cheaper than a shader) of the whole frame with its far-plane depth, or a scissored
        clear and blit, or with multisampling, which cannot take a blit from a single-sample
        image, a far-plane triangle reading the cache."""
        if rect is None:
            return
        self.ctx.viewport = (0, 0, self.width, self.height)
        if multisampled:
            self.ctx.scissor = box(rect)
            self.passes.restore(self.texture)
        elif (rect[2] - rect[0]) * (rect[3] - rect[1]) > _WHOLE * self.width * self.height:
            self.ctx.copy_framebuffer(target, self._fbo)  # it is the background outside rect: all of it, depth too
        else:
            self.ctx.scissor = box(rect)
            clear_depth(target, box(rect))  # (a scissored clear costs less than a scissored depth copy)
            self.ctx.copy_framebuffer(target, self._colour_fbo)
        self.ctx.scissor = None

    def _floor_rows(self, t: Tile) -> Rect | None:
        """The tile's rows below the top of its grid (the far edge of the fogged disk the lines
        fade out in)."""
        x, y, tw, th = t.viewport
        cam, stage = t.camera, t.stage
        if float(np.dot(cam.eye, stage.up)) <= stage.ground:
            return None
        axis_u, axis_v = floor_axes(stage.up)
        angle = np.linspace(0, 2 * np.pi, 64, endpoint=False)
        circle = np.outer(np.cos(angle), axis_u) + np.outer(np.sin(angle), axis_v)
        ring = np.asarray(t.centre) + GRID_REACH * t.fade * circle
        px = cam.project(ring, tw, th)
        ahead = px[:, 2] > 0
        top = float(px[ahead, 1].min()) - 3 if ahead.any() else 0.0  # the far edge is ahead
        return clip_rect((x, y + max(top, 0.0), x + tw, y + th), self.width, self.height)
