"""Framing: where the camera stands, from the clip's own extent, so units never matter.

Pure NumPy. Conventions: the up axis is world +Y or +Z; "front" is the side the figure faces
(+Z for Y-up, -Y for Z-up unless the figure says otherwise); azimuth turns about the up axis
from the front towards the figure's left, elevation lifts above the horizon. Matrices act on
column vectors; the projection flips Y so image row 0 is the top of the picture as GL reads it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

UP = {"y": np.array([0.0, 1.0, 0.0]), "z": np.array([0.0, 0.0, 1.0])}
FRONT = {"y": np.array([0.0, 0.0, 1.0]), "z": np.array([0.0, -1.0, 0.0])}
# (azimuth, elevation) in degrees for each --view; None is the three-quarter default. Azimuth
# turns from the front towards the figure's left, so "left" (and "side") sees its left side.
VIEW_ANGLES = {None: (35.0, 16.0), "three-quarter": (35.0, 16.0), "front": (0.0, 8.0), "back": (180.0, 8.0),
               "left": (90.0, 8.0), "side": (90.0, 8.0), "right": (-90.0, 8.0), "top": (0.0, 90.0)}
FOV_Y = 30.0  # degrees: long enough a lens to keep perspective gentle
MARGIN = 0.88  # share of the half-frame the subject may fill
MIN_FILL = 1 / 3  # --camera auto: below this share of the frame's height the fitted view follows instead
FOLLOW_FILL = 2 / 3  # ...and the follow camera keeps the figure about this tall
EDGE = 0.96  # the share of the half-frame auto's follow camera lets the figure reach
LAG = 0.5  # the farthest, in figure sizes, a follow camera's track strays from the root's path


@dataclass(frozen=True, eq=False)
class Camera:
    """A perspective pin-hole: eye, target, screen-up, vertical field of view, aspect, clip planes.

    Its matrices are computed once (the renderer asks for them several times a frame)."""

    eye: np.ndarray
    target: np.ndarray
    up: np.ndarray
    aspect: float
    near: float
    far: float
    fov_y: float = FOV_Y

    def view(self) -> np.ndarray:
        """World to camera (4, 4): camera looks down its -Z, +Y up on screen."""
        return self._view

    def projection(self) -> np.ndarray:
        """Camera to clip (4, 4), GL depth range, Y flipped so the picture's top is row 0."""
        return self._projection

    @cached_property
    def _view(self) -> np.ndarray:
        f = self.target - self.eye
        f = f / np.linalg.norm(f)
        r = np.cross(f, self.up)
        r = r / np.linalg.norm(r)
        u = np.cross(r, f)
        m = np.eye(4)
        m[0, :3], m[1, :3], m[2, :3] = r, u, -f
        m[:3, 3] = -m[:3, :3] @ self.eye
        m.flags.writeable = False
        return m

    @cached_property
    def _projection(self) -> np.ndarray:
        t = 1.0 / math.tan(math.radians(self.fov_y) / 2)
        n, f = self.near, self.far
        p = np.zeros((4, 4))
        p[0, 0] = t / self.aspect
        p[1, 1] = -t
        p[2, 2] = (f + n) / (n - f)
        p[2, 3] = 2 * f * n / (n - f)
        p[3, 2] = -1.0
        p.flags.writeable = False
        return p

    def shifted(self, delta: np.ndarray) -> Camera:
        """The same camera moved by ``delta`` (eye and target together): the same rotation and
        projection, bit for bit (a follow camera makes one a tile a frame), and the same ``base``."""
        cam = replace(self, eye=self.eye + delta, target=self.target + delta)
        view = self._view.copy()
        view[:3, 3] = -view[:3, :3] @ cam.eye
        view.flags.writeable = False
        # where cached_property keeps the matrices
        cam.__dict__.update(_view=view, _projection=self._projection, _base=self.base)
        return cam

    @property
    def base(self) -> Camera:
        """The camera this one was ``shifted`` from, else itself: all it shares with it (rotation,
        projection, distance to the target) is the same, so the renderer works that out once."""
        return self.__dict__.get("_base", self)

    def project(self, points: np.ndarray, width: int, height: int) -> np.ndarray:
        """(..., 3) world points to (..., 3): pixel x, pixel y from the top, distance along the view."""
        view = self.view()
        p = np.asarray(points, float) @ view[:3, :3].T + view[:3, 3]
        proj = self.projection()
        depth = -p[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            x = proj[0, 0] * p[..., 0] / depth
            y = proj[1, 1] * p[..., 1] / depth
        return np.stack([(x + 1) * width / 2, (y + 1) * height / 2, depth], axis=-1)


@dataclass(frozen=True)
class Rig:
    """The camera for every frame: a base camera plus, for ``follow``, a per-frame shift."""

    base: Camera
    track: np.ndarray | None = None  # (F, 3) shift per frame; None: the camera stands still

    @property
    def still(self) -> bool:
        return self.track is None


def orbit(up_axis: str, azimuth: float, elevation: float,
          front: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Unit direction from the target to the eye and the screen-up vector for these angles.

    Screen-up is the derivative of the direction by elevation, so it stays defined (and
    continuous) straight overhead.
    """
    up = UP[up_axis]
    f = FRONT[up_axis] if front is None else front
    left = np.cross(up, f)
    az, el = math.radians(azimuth), math.radians(elevation)
    h = math.cos(az) * f + math.sin(az) * left
    d = math.cos(el) * h + math.sin(el) * up
    screen_up = -math.sin(el) * h + math.cos(el) * up
    return d, screen_up


def box_corners(boxes: np.ndarray) -> np.ndarray:
    """The 8 corners of each (..., 2, 3) min/max box, as (K, 3) points."""
    b = np.asarray(boxes, float).reshape(-1, 2, 3)
    pick = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    return b[:, pick, np.arange(3)].reshape(-1, 3)


def frame_points(points: np.ndarray, d: np.ndarray, screen_up: np.ndarray, aspect: float,
                 distance: float | None = None, fov_y: float = FOV_Y,
                 margin: float = MARGIN) -> tuple[np.ndarray, float]:
    """Target and distance along ``d`` that keep every point (K, 3) inside the frame, as close as possible.

    A point at camera-space (x, y) and depth D - z is inside when |x - ox| <= tx (D - z), with
    ox the target's sideways shift; such an ox exists iff max(x - tx (D - z)) <= min(x + tx (D - z)).
    Both sides move monotonically with D, so the least D is found by bisection; the target then
    sits mid-way in the feasible shifts, centring the subject.
    """
    pts = np.asarray(points, float)
    centre = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    rel = pts - centre
    right = np.cross(-d, screen_up)
    x, y, z = rel @ right, rel @ screen_up, rel @ d
    ty = math.tan(math.radians(fov_y) / 2) * margin
    tx = ty * aspect

    def slack(dist: float) -> float:
        depth = dist - z
        return min(np.min(x + tx * depth) - np.max(x - tx * depth), np.min(y + ty * depth) - np.max(y - ty * depth))

    if distance is None:
        extent = float(np.ptp(pts, axis=0).max()) or 1.0
        lo, hi = float(z.max()), float(z.max()) + extent / min(tx, ty) + extent
        while slack(hi) < 0:
            hi *= 2
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if slack(mid) >= 0 else (mid, hi)
        distance = hi
    depth = distance - z
    ox = 0.5 * (np.min(x + tx * depth) + np.max(x - tx * depth))
    oy = 0.5 * (np.min(y + ty * depth) + np.max(y - ty * depth))
    return centre + ox * right + oy * screen_up, float(distance)


def facing(left_points: np.ndarray, right_points: np.ndarray, up_axis: str) -> np.ndarray | None:
    """The horizontal direction a figure faces, from where its left and right joints are.

    ``left_points``/``right_points``: (K, 3) positions of the joints named left and right in one
    pose. Facing = left x up (a figure facing +Z with +Y up has its left at +X). None when the
    names say nothing or the sides coincide.
    """
    if len(left_points) == 0 or len(right_points) == 0:
        return None
    up = UP[up_axis]
    side = left_points.mean(axis=0) - right_points.mean(axis=0)
    side -= up * (side @ up)
    n = np.linalg.norm(side)
    if not n > 1e-9:
        return None
    f = np.cross(side / n, up)
    return f / np.linalg.norm(f)


def make_rig(
    kind: str,
    points: np.ndarray,
    up_axis: str,
    aspect: float,
    *,
    azimuth: float | None = None,
    elevation: float | None = None,
    distance: float | None = None,
    view: str | None = None,
    front: np.ndarray | None = None,
    track: np.ndarray | None = None,
    margin: float = MARGIN,
) -> Rig:
    """The camera rig for ``--camera fit|follow|fixed``.

    ``points`` (K, 3) must all stay in the picture: the corners of every frame's box (padded by
    the drawn radius) for ``fit`` and ``fixed``; for ``follow`` the same relative to each frame's
    ``track`` point (F, 3), the smoothed ground path the camera rides along, so the ground scrolls.
    ``margin``: the share of the half-frame the points may fill.
    """
    default_az, default_el = VIEW_ANGLES[view]
    el = default_el if elevation is None else elevation
    el = max(-89.0, min(90.0, el))
    pts = np.asarray(points, float)
    size = float(np.linalg.norm(np.ptp(pts, axis=0))) or 1.0
    if distance is not None and distance <= 0:
        raise ValueError(f"distance must be positive, got {distance}")
    # Looking straight down, no turn is the natural one: take the quarter turn that lays the
    # motion along the picture's longer side (the closer framing).
    turns = (default_az, default_az + 90.0) if view == "top" and azimuth is None else (
        default_az if azimuth is None else azimuth,)
    # the turn that frames closest, even at a given distance (then framed at that distance)
    orbits = [orbit(up_axis, az, el, front) for az in turns]
    d, screen_up = min(orbits, key=lambda o: frame_points(pts, *o, aspect, margin=margin)[1]) if len(turns) > 1 \
        else orbits[0]
    target, dist = frame_points(pts, d, screen_up, aspect, distance, margin=margin)
    reach = size * 4 + dist  # as far as the fogged floor is worth drawing
    cam = Camera(target + d * dist, target, screen_up, aspect, near=max(dist - size, dist * 0.02), far=dist + reach)
    return Rig(cam, np.asarray(track, float) if kind == "follow" else None)


def screen_heights(cam: Camera, boxes: np.ndarray, shift: np.ndarray | None = None) -> np.ndarray:
    """The share of the frame's height each frame's box (F, 2, 3) spans on screen, seen by
    ``cam`` (moved by ``shift`` (F, 3) per frame, for a follow camera)."""
    b = np.asarray(boxes, float)
    if shift is not None:
        b = b - shift[:, None, :]
    corners = box_corners(b).reshape(len(b), 8, 3)
    y = cam.project(corners, 1, 1)[..., 1]
    return np.ptp(y, axis=1)


def smooth_track(root: np.ndarray, up_axis: str, window: int) -> np.ndarray:
    """The root's ground-plane path (F, 3) smoothed by two passes of a centred moving average.

    Two box filters make a triangle filter: no lag (it is centred, computed ahead of time), and
    steps and foot sway are averaged out so the camera glides. The ends are padded by the path
    mirrored through its end points, so a figure walking on at the start or the end is not left
    behind (holding the end pose would lag by a quarter window). The up component is zeroed: the
    camera keeps its height, only the ground scrolls. A window of 1 is the path itself.
    """
    up = UP[up_axis]
    return _triangle(root - np.outer(root @ up, up), window // 2, mode="reflect", reflect_type="odd")


def follow_track(root: np.ndarray, up_axis: str, window: int, reach: float) -> np.ndarray:
    """The path (F, 3) a follow camera rides: ``smooth_track`` over ``window`` frames wherever
    that stays within ``reach`` of the root's ground path, over shorter ones where the root moves
    too fast or turns too sharply for it.

    The windows halve down to the path itself. Each frame takes the longest that is within reach
    there and all shorter ones too, the least of those over the ``window`` frames around it, eased
    by a triangle filter of that width: the camera blends from one window's path to the next
    instead of jumping, and since both are within reach at that frame, so is the blend. A clip
    whose root stays within reach of its ``window`` path rides that path exactly.
    """
    windows = [window]
    while windows[-1] // 2 >= 3:
        windows.append(windows[-1] // 2)
    paths = np.stack([smooth_track(root, up_axis, w) for w in [1, *reversed(windows)]])  # the root's own first
    near = np.linalg.norm(paths - paths[0], axis=2) <= reach
    longest = np.cumprod(near, axis=0).sum(axis=0) - 1.0  # (F,) the index of that frame's path
    half = window // 4  # the triangle's half-width: it spans 4 half + 1 frames
    around = np.lib.stride_tricks.sliding_window_view(np.pad(longest, 2 * half, mode="edge"), 4 * half + 1)
    pick = _triangle(around.min(axis=1)[:, None], half, mode="edge")[:, 0]
    lo = np.floor(pick).astype(int)
    hi = np.minimum(lo + 1, len(paths) - 1)
    share, frames = (pick - lo)[:, None], np.arange(len(root))
    return (1 - share) * paths[lo, frames] + share * paths[hi, frames]


def _triangle(values: np.ndarray, half: int, **pad) -> np.ndarray:
    """(F, K) ``values`` averaged twice over 2 ``half`` + 1 frames, the ends padded by ``np.pad``'s
    ``pad``; ``half`` 0 leaves them as they are."""
    for _ in range(2 if half else 0):
        padded = np.pad(values, ((half, half), (0, 0)), **pad)
        csum = np.cumsum(np.concatenate([np.zeros((1, values.shape[1])), padded]), axis=0)
        values = (csum[2 * half + 1 :] - csum[: -2 * half - 1]) / (2 * half + 1)
    return values
