"""The draw passes: the shader programs and one method per thing drawn (the fogged floor, its
grid, the shadows and figure of a tile, a label), each drawing into whatever framebuffer is
bound, inside the scissor box it is given.

- floor: a full-screen triangle ray-casting the floor plane, fogged around the tile's centre;
- grid: one full-tile pass over the floor's rows whose lines, each filtered by its pixel width,
  blend onto the floor by how much of it shows through the fog (grid.*.glsl);
- shadows: one instanced draw of soft quads on the floor, each writing the cached floor darkened,
  MIN-blended so the darkest wins and overlaps never darken twice;
- figure: one instanced draw of ray-cast capsule impostors sorted back to front, exact depth,
  anti-aliased edges from the distance to the silhouette (no multisampling needed), after the
  tile's skinned bodies (``body.BodyPass``), if any;
- label: one small texture each.

(The yuv420p conversion's programs live here too; ``readback`` draws them.)
"""

from __future__ import annotations

import re
from collections import OrderedDict
from functools import lru_cache
from importlib import resources
from typing import Any

import numpy as np

from .. import yuv
from ..bounds import SHADOW_BASE, SHADOW_HEIGHT, SHADOW_SPREAD
from ..errors import RenderError
from ..frame import ROW, Label, Tile
from .body import BodyPass

SHADOW_STRENGTH = 0.55  # how dark a shadow gets (its reach: bounds.py)
LIGHT = np.array([-0.45, 0.75, 0.55]) / np.linalg.norm([-0.45, 0.75, 0.55])  # in camera space

_LABELS_KEPT = 64  # label textures kept on the GPU, the least recently drawn released first
FLOOR_STEP = 0.12  # a floor without grid lines: this much lighter than the sky (0.045 with them)
_VALUES_KEPT = 32  # uniform values kept per pass kind and tile (a grid of samples has a dozen tiles)

_INCLUDE = re.compile(r'^#include "([\w.]+)"$', re.MULTILINE)


def shader_source(name: str, defines: dict[str, str] | None = None) -> str:
    """A shader from the package, with its ``#include "file"`` lines replaced by those files
    and ``defines`` as ``#define NAME value`` lines after its ``#version``."""
    text = resources.files("bvhrender").joinpath("shaders", name).read_text()
    text = _INCLUDE.sub(lambda m: shader_source(m.group(1)), text)
    if defines:
        version, rest = text.split("\n", 1)
        text = "\n".join([version, *(f"#define {k} {v}" for k, v in defines.items()), rest])
    return text


def _vec3(values) -> str:
    return "vec3({})".format(", ".join(repr(float(v)) for v in values))


# The constants every shader is built with: the key light (shading.glsl) and the shadows'
# numbers (shadow_reach.glsl). Compiled in, not uniforms, which a CPU rasteriser reads every pixel.
_CONSTANTS = {"LIGHT": _vec3(LIGHT), "SHADOW_HEIGHT": repr(SHADOW_HEIGHT), "SHADOW_SPREAD": repr(SHADOW_SPREAD),
              "SHADOW_BASE": repr(SHADOW_BASE), "SHADOW_STRENGTH": repr(SHADOW_STRENGTH)}

# yuv.py's conversion for the yuv shader, as constants the compiler folds (rgb and bytes in 0..1)
_YUV = {"YUV_Y": _vec3(yuv.MATRIX[0]), "YUV_U": _vec3(yuv.MATRIX[1]), "YUV_V": _vec3(yuv.MATRIX[2]),
        "YUV_OFFSET": _vec3(yuv.OFFSET / 255.0)}


def matrix_bytes(m: np.ndarray) -> bytes:
    """A row-major NumPy matrix as the column-major float32 bytes GLSL expects."""
    return np.ascontiguousarray(np.asarray(m, np.float32).T).tobytes()


def floor_axes(up) -> tuple[np.ndarray, np.ndarray]:
    """Two orthonormal axes spanning the floor, in a fixed order (the grid's u and v), read-only."""
    return _floor_axes(tuple(float(v) for v in up))


@lru_cache(maxsize=8)
def _floor_axes(up: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """(Asked for by every tile of every frame, of a handful of up vectors: kept.)"""
    up = np.asarray(up)
    axis_u = np.cross(up, [1.0, 0.0, 0.0] if abs(up[0]) < 0.9 else [0.0, 1.0, 0.0])
    axis_u /= np.linalg.norm(axis_u)
    axes = axis_u, np.cross(up, axis_u)
    for axis in axes:
        axis.flags.writeable = False
    return axes


@lru_cache(maxsize=8)
def floor_colours(bg: tuple[float, float, float], grid: bool = True) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Floor and grid-line colours a step lighter than a dark background (darker than a light
    one); a floor without lines a larger step, so that it still reads as the ground the feet and
    their shadows are on. (Asked for by every tile of every frame, of a render's one background:
    kept.)"""
    rgb = np.asarray(bg, float)
    step = 1.0 if rgb @ (0.299, 0.587, 0.114) < 0.5 else -1.0
    floor = np.clip(rgb + step * (0.045 if grid else FLOOR_STEP), 0, 1)
    return tuple(floor.tolist()), tuple(np.clip(rgb + step * 0.17, 0, 1).tolist())


def label_image(mask: np.ndarray, shadow: int) -> np.ndarray:
    """(h + shadow, w + shadow, 2) float32: a text mask over its drop shadow (80% black, moved
    ``shadow`` pixels down and right) as the opacity and the share of it that is text."""
    h, w = mask.shape
    text, shade = np.zeros((2, h + shadow, w + shadow), np.float32)
    text[:h, :w] = mask
    shade[shadow:, shadow:] = 0.8 * mask
    alpha = text + shade * (1 - text)
    return np.stack([alpha, np.divide(text, alpha, out=np.zeros_like(text), where=alpha > 0)], axis=-1)


def box(rect: tuple[int, int, int, int]) -> tuple[int, int, int, int]:
    """(x0, y0, x1, y1) as the (x, y, width, height) box GL's scissor and viewport take."""
    return rect[0], rect[1], rect[2] - rect[0], rect[3] - rect[1]


class Passes:
    """The programs of one context and the buffers they draw from."""

    def __init__(self, ctx):
        import moderngl

        self.ctx, self.gl = ctx, moderngl
        self.programs = {
            "ground": self._program("fullscreen.vert.glsl", "ground.frag.glsl"),
            "grid": self._program("grid.vert.glsl", "grid.frag.glsl"),
            "restore": self._program("fullscreen.vert.glsl", "restore.frag.glsl"),
            "label": self._program("label.vert.glsl", "label.frag.glsl"),
            "shadow": self._program("shadow.vert.glsl", "shadow.frag.glsl"),
            "impostor": self._program("impostor.vert.glsl", "impostor.frag.glsl"),
            "yuv": self._program("yuv.vert.glsl", "yuv.frag.glsl", _YUV),
        }
        self.full = {k: ctx.vertex_array(self.programs[k], []) for k in ("ground", "grid", "restore", "label")}
        self.bodies: BodyPass | None = None  # compiled on the first body drawn
        self._lit = [self.programs["impostor"]]  # the programs using shading.glsl
        self._names: dict[int, set[str]] = {}  # each program's member names, by GL name
        self._sent: dict[tuple[int, str], object] = {}  # what ``_set`` last gave each (program, uniform)
        self._capacity = 0
        self._instances = None
        self._instance_vaos: dict = {}
        self._label_textures: dict[tuple, object] = {}  # by the mask (shape and bytes) and shadow
        self._figure_key: tuple | None = None  # the camera and stage the figure uniforms hold
        self._values: OrderedDict[tuple, tuple] = OrderedDict()  # ``_kept``'s, the last used last

    def _program(self, vert: str, frag: str | None, defines: dict[str, str] | None = None, *,
                 geometry: str | None = None, varyings: tuple[str, ...] = ()):
        """A program from shader files; ``frag`` None with ``varyings``: transform feedback."""
        try:
            defines = {**_CONSTANTS, **(defines or {})}
            return self.ctx.program(vertex_shader=shader_source(vert, defines),
                                    fragment_shader=shader_source(frag, defines) if frag else None,
                                    geometry_shader=shader_source(geometry, defines) if geometry else None,
                                    varyings=varyings)
        except Exception as e:
            raise RenderError(f"shader {vert}/{frag} does not compile: {' '.join(str(e).split())}") from None

    # -- the floor -----------------------------------------------------------------------------
    def _kept(self, kind: str, t: Tile, make) -> Any:
        """What ``make()`` gives for the tile's base camera (``Camera.base``: a follow camera's
        shifts share one), stage, viewport and fog, kept for the last few: per frame, a follow
        camera and tiles taking turns work out only what moves (a grid of samples spent ~0.8 ms
        a frame working out all of its ten tiles' uniforms, ad hoc). Kept by identity, with the
        objects held, so a camera or stage made anew is worked out anew."""
        base = t.camera.base
        key = (kind, id(base), id(t.stage), t.viewport, t.fade)
        kept = self._values.get(key)
        if kept is not None and kept[0] is base and kept[1] is t.stage:
            self._values.move_to_end(key)
            return kept[2]
        value = make()
        self._values[key] = (base, t.stage, value)
        while len(self._values) > _VALUES_KEPT:
            self._values.popitem(last=False)
        return value

    def _floor_uniforms(self, p, t: Tile) -> None:
        """The uniforms ground and grid share: camera, floor plane, colours."""
        def fixed() -> dict:
            cam, stage = t.camera, t.stage
            proj = cam.projection()
            axis_u, axis_v = floor_axes(stage.up)
            floor, line = floor_colours(stage.background, stage.grid)
            return {"u_viewport": tuple(float(v) for v in t.viewport), "u_proj": (proj[0, 0], proj[1, 1]),
                    "u_up": tuple(stage.up), "u_axis_u": tuple(axis_u), "u_axis_v": tuple(axis_v),
                    "u_ground": stage.ground, "u_fade": t.fade, "u_spacing": stage.spacing,
                    "u_bg": tuple(stage.background), "u_floor": floor, "u_line": line,
                    "u_delta": tuple(abs(a - b) for a, b in zip(line, floor)),  # the grid's
                    "u_cam_rot": matrix_bytes(cam.view()[:3, :3].T)}

        self._set(p, self._kept("floor", t, fixed))
        self._set(p, {"u_eye": tuple(t.camera.eye), "u_centre": tuple(t.centre)})

    def ground(self, t: Tile) -> None:
        """The sky and the fogged floor over the whole tile."""
        p = self.programs["ground"]
        self._floor_uniforms(p, t)
        self.ctx.viewport = t.viewport
        self.ctx.scissor = t.viewport
        self.full["ground"].render(vertices=3)
        self.ctx.scissor = None

    def grid(self, t: Tile, rows: tuple[int, int, int, int]) -> None:
        """The grid lines over the floor inside ``rows`` (the tile's floor rows) of a target that
        holds ``ground``'s image: one full-tile triangle, not a quad per line (on a CPU
        rasteriser thin primitives cost ~25 times a full pass's per pixel). Each line adds its
        colour step scaled by how much floor shows there, the target's alpha, by blending (which
        reads the target far cheaper than a texture fetch would)."""
        gl, ctx = self.gl, self.ctx
        cam, stage = t.camera, t.stage
        if float(np.dot(cam.eye, stage.up)) <= stage.ground:
            return
        p = self.programs["grid"]
        self._floor_uniforms(p, t)
        axis_u, axis_v = floor_axes(stage.up)
        floor, line = floor_colours(stage.background)
        self._set(p, {"u_phase": tuple(np.mod([np.dot(t.centre, axis_u), np.dot(t.centre, axis_v)], stage.spacing))})
        ctx.enable_only(gl.BLEND)
        # lines lighter than the floor add, darker ones take away; the alpha stays the floor's
        ctx.blend_equation = gl.FUNC_ADD if sum(line) >= sum(floor) else gl.FUNC_REVERSE_SUBTRACT
        ctx.blend_func = gl.DST_ALPHA, gl.ONE, gl.ZERO, gl.ONE
        ctx.viewport = t.viewport
        ctx.scissor = box(rows)
        self.full["grid"].render(vertices=3)
        ctx.scissor = None
        ctx.blend_equation = gl.FUNC_ADD
        ctx.enable_only(0)

    def restore(self, background) -> None:
        """The texture ``background`` over the scissor box, at the far plane (the restore for
        multisampled targets, which cannot take a blit from a single-sample image)."""
        background.use(0)
        self.programs["restore"]["u_background"] = 0
        self.full["restore"].render(vertices=3)

    # -- the figure ----------------------------------------------------------------------------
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
                "shadow": self.ctx.vertex_array(self.programs["shadow"],
                                                [(self._instances, "4f 4f 12x 1f/i", "in_a", "in_b", "in_alpha")]),
                "impostor": self.ctx.vertex_array(self.programs["impostor"],
                                                  [(self._instances, "4f 4f 4f/i", "in_a", "in_b", "in_color")]),
            }
        self._instances.write(np.ascontiguousarray(rows, np.float32))

    def figure(self, t: Tile, rect: tuple[int, int, int, int], background) -> None:
        """The tile's shadows (the floor from ``background`` darkened) and capsules, in ``rect``."""
        gl, ctx = self.gl, self.ctx
        if t.bodies and self.bodies is None:
            self.bodies = BodyPass(ctx, self._program)
            self._lit += [*self.bodies.skin.values(), *self.bodies.mesh.values(), *self.bodies.fins.values()]
            self._figure_key = None  # their camera uniforms too
            self._values.clear()
        self._upload(t.rows)
        self._figure_uniforms(t)
        ctx.viewport = t.viewport
        ctx.scissor = box(rect)
        n = len(t.rows)

        ctx.disable(gl.DEPTH_TEST)
        ctx.enable(gl.BLEND)
        ctx.blend_equation = gl.MIN
        background.use(0)
        self._instance_vaos["shadow"].render(gl.TRIANGLE_STRIP, vertices=4, instances=n)

        ctx.enable(gl.DEPTH_TEST)
        ctx.depth_func = "<"
        ctx.blend_equation = gl.FUNC_ADD
        if t.bodies:
            self.bodies.draw(t, t.camera.view(), t.camera.projection())
            if not (t.rows[:, 11] > 0).any():  # nothing but the bodies' shadow casters
                ctx.scissor = None
                return
            ctx.enable(gl.BLEND)
        ctx.blend_func = gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA, gl.ONE, gl.ONE_MINUS_SRC_ALPHA
        self._instance_vaos["impostor"].render(gl.TRIANGLE_STRIP, vertices=4, instances=n)
        ctx.disable(gl.BLEND)
        ctx.scissor = None

    def _figure_uniforms(self, t: Tile) -> None:
        """The shadow and impostor programs' uniforms for this tile's camera and stage; skipped
        when the last figure drawn had the very same (a still camera: every frame of a clip)."""
        key = (t.camera, t.stage, t.viewport)
        if self._figure_key is not None and key[0] is self._figure_key[0] and key[1:] == self._figure_key[1:]:
            return
        self._figure_key = key
        for p, values in self._kept("figure", t, lambda: self._figure_fixed(t)):
            self._set(p, values)
        cam = t.camera
        view = cam.view()
        self._set(self.programs["shadow"], {"u_view_proj": matrix_bytes(cam.projection() @ view)})
        self._set(self.programs["impostor"], {"u_view": matrix_bytes(view)})

    def _figure_fixed(self, t: Tile) -> list[tuple[Any, dict]]:
        """Each figure program with the uniform values its tile's camera shares with the camera's
        ``base`` (all but where it is), for its stage and viewport."""
        cam, stage = t.camera, t.stage
        view, proj = cam.view(), cam.projection()
        dist = float(np.linalg.norm(cam.target - cam.eye))
        shading = {"u_up_cam": tuple(view[:3, :3] @ np.asarray(stage.up, float)), "u_bg": tuple(stage.background),
                   "u_fog": (dist, dist + 2.5 * stage.size)}
        return [
            (self.programs["shadow"], {
                "u_background": 0, "u_up": tuple(stage.up), "u_ground": stage.ground, "u_size": stage.size,
                "u_balls": int(not stage.bones)}),
            (self.programs["impostor"], {
                "u_proj": (proj[0, 0], proj[1, 1]), "u_viewport": tuple(float(v) for v in t.viewport),
                "u_near": cam.near, "u_min_px": stage.min_px, "u_depth": (proj[2, 2], proj[2, 3])}),
            *((p, shading) for p in self._lit)]

    def _set(self, p, values: dict) -> None:
        """``values`` (numbers, tuples; bytes for a matrix) into those of ``p``'s uniforms it
        has, but for what it already holds: a moving camera changes a few a frame, and moderngl
        packs and sends every one it is given (a grid of samples set ~300 a frame)."""
        names, glo, sent = self._uniforms(p), p.glo, self._sent
        for name, value in values.items():
            if name in names and sent.get((glo, name)) != value:
                if isinstance(value, bytes):
                    p[name].write(value)
                else:
                    p[name] = value
                sent[glo, name] = value

    def _uniforms(self, p) -> set[str]:
        """The names ``p`` has (``name in program`` walks all of them, each time)."""
        names = self._names.get(p.glo)
        if names is None:
            names = self._names[p.glo] = set(p)
        return names

    def _label_texture(self, lab: Label):
        """The texture of a label (``label_image``), made the first time that text is drawn: a
        caption or a tile's name is the same every frame (a grid of samples draws twenty a frame)."""
        key = (lab.mask.shape, lab.shadow, np.ascontiguousarray(lab.mask).tobytes())
        tex = self._label_textures.pop(key, None)
        if tex is None:
            image = np.clip(label_image(lab.mask, lab.shadow) * 255 + 0.5, 0, 255).astype(np.uint8)
            tex = self.ctx.texture(image.shape[1::-1], 2, image.tobytes())
            tex.filter = (self.gl.NEAREST, self.gl.NEAREST)
        self._label_textures[key] = tex  # the most recent last
        while len(self._label_textures) > _LABELS_KEPT:
            self._label_textures.pop(next(iter(self._label_textures))).release()
        return tex

    def label(self, lab: Label, rect: tuple[int, int, int, int]) -> None:
        """One label's text, drop shadow first, blended over the frame inside ``rect``."""
        gl, ctx = self.gl, self.ctx
        ctx.disable(gl.DEPTH_TEST)
        ctx.enable(gl.BLEND)
        ctx.blend_func = gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA
        ctx.scissor = box(rect)
        p = self.programs["label"]
        self._label_texture(lab).use(0)
        p["u_label"] = 0
        p["u_origin"] = (lab.x, lab.y)
        p["u_color"] = tuple(lab.color)
        self.full["label"].render(vertices=3)
        ctx.disable(gl.BLEND)
        ctx.scissor = None
