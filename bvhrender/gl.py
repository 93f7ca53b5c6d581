"""The only module with GL state: one standalone EGL context, its shaders, buffers and readback.

A frame is a handful of draw calls whatever the joint count, per tile:

1. background: the sky and fogged floor live in a cached texture, drawn again only when the
   camera turns or the floor changes (a follow camera only slides along the floor, taking its
   fog with it, so it never does); the grid lines are thin instanced quads over it, drawn again
   only when the camera moves, over just the rows the floor covers. Each frame copies back the
   rectangle the figure touched last frame or touches now (the copy also resets depth);
2. shadows: one instanced draw of soft floor quads, each writing the cached floor darkened,
   MIN-blended so the darkest wins and overlaps never darken twice;
3. the figure: one instanced draw of ray-cast capsule impostors sorted back to front, exact
   depth, anti-aliased edges from the distance to the silhouette (no multisampling needed);
4. labels: one small texture each.

Readback is RGBA into a reused buffer, or yuv420p converted on the GPU by one more draw over
only the changed pixels, which is what an MP4 sink wants and the cheapest thing to pipe. The projection flips Y, so row 0 of
every read is the top of the picture and no image is flipped in NumPy.
"""

from __future__ import annotations

import ctypes
import os
from dataclasses import dataclass
from importlib import resources

import numpy as np

from .camera import Camera
from .errors import RenderError
from . import scene
from .scene import ROW

_DEBIAN_PACKAGES = "libegl1 libegl-mesa0 libgl1-mesa-dri"
_LIBS = ("libEGL.so.1", "libGL.so.1")


@dataclass(frozen=True)
class Stage:
    """What stays the same for a whole render: colours, the floor, the light, the scale."""

    background: tuple[float, float, float]
    up: tuple[float, float, float]
    ground: float  # floor height along ``up``
    spacing: float  # grid step
    size: float  # figure size: shadow softness, fog reach
    min_px: float = 0.0  # thinnest drawn radius in pixels (sticks stay visible when small)
    bones: bool = True  # bones cast the shadows (the balls on them add nothing but cost)


@dataclass
class Tile:
    """One view in the frame: where it sits, its camera, the sorted instance rows, the
    rectangle (x0, y0, x1, y1) in frame pixels, top-left origin, the drawing may touch
    (None: all of the tile), and its stage (floor, colours, scale)."""

    viewport: tuple[int, int, int, int]  # x, y from the top, width, height
    camera: Camera
    rows: np.ndarray  # (M, ROW) float32
    centre: tuple[float, float, float]  # floor point where the fog is thinnest
    fade: float  # fog radius on the floor
    stage: Stage
    dirty: tuple[int, int, int, int] | None = None


@dataclass(frozen=True)
class Label:
    """Text coverage (h, w) float32 with its top-left corner at (x, y) in frame pixels."""

    mask: np.ndarray
    x: int
    y: int
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    shadow: int = 1  # drop-shadow offset in pixels


def _missing_library() -> str | None:
    for lib in _LIBS:
        try:
            ctypes.CDLL(lib)
        except OSError:
            return lib
    return None


def _create_context():
    try:
        import moderngl
    except ImportError as e:  # the wheel is a dependency; its C part can still fail to load
        raise RenderError(f"cannot import moderngl: {e}") from None
    missing = _missing_library()
    if missing:
        raise RenderError(
            f"cannot open EGL: {missing} is missing (Debian/Ubuntu: apt-get install {_DEBIAN_PACKAGES})"
        )
    # llvmpipe: rasterise in the calling thread. Its worker threads save no wall time here and
    # cost CPU the encoder needs (measured: 2.8 -> 2.0 ms CPU a frame at 640x480).
    os.environ.setdefault("LP_NUM_THREADS", "0")
    try:
        # Naming the libraries skips ctypes.util.find_library, which costs ~0.2 s of ldconfig.
        return moderngl.create_standalone_context(backend="egl", libgl="libGL.so.1", libegl="libEGL.so.1")
    except Exception as e:
        why = " ".join(str(e).split()) or type(e).__name__
        raise RenderError(
            f"cannot open an EGL OpenGL 3.3 context ({why}); the Mesa driver may be missing "
            f"(Debian/Ubuntu: apt-get install {_DEBIAN_PACKAGES})"
        ) from None


def _source(name: str) -> str:
    return resources.files("bvhrender").joinpath("shaders", name).read_text()


def _mat(m: np.ndarray) -> bytes:
    """A row-major NumPy matrix as the column-major float32 bytes GLSL expects."""
    return np.ascontiguousarray(np.asarray(m, np.float32).T).tobytes()


def _union(a, b):
    if a is None:
        return b
    if b is None:
        return a
    return (min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3]))


def _clip_rect(rect, width, height):
    x0, y0, x1, y1 = rect
    x0, y0 = max(0, int(x0)), max(0, int(y0))
    x1, y1 = min(width, int(np.ceil(x1))), min(height, int(np.ceil(y1)))
    return (x0, y0, x1, y1) if x1 > x0 and y1 > y0 else None


def _same_base(a, b) -> bool:
    """Whether two frames' base keys match; a camera shifted along the floor gets a rotation and
    an offset from the centre a few ulps off, which must not redraw the base."""
    return b is not None and len(a) == len(b) and all(
        x[:3] == y[:3] and np.allclose(x[3], y[3], rtol=0, atol=1e-9) for x, y in zip(a, b))


def _floor_axes(up) -> tuple[np.ndarray, np.ndarray]:
    """Two orthonormal axes spanning the floor, in a fixed order (the grid's u and v)."""
    up = np.asarray(up, float)
    axis_u = np.cross(up, [1.0, 0.0, 0.0] if abs(up[0]) < 0.9 else [0.0, 1.0, 0.0])
    axis_u /= np.linalg.norm(axis_u)
    return axis_u, np.cross(up, axis_u)


def _grid_reach(t: Tile) -> float:
    """How far from the fog centre grid lines are drawn: beyond it the fog (exp(-6.25)) hides them."""
    return 2.5 * t.fade


def _floor_colours(bg: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """Floor and grid-line colours a step lighter than a dark background (darker than a light one)."""
    bg = np.asarray(bg, float)
    step = 1.0 if bg @ (0.299, 0.587, 0.114) < 0.5 else -1.0
    return np.clip(bg + step * 0.045, 0, 1), np.clip(bg + step * 0.17, 0, 1)


class Renderer:
    """Owns the GL context; draws frames of ``width`` x ``height`` and reads them back.

    Create one per process and reuse it across clips and sizes (``resize``); ``release`` or use
    it as a context manager. ``msaa`` (2, 4, 8) adds multisampling on top of the analytic
    anti-aliasing, at a large cost on a CPU rasteriser.
    """

    def __init__(self, width: int, height: int, msaa: int = 0):
        self.ctx = _create_context()
        import moderngl

        self._gl = moderngl
        self._programs = {
            "ground": self._program("fullscreen.vert.glsl", "ground.frag.glsl"),
            "grid": self._program("grid.vert.glsl", "grid.frag.glsl"),
            "restore": self._program("fullscreen.vert.glsl", "restore.frag.glsl"),
            "label": self._program("fullscreen.vert.glsl", "label.frag.glsl"),
            "yuv": self._program("yuv.vert.glsl", "yuv.frag.glsl"),
            "shadow": self._program("shadow.vert.glsl", "shadow.frag.glsl"),
            "impostor": self._program("impostor.vert.glsl", "impostor.frag.glsl"),
        }
        self._full = {k: self.ctx.vertex_array(self._programs[k], []) for k in ("ground", "grid", "restore", "label")}
        self._yuv_quads = self.ctx.buffer(reserve=5 * 6 * 8, dynamic=True)
        self._yuv_vao = self.ctx.vertex_array(self._programs["yuv"], [(self._yuv_quads, "2f", "in_pos")])
        self._capacity = 0
        self._instances = None
        self._label_tex = None
        self.width = self.height = self.msaa = 0
        self._targets: list = []
        self.resize(width, height, msaa)

    # -- lifecycle ---------------------------------------------------------------------------
    def _program(self, vert: str, frag: str):
        try:
            return self.ctx.program(vertex_shader=_source(vert), fragment_shader=_source(frag))
        except Exception as e:
            raise RenderError(f"shader {vert}/{frag} does not compile: {' '.join(str(e).split())}") from None

    def resize(self, width: int, height: int, msaa: int | None = None) -> None:
        """Frames of a new size (and sample count); a no-op when nothing changes."""
        msaa = self.msaa if msaa is None else msaa
        if (width, height, msaa) == (self.width, self.height, self.msaa):
            return
        if msaa not in (0, 2, 4, 8):
            raise RenderError(f"msaa must be 0, 2, 4 or 8, got {msaa}")
        for obj in self._targets:
            obj.release()
        ctx, size = self.ctx, (width, height)
        self._color = ctx.texture(size, 4)
        self._depth = ctx.depth_renderbuffer(size)
        self._fbo = ctx.framebuffer([self._color], self._depth)
        self._targets = [self._color, self._depth, self._fbo]
        if msaa:
            ms_color = ctx.renderbuffer(size, 4, samples=msaa)
            ms_depth = ctx.depth_renderbuffer(size, samples=msaa)
            self._draw_fbo = ctx.framebuffer([ms_color], ms_depth)
            self._resolve_fbo = ctx.framebuffer([self._color])
            self._targets += [ms_color, ms_depth, self._draw_fbo, self._resolve_fbo]
        else:
            self._draw_fbo = self._fbo
        self._base_tex = ctx.texture(size, 4)  # the background without its grid
        self._base_fbo = ctx.framebuffer([self._base_tex])
        self._bg_tex = ctx.texture(size, 4)  # with it: what the frame is restored from
        self._bg_fbo = ctx.framebuffer([self._bg_tex])
        self._targets += [self._base_tex, self._base_fbo, self._bg_tex, self._bg_fbo]
        self._color.filter = (self._gl.LINEAR, self._gl.LINEAR)  # the yuv pass averages 2x2 blocks
        # yuv420p on the GPU, four bytes to an RGBA texel, laid out as the encoder's frame; it is
        # converted only where pixels changed and read back in bands of whole rows.
        self.yuv_ok = width % 8 == 0 and height % 2 == 0
        self._yuv_tex = ctx.texture((max(1, width // 4), height * 3 // 2), 4)
        self._yuv_fbo = ctx.framebuffer([self._yuv_tex])
        self._targets += [self._yuv_tex, self._yuv_fbo]
        self._rgba = np.empty((height, width, 4), np.uint8)
        self._yuv = np.zeros(self._yuv_tex.width * 4 * self._yuv_tex.height, np.uint8)
        self._stale = (0, 0, width, height)  # pixels whose yuv bytes are out of date
        self.width, self.height, self.msaa = width, height, msaa
        self._base_key = self._bg_key = None
        self._floor_rect = None  # where the grid lines may lie: the frame rows the floor covers
        self._prev_dirty = None

    def release(self) -> None:
        """Free every GL object and the context."""
        if self.ctx is None:
            return
        self.ctx.release()
        self.ctx = None

    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc) -> None:
        self.release()

    # -- drawing -----------------------------------------------------------------------------
    def draw(self, tiles: list[Tile], labels: tuple[Label, ...] | list[Label] = ()) -> None:
        """Draw one frame, reusing whatever of the cached background the cameras and stages allow."""
        gl, ctx = self._gl, self.ctx
        w, h = self.width, self.height
        dirty = None
        for t in tiles:
            x, y, tw, th = t.viewport
            rect = (x, y, x + tw, y + th) if t.dirty is None else t.dirty
            dirty = _union(dirty, _clip_rect(rect, w, h))
        for lab in labels:
            dirty = _union(dirty, _clip_rect((lab.x, lab.y, lab.x + lab.mask.shape[1] + lab.shadow,
                                              lab.y + lab.mask.shape[0] + lab.shadow), w, h))

        # The base depends on the view relative to the fog centre; the grid also on the centre.
        base_key = [(t.stage, t.viewport, t.fade, np.concatenate([
            t.camera.view()[:3, :3].ravel(), t.camera.projection().ravel(),
            (t.camera.eye - np.asarray(t.centre)) / t.fade])) for t in tiles]
        key = (base_key, [tuple(t.centre) for t in tiles])
        changed = self._prev_dirty
        if not _same_base(base_key, self._base_key):
            ctx.enable_only(0)
            self._base_fbo.use()
            for t in tiles:
                self._ground(t)
            self._base_key, self._bg_key = base_key, None
            self._floor_rect = None
            for t in tiles:
                self._floor_rect = _union(self._floor_rect, self._floor_rows(t))
            changed = (0, 0, w, h)
        if self._bg_key is None or key[1] != self._bg_key[1]:
            ctx.enable_only(0)
            ctx.scissor = self._floor_rect_box(changed)
            ctx.copy_framebuffer(self._bg_fbo, self._base_fbo)
            self._bg_fbo.use()
            for t in tiles:
                self._grid(t)
            self._bg_key = key
            changed = _union(changed, self._floor_rect)
        fbo = self._draw_fbo
        ctx.enable_only(gl.DEPTH_TEST)
        ctx.depth_func = "1"
        fbo.use()
        self._restore(changed)
        self._stale = _union(self._stale, _union(changed, dirty))
        self._prev_dirty = dirty

        for t in tiles:
            if len(t.rows):
                self._figure(t.stage, t)
        ctx.scissor = None
        ctx.viewport = (0, 0, w, h)
        for lab in labels:
            self._label(lab)
        if self.msaa:
            ctx.copy_framebuffer(self._resolve_fbo, self._draw_fbo)

    def _restore(self, rect) -> None:
        """The cached background back over ``rect``, depth reset: a scissored clear and blit
        (a memory copy, ~8x cheaper than a shader), or with multisampling, which cannot take a
        blit from a single-sample image, a far-plane triangle reading the cache."""
        if rect is None:
            return
        x0, y0, x1, y1 = rect
        box = (x0, y0, x1 - x0, y1 - y0)
        self.ctx.viewport = (0, 0, self.width, self.height)
        if self.msaa:
            self.ctx.scissor = box
            self._bg_tex.use(0)
            self._programs["restore"]["u_background"] = 0
            self._full["restore"].render(vertices=3)
        else:
            self._fbo.clear(depth=1.0, viewport=box)
            self.ctx.scissor = box
            self.ctx.copy_framebuffer(self._fbo, self._bg_fbo)
        self.ctx.scissor = None

    def _floor_rect_box(self, changed) -> tuple[int, int, int, int] | None:
        """Scissor box for refreshing the grid: all of the frame after the base changed, else the floor rows."""
        rect = changed if changed == (0, 0, self.width, self.height) else self._floor_rect
        return (0, 0, 0, 0) if rect is None else (rect[0], rect[1], rect[2] - rect[0], rect[3] - rect[1])

    def _floor_rows(self, t: Tile):
        """The tile's rows below the top of its grid (the fogged disk's far edge), top-left origin."""
        x, y, tw, th = t.viewport
        cam, stage = t.camera, t.stage
        if float(np.dot(cam.eye, stage.up)) <= stage.ground:
            return None
        axis_u, axis_v = _floor_axes(stage.up)
        angle = np.linspace(0, 2 * np.pi, 64, endpoint=False)
        ring = np.asarray(t.centre) + _grid_reach(t) * (np.outer(np.cos(angle), axis_u) + np.outer(np.sin(angle), axis_v))
        px = cam.project(ring, tw, th)
        ahead = px[:, 2] > 0
        top = float(px[ahead, 1].min()) - 3 if ahead.any() else 0.0  # the far edge is ahead
        return _clip_rect((x, y + max(top, 0.0), x + tw, y + th), self.width, self.height)

    def _floor_uniforms(self, p, t: Tile) -> None:
        """The uniforms ground and grid share: camera, floor plane, colours."""
        cam, stage = t.camera, t.stage
        proj = cam.projection()
        axis_u, axis_v = _floor_axes(stage.up)
        floor, line = _floor_colours(stage.background)
        values = {"u_viewport": tuple(float(v) for v in t.viewport), "u_proj": (proj[0, 0], proj[1, 1]),
                  "u_eye": tuple(cam.eye), "u_up": tuple(stage.up), "u_axis_u": tuple(axis_u),
                  "u_axis_v": tuple(axis_v), "u_ground": stage.ground, "u_centre": tuple(t.centre),
                  "u_fade": t.fade, "u_spacing": stage.spacing, "u_bg": tuple(stage.background),
                  "u_floor": tuple(floor), "u_line": tuple(line)}
        for name, value in values.items():
            if name in p:
                p[name] = value
        p["u_cam_rot"].write(_mat(cam.view()[:3, :3].T))

    def _ground(self, t: Tile) -> None:
        p = self._programs["ground"]
        self._floor_uniforms(p, t)
        self.ctx.viewport = t.viewport
        self.ctx.scissor = t.viewport
        self._full["ground"].render(vertices=3)
        self.ctx.scissor = None

    def _grid(self, t: Tile) -> None:
        """The grid lines over the floor, one instanced draw of quads (see grid.vert.glsl)."""
        gl, ctx = self._gl, self.ctx
        cam, stage = t.camera, t.stage
        if float(np.dot(cam.eye, stage.up)) <= stage.ground:
            return
        view, proj = cam.view(), cam.projection()
        p = self._programs["grid"]
        self._floor_uniforms(p, t)
        axis_u, axis_v = _floor_axes(stage.up)
        centre = np.asarray(t.centre, float)
        forward = -view[2, :3]  # depth of a point: forward . (p - eye)
        reach = _grid_reach(t)
        focal = abs(proj[1, 1]) * t.viewport[3] / 2
        p["u_view_proj"].write(_mat(proj @ view))
        p["u_phase"] = tuple(np.mod([centre @ axis_u, centre @ axis_v], stage.spacing))
        count = 2 * int(np.ceil(reach / stage.spacing)) + 2
        p["u_count"] = count
        p["u_reach"] = reach
        p["u_depth"] = (float(forward @ (centre - cam.eye)), float(forward @ axis_u), float(forward @ axis_v))
        # Nearer than a hair the floor is far off screen; farther than 0.45 grid cells a pixel
        # (at best) grid.frag.glsl has faded the lines out.
        p["u_depth_range"] = (1e-3 * cam.near, 0.47 * stage.spacing * focal)
        floor, line = _floor_colours(stage.background)
        ctx.enable_only(gl.BLEND)
        ctx.blend_equation = gl.MAX if line.sum() >= floor.sum() else gl.MIN
        ctx.viewport = t.viewport
        ctx.scissor = t.viewport
        self._full["grid"].render(gl.TRIANGLE_STRIP, vertices=4, instances=2 * count)
        ctx.blend_equation = gl.FUNC_ADD
        ctx.enable_only(0)
        ctx.scissor = None

    def _upload(self, rows: np.ndarray) -> None:
        """Instance rows into the reused buffer (grown on demand)."""
        if len(rows) > self._capacity:
            if self._instances is not None:
                self._instances.release()
                for vao in self._instance_vaos.values():
                    vao.release()
            self._capacity = max(64, 2 * len(rows))
            self._instances = self.ctx.buffer(reserve=self._capacity * ROW * 4, dynamic=True)
            self._instance_vaos = {
                "shadow": self.ctx.vertex_array(self._programs["shadow"],
                                                [(self._instances, "4f 4f 16x/i", "in_a", "in_b")]),
                "impostor": self.ctx.vertex_array(self._programs["impostor"],
                                                  [(self._instances, "4f 4f 4f/i", "in_a", "in_b", "in_color")]),
            }
        self._instances.write(np.ascontiguousarray(rows, np.float32))

    def _figure(self, stage: Stage, t: Tile) -> None:
        gl, ctx = self._gl, self.ctx
        self._upload(t.rows)
        cam = t.camera
        view, proj = cam.view(), cam.projection()
        up = np.asarray(stage.up, float)
        x, y, tw, th = t.viewport
        rect = _clip_rect((x, y, x + tw, y + th) if t.dirty is None else t.dirty, self.width, self.height)
        rect = rect and _clip_rect((max(rect[0], x), max(rect[1], y), min(rect[2], x + tw), min(rect[3], y + th)),
                                   self.width, self.height)
        if rect is None:
            return
        ctx.viewport = t.viewport
        ctx.scissor = (rect[0], rect[1], rect[2] - rect[0], rect[3] - rect[1])
        n = len(t.rows)

        # shadows: the cached floor darkened, the darkest wins
        ctx.disable(gl.DEPTH_TEST)
        ctx.enable(gl.BLEND)
        ctx.blend_equation = gl.MIN
        self._bg_tex.use(0)
        s = self._programs["shadow"]
        s["u_background"] = 0
        s["u_view_proj"].write(_mat(proj @ view))
        s["u_up"] = tuple(up)
        s["u_ground"] = stage.ground
        s["u_size"] = stage.size
        s["u_strength"] = 0.55
        s["u_shadow"] = (scene.SHADOW_HEIGHT, scene.SHADOW_SPREAD, scene.SHADOW_BASE)
        s["u_balls"] = int(not stage.bones)
        self._instance_vaos["shadow"].render(gl.TRIANGLE_STRIP, vertices=4, instances=n)

        # the figure, back to front, with exact depth
        ctx.enable(gl.DEPTH_TEST)
        ctx.depth_func = "<"
        ctx.blend_equation = gl.FUNC_ADD
        ctx.blend_func = gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA, gl.ONE, gl.ONE_MINUS_SRC_ALPHA
        p = self._programs["impostor"]
        p["u_view"].write(_mat(view))
        p["u_proj"] = (proj[0, 0], proj[1, 1])
        p["u_viewport"] = tuple(float(v) for v in t.viewport)
        p["u_near"] = cam.near
        p["u_min_px"] = stage.min_px
        p["u_depth"] = (proj[2, 2], proj[2, 3])
        light = np.array([-0.45, 0.75, 0.55])
        p["u_light"] = tuple(light / np.linalg.norm(light))
        p["u_up_cam"] = tuple(view[:3, :3] @ up)
        p["u_bg"] = tuple(stage.background)
        dist = float(np.linalg.norm(cam.target - cam.eye))
        p["u_fog"] = (dist, dist + 2.5 * stage.size)
        self._instance_vaos["impostor"].render(gl.TRIANGLE_STRIP, vertices=4, instances=n)
        ctx.disable(gl.BLEND)
        ctx.scissor = None

    def _label(self, lab: Label) -> None:
        gl, ctx = self._gl, self.ctx
        mh, mw = lab.mask.shape
        if mh == 0 or mw == 0:
            return
        if self._label_tex is None or self._label_tex.size != (mw, mh):
            if self._label_tex is not None:
                self._label_tex.release()
            self._label_tex = ctx.texture((mw, mh), 1)
            self._label_tex.filter = (gl.NEAREST, gl.NEAREST)
        self._label_tex.write(np.ascontiguousarray(np.clip(lab.mask * 255 + 0.5, 0, 255), np.uint8))
        rect = _clip_rect((lab.x, lab.y, lab.x + mw + lab.shadow, lab.y + mh + lab.shadow), self.width, self.height)
        if rect is None:
            return
        ctx.disable(gl.DEPTH_TEST)
        ctx.enable(gl.BLEND)
        ctx.blend_func = gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA
        ctx.scissor = (rect[0], rect[1], rect[2] - rect[0], rect[3] - rect[1])
        p = self._programs["label"]
        self._label_tex.use(0)
        p["u_mask"] = 0
        p["u_origin"] = (lab.x, lab.y)
        p["u_color"] = tuple(lab.color)
        p["u_shadow"] = lab.shadow
        self._full["label"].render(vertices=3)
        ctx.disable(gl.BLEND)
        ctx.scissor = None

    # -- readback ----------------------------------------------------------------------------
    def rgba(self) -> np.ndarray:
        """The frame as (H, W, 4) uint8, top row first, in a buffer reused by the next call."""
        self._fbo.read_into(self._rgba, components=4, alignment=1)
        return self._rgba

    def rgb(self) -> np.ndarray:
        """The frame as a new (H, W, 3) uint8 array."""
        return np.ascontiguousarray(self.rgba()[:, :, :3])

    def yuv420p(self) -> np.ndarray:
        """The frame as yuv420p bytes (Y, U, V planes; BT.601 limited range, as encode.py takes
        them), converted on the GPU for only the pixels that changed since the last call, in a
        buffer reused by the next call. Needs ``yuv_ok``: width a multiple of 8, height even."""
        if not self.yuv_ok:
            raise RenderError(f"GPU yuv420p needs a width divisible by 8 and an even height, not {self.width}x{self.height}")
        if self._stale is None:
            return self._yuv
        w, h = self.width, self.height
        x0, y0, x1, y1 = self._stale
        x0, x1 = x0 // 8 * 8, min(w, -(-x1 // 8) * 8)
        y0, y1 = y0 // 2 * 2, min(h, -(-y1 // 2) * 2)
        self._stale = None
        tw = w // 4
        # Texel rows: Y rows y, then chroma row r of U at h + r // 2, of V at h + (h / 2 + r) // 2.
        r0, r1 = y0 // 2, y1 // 2
        bands = [(y0, y1), (h + r0 // 2, h + (r1 + 1) // 2), (h + (h // 2 + r0) // 2, h + (h // 2 + r1 + 1) // 2)]
        # the changed columns: of the Y rows, and of both half-rows of each chroma band
        e0, e1, half = x0 // 8, x1 // 8, w // 8
        quads = [(x0 // 4, y0, x1 // 4, y1)]
        for top, bottom in bands[1:]:
            quads += [(e0, top, e1, bottom), (half + e0, top, half + e1, bottom)]
        verts = np.array([[(a, b), (c, b), (a, d), (a, d), (c, b), (c, d)] for a, b, c, d in quads], np.float32)
        self._yuv_quads.write(verts.tobytes())
        ctx = self.ctx
        ctx.enable_only(0)
        self._yuv_fbo.use()
        ctx.viewport = (0, 0) + self._yuv_tex.size
        self._color.use(0)
        p = self._programs["yuv"]
        p["u_frame"] = 0
        p["u_size"] = (w, h)
        p["u_target"] = tuple(float(v) for v in self._yuv_tex.size)
        self._yuv_vao.render(self._gl.TRIANGLES, vertices=30)
        rows = list(bands)
        if rows[2][0] <= rows[1][1]:  # the U and V bands touch: one read
            rows[1:] = [(rows[1][0], rows[2][1])]
        for top, bottom in rows:
            self._yuv_fbo.read_into(self._yuv, viewport=(0, top, tw, bottom - top), components=4,
                                    alignment=1, write_offset=top * w)
        return self._yuv
