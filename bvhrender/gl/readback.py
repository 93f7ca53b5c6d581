"""Reading a frame back: RGBA into a reused buffer, or yuv420p made on the GPU.

The yuv420p conversion (the layout and matrix of ``yuv.py``) is one more draw, a fragment per
4x2 block of pixels, into four targets of W/4 by H/2 texels: the Y plane's even rows and its
odd rows, four bytes to a texel, and the U and the V plane, two bytes to a texel, so that their
memory is exactly the plane. It converts only the pixels that changed since the last read and
reads back bands of whole rows, which is what an MP4 sink wants and the cheapest thing to pipe;
the even and odd rows are read into a buffer of their own and interleaved by NumPy (a memory
copy). The projection flips Y, so row 0 of every read is the top of the picture and no image
is flipped in NumPy.
"""

from __future__ import annotations

import numpy as np

from ..errors import RenderError
from .background import Rect, union
from .passes import Passes


def yuv_possible(width: int, height: int) -> bool:
    """Whether the GPU conversion takes this size: whole 4x2 blocks (a width divisible by 4, an
    even height)."""
    return width % 4 == 0 and height % 2 == 0


class Readback:
    """Reads one frame size's colour texture back; ``changed`` marks what was drawn over."""

    def __init__(self, ctx, passes: Passes, color, width: int, height: int):
        self.ctx, self.gl = ctx, passes.gl
        self.color = color  # the resolved RGBA colour texture, row 0 at the top
        self.width, self.height = width, height
        self.yuv_ok = yuv_possible(width, height)
        self._rgba = np.empty((height, width, 4), np.uint8)
        self._quads = ctx.buffer(reserve=4 * 6 * 8, dynamic=True)  # a quad per rectangle
        self._vao = ctx.vertex_array(passes.programs["yuv"], [(self._quads, "2f", "in_pos")])
        size = (max(1, width // 4), max(1, height // 2))
        self._planes = [ctx.texture(size, 4), ctx.texture(size, 4), ctx.texture(size, 2), ctx.texture(size, 2)]
        self._fbo = ctx.framebuffer(self._planes)
        self._yuv = np.zeros(width * height * 3 // 2, np.uint8)
        self._rows = np.zeros((2, height // 2, width), np.uint8)  # the even and the odd Y rows
        self._stale: list[Rect] = [(0, 0, width, height)]  # pixels whose yuv bytes are out of date

    def release(self) -> None:
        for obj in (self._fbo, *self._planes, self._vao, self._quads):
            obj.release()

    def changed(self, rects: list[Rect | None]) -> None:
        self._stale += [r for r in rects if r is not None]

    def rgba(self, fbo) -> np.ndarray:
        """The frame as (H, W, 4) uint8, top row first, in a buffer reused by the next call."""
        fbo.read_into(self._rgba, components=4, alignment=1)
        return self._rgba

    def yuv420p(self) -> np.ndarray:
        """The frame as yuv420p bytes (``yuv.py``), in a buffer reused by the next call. Needs
        ``yuv_ok``: a width divisible by 4 and an even height."""
        if not self.yuv_ok:
            raise RenderError("GPU yuv420p needs a width divisible by 4 and an even height, "
                              f"not {self.width}x{self.height}")
        if not self._stale:
            return self._yuv
        w, h = self.width, self.height
        rects, self._stale = _merged([_aligned(r, w, h) for r in self._stale]), []
        blocks = [(x0 // 4, y0 // 2, x1 // 4, y1 // 2) for x0, y0, x1, y1 in rects]
        verts = np.array([[(a, b), (c, b), (a, d), (a, d), (c, b), (c, d)] for a, b, c, d in blocks], np.float32)
        if verts.nbytes > self._quads.size:
            self._quads.orphan(2 * verts.nbytes)
        self._quads.write(verts.tobytes())
        ctx = self.ctx
        ctx.enable_only(0)
        self._fbo.use()
        ctx.viewport = (0, 0) + self._planes[0].size
        ctx.scissor = None  # (moderngl keeps viewport and scissor per framebuffer)
        self.color.use(0)
        p = self._vao.program
        p["u_frame"] = 0
        p["u_target"] = tuple(float(v) for v in self._planes[0].size)
        self._vao.render(self.gl.TRIANGLES, vertices=6 * len(blocks))
        # Whole rows of every rectangle, of each plane (a memory copy: reading the rows between
        # the rectangles costs less than a read each)
        top, bottom = min(b[1] for b in blocks), max(b[3] for b in blocks)
        band = (0, top, w // 4, bottom - top)
        for parity in (0, 1):
            self._fbo.read_into(self._rows[parity], viewport=band, components=4, attachment=parity, alignment=1,
                                write_offset=top * w)
        self._yuv[:w * h].reshape(h // 2, 2, w)[top:bottom] = self._rows[:, top:bottom].transpose(1, 0, 2)
        for plane in (0, 1):
            self._fbo.read_into(self._yuv, viewport=band, components=2, attachment=2 + plane, alignment=1,
                                write_offset=w * h + plane * (w * h // 4) + top * (w // 2))
        return self._yuv


def _aligned(rect: Rect, width: int, height: int) -> Rect:
    """``rect`` grown to whole 4x2 blocks (a texel of every plane)."""
    x0, y0, x1, y1 = rect
    return x0 // 4 * 4, y0 // 2 * 2, min(width, -(-x1 // 4) * 4), min(height, -(-y1 // 2) * 2)


def _merged(rects: list[Rect]) -> list[Rect]:
    """``rects`` with any two that overlap replaced by the rectangle around both, until none
    do: each pixel is converted once (a union of far-apart rectangles, a figure's and a
    label's, a tile's and the next one's, would convert all between them)."""
    out: list[Rect] = []
    for rect in rects:
        while (hit := next((o for o in out if o[0] < rect[2] and rect[0] < o[2] and o[1] < rect[3]
                            and rect[1] < o[3]), None)) is not None:
            out.remove(hit)
            rect = union(hit, rect)
        out.append(rect)
    return out
