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
        self._quads = ctx.buffer(reserve=5 * 6 * 8, dynamic=True)  # per rectangle a Y quad, four of chroma
        self._luma, self._chroma = (ctx.vertex_array(passes.programs[name], [(self._quads, "2f", "in_pos")])
                                    for name in ("yuv_luma", "yuv_chroma"))
        self._tex = ctx.texture((max(1, width // 4), height * 3 // 2), 4)
        self._fbo = ctx.framebuffer([self._tex])
        self._yuv = np.zeros(self._tex.width * 4 * self._tex.height, np.uint8)
        self._stale: list[Rect] = [(0, 0, width, height)]  # pixels whose yuv bytes are out of date

    def release(self) -> None:
        for obj in (self._fbo, self._tex, self._luma, self._chroma, self._quads):
            obj.release()

    def changed(self, rects: list[Rect | None]) -> None:
        self._stale += [r for r in rects if r is not None]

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
        if not self._stale:
            return self._yuv
        w, h = self.width, self.height
        rects, self._stale = _merged([self._aligned(r) for r in self._stale]), []
        # Per rectangle: its Y texels, then its chroma in the U and the V band, both half-rows
        # of each (see _bands); all the Y quads first, then all the chroma ones.
        half = w // 8
        luma, chroma = [], []
        for x0, y0, x1, y1 in rects:
            luma.append((x0 // 4, y0, x1 // 4, y1))
            for top, bottom in self._bands(y0, y1)[1:]:
                chroma += [(x0 // 8, top, x1 // 8, bottom), (half + x0 // 8, top, half + x1 // 8, bottom)]
        verts = np.array([[(a, b), (c, b), (a, d), (a, d), (c, b), (c, d)] for a, b, c, d in luma + chroma],
                         np.float32)
        if verts.nbytes > self._quads.size:
            self._quads.orphan(2 * verts.nbytes)
        self._quads.write(verts.tobytes())
        ctx = self.ctx
        ctx.enable_only(0)
        self._fbo.use()
        ctx.viewport = (0, 0) + self._tex.size
        ctx.scissor = None  # (moderngl keeps viewport and scissor per framebuffer)
        self.color.use(0)
        for vao, first, count in ((self._luma, 0, 6 * len(luma)), (self._chroma, 6 * len(luma), 6 * len(chroma))):
            p = vao.program
            p["u_frame"] = 0
            if "u_size" in p:
                p["u_size"] = (w, h)
            p["u_target"] = tuple(float(v) for v in self._tex.size)
            vao.render(self.gl.TRIANGLES, vertices=count, first=first)
        # Read back whole rows: those of every rectangle (a memory copy: reading rows between
        # the rectangles costs less than a read each).
        rows = self._bands(min(r[1] for r in rects), max(r[3] for r in rects))
        if rows[2][0] <= rows[1][1]:  # the U and V bands touch: one read
            rows[1:] = [(rows[1][0], rows[2][1])]
        for top, bottom in rows:
            self._fbo.read_into(self._yuv, viewport=(0, top, w // 4, bottom - top), components=4,
                                alignment=1, write_offset=top * w)
        return self._yuv

    def _aligned(self, rect: Rect) -> Rect:
        """``rect`` grown to whole chroma texels: columns in eights, rows in pairs."""
        x0, y0, x1, y1 = rect
        return x0 // 8 * 8, y0 // 2 * 2, min(self.width, -(-x1 // 8) * 8), min(self.height, -(-y1 // 2) * 2)

    def _bands(self, y0: int, y1: int) -> list[tuple[int, int]]:
        """The texel rows holding frame rows y0..y1 (even): of the Y plane, then of U and of V
        (chroma row r of U at h + r // 2, of V at h + (h / 2 + r) // 2)."""
        h = self.height
        r0, r1 = y0 // 2, y1 // 2
        return [(y0, y1), (h + r0 // 2, h + (r1 + 1) // 2), (h + (h // 2 + r0) // 2, h + (h // 2 + r1 + 1) // 2)]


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
