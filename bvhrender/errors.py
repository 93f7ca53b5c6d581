"""Exceptions users see: each one's message is a single line, ready for stderr.

Every error the library raises on purpose is a ``BVHRenderError``; the command line prints its
message as one line and exits 1 (``OptionError`` from a command-line flag exits 2, as click's
own usage errors do).
"""

from __future__ import annotations

from os import PathLike


class BVHRenderError(Exception):
    """Base of every error the library raises for bad input, bad options or a failed render."""


class InputError(BVHRenderError, ValueError):
    """An input file that cannot be read as what it claims to be; the message reads
    ``clip.bvh:42: what is wrong`` (``file: what is wrong`` where no line applies)."""

    def __init__(self, message: str, source: str | PathLike | None = None, line: int | None = None):
        self.reason = message
        self.source = None if source is None else str(source)
        self.line = line
        where = self.source or "<string>"
        if line is not None:
            where = f"{where}:{line}"
        super().__init__(f"{where}: {message}")


class BVHError(InputError):
    """Malformed BVH input: ``clip.bvh:42: what is wrong``."""


class OptionError(BVHRenderError, ValueError):
    """An option that makes no sense: ``field`` names it as the library knows it (``width``,
    ``start``), so the command line can name its flag instead (``--size``, ``--start``)."""

    def __init__(self, field: str, reason: str):
        self.field = field
        self.reason = reason
        super().__init__(f"{field}: {reason}")


class OutputError(BVHRenderError):
    """The output cannot be written: unknown extension, unwritable folder, encoder failure."""


class RenderError(BVHRenderError):
    """The renderer cannot run (no EGL, no usable OpenGL), or a clip cannot be rendered."""
