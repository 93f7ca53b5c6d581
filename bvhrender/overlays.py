"""Overlays as more capsule rows in the figure's own impostor pass: foot contacts, trails,
highlighted joints and frames, target points. Pure NumPy, per chunk of output frames.

``Overlays(scene)`` is made once per scene: it reads what it needs of every output frame in one
chunked pass (the few points it tracks, not whole poses) and resolves names against each
skeleton, so a joint a skeleton lacks fails before any frame is drawn. ``add(chunk, rows)`` then
recolours each clip's figure rows (planted and skating feet, highlights) and appends its overlay
rows. Every overlay array has a fixed width per chunk; rows not shown on a frame have alpha 0,
which the renderer skips. A translucent row (alpha under 1) is a link of a chain, a trail or the
line through targets: the impostor cuts its ends flat, so where two links meet each pixel blends
once (round ends would overlap and show a bead at every join), and it casts no shadow.

A body's figure rows are its shadow capsules, which draw nothing: ``tints`` turns the colours
``add`` gave them into its joints' (``frame.BodyPose.tints``), so the mesh shows them too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import contacts, figure, targets
from .errors import RenderError
from .frame import ROW
from .options import RenderOptions, frame_ranges, parse_color

PLANTED = (0.30, 0.85, 0.45)  # a foot planted on the floor, and its mark there
SKATING = (0.95, 0.28, 0.25)  # a foot in contact but sliding
TARGET = (0.93, 0.36, 0.82)  # target markers and the line joining them
TARGET_PATH_ALPHA = 0.8
TRAIL_ALPHA = 0.85  # the newest part of a trail; older parts fade to nothing
TRAIL_ALL_FLOOR = 0.3  # with --trail-length all, the oldest part keeps this share of it
SEGMENTS = 32  # capsules per trail on a frame, at most: a long trail samples every few frames
# Sizes as fractions of the figure size.
MARK_RADIUS = 0.011
TRAIL_RADIUS = 0.005
TARGET_RADIUS = 0.016
FLOOR_TRAIL_RADIUS = 0.007
LIFT = 0.002  # floor marks and the root's trail sit this far over the floor
_HAND_WORDS = ("hand", "wrist")


def wanted(o: RenderOptions) -> bool:
    """Whether ``o`` asks for any overlay."""
    return bool(o.contacts or o.trail or o.highlight or o.highlight_frames) or o.targets is not None


def row_block(count: int, frames: int) -> np.ndarray:
    """(frames, count, ROW) float32 zeros: rows not drawn until given an alpha."""
    return np.zeros((frames, count, ROW), np.float32)


def on_floor(p: np.ndarray, up: np.ndarray, height: float) -> np.ndarray:
    """Points moved along ``up`` to ``height``."""
    return p - (p @ up - height)[..., None] * up


def root_of(parents) -> int:
    return int(np.flatnonzero(np.asarray(parents) < 0)[0])


def joints(clip, spec: str, flag: str) -> list[int]:
    """Point indices from comma-separated names or indices; ``RenderError`` naming the clip for
    one this skeleton lacks."""
    names = list(clip.names)
    out = []
    for item in spec.split(","):
        if item in names:
            out.append(names.index(item))
        elif item.isdigit() and int(item) < len(names):
            out.append(int(item))
        else:
            what = f"no point {item}: it has {len(names)}" if item.isdigit() else f"no joint named {item!r}"
            raise RenderError(f"{where(clip)}: {flag}: {what}")
    return out


def where(clip) -> str:
    return clip.source if clip.source != "<string>" else clip.name


@dataclass
class _Trail:
    """One clip's trails: the points followed, where each is drawn (on the floor or in 3-D),
    their colours and positions at every output frame."""

    floor: np.ndarray  # (P,) bool
    colors: np.ndarray  # (P, 3)
    track: np.ndarray  # (F, P, 3), floor ones already on the floor


@dataclass
class _Highlight:
    """One clip's highlights: the figure rows of the highlighted joints, the frames (output
    frames, (F,) bool) on which the whole figure takes the highlight colour, and the colours."""

    rows: np.ndarray  # (M,) bool
    frames: np.ndarray | None  # (F,) bool
    color: tuple[float, float, float]
    tinted: np.ndarray  # (M, 3): each figure row in the highlight colour's tint for its side


def capture_frame_ranges(clip, text: str | None) -> list[tuple[int, int]]:
    """``--highlight-frames`` as half-open capture frame ranges of ``clip``; ``RenderError``
    naming it for a range past its end."""
    out = []
    for start, end in frame_ranges(text):
        a, b = start.first_frame(clip.frame_time), end.first_frame(clip.frame_time)
        if b > len(clip) or a >= b:
            raise RenderError(f"{where(clip)}: --highlight-frames: {start}:{end} "
                              + (f"is past its end ({len(clip)} frames, {clip.duration:.3f} s)" if b > len(clip)
                                 else "holds no frame"))
        out.append((a, b))
    return out


@dataclass
class _Feet:
    """One clip's feet as drawn: which figure rows each colours, the states per output frame,
    and each frame's floor mark (heel and toe on the floor where the planted run began)."""

    rows: list[np.ndarray]  # per foot, (M,) bool over the figure's rows
    planted: np.ndarray  # (F, K) bool
    skating: np.ndarray  # (F, K) bool
    mark_a: np.ndarray  # (F, K, 3)
    mark_b: np.ndarray  # (F, K, 3)


class Overlays:
    """The overlays of one scene (see the module)."""

    def __init__(self, scene):
        self.scene = scene
        o = scene.options
        self.up = np.asarray(scene.upv, float)
        self.grounds = [next(v.stage.ground for v in scene.views if i in v.clips) for i in range(len(scene.clips))]
        self.sizes = [max(v.stage.size for v in scene.views if i in v.clips) for i in range(len(scene.clips))]
        self.feet = [self._feet(i) if o.contacts else None for i in range(len(scene.clips))]
        self.trails = [self._trails(i) if o.trail else None for i in range(len(scene.clips))]
        self.targets = self._targets() if o.targets is not None else None
        self.highlights = [self._highlight(i) if o.highlight or o.highlight_frames else None
                           for i in range(len(scene.clips))]
        length = o.trail_length
        self.trail_frames = scene.length if length == "all" else max(1, round(length.frames(1.0 / scene.fps)))

    # -- made once -----------------------------------------------------------------------------
    def _track(self, i: int, points: list[int]) -> np.ndarray:
        """Positions (F, P, 3) of clip ``i``'s ``points`` at every output frame, in the scene's axes."""
        n = self.scene.length
        out = np.empty((n, len(points), 3))
        for s in range(0, n, 4096):
            out[s : s + 4096] = self.scene.positions(i, np.arange(s, min(s + 4096, n)))[:, points]
        return out

    def _sample(self, i: int) -> np.ndarray:
        n = self.scene.length
        return self.scene.positions(i, np.unique(np.linspace(0, n - 1, min(n, 64)).astype(int)))

    def _feet_and_toes(self, i: int, sample: np.ndarray) -> tuple[tuple[contacts.Foot, ...], list[int]]:
        """The clip's feet, and each one's toe: its point farthest from its top (the heel)."""
        clip = self.scene.clips[i]
        feet = contacts.find_feet(clip.names, clip.parents, sample, self.up)
        return feet, [f.points[int(np.argmax(np.linalg.norm(sample[0, list(f.points)] - sample[0, f.points[0]],
                                                            axis=1)))] for f in feet]

    def _hands(self, i: int, sample: np.ndarray) -> list[int]:
        """The first point named like a hand or wrist on each side; else each side's highest leaf."""
        clip = self.scene.clips[i]
        side = figure.sides(list(clip.names), np.asarray(clip.parents))
        named = np.array([any(w in n.rsplit(":", 1)[-1].lower() for w in _HAND_WORDS) for n in clip.names], bool)
        leaves = np.setdiff1d(np.arange(len(side)), np.asarray(clip.parents))
        out = []
        for s in (figure.LEFT, figure.RIGHT):
            pts = np.flatnonzero(named & (side == s))
            if not len(pts):
                pts = leaves[side[leaves] == s]
                pts = pts[np.argsort(-np.median(sample[:, pts] @ self.up, axis=0))]
            out += [int(pts[0])] if len(pts) else []
        return out

    def _trails(self, i: int) -> _Trail:
        clip, o = self.scene.clips[i], self.scene.options
        sample = self._sample(i)
        points: list[int] = []
        for spec in o.trail:
            if spec == "root":
                found = [root_of(clip.parents)]
            elif spec == "feet":
                found = self._feet_and_toes(i, sample)[1]
            elif spec == "hands":
                found = self._hands(i, sample)
            else:
                found = joints(clip, spec, "--trail")
            if not found:
                raise RenderError(f"{where(clip)}: --trail {spec}: this skeleton has none that its names show")
            points += [p for p in found if p not in points]
        floor = np.array([p == root_of(clip.parents) and "root" in o.trail for p in points])
        side = figure.sides(list(clip.names), np.asarray(clip.parents))
        tints = figure.tints(self.scene.colors[i])
        colors = np.array([tints[int(side[p])] for p in points])
        track = self._track(i, points)
        track[:, floor] = on_floor(track[:, floor], self.up, self.grounds[i] + LIFT * self.sizes[i])
        return _Trail(floor, colors, track)

    def _targets(self) -> np.ndarray:
        """The targets (F or 1, K, 3) in the scene's axes, drawn with the first clip; per-frame
        ones indexed by output frame. NaN where there is none."""
        scene, clip = self.scene, self.scene.clips[0]
        points = targets.load(scene.options.targets, len(clip), where(clip))
        if len(points) > 1:
            before, weight = scene.timelines[0].sources(np.arange(scene.length))
            points = points[np.minimum(before + (weight >= 0.5), len(points) - 1)]
        return scene.place(0, points)

    def _highlight(self, i: int) -> _Highlight:
        scene, clip, o = self.scene, self.scene.clips[i], self.scene.options
        fig = scene.figures[i]
        picked = joints(clip, ",".join(o.highlight), "--highlight") if o.highlight else []
        leaf = ~np.isin(fig.b, np.asarray(clip.parents))
        rows = np.isin(fig.a, picked) | (np.isin(fig.b, picked) & leaf)
        frames = None
        if o.highlight_frames:
            before, weight = scene.timelines[i].sources(np.arange(scene.length))
            source = before + (weight >= 0.5)
            frames = np.zeros(scene.length, bool)
            for a, b in capture_frame_ranges(clip, o.highlight_frames):
                frames |= (source >= a) & (source < b)
        # Each row's side from its colour (the figure's tints), then that side's highlight tint.
        base, color = figure.tints(scene.colors[i]), parse_color(o.highlight_color, "highlight_color")
        keys = list(base)
        side = np.argmin([np.abs(fig.static[:, 8:11] - base[k]).sum(axis=1) for k in keys], axis=0)
        hl = figure.tints(color)
        return _Highlight(rows, frames, color, np.array([hl[keys[s]] for s in side]).reshape(-1, 3))

    def _feet(self, i: int) -> _Feet | None:
        scene = self.scene
        fig = scene.figures[i]
        feet, toes = self._feet_and_toes(i, self._sample(i))
        if not feet:
            return None
        track = self._track(i, [f.points[0] for f in feet] + toes)
        k = len(feet)
        found = contacts.detect(track[:, :k], feet, self.up, scene.fps, scene.clips[i].figure_height())
        planted = found.planted
        f = np.arange(len(planted))[:, None]
        begins = planted & ~np.concatenate([np.zeros_like(planted[:1]), planted[:-1]])
        start = np.maximum.accumulate(np.where(begins, f, 0), axis=0)  # where each planted run began
        floor = self.grounds[i] + LIFT * self.sizes[i]
        ends = on_floor(np.take_along_axis(track, np.concatenate([start, start], axis=1)[:, :, None], axis=0),
                        self.up, floor)
        rows = [np.isin(fig.a, foot.points) for foot in feet]
        return _Feet(rows, planted, found.skating, ends[:, :k], ends[:, k:])

    # -- per chunk -----------------------------------------------------------------------------
    def add(self, chunk: np.ndarray, rows: list[np.ndarray]) -> list[np.ndarray]:
        """Each clip's figure rows (C, M, ROW) for output frames ``chunk``, recoloured, with its
        overlay rows appended."""
        out = []
        for i, fig_rows in enumerate(rows):
            extra = []
            if self.highlights[i] is not None:
                self._highlighted(self.highlights[i], chunk, fig_rows)
            feet = self.feet[i]
            if feet is not None:
                extra.append(self._contacts(feet, chunk, fig_rows, self.sizes[i]))
            if self.trails[i] is not None:
                extra.append(self._trail(self.trails[i], chunk, self.sizes[i]))
            if i == 0 and self.targets is not None:
                extra.append(self._target_rows(chunk, self.sizes[0]))
            out.append(np.concatenate([fig_rows, *extra], axis=1) if extra else fig_rows)
        return out

    @staticmethod
    def _highlighted(hl: _Highlight, chunk: np.ndarray, fig_rows: np.ndarray) -> None:
        """The highlighted frames' figures in the highlight tints, the highlighted joints in the colour."""
        if hl.frames is not None:
            fig_rows[hl.frames[chunk], :, 8:11] = hl.tinted
        fig_rows[:, hl.rows, 8:11] = hl.color

    def _contacts(self, feet: _Feet, chunk: np.ndarray, fig_rows: np.ndarray, size: float) -> np.ndarray:
        """Planted and skating feet recoloured in ``fig_rows``; the floor marks of planted feet."""
        planted, skating = feet.planted[chunk], feet.skating[chunk]
        for k, sel in enumerate(feet.rows):
            for state, color in ((planted[:, k], PLANTED), (skating[:, k], SKATING)):
                fig_rows[np.ix_(state, sel, [8, 9, 10])] = color
        marks = row_block(planted.shape[1], len(chunk))
        marks[:, :, 0:3] = feet.mark_a[chunk]
        marks[:, :, 3] = MARK_RADIUS * size
        marks[:, :, 4:7] = feet.mark_b[chunk]
        marks[:, :, 8:11] = PLANTED
        marks[:, :, 11] = planted  # opaque: a mark is no trail link (see the module)
        return marks


    def _trail(self, trail: _Trail, chunk: np.ndarray, size: float) -> np.ndarray:
        """(C, S x P, ROW): each frame's trails as up to ``SEGMENTS`` capsules per point, joining
        positions at whole multiples of a stride (so they stay put as the frames go by) and the
        current one, fading with age."""
        span = self.trail_frames
        stride = -(-span // SEGMENTS)
        count = -(-span // stride) + 1
        older = (chunk // stride * stride)[:, None] - stride * np.arange(count)  # (C, S), newest first
        newer = np.concatenate([chunk[:, None], older[:, :-1]], axis=1)
        fade = np.clip(1 - (chunk[:, None] - (older + newer) / 2) / span, 0, 1)
        if self.scene.options.trail_length == "all":
            fade = TRAIL_ALL_FLOOR + (1 - TRAIL_ALL_FLOOR) * fade
        alpha = np.where((older >= 0) & (newer > older), TRAIL_ALPHA * fade, 0.0)
        p = len(trail.floor)
        rows = row_block(count * p, len(chunk)).reshape(len(chunk), count, p, ROW)
        rows[..., 0:3] = trail.track[np.maximum(older, 0)]
        rows[..., 3] = np.where(trail.floor, FLOOR_TRAIL_RADIUS, TRAIL_RADIUS) * size
        rows[..., 4:7] = trail.track[np.maximum(newer, 0)]
        rows[..., 8:11] = trail.colors
        rows[..., 11] = alpha[:, :, None]
        return rows.reshape(len(chunk), count * p, ROW)


    def _target_rows(self, chunk: np.ndarray, size: float) -> np.ndarray:
        """A ball per target (K) and, with ``targets_path``, a capsule joining each to the next (K - 1)."""
        points = self.targets[np.minimum(chunk, len(self.targets) - 1)]  # (C, K, 3)
        there = np.isfinite(points).all(axis=2)
        points = np.where(there[:, :, None], points, 0.0)
        k = points.shape[1]
        path = self.scene.options.targets_path and k > 1
        rows = row_block(2 * k - 1 if path else k, len(chunk))
        balls, line = rows[:, :k], rows[:, k:]
        balls[..., 0:3] = balls[..., 4:7] = points
        balls[..., 3] = TARGET_RADIUS * size
        balls[..., 7] = 0.3 * TARGET_RADIUS * size  # over the line where they meet
        balls[..., 11] = there
        if path:
            line[..., 0:3], line[..., 4:7] = points[:, :-1], points[:, 1:]
            line[..., 3] = TRAIL_RADIUS * size
            line[..., 11] = np.where(there[:, :-1] & there[:, 1:], TARGET_PATH_ALPHA, 0.0)
        rows[..., 8:11] = TARGET
        return rows


def carriers(parents: np.ndarray, owners: np.ndarray) -> np.ndarray:
    """For each joint, the one whose capsules colour it: itself where it owns one (``owners``,
    each capsule's joint), else its nearest ancestor that does (fingers and toes folded into a
    hand or foot), else itself (it never takes a tint)."""
    owned = np.zeros(len(parents), bool)
    owned[owners] = True
    out = np.arange(len(parents))
    for j in range(len(parents)):  # a parent comes before its children
        p = parents[j]
        if not owned[j] and p >= 0 and owned[out[p]]:
            out[j] = out[p]
    return out


def tints(fig: figure.Figure, rows: np.ndarray, carrier: np.ndarray) -> np.ndarray | None:
    """The joints' tints (C, N, 4) float32 of a body whose shadow capsules ``fig`` came out of
    ``Overlays.add`` as the first rows of ``rows`` (C, M, ROW): each joint (through its
    ``carriers``) takes the colour of a capsule of its own that the overlays changed, alpha 1;
    None where they changed none, so the body is drawn as it is."""
    colours = rows[:, : len(fig.static), 8:11]
    changed = (colours != fig.static[None, :, 8:11]).any(axis=2)
    if not changed.any():
        return None
    by_joint = np.zeros((len(rows), len(carrier), 4), np.float32)
    frames, capsules = np.nonzero(changed)
    by_joint[frames, fig.a[capsules], :3] = colours[frames, capsules]
    by_joint[frames, fig.a[capsules], 3] = 1.0
    return np.ascontiguousarray(by_joint[:, carrier])


def visible(rows: np.ndarray) -> np.ndarray:
    """A frame's rows (M, ROW) without those not drawn (alpha 0; a body's shadow casters, alpha
    below 0, stay)."""
    return rows[rows[:, 11] != 0]

