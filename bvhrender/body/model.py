"""One skeleton's body, made once: the skinned mesh (``BodyMesh``, what the GL pass draws), the
capsules its contact shadow and footprint come from (a ``figure.Figure``), and the per-frame
bone transforms in the scene's axes (``Body.bones``).

The mesh is made in the *bind pose*: the rest pose (every channel zero, the OFFSETs) where it is
a pose (most are a T-pose), else the first frame (rigs whose OFFSETs are all zero and whose
positions come from the channels). Geometry is cached per skeleton and bind pose, so a batch of
captures of one rig, or a sheet of several styles, meshes it once.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from .. import figure
from ..frame import ROW
from . import pose, profile, skin, surface

_CACHE: OrderedDict = OrderedDict()  # geometry by skeleton and bind pose
_CACHE_SIZE = 8
SHADOW_ONLY = -1.0  # the alpha of an instance row that is not drawn but casts its shadow (frame.ROW)


@dataclass(frozen=True, eq=False)
class BodyMesh:
    """A mesh bound to a skeleton of ``bones`` joints, in the bind pose's file coordinates; the
    GL pass keeps its buffers for as long as the object lives. float32 unless said."""

    vertices: np.ndarray  # (V, 3)
    normals: np.ndarray  # (V, 3)
    uvs: np.ndarray  # (V, 3): cos and sin around the limb, distance along it (skin.texture_coords)
    colors: np.ndarray  # (V, 3) linear 0..1
    joints: np.ndarray  # (V, 4) joint indices (as floats: exact below 2**24)
    weights: np.ndarray  # (V, 4), each row summing to 1
    triangles: np.ndarray  # (T, 3) uint32, counter-clockwise seen from outside
    edges: np.ndarray  # (E, 4) uint32, lines with adjacency (skin.silhouette_edges)
    bones: int
    texture: np.ndarray | None = None  # (H, W, 4) uint8, top row first


@dataclass(frozen=True)
class _Geometry:
    vertices: np.ndarray
    normals: np.ndarray
    uvs: np.ndarray
    joints: np.ndarray
    weights: np.ndarray
    triangles: np.ndarray
    edges: np.ndarray
    prims: profile.Primitives


def bind_pose(rest: np.ndarray, first: np.ndarray, parents: np.ndarray) -> bool:
    """Whether to bind to the rest pose (True) rather than the first frame: the rest pose must
    be no flatter than a T-pose and have the bones the motion has (rigs with six channels a joint
    may have all-zero OFFSETs)."""
    ext = np.sort(np.ptp(rest, axis=0))
    if ext[1] < 0.15 * ext[2]:
        return False
    child = np.flatnonzero(parents >= 0)
    if not len(child):
        return True
    lr = np.linalg.norm(rest[child] - rest[parents[child]], axis=1)
    lf = np.linalg.norm(first[child] - first[parents[child]], axis=1)
    return float(np.median(np.abs(lr - lf))) <= 0.1 * float(np.median(np.maximum(lf, lr))) + 1e-12


def geometry(names, parents: np.ndarray, is_end_site: np.ndarray, bind: np.ndarray, up: np.ndarray,
             cells: int = surface.CELLS) -> _Geometry:
    """The bound mesh of a skeleton in bind pose ``bind`` (N, 3), polygonised on ``cells`` grid
    cells along its largest extent, from the cache when it has it."""
    is_end_site = np.asarray(is_end_site, bool)
    key = (tuple(names), parents.tobytes(), is_end_site.tobytes(), np.asarray(bind, np.float64).tobytes(), tuple(up),
           cells)
    if key in _CACHE:
        _CACHE.move_to_end(key)
        return _CACHE[key]
    side = figure.sides(names, parents)
    prims = profile.primitives(names, parents, bind, side, up, is_end_site)
    vertices, normals, triangles = surface.polygonise(prims, cells)
    joints, weights = skin.weights(prims, parents, vertices)
    front = profile.front_axis(bind, side, up)
    if front is None:
        front = np.cross(up, [1.0, 0.0, 0.0] if abs(up[0]) < 0.9 else [0.0, 1.0, 0.0])
    uvs = skin.texture_coords(prims, parents, vertices, joints, weights, front)
    geo = _Geometry(vertices.astype(np.float32), normals.astype(np.float32), uvs, joints, weights,
                    triangles.astype(np.uint32), skin.silhouette_edges(triangles), prims)
    _CACHE[key] = geo
    while len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return geo


class Body:
    """A clip's body for one scene: its mesh in the scene's colours, its shadow capsules, and
    the transforms from the bind pose to any frame's pose in the scene's axes.

    ``skeleton``: names, parents, is_end_site (a ``Skeleton``); ``bind_world`` (N, 4, 4): the
    bind pose's world transforms (file axes); ``to_scene`` (4, 4):
    file axes to the scene's (the up-axis turn and the origin shift); ``side``: each joint's
    side tint (``figure.LEFT``/``RIGHT``/``CENTRE``); ``texture``: an image or None; ``cells``:
    the mesh's resolution (``surface.cells_for`` a frame height).
    """

    def __init__(self, skeleton, bind_world: np.ndarray, up: np.ndarray, to_scene: np.ndarray,
                 side: np.ndarray, color: tuple[float, float, float], texture: np.ndarray | None = None,
                 cells: int = surface.CELLS):
        parents = np.asarray(skeleton.parents)
        bind = bind_world[:, :3, 3]
        geo = geometry(skeleton.names, parents, skeleton.is_end_site, bind, up, cells)
        self._unbind = np.linalg.inv(bind_world)
        self._to_scene = np.asarray(to_scene, float)
        tints = figure.tints(color)
        joint_color = np.stack([tints[int(s)] for s in side])  # (N, 3)
        colors = np.einsum("vk,vkc->vc", geo.weights, joint_color[geo.joints]).astype(np.float32)
        self.mesh = BodyMesh(geo.vertices, geo.normals, geo.uvs, colors, geo.joints.astype(np.float32),
                             geo.weights, geo.triangles, geo.edges, len(parents), texture)
        self.figure = _shadow_figure(geo.prims, bind, side, up, color)

    def bones(self, world: np.ndarray) -> np.ndarray:
        """Dual quaternions (F, N, 8) float32 of the skinning transforms for world transforms
        (F, N, 4, 4) in the file's axes: the scene's axes after each joint's pose after its bind
        pose undone."""
        return pose.dual_quaternions(self._to_scene @ world @ self._unbind)


def _shadow_figure(prims: profile.Primitives, bind: np.ndarray, side: np.ndarray, up: np.ndarray,
                   color) -> figure.Figure:
    """The body's capsules as figure instances that draw nothing (alpha ``SHADOW_ONLY``) but
    cast the contact shadow and bound the footprint: from each capsule's joint to the point it reaches towards,
    as thick as the capsule (plus any reach past that point, for hands and heads with no points
    beyond them). Its ``max_radius`` is the body's radius at its lowest point, where the floor goes."""
    reach = np.linalg.norm(prims.b - bind[prims.toward], axis=1)
    radius = np.maximum(prims.r0, prims.r1) * (1 + np.linalg.norm(prims.flat, axis=1)) + reach
    static = np.zeros((len(prims), ROW), np.float32)
    static[:, 3] = radius
    static[:, 8:11] = np.stack([figure.tints(color)[int(side[j])] for j in prims.owner])
    static[:, 11] = SHADOW_ONLY
    low = int(np.argmin(np.minimum(prims.a @ up - prims.r0, prims.b @ up - prims.r1)))
    return figure.Figure(prims.owner.copy(), prims.toward.copy(), static, float(max(prims.r0[low], prims.r1[low])))
