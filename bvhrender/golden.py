"""A golden set: one folder of ``frame_00050.png`` images (output frame numbers) and the
``options.json`` they were made with::

    {"frames": [0, 50, ...], "tolerance": null, "read": {every ReadOptions field},
     "options": {every RenderOptions field}}

so a later check renders exactly the same way without repeating the options, even once a
default has changed: a field missing from an older file means the default of its day
(``FORMER_DEFAULTS``), not today's. (Files before ``read`` held only its ``positions``, as a key
of their own.)

A stored file is read as untrusted input: every value is validated, and a bad one is a
``StoredError`` naming the file and what is wrong (the check fails that clip alone; ``--update``
rewrites it). A set is written as one step (``write``): its images and ``options.json`` are staged
and swapped for the old set with ``files.replace_set``, so an interrupted or failed update leaves
the old set whole, and the old set's frames that the new one lacks go with the swap.
"""

from __future__ import annotations

import dataclasses
import json
import numbers
import os
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import files
from .errors import BVHRenderError, OptionError
from .options import ReadOptions, RenderOptions
from .timeline import MAX_FRAMES

OPTIONS_FILE = "options.json"
_FRAME = re.compile(r"frame_(\d+)\.png")
_PNG = b"\x89PNG\r\n\x1a\n"  # the first bytes of every PNG file
_KEYS = ("frames", "read", "positions", "tolerance", "options")
# RenderOptions fields whose default changed, with the default they had before: a stored set
# without the field was made before it existed or changed, so it meant the old default.
# (A field added later with a default that keeps the old look needs no entry.)
FORMER_DEFAULTS = {"camera": "fit", "floor": "lowest", "rescale": False}


class StoredError(BVHRenderError):
    """A golden set's stored file that cannot be used as it is: rewrite it with ``--update``."""

    def __init__(self, where: str | os.PathLike, reason: str, advice: str = "rewrite it with --update"):
        super().__init__(f"{os.fspath(where)}: {reason}; {advice}")


def frame_file(index: int) -> str:
    return f"frame_{index:05d}.png"


def belongs(name: str) -> bool:
    """Whether a file name is part of a golden set (what an update replaces)."""
    m = _FRAME.fullmatch(name)
    return name == OPTIONS_FILE or (m is not None and frame_file(int(m.group(1))) == name)


@dataclass(frozen=True)
class Settings:
    """What a golden set is made and judged with: render options, how the file is read, the
    output frames (None: choose evenly spaced ones) and the tolerance (the fraction of pixels
    that may differ; None: ``imagediff.MAX_BAD``). Validated here, so a stored file and the
    command line are held to the same rules."""

    options: RenderOptions = dataclasses.field(default_factory=RenderOptions)
    read: ReadOptions = dataclasses.field(default_factory=ReadOptions)
    frames: tuple[int, ...] | None = None
    tolerance: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.options, RenderOptions):
            raise OptionError("options", f"must be a RenderOptions, got {type(self.options).__name__}")
        self.options.to_dict()  # what it stores must have a text form (no target points in memory)
        if not isinstance(self.read, ReadOptions):
            raise OptionError("read", f"must be a ReadOptions, got {type(self.read).__name__}")
        if self.frames is not None:
            object.__setattr__(self, "frames", _frames(self.frames))
        if self.tolerance is not None:
            t = self.tolerance
            if not isinstance(t, numbers.Real) or isinstance(t, bool) or not 0 <= t <= 1:
                raise OptionError("tolerance", f"must be a fraction of pixels from 0 to 1, got {t!r}")
            object.__setattr__(self, "tolerance", float(t))

    def merged(self, given: Settings, explicit: set[str]) -> Settings:
        """These (stored) settings with what was given explicitly taken from ``given``: the
        ``RenderOptions`` and ``ReadOptions`` fields and ``tolerance`` named in ``explicit``, and
        ``frames`` when not None."""
        def taken(record: Any) -> dict[str, Any]:
            names = {f.name for f in dataclasses.fields(record)} & explicit
            return {name: getattr(record, name) for name in names}

        options = taken(given.options)
        for one, other in (("view", "views"), ("views", "view")):  # either replaces the other
            if one in options and other not in options:
                options[other] = None
        return Settings(
            self.options.replace(**options),
            self.read.replace(**taken(given.read)),
            given.frames if given.frames is not None else self.frames,
            given.tolerance if "tolerance" in explicit else self.tolerance,
        )

    def to_dict(self) -> dict[str, Any]:
        return {"frames": list(self.frames or ()), "tolerance": self.tolerance, "read": self.read.to_dict(),
                "options": self.options.to_dict()}

    @classmethod
    def from_dict(cls, doc: Any) -> Settings:
        """The inverse of ``to_dict``; ``OptionError`` naming the key for anything missing,
        unknown or of the wrong kind (``options.width`` for a field of the options)."""
        if not isinstance(doc, Mapping):
            raise OptionError("options.json", f"expected a JSON object with {', '.join(_KEYS)}")
        for key in doc:
            if key not in _KEYS:
                raise OptionError(str(key), f"unknown key (expected {', '.join(_KEYS)})")
        for key in ("frames", "read" if "positions" not in doc else "positions", "options"):
            if key not in doc:
                raise OptionError(key, "missing")
        if not isinstance(doc["frames"], list):
            raise OptionError("frames", f"must be a list of frame numbers, got {doc['frames']!r}")
        stored = doc["options"]
        options = _from_dict("options", RenderOptions,
                             {**FORMER_DEFAULTS, **stored} if isinstance(stored, Mapping) else stored)
        read = _from_dict("read", ReadOptions, doc["read"] if "read" in doc else {"positions": doc["positions"]})
        return cls(options, read, tuple(doc["frames"]), doc.get("tolerance"))


def _from_dict(key: str, kind: type, doc: Any) -> Any:
    """``kind.from_dict(doc)``, its ``OptionError`` naming the field under ``key`` (``options.width``)."""
    try:
        return kind.from_dict(doc)
    except OptionError as e:
        raise OptionError(f"{key}.{e.field}" if e.field != "options" else key, e.reason) from None


def _frames(frames: Iterable[Any]) -> tuple[int, ...]:
    """Sorted, distinct output frame numbers; ``OptionError`` for an empty list or one that is
    not a whole number a render can have."""
    out = tuple(frames)
    for f in out:
        if not isinstance(f, numbers.Integral) or isinstance(f, bool) or not 0 <= f < MAX_FRAMES:
            raise OptionError("frames", f"must be output frame numbers from 0 to {MAX_FRAMES - 1}, got {f!r}")
    if not out:
        raise OptionError("frames", "no frames given")
    return tuple(sorted({int(f) for f in out}))


def read(folder: str | os.PathLike) -> Settings | None:
    """The settings stored in ``folder``; None when it has none; ``StoredError`` for a file that
    is not valid JSON or holds a value that is not valid (nothing in it is trusted). A dead
    run's half-done swap is first made whole (``files.sweep``), so the set read is one set."""
    files.sweep(folder)
    path = Path(folder) / OPTIONS_FILE
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return None
    except OSError as e:
        raise StoredError(path, f"cannot read it ({e.strerror})") from None
    try:
        doc = json.loads(data)
    except json.JSONDecodeError as e:
        raise StoredError(f"{path}:{e.lineno}", f"not JSON ({e.msg})") from None
    except (ValueError, RecursionError) as e:  # not UTF-8, a 5,000-digit number, nested too deep
        raise StoredError(path, f"not JSON ({type(e).__name__})") from None
    try:
        return Settings.from_dict(doc)
    except OptionError as e:
        raise StoredError(path, str(e)) from None


def write(folder: str | os.PathLike, settings: Settings, images: Iterable[np.ndarray]) -> None:
    """Replace the golden set in ``folder`` (made if missing) with ``images``, one per frame of
    ``settings.frames`` in order, and ``options.json``, as one step. Whatever fails (the images'
    source included, Ctrl-C too), the old set is left as it was and nothing new remains."""
    if settings.frames is None:
        raise OptionError("frames", "a golden set is written for chosen frames")
    folder = Path(folder)
    made = files.make_folders(folder)
    try:
        files.sweep(folder)  # a dead run's half swap is made whole before this one starts
        with files.replace_set(folder, belongs) as staged:
            for index, image in zip(settings.frames, images, strict=True):
                files.write_png(staged / frame_file(index), image)
            files.write_json(staged / OPTIONS_FILE, settings.to_dict())
    except BaseException:
        files.remove_empty(made)
        raise


def image(path: Path) -> np.ndarray:
    """A golden image as (H, W, 3) uint8; ``StoredError`` when it is missing or is not an 8-bit
    grey, RGB or RGBA image (its header is read first, so a bad one decodes nothing)."""
    import imageio.v3 as iio

    if not path.is_file():
        raise StoredError(path, "no golden image", "write it with --update")
    with open(path, "rb") as f:
        if f.read(len(_PNG)) != _PNG:  # (imageio's own error would suggest installing packages)
            raise StoredError(path, "not a PNG image")
    try:
        props = iio.improps(path)
        shape = props.shape
        if props.dtype != np.uint8 or len(shape) not in (2, 3) or (len(shape) == 3 and shape[2] > 4):
            raise ValueError(f"a {props.dtype} image of shape {shape}, not 8-bit grey, RGB or RGBA")
        pixels = np.asarray(iio.imread(path))
    except Exception as e:  # noqa: BLE001 - Pillow raises OSError, ValueError, SyntaxError, bomb errors...
        raise StoredError(path, f"unreadable golden image ({' '.join(str(e).split())})") from None
    if pixels.ndim == 2:
        pixels = pixels[..., None]
    return np.ascontiguousarray(np.repeat(pixels[..., :1], 3, axis=2) if pixels.shape[2] < 3 else pixels[..., :3])
