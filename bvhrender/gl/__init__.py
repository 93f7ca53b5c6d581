"""The only package with GL state: a ``Renderer`` draws ``frame.Frame`` descriptions through
one standalone EGL context and reads the pixels back.

    platform     the EGL/GL libraries, the device list, the context
    passes       the shader programs and one draw method per thing drawn
    background   the cached floor and grid, and each frame's footprint to restore
    readback     RGBA, or yuv420p converted on the GPU

A frame is a handful of draw calls whatever the joint count, per tile: the background restored
where the last frame drew and this one will, the shadows, the figure, then the labels.

What a CPU rasteriser (Mesa's llvmpipe) charges, which shaped this package:
- both sides of a branch, for every pixel: a shader that would branch on what a draw or a
  region decides is built twice instead (the textured body);
- a whole-frame copy is a memory copy, a scissored one ~10 ns a pixel; a clear costs when it
  is rasterised (~0.25 ms for a 640x480 depth buffer; of depth alone, half one of colour and
  depth), so the cached background carries a far-plane depth its whole-frame copy brings along;
- per triangle and per 4x4 block touched: long thin or tiny triangles (a body's faces, trail
  links) cost several times the pixels they cover; grid lines drawn as quads cost ~25 times a
  full-tile pass's per pixel, so the grid is a full pass over the floor's rows instead, and the
  body's mesh has fewer triangles where it is flat (``body/simplify.py``);
- a vertex shader run per index of an indexed draw, not per vertex: lines with adjacency cost
  four runs an edge, so the body's fins take one point an edge and read their vertices;
- every use of a uniform in a fragment shader, for every pixel (~0.1 ms a 640x480 frame a
  component), and a texel fetch ~2 ns a pixel: what is linear across the screen comes from
  the vertex shader (the grid's floor coordinates, the impostors' rays), a draw's own values
  as flat inputs (next to free), constants are compiled in (the light, the yuv matrix), and
  what a pass would fetch from the image it draws over comes by blending instead (the grid).
"""

from __future__ import annotations

import contextlib
import os
import threading
from collections.abc import Iterator

from .. import signals
from ..errors import OptionError, RenderError
from ..frame import Frame
from .background import Background, clip_rect, footprints, union_all
from .passes import Passes
from .platform import create_context, default_device, device_count
from .readback import Readback, yuv_possible

__all__ = ["Renderer", "device_count", "lent", "shared", "yuv_possible"]

_current = threading.local()  # the Renderer whose context this thread's GL calls go to
_KEPT_PIXELS = 4_000_000  # a shared renderer frees frames larger than this after each call (``trim``)


class Renderer:
    """Owns a GL context; draws ``Frame``s and reads them back. A pyrender-style lifecycle:
    create one per process and reuse it for every clip and size (``draw`` resizes to each
    frame's own size), then ``release`` it or use it as a context manager.

    ``device``: an index into the EGL devices (``device_count()``); None takes the
    ``BVHRENDER_DEVICE`` variable, else EGL's default.
    """

    def __init__(self, width: int = 1280, height: int = 720, msaa: int = 0, *, device: int | None = None):
        self.device = default_device() if device is None else device
        self.ctx = None
        self._kept = False  # this thread's shared one (``shared``), trimmed after each call
        try:
            # A stop signal raised inside the driver's start-up or a shader's compilation (Python
            # callbacks under C) once crashed the process: it waits until they are done.
            with signals.deferred():
                self.ctx = create_context(self.device)
                _current.renderer = self
                self.renderer = self.ctx.info.get("GL_RENDERER", "OpenGL")
                self.max_samples = int(self.ctx.max_samples)
                self._passes = Passes(self.ctx)
                self.width = self.height = self.msaa = 0
                self._targets: list = []
                self._background: Background | None = None
                self._readback: Readback | None = None
                self.resize(width, height, msaa)
        except BaseException:
            self.release()
            raise

    # -- lifecycle ---------------------------------------------------------------------------
    def _use(self) -> None:
        """Make this renderer's context the thread's current one (another Renderer, or a
        render that made and released its own, may have taken over)."""
        if self.ctx is None:
            raise RenderError("this Renderer has been released; make another")
        if getattr(_current, "renderer", None) is not self:
            self.ctx.__enter__()  # makes it current; there is nothing to return to
            _current.renderer = self

    def resize(self, width: int, height: int, msaa: int | None = None) -> None:
        """Frames of a new size (and sample count); a no-op when nothing changes. ``msaa``
        beyond what this OpenGL supports is an ``OptionError`` (before any frame is drawn)."""
        msaa = self.msaa if msaa is None else msaa
        if (width, height, msaa) == (self.width, self.height, self.msaa):
            return
        self._use()
        if msaa not in (0, 2, 4, 8):
            raise OptionError("msaa", f"must be 0, 2, 4 or 8, got {msaa}")
        if msaa > self.max_samples:
            raise OptionError("msaa", f"{msaa} samples asked, but {self.renderer} supports at most "
                                      f"{self.max_samples}")
        self._free_targets()
        ctx, size = self.ctx, (width, height)
        self._color = ctx.texture(size, 4)
        self._depth = ctx.depth_renderbuffer(size)
        self._fbo = ctx.framebuffer([self._color], self._depth)
        self._targets = [self._fbo, self._color, self._depth]
        self._draw_fbo = self._fbo
        if msaa:
            ms_color = ctx.renderbuffer(size, 4, samples=msaa)
            ms_depth = ctx.depth_renderbuffer(size, samples=msaa)
            self._draw_fbo = ctx.framebuffer([ms_color], ms_depth)
            self._resolve_fbo = ctx.framebuffer([self._color])
            self._targets += [self._draw_fbo, self._resolve_fbo, ms_color, ms_depth]
        self._background = Background(ctx, self._passes, width, height)
        self._readback = Readback(ctx, self._passes, self._color, width, height)
        self.width, self.height, self.msaa = width, height, msaa

    def trim(self) -> None:
        """Of a renderer kept between calls (``shared``), free the frame buffers if they are large
        (more than ``_KEPT_PIXELS``), as it does after each call, so one 8K still does not hold
        ~1 GB; a renderer of the caller's own is left as it is (its frame may still be read)."""
        if self._kept and self.ctx is not None and self.width * self.height > _KEPT_PIXELS:
            self.resize(16, 16, 0)

    @property
    def yuv_ok(self) -> bool:
        """Whether ``yuv420p`` works at this size (a width divisible by 4, an even height)."""
        return yuv_possible(self.width, self.height)

    def _free_targets(self) -> None:
        for part in (self._background, self._readback):
            if part is not None:
                part.release()
        for obj in self._targets:
            obj.release()
        self._targets, self._background, self._readback = [], None, None

    def release(self) -> None:
        """Free every GL object and the context."""
        if self.ctx is None:
            return
        with signals.deferred():  # the driver's clean-up runs Python finalisers under C
            self._use()
            self.ctx.release()
            self.ctx = None
            _current.renderer = None

    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc) -> None:
        self.release()

    # -- drawing -----------------------------------------------------------------------------
    def draw(self, frame: Frame) -> None:
        """Draw one frame, reusing whatever of the cached background its cameras allow."""
        self._use()
        self.resize(frame.width, frame.height, frame.msaa)
        w, h = self.width, self.height
        parts = [footprints(t) for t in frame.tiles]
        labels = [(lab, rect) for lab in frame.labels if lab.mask.size and (rect := clip_rect(lab.rect, w, h))]
        plan = self._background.update(frame, [r for rects in parts for r in rects], labels, direct=not self.msaa)
        self.ctx.enable_only(self._passes.gl.DEPTH_TEST)
        self.ctx.depth_func = "1"  # the restore writes the far plane's depth wherever it draws
        self._draw_fbo.use()
        if plan.lines:
            self._background.redraw_floor(self._draw_fbo, plan)
        self._background.restore(self._draw_fbo, plan.restore, multisampled=bool(self.msaa))
        self._background.unlabel(self._draw_fbo, plan.unlabel)
        self._readback.changed([*plan.changed, *plan.drawn])
        for t, rects in zip(frame.tiles, parts):
            if rects:
                self._passes.figure(t, union_all(rects), self._background.texture)
        self.ctx.scissor = None
        self.ctx.viewport = (0, 0, w, h)
        for lab, rect in plan.labels:
            self._passes.label(lab, rect)
        if self.msaa:
            self.ctx.copy_framebuffer(self._resolve_fbo, self._draw_fbo)

    # -- readback ----------------------------------------------------------------------------
    def rgba(self):
        """The frame as (H, W, 4) uint8, top row first, in a buffer reused by the next call."""
        self._use()
        return self._readback.rgba(self._fbo)

    def rgb(self):
        """The frame as a new (H, W, 3) uint8 array."""
        import numpy as np

        return np.ascontiguousarray(self.rgba()[:, :, :3])

    def yuv420p(self):
        """The frame as yuv420p bytes (``yuv.py``), converted on the GPU for only the pixels that
        changed since the last call, in a buffer reused by the next call."""
        self._use()
        return self._readback.yuv420p()


def shared(device: int | None = None) -> Renderer:
    """This thread's renderer on ``device`` (None: ``default_device()``), made on first use and
    kept: what ``render``, ``frames``, ``sheet``, ``check`` and ``onion`` draw with when given
    none. A context made and released for each call costs ~30 ms and leaks ~0.1 MB in the EGL
    driver, which a notebook rendering thousands of samples would feel. Call ``trim`` after use."""
    kept = getattr(_current, "shared", None)
    if kept is None:
        kept = _current.shared = {}
    key = default_device() if device is None else device
    if kept.get(key) is None or kept[key].ctx is None:
        kept[key] = Renderer(16, 16, device=key)
        kept[key]._kept = True
    return kept[key]


@contextlib.contextmanager
def lent(renderer: Renderer | None = None, device: int | None = None) -> Iterator[Renderer]:
    """``renderer``, else this thread's ``shared`` one on ``device``, trimmed when done."""
    r = shared(device) if renderer is None else renderer
    try:
        yield r
    finally:
        r.trim()


def _forget_shared() -> None:
    """In a forked child: the parent's contexts are not the child's to use."""
    _current.shared, _current.renderer = {}, None


os.register_at_fork(after_in_child=_forget_shared)
