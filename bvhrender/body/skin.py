"""Binding the surface to the skeleton, once: each vertex's (at most) four joints and weights,
its texture coordinates around and along the limbs, and the edge list the anti-aliasing pass
draws silhouettes from.

Weights come from the distance to each joint's capsules: the nearest joint and the ones it
touches in the tree (its parent and children) share a vertex by how much farther each is than
the nearest, over a band a little wider than the limb's radius, so every joint blends softly
and a hand resting on a thigh in the bind pose never follows the leg.
"""

from __future__ import annotations

import numpy as np

from .profile import Primitives
from .surface import distances

INFLUENCES = 4
FALLOFF = 0.6  # blend band across a joint, as a share of the local radius


def _owner_tree(prims: Primitives, parents: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The joints owning capsules (U,) and, for each, the index among them of its nearest
    owning ancestor (-1 for none)."""
    owners = np.unique(prims.owner)
    slot = {int(j): k for k, j in enumerate(owners)}
    up = np.full(len(owners), -1)
    for k, j in enumerate(owners):
        p = parents[j]
        while p >= 0 and int(p) not in slot:
            p = parents[p]
        up[k] = slot.get(int(p), -1)
    return owners, up


def weights(prims: Primitives, parents: np.ndarray, vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Joint indices (V, 4) int64 and weights (V, 4) float32 summing to 1 (unused slots: weight 0
    on the first joint)."""
    owners, up = _owner_tree(prims, parents)
    d = distances(prims, vertices)  # (V, P)
    per = np.full((len(vertices), len(owners)), np.inf)
    slot = np.searchsorted(owners, prims.owner)
    for k in range(len(owners)):
        cols = slot == k
        per[:, k] = d[:, cols].min(axis=1)
    touch = np.eye(len(owners), dtype=bool)  # a joint, its parent and its children
    child = np.flatnonzero(up >= 0)
    touch[child, up[child]] = touch[up[child], child] = True
    near = per.argmin(axis=1)
    best = per[np.arange(len(vertices)), near]
    cand = np.where(touch[near], per, np.inf)
    radius = 0.5 * (prims.r0 + prims.r1)
    nearest_prim = d.argmin(axis=1)
    band = FALLOFF * np.maximum(radius[nearest_prim] + np.maximum(best, 0), 1e-12)
    w = np.clip(1 - (cand - best[:, None]) / band[:, None], 0, 1) ** 2
    k = min(INFLUENCES, len(owners))
    top = np.argsort(-w, axis=1)[:, :k]
    tw = np.take_along_axis(w, top, axis=1)
    tw = tw / tw.sum(axis=1, keepdims=True)
    joints = np.zeros((len(vertices), INFLUENCES), np.int64)
    out = np.zeros((len(vertices), INFLUENCES), np.float32)
    joints[:, :k] = owners[top]
    out[:, :k] = tw
    joints[:, k:] = joints[:, :1]
    return joints, out


def texture_coords(prims: Primitives, parents: np.ndarray, vertices: np.ndarray, joints: np.ndarray,
                   w: np.ndarray, front: np.ndarray) -> np.ndarray:
    """(V, 3) float32: the direction around the limb as (cos, sin) and the distance along the
    body from the root, in limb circumferences. Each joint's angle is measured from a reference
    carried down the tree from its parent's (the least turn), so coordinates of neighbouring
    joints agree where their weights blend (between joints that carry on the same way; where
    the body branches, each vertex takes its main joint's); the fragment shader takes the angle
    of the blended (cos, sin), so the seam where it wraps costs nothing."""
    owners, up = _owner_tree(prims, parents)
    slot = np.searchsorted(owners, prims.owner)
    length = np.linalg.norm(prims.b - prims.a, axis=1)
    axis, start, ref, along0 = np.zeros((len(owners), 3)), np.zeros((len(owners), 3)), np.zeros((len(owners), 3)), \
        np.zeros(len(owners))
    for k in range(len(owners)):  # owners are in file order: parents first
        mine = np.flatnonzero(slot == k)
        main = mine[np.argmax(length[mine])]
        axis[k] = (prims.b[main] - prims.a[main]) / max(length[main], 1e-12)
        start[k] = prims.a[main]
        base = ref[up[k]] if up[k] >= 0 else front
        r = base - (base @ axis[k]) * axis[k]
        if np.linalg.norm(r) < 1e-6:
            r = np.cross(axis[k], [1.0, 0.0, 0.0] if abs(axis[k][0]) < 0.9 else [0.0, 1.0, 0.0])
        ref[k] = r / np.linalg.norm(r)
        if up[k] >= 0:
            along0[k] = along0[up[k]] + max(0.0, float((start[k] - start[up[k]]) @ axis[up[k]]))
    k = np.searchsorted(owners, joints)  # (V, 4)
    # blend only across joints that carry on the same way (a thigh into its shin): where the
    # pelvis turns into the legs the coordinates would cancel into a smear; there they meet
    main = k[np.arange(len(k)), w.argmax(axis=1)]
    w = w * ((np.einsum("vik,vk->vi", axis[k], axis[main]) > 0.5) | (k == main[:, None]))
    w = w / w.sum(axis=1, keepdims=True)
    rel = vertices[:, None, :] - start[k]
    t = np.einsum("vik,vik->vi", rel, axis[k])
    radial = rel - t[..., None] * axis[k]
    cos = np.einsum("vik,vik->vi", radial, ref[k])
    sin = np.einsum("vik,vik->vi", radial, np.cross(axis[k], ref[k]))
    norm = np.maximum(np.hypot(cos, sin), 1e-12)
    circumference = 2 * np.pi * float(np.median(0.5 * (prims.r0 + prims.r1)))
    out = np.empty((len(vertices), 3), np.float32)
    out[:, 0] = (w * cos / norm).sum(axis=1)
    out[:, 1] = (w * sin / norm).sum(axis=1)
    out[:, 2] = (w * (along0[k] + t)).sum(axis=1) / circumference
    return out


def silhouette_edges(triangles: np.ndarray) -> np.ndarray:
    """(E, 4) uint32 ``(o1, v0, v1, o2)`` for every edge two triangles share, ``o1`` opposite it
    in the triangle ``(v0, v1, o1)`` and ``o2`` in ``(v1, v0, o2)``: lines-with-adjacency, from
    which a geometry shader sees where the surface turns from facing the camera to facing away.
    Where more than two triangles meet at an edge (surface nets pinch thin parts so), each one
    running one way is paired with one running the other; an edge with no partner is left out."""
    tri = np.asarray(triangles, np.int64)
    v0 = tri.reshape(-1)
    v1 = np.roll(tri, -1, axis=1).reshape(-1)
    opp = np.roll(tri, -2, axis=1).reshape(-1)
    n = int(tri.max()) + 1 if len(tri) else 1
    fwd, bwd = np.flatnonzero(v0 < v1), np.flatnonzero(v0 > v1)

    def ranked(edges, key):
        """The edges sorted by key, with each one's rank among those of equal key folded in."""
        order = np.argsort(key, kind="stable")
        k = key[order]
        first = np.r_[0, np.flatnonzero(np.diff(k)) + 1]
        rank = np.arange(len(k)) - np.repeat(first, np.diff(np.r_[first, len(k)]))
        return edges[order], k * 64 + np.minimum(rank, 63)

    f, kf = ranked(fwd, v0[fwd] * n + v1[fwd])
    b, kb = ranked(bwd, v1[bwd] * n + v0[bwd])
    pos = np.minimum(np.searchsorted(kb, kf), max(len(kb) - 1, 0))
    found = (kb[pos] == kf) if len(kb) else np.zeros(len(kf), bool)
    f, b = f[found], b[pos[found]]
    return np.stack([opp[f], v0[f], v1[f], opp[b]], axis=1).astype(np.uint32)
