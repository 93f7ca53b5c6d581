"""Exceptions users see: each one's message is a single line, ready for stderr."""

from __future__ import annotations

from os import PathLike


class BVHRenderError(Exception):
    """Base of every error the command line reports as one line with exit status 1."""


class BVHError(BVHRenderError, ValueError):
    """Malformed BVH input; the message reads ``clip.bvh:42: what is wrong``."""

    def __init__(self, message: str, source: str | PathLike | None = None, line: int | None = None):
        self.reason = message
        self.source = None if source is None else str(source)
        self.line = line
        where = self.source or "<string>"
        if line is not None:
            where = f"{where}:{line}"
        super().__init__(f"{where}: {message}")


class OutputError(BVHRenderError):
    """The output cannot be written: unknown extension, unwritable folder, encoder failure."""


class RenderError(BVHRenderError):
    """The renderer cannot run: no EGL, no usable OpenGL, a render option that makes no sense."""
