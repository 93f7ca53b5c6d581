"""A figure as NumPy arrays: capsule instances per frame, their sizes and colours, the floor's height.

Every drawn thing is a capsule from point ``a`` to point ``b`` with a radius (a sphere is a
capsule with ``a == b``), so one instanced draw covers a whole figure and back-to-front order
holds between joints and bones alike. One instance row is ``frame.ROW`` float32s::

    a.xyz, radius,  b.xyz, depth bias,  r, g, b, alpha

(alpha 1 for the figure; under 1 a translucent link of a chain, a trail, with flat ends and no
shadow; 0 not drawn)

Radii scale with the figure (``figure_size``), so file units never matter, and shrink where
points crowd (fingers, face rigs) so neighbouring balls and bones never swell into one blob.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from .frame import ROW

LEFT, CENTRE, RIGHT = 1, 0, -1

# Depth priority where shapes coincide (a ball around a bone end, two bones meeting): the
# higher wins, in units of the shape's own radius. Joints, then centre bones, then side bones.
BIAS = {"joint": 0.30, "centre": 0.15, "side": 0.0}

# Radii as fractions of the figure size, per style: (joint ball, bone).
RADII = {
    "bones": (0.017, 0.011),
    "points": (0.020, 0.0),
    "sticks": (0.0, 0.0045),
    "points+sticks": (0.016, 0.0045),
}

_TOKEN_SPLIT = re.compile(r"[\s_.\-:|]+")
_CAMEL_SIDE = re.compile(r"^([lrLR])(?=[A-Z])")  # lShldr, rThigh, LHipJoint, RKnee (not Root)


def side_of(name: str) -> int:
    """LEFT, RIGHT or CENTRE from a joint name, the way exporters spell it.

    ``LeftArm``, ``mixamorig:RightHand``, ``L_Hip``, ``hip_R``, ``thigh.L``, ``Bip01 L Thigh``,
    ``lShldr``, ``RHipJoint`` — case-insensitive for whole words, case-sensitive for the one-letter camel
    prefix so that ``Root`` or ``LowerBack`` stay centre.
    """
    base = name.rsplit(":", 1)[-1]  # drop a namespace such as "mixamorig:"
    low = base.lower()
    if "left" in low:
        return LEFT
    if "right" in low:
        return RIGHT
    tokens = {t.lower() for t in _TOKEN_SPLIT.split(base) if t}
    # A lone letter anywhere: "L_Hip", "hip_R", and 3ds Max Biped's "Bip01 L Thigh".
    if len(tokens) > 1 and len(tokens & {"l", "r"}) == 1:
        return LEFT if "l" in tokens else RIGHT
    m = _CAMEL_SIDE.match(base)
    if m:
        return LEFT if m.group(1) in "lL" else RIGHT
    return CENTRE


def sides(names: tuple[str, ...] | list[str], parents: np.ndarray) -> np.ndarray:
    """Side of every point; a point whose name says nothing takes its parent's (End Sites, fingers)."""
    out = np.zeros(len(names), np.int64)
    for i, name in enumerate(names):
        s = side_of(name)
        out[i] = s if s != CENTRE or parents[i] < 0 else out[parents[i]]
    return out


def tints(color: tuple[float, float, float]) -> dict[int, np.ndarray]:
    """Base colour for centre, cool for left, warm for right: sides read at a glance."""
    base = np.asarray(color, float)
    cool, warm = np.array([0.30, 0.58, 0.98]), np.array([0.98, 0.45, 0.30])
    return {CENTRE: base, LEFT: 0.45 * base + 0.55 * cool, RIGHT: 0.45 * base + 0.55 * warm}


def figure_size(extents: np.ndarray) -> float:
    """One length for the figure: the diagonal of its typical per-frame box."""
    return float(np.linalg.norm(extents)) or 1.0


@dataclass(frozen=True)
class Figure:
    """The static part of one skeleton's drawing: which points each instance joins, and how."""

    a: np.ndarray  # (M,) point index
    b: np.ndarray  # (M,) point index (== a for a ball)
    static: np.ndarray  # (M, ROW) float32 with radius, bias and colour filled in
    max_radius: float

    def __len__(self) -> int:
        return len(self.a)


_PAIRS = 1 << 20  # point pairs compared at once: memory stays linear in a sibling group's size


def crowding(parents: np.ndarray, rest: np.ndarray, size: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Which points coincide, and how close the others crowd, among points rigidly tied together.

    Only a point's parent, children and siblings count: their distances are fixed by the
    skeleton's offsets, so one pose (``rest``) stands for every frame, while two hands touching
    in that pose prove nothing. Returns ``same`` (N,), the first point each one coincides with
    (itself if none; helper joints such as MakeHuman's ``__Eye_L``/``__Eye_R`` share one spot),
    ``near`` (N,), the distance to the nearest tied point that does not coincide, and ``sib``
    (N,), the same over siblings only (inf where there is none).
    """
    parents = np.asarray(parents)
    n = len(parents)
    eps = 1e-4 * size
    same = np.arange(n)
    near = np.full(n, np.inf)
    sib = np.full(n, np.inf)
    children = np.flatnonzero(parents >= 0)
    children = children[np.argsort(parents[children], kind="stable")]
    bounds = np.flatnonzero(np.diff(parents[children])) + 1
    # Groups in parent order: a parent precedes its children in BVH order, so a parent's own
    # ``same`` is final before its children are matched against it.
    for kids in np.split(children, bounds) if len(children) else []:
        group = np.concatenate([[parents[kids[0]]], kids])
        pts = rest[group]
        block = max(1, _PAIRS // len(group))
        for s in range(0, len(group), block):
            d = np.linalg.norm(pts[s : s + block, None] - pts[None], axis=2)  # (block, group)
            together = d <= eps
            firsts = together.argmax(axis=1)  # the earliest of the group at each one's spot
            for i in np.flatnonzero(firsts < np.arange(s, s + len(d))):
                same[group[s + i]] = same[group[firsts[i]]]
            d[together] = np.inf
            near[group[s : s + len(d)]] = np.minimum(near[group[s : s + len(d)]], d.min(axis=1))
            kids_here = slice(1 if s == 0 else 0, None)  # the parent's row is no sibling's
            rows = group[s : s + len(d)][kids_here]
            sib[rows] = np.minimum(sib[rows], d[kids_here, 1:].min(axis=1, initial=np.inf))
    return same, near, sib


def build_figure(
    parents: np.ndarray,
    is_end_site: np.ndarray,
    side: np.ndarray,
    rest: np.ndarray,
    style: str,
    size: float,
    color: tuple[float, float, float],
) -> Figure:
    """Instances for one skeleton in ``style``.

    Bones join each point to its parent, roots' children included; bones of zero length in
    ``rest`` (a typical pose) are dropped, and so are balls and bones that another one already
    draws at the same spot (coincident helper joints), which would otherwise flicker between
    two tints as the depth order of equals changes. Balls sit on joints, not End Sites (a bone's
    rounded end already closes it), except in ``points``, where every point is a ball.
    """
    parents = np.asarray(parents)
    n = len(parents)
    r_joint, r_bone = (f * size for f in RADII[style])
    same, near, sib = crowding(parents, rest, size)
    # One spot, one tint: a spot that left and right helpers share is drawn neutral.
    spot_side = np.asarray(side, np.int64).copy()
    for j in np.flatnonzero(same != np.arange(n)):
        if spot_side[same[j]] != side[j]:
            spot_side[same[j]] = CENTRE
    child = np.flatnonzero(parents >= 0)
    length = np.linalg.norm(rest[child] - rest[parents[child]], axis=1) if len(child) else np.zeros(0)
    keep = length > 1e-4 * size
    child, length = child[keep], length[keep]
    colors = tints(color)

    rows, a_idx, b_idx = [], [], []
    if r_bone > 0:
        # A short bone gets thinner, never fatter than a third of its length, and bones fanning
        # out to close siblings (metacarpals, face bones) no fatter than half their spacing.
        radius = np.minimum(np.minimum(r_bone, length / 3), 0.5 * sib[child])
        drawn = set()
        for c, r in zip(child, radius):
            ends = (int(same[parents[c]]), int(same[c]))
            if ends in drawn:
                continue
            drawn.add(ends)
            s = int(spot_side[same[c]])
            rows.append((r, BIAS["centre" if s == CENTRE else "side"], colors[s]))
            a_idx.append(parents[c])
            b_idx.append(c)
    if r_joint > 0:
        # A ball is no wider than half the gap to its nearest tied neighbour: balls never overlap.
        balls = np.arange(n) if style == "points" else np.flatnonzero(~np.asarray(is_end_site))
        for j in balls:
            if same[j] != j:
                continue
            rows.append((min(r_joint, 0.5 * near[j]), BIAS["joint"], colors[int(spot_side[j])]))
            a_idx.append(j)
            b_idx.append(j)

    static = np.zeros((len(rows), ROW), np.float32)
    for k, (r, bias, col) in enumerate(rows):
        static[k, 3] = r
        static[k, 7] = bias * r
        static[k, 8:11] = col
        static[k, 11] = 1.0
    max_radius = float(static[:, 3].max()) if len(rows) else 0.0
    return Figure(np.asarray(a_idx, np.int64), np.asarray(b_idx, np.int64), static, max_radius)


def instances(figure: Figure, positions: np.ndarray) -> np.ndarray:
    """(F, M, ROW) float32 instance rows for positions (F, N, 3)."""
    out = np.broadcast_to(figure.static, (len(positions),) + figure.static.shape).copy()
    out[:, :, 0:3] = positions[:, figure.a]
    out[:, :, 4:7] = positions[:, figure.b]
    return out


def back_to_front(rows: np.ndarray, eye: np.ndarray | list[np.ndarray]) -> np.ndarray:
    """Rows (F, M, ROW) sorted farthest first from ``eye`` (one (3,) or one per frame), so each
    shape's soft edge blends over what lies behind it."""
    mid = 0.5 * (rows[:, :, 0:3] + rows[:, :, 4:7])
    eye = np.asarray(eye, np.float32).reshape(-1, 1, 3)
    dist = np.einsum("fmk,fmk->fm", mid - eye, mid - eye)
    order = np.argsort(-dist, axis=1)
    return np.take_along_axis(rows, order[:, :, None], axis=1)


def ground_height(lowest: float, radius: float) -> float:
    """The floor: under the lowest point of the whole clip by the drawn radius there, so feet rest on it."""
    return lowest - radius


def grid_spacing(size: float) -> float:
    """A round grid step (1, 2 or 5 times a power of ten) near a quarter of the figure's size."""
    target = size / 4
    exp = np.floor(np.log10(target))
    for m in (1, 2, 5, 10):
        if m * 10**exp >= target * 0.7:
            return float(m * 10**exp)
    return float(10 ** (exp + 1))
