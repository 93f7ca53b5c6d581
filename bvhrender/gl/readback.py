"""Reading a frame back: RGBA into a reused buffer, or yuv420p made on the GPU.

The yuv420p conversion (the layout and matrix of ``yuv.py``) is two more draws into a texture
whose memory is exactly the encoder's frame, four bytes to a texel: W/4 texels wide and 3H/2
tall, the Y rows first, then the U plane and the V plane, two chroma rows to a texel row. It
converts only the pixels that changed since the last read and reads back bands of whole rows,
which is what an MP4 sink wants and the cheapest thing to pipe. The projection flips Y, so row 0
of every read is the top of the picture and no image is flipped in NumPy.
"""

from __future__ import annotations

import numpy as np

from ..errors import RenderError
from .background import Rect, union
from .passes import Passes


def yuv_possible(width: int, height: int) -> bool:
    """Whether the GPU conversion takes this size: a width divisible by 8, an even height."""
    return width % 8 == 0 and height % 2 == 0


class Readback:
    """Reads one frame size's colour texture back; ``changed`` marks what was drawn over."""

    def __init__(self, ctx, passes: Passes, color, width: int, height: int):
        self.ctx, self.gl = ctx, passes.gl
        self.color = color  # the resolved RGBA colour texture, row 0 at the top
        self.width, self.height = width, height
        self.yuv_ok = yuv_possible(width, height)
        self._rgba = np.empty((height, width, 4), np.uint8)
        self._quads = ctx.buffer(reserve=5 * 6 * 8, dynamic=True)  # the Y rectangle, then four of chroma
        self._luma, self._chroma = (ctx.vertex_array(passes.programs[name], [(self._quads, "2f", "in_pos")])
                                    for name in ("yuv_luma", "yuv_chroma"))
        self._tex = ctx.texture((max(1, width // 4), height * 3 // 2), 4)
        self._fbo = ctx.framebuffer([self._tex])
        self._yuv = np.zeros(self._tex.width * 4 * self._tex.height, np.uint8)
        self._stale: Rect | None = (0, 0, width, height)  # pixels whose yuv bytes are out of date

    def release(self) -> None:
        for obj in (self._fbo, self._tex, self._luma, self._chroma, self._quads):
            obj.release()

    def changed(self, rect: Rect | None) -> None:
        self._stale = union(self._stale, rect)

    def rgba(self, fbo) -> np.ndarray:
        """The frame as (H, W, 4) uint8, top row first, in a buffer reused by the next call."""
        fbo.read_into(self._rgba, components=4, alignment=1)
        return self._rgba

    def yuv420p(self) -> np.ndarray:
        """The frame as yuv420p bytes (``yuv.py``), in a buffer reused by the next call. Needs
        ``yuv_ok``: a width divisible by 8 and an even height."""
        if not self.yuv_ok:
            raise RenderError("GPU yuv420p needs a width divisible by 8 and an even height, "
                              f"not {self.width}x{self.height}")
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
        self._quads.write(verts.tobytes())
        ctx = self.ctx
        ctx.enable_only(0)
        self._fbo.use()
        ctx.viewport = (0, 0) + self._tex.size
        ctx.scissor = None  # (moderngl keeps viewport and scissor per framebuffer)
        self.color.use(0)
        for vao, first, count in ((self._luma, 0, 6), (self._chroma, 6, 24)):
            p = vao.program
            p["u_frame"] = 0
            if "u_size" in p:
                p["u_size"] = (w, h)
            p["u_target"] = tuple(float(v) for v in self._tex.size)
            vao.render(self.gl.TRIANGLES, vertices=count, first=first)
        rows = list(bands)
        if rows[2][0] <= rows[1][1]:  # the U and V bands touch: one read
            rows[1:] = [(rows[1][0], rows[2][1])]
        for top, bottom in rows:
            self._fbo.read_into(self._yuv, viewport=(0, top, tw, bottom - top), components=4,
                                alignment=1, write_offset=top * w)
        return self._yuv
