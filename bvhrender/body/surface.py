"""A closed, smooth surface around capsules: the smooth union of their signed distances,
polygonised once with surface nets (one vertex per grid cell the surface crosses, one quad per
grid edge it crosses), then each vertex moved onto the surface along the gradient, and the flat
parts' triangles merged into fewer (``simplify.py``).

Pure NumPy, vectorised over grid points and vertices; the grid is only evaluated in each
capsule's own box (a narrow band), so the cost follows the body's volume, not the box around it.
"""

from __future__ import annotations

import numpy as np

from .profile import Primitives
from .simplify import simplify

CELLS = 56  # grid cells along the body's largest extent, for frames up to REFERENCE_HEIGHT
REFERENCE_HEIGHT = 720  # taller frames get proportionally more (up to MAX_CELLS)
MAX_CELLS = 112
_FAR = 1e30


def distances(prims: Primitives, points: np.ndarray, near: np.ndarray | None = None) -> np.ndarray:
    """Signed distance (approximate for tapered and squashed capsules) from each of ``points``
    (M, 3) to each capsule, (M, P), negative inside; or only to capsules ``near`` (M, K), (M, K)."""
    pick = (lambda x: x[None]) if near is None else (lambda x: x[near])
    a, ab, flat = pick(prims.a), pick(prims.b - prims.a), pick(prims.flat)
    ab2 = np.maximum(np.einsum("...k,...k->...", ab, ab), 1e-30)
    rel = points[:, None, :] - a
    t = np.clip(np.einsum("...k,...k->...", rel, ab) / ab2, 0.0, 1.0)
    q = rel - t[..., None] * ab
    # q's component along the squash axis grows by |flat|: q + (q.f) f / |f|
    q = q + np.einsum("...k,...k->...", q, flat)[..., None] * (flat / _length(flat))
    r0, r1 = pick(prims.r0), pick(prims.r1)
    return np.linalg.norm(q, axis=-1) - (r0 + t * (r1 - r0))


def _length(v: np.ndarray) -> np.ndarray:
    """|v| along the last axis, kept as an axis (1 for zero rows)."""
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(n > 0, n, 1.0)


def smooth_min(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    """Polynomial smooth minimum: min(a, b) rounded over a band of width ``k``."""
    h = np.clip(0.5 + 0.5 * (b - a) / k, 0.0, 1.0)
    return b + (a - b) * h - k * h * (1.0 - h)


def field(prims: Primitives, points: np.ndarray, near: np.ndarray | None = None) -> np.ndarray:
    """The body's signed distance at ``points`` (M, 3): the capsules smoothly united in their
    order, all of them or only each point's ``near`` ones (M, K), in increasing order."""
    d = distances(prims, points, near)
    blend = prims.blend[None] if near is None else prims.blend[near]
    out = d[:, 0]
    for i in range(1, d.shape[1]):
        out = smooth_min(out, d[:, i], blend[:, i])
    return out


def _grid(prims: Primitives, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """The field sampled on a grid around the body (+inf far outside): values (X, Y, Z), origin."""
    rmax = np.maximum(prims.r0, prims.r1)[:, None] * (1 + np.linalg.norm(prims.flat, axis=1))[:, None]
    lo_p = np.minimum(prims.a, prims.b) - rmax - prims.blend[:, None]
    hi_p = np.maximum(prims.a, prims.b) + rmax + prims.blend[:, None]
    origin = lo_p.min(axis=0) - 2 * cell
    shape = np.ceil((hi_p.max(axis=0) + 2 * cell - origin) / cell).astype(int) + 1
    values = np.full(tuple(shape), _FAR)
    for i in range(len(prims)):
        lo = np.floor((lo_p[i] - origin) / cell).astype(int)
        hi = np.ceil((hi_p[i] - origin) / cell).astype(int) + 1
        axes = [origin[k] + cell * np.arange(lo[k], hi[k]) for k in range(3)]
        pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        d = distances(prims, pts, np.full((len(pts), 1), i))[:, 0].reshape(hi - lo)
        block = values[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]]
        values[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]] = np.where(
            block >= _FAR, d, smooth_min(np.minimum(block, _FAR / 2), d, prims.blend[i]))
    return values, origin


# the 12 edges of a unit cell as pairs of corner numbers (corner = x + 2y + 4z)
_EDGES = np.array([(0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7)])
_CORNERS = np.array([(c & 1, (c >> 1) & 1, (c >> 2) & 1) for c in range(8)], float)


def surface_nets(values: np.ndarray, origin: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) and triangles (T, 3), wound counter-clockwise seen from outside, of the
    zero level of ``values`` sampled on a grid at ``origin`` with step ``cell``."""
    inside = values < 0
    nx, ny, nz = values.shape
    corner = np.stack([inside[(c & 1) : nx - 1 + (c & 1), ((c >> 1) & 1) : ny - 1 + ((c >> 1) & 1),
                              ((c >> 2) & 1) : nz - 1 + ((c >> 2) & 1)] for c in range(8)], axis=-1)
    count = corner.sum(axis=-1)
    active = (count > 0) & (count < 8)
    cells = np.argwhere(active)  # (V, 3)
    index = np.full(active.shape, -1, np.int64)
    index[tuple(cells.T)] = np.arange(len(cells))
    # each vertex at the mean of the points where its cell's edges cross zero
    f = np.stack([values[cells[:, 0] + int(o[0]), cells[:, 1] + int(o[1]), cells[:, 2] + int(o[2])]
                  for o in _CORNERS], axis=1)  # (V, 8)
    f = np.minimum(f, 1e6 * cell)
    f0, f1 = f[:, _EDGES[:, 0]], f[:, _EDGES[:, 1]]  # (V, 12)
    crossing = (f0 < 0) != (f1 < 0)
    t = np.where(crossing, f0 / np.where(crossing, f0 - f1, 1.0), 0.0)
    p = _CORNERS[_EDGES[:, 0]][None] + t[..., None] * (_CORNERS[_EDGES[:, 1]] - _CORNERS[_EDGES[:, 0]])[None]
    local = (p * crossing[..., None]).sum(axis=1) / crossing.sum(axis=1, keepdims=True)
    vertices = origin + (cells + local) * cell

    quads = []
    for axis in range(3):
        # grid edges along ``axis`` whose ends differ; the four cells around each share it
        a, b = (axis + 1) % 3, (axis + 2) % 3
        lo = [slice(0, n - 1) if k == axis else slice(1, n - 1) for k, n in enumerate(values.shape)]
        hi = [slice(1, n) if k == axis else slice(1, n - 1) for k, n in enumerate(values.shape)]
        flip = inside[tuple(lo)] != inside[tuple(hi)]
        edges = np.argwhere(flip)
        for k in (a, b):
            edges[:, k] += 1
        out = inside[tuple(edges.T)]  # inside at the low end: the surface faces +axis
        step_a, step_b = np.eye(3, dtype=np.int64)[a], np.eye(3, dtype=np.int64)[b]
        c00 = edges - step_a - step_b
        ring = np.stack([index[tuple(c.T)] for c in (c00, c00 + step_a, c00 + step_a + step_b, c00 + step_b)], 1)
        ring[~out] = ring[~out][:, ::-1]
        quads.append(ring)
    quads = np.concatenate(quads)
    quads = quads[(quads >= 0).all(axis=1)]
    # split each quad along its shorter diagonal
    d02 = np.linalg.norm(vertices[quads[:, 0]] - vertices[quads[:, 2]], axis=1)
    d13 = np.linalg.norm(vertices[quads[:, 1]] - vertices[quads[:, 3]], axis=1)
    short = (d02 <= d13)[:, None]
    tri_a = np.where(short, quads[:, [0, 1, 2]], quads[:, [0, 1, 3]])
    tri_b = np.where(short, quads[:, [0, 2, 3]], quads[:, [1, 2, 3]])
    return vertices, np.concatenate([tri_a, tri_b])


_TETRA = np.array([[1, -1, -1], [-1, -1, 1], [-1, 1, -1], [1, 1, 1]], float)
NEAR = 6  # capsules that can shape the surface at one vertex: the nearest few


def sample(prims: Primitives, points: np.ndarray, step: float, near: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The field (M,) and its gradient (M, 3) at ``points`` from four samples ``step`` away on a
    tetrahedron's corners (their mean is the value, to second order)."""
    f = np.stack([field(prims, points + step * k, near) for k in _TETRA], axis=1)  # (M, 4)
    return f.mean(axis=1), f @ _TETRA / (4 * step)


def cells_for(height: int) -> int:
    """Grid cells for a frame ``height`` pixels tall: a body's silhouette keeps segments of a
    few pixels (no more cells below 720 rows, where llvmpipe's cost per triangle tells)."""
    return int(np.clip(round(CELLS * height / REFERENCE_HEIGHT), CELLS, MAX_CELLS))


def polygonise(prims: Primitives, cells: int = CELLS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertices (V, 3), unit normals (V, 3) and triangles (T, 3) of the body's surface, with
    fewer triangles where it is flat (``simplify``)."""
    span = np.ptp(np.concatenate([prims.a, prims.b]), axis=0).max() + 2 * max(prims.r0.max(), prims.r1.max())
    cell = span / cells
    values, origin = _grid(prims, cell)
    vertices, triangles = surface_nets(values, origin, cell)
    vertices, normals = _onto(prims, vertices, cell)
    vertices, normals, triangles = simplify(vertices, normals, triangles, cell)
    vertices, normals = _onto(prims, vertices, cell)
    return vertices, normals, triangles


def _onto(prims: Primitives, vertices: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """``vertices`` moved onto the surface (Newton steps along the gradient), and their normals."""
    near = np.sort(np.argsort(distances(prims, vertices), axis=1)[:, :NEAR], axis=1)
    for _ in range(2):
        f, g = sample(prims, vertices, 0.25 * cell, near)
        step = f[:, None] * g / np.maximum(np.einsum("vk,vk->v", g, g), 1e-12)[:, None]
        vertices = vertices - np.clip(step, -cell, cell)
    _, g = sample(prims, vertices, 0.25 * cell, near)
    return vertices, g / np.maximum(np.linalg.norm(g, axis=1, keepdims=True), 1e-12)
