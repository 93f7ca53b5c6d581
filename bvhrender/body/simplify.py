"""Fewer triangles where the body is flat: edge collapses on the polygonised surface.

Surface nets give every part of the body triangles of one size, the one its thinnest limbs
need; a CPU rasteriser pays per triangle, and the torso and thighs do not need them. Each round
collapses, to its midpoint, every edge it can of an independent set (no two within a vertex's
ring of each other) whose ends' normals nearly agree, where the mesh keeps its topology (the
ends share exactly the two neighbours across the edge), no triangle around it turns over and no
edge grows past a few cells. Thin limbs and the blends across joints are curved, so their
triangles stay. Pure NumPy but for the choice of each round's set.
"""

from __future__ import annotations

import numpy as np

FLAT = 0.04  # 1 - cos of the largest angle between the normals of an edge's ends it collapses (~16 deg)
LONGEST = 4.0  # cells: no edge is made longer (skinning bends a long edge less smoothly)
KEEP = 0.55  # stop at this share of the triangles
ROUNDS = 8


def simplify(vertices: np.ndarray, normals: np.ndarray, triangles: np.ndarray,
             cell: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(vertices, normals, triangles) of a closed mesh with flat parts' edges collapsed; the
    moved vertices lie off the surface by a fraction of a cell (``surface.polygonise`` moves
    them back)."""
    v, n, tri = vertices.copy(), normals.copy(), np.asarray(triangles, np.int64)
    target = KEEP * len(tri)
    for _ in range(ROUNDS):
        if len(tri) <= target:
            break
        pairs = _chosen(v, n, tri)
        if not len(pairs):
            break
        pairs = pairs[_valid(v, tri, pairs, LONGEST * cell)]
        if not len(pairs):
            break
        a, b = pairs.T
        v[a] = 0.5 * (v[a] + v[b])
        n[a] = n[a] + n[b]
        n[a] /= np.linalg.norm(n[a], axis=1, keepdims=True)
        into = np.arange(len(v))
        into[b] = a
        tri = into[tri]
        tri = tri[(tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 2] != tri[:, 0])]
    used = np.unique(tri)
    index = np.full(len(v), -1, np.int64)
    index[used] = np.arange(len(used))
    return v[used], n[used], index[tri]


def _chosen(v: np.ndarray, n: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """(C, 2) edges to collapse this round, flattest first: no two within a ring of each other,
    each with exactly two neighbours in common (those across it)."""
    pairs = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    key = np.unique(pairs[:, 0] * len(v) + pairs[:, 1])
    edges = np.stack([key // len(v), key % len(v)], axis=1)
    cost = 1.0 - np.einsum("ij,ij->i", n[edges[:, 0]], n[edges[:, 1]])
    flat = np.flatnonzero(cost < FLAT)
    ring: list[set[int]] = [set() for _ in range(len(v))]
    for a, b in edges.tolist():
        ring[a].add(b)
        ring[b].add(a)
    locked = np.zeros(len(v), bool)
    out = []
    for a, b in edges[flat[np.argsort(cost[flat], kind="stable")]].tolist():
        if locked[a] or locked[b] or len(ring[a] & ring[b]) != 2:
            continue
        out.append((a, b))
        locked[[a, b, *ring[a], *ring[b]]] = True
    return np.array(out, np.int64).reshape(-1, 2)


def _valid(v: np.ndarray, tri: np.ndarray, pairs: np.ndarray, longest: float) -> np.ndarray:
    """Which collapses of ``pairs`` (an independent set) turn no triangle around them over and
    make no edge longer than ``longest``."""
    owner = np.full(len(v), -1, np.int64)
    owner[pairs[:, 0]] = owner[pairs[:, 1]] = np.arange(len(pairs))
    moved = v.copy()
    moved[pairs[:, 0]] = moved[pairs[:, 1]] = 0.5 * (v[pairs[:, 0]] + v[pairs[:, 1]])
    corner = owner[tri]  # (T, 3): the collapse each corner belongs to, -1 for none
    mine = corner.max(axis=1)  # one collapse at most touches a triangle (the set is independent)
    touched = np.flatnonzero(mine >= 0)
    t = tri[touched]
    gone = (corner[touched] >= 0).sum(axis=1) == 2  # the edge's own two triangles vanish
    before = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    p = moved[t]
    after = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    size = np.linalg.norm(before, axis=1) * np.linalg.norm(after, axis=1)
    turned = np.einsum("ij,ij->i", before, after) <= 0.3 * np.maximum(size, 1e-30)
    long = np.linalg.norm(p - np.roll(p, 1, axis=1), axis=2).max(axis=1) > longest
    bad = np.zeros(len(pairs), bool)
    np.logical_or.at(bad, mine[touched], ~gone & (turned | long))
    return ~bad
