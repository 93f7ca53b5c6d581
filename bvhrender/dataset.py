"""A dataset: the files under a folder that a pattern picks, the share of them a shard takes, and
where each one's output goes inside a target folder (``batch``'s renders, ``check``'s golden sets).

Every output lands inside its target folder: a pattern that reaches outside the input folder is
refused, and so is a name from which no output name inside the target can be made (``..bvh``).
Two inputs whose outputs would be one file are found before any work (``collisions``).
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Mapping, Sequence
from pathlib import Path, PurePosixPath

from . import files
from .errors import BVHRenderError, OptionError, OutputError

DEFAULT_GLOB = "**/*.bvh"


def check_pattern(pattern: str) -> None:
    """``OptionError`` for a pattern that is empty, absolute, or steps out with ``..``."""
    if not pattern or not pattern.strip():
        raise OptionError("glob", "the pattern is empty; use e.g. '**/*.bvh'")
    parts = PurePosixPath(pattern.replace("\\", "/"))
    if parts.is_absolute() or pattern.startswith("~"):
        raise OptionError("glob", f"{pattern!r} is absolute; patterns are relative to the input folder")
    if ".." in parts.parts:
        raise OptionError("glob", f"{pattern!r} reaches outside the input folder ('..')")


def discover(root: str | os.PathLike, pattern: str = DEFAULT_GLOB) -> list[PurePosixPath]:
    """Files under ``root`` matching ``pattern`` (``Path.glob`` syntax), as POSIX paths relative
    to ``root``, sorted by their bytes so every machine lists a dataset in the same order; this
    tool's own temporaries are never among them."""
    check_pattern(pattern)
    base = Path(root)
    if not base.is_dir():
        raise BVHRenderError(f"{os.fspath(root)}: not a folder")
    found = []
    for path in base.glob(pattern):
        if path.is_file() and not files.is_temporary(path.name):
            relative = PurePosixPath(path.relative_to(base).as_posix())
            if ".." not in relative.parts:
                found.append(relative)
    return sorted(set(found), key=lambda p: os.fsencode(str(p)))


def parse_shard(text: str) -> tuple[int, int]:
    """``"K/N"`` to (K, N), with 0 <= K < N (shards are numbered from 0, as Slurm array and
    Kubernetes completion indices are)."""
    try:
        k, n = (int(part) for part in text.split("/"))
    except ValueError:
        raise OptionError("shard", f"{text!r}: expected K/N, e.g. 0/8") from None
    if not 0 <= k < n:
        raise OptionError("shard", f"{text!r}: need 0 <= K < N (shards are numbered 0 to N-1)")
    return k, n


def in_shard(relative: PurePosixPath | str, k: int, n: int) -> bool:
    """Whether a file belongs to shard K of N: the first 8 bytes of the SHA-1 of its relative
    POSIX path (the file name's own bytes: UTF-8 for any name that is valid UTF-8), as a
    big-endian integer, mod N.

    It depends on the file's own name only, so machines agree without a coordinator or even the
    same listing, and adding files to a dataset never moves the others to another shard. (CRC-32
    is not used: its low bits barely change between names like take_0001 and take_0017, which
    left some of 16 shards with half the files of others.)
    """
    digest = hashlib.sha1(os.fsencode(str(PurePosixPath(relative)))).digest()
    return int.from_bytes(digest[:8], "big") % n == k


def target(relative: PurePosixPath | str, into: str | os.PathLike, suffix: str) -> Path:
    """Where the output of input ``relative`` goes inside folder ``into``: its folders mirrored,
    its name's extension replaced by ``suffix`` (``a/b.bvh`` -> ``INTO/a/b.mp4``; with ``""``
    the folder ``INTO/a/b``). ``OutputError`` when that would not be a name inside ``into``."""
    relative = PurePosixPath(relative)
    stem = relative.name[: len(relative.name) - len(relative.suffix)] if relative.suffix else relative.name
    if stem in ("", ".", "..") or ".." in relative.parts:
        raise OutputError(f"{relative}: no output name inside {os.fspath(into)!r} can be made from this file name")
    path = Path(into, *relative.parent.parts, stem + suffix)
    if not files.inside(path, into):
        raise OutputError(f"{relative}: its output {os.fspath(path)!r} would lie outside {os.fspath(into)!r}")
    return path


def collisions(outputs: Mapping[PurePosixPath, Path | Sequence[Path]]) -> dict[PurePosixPath, PurePosixPath]:
    """Inputs whose output another input also takes (``x.bvh`` and ``x.BVH``; or ``r.npy``, whose
    samples go to ``r_00.mp4``, ``r_01.mp4``, and ``r_01.bvh``): each one mapped to the first
    input (in sorted order) that takes one of the same outputs. An input has one output, or
    several."""
    first: dict[str, PurePosixPath] = {}
    clashes = {}
    for relative in sorted(outputs, key=lambda p: os.fsencode(str(p))):
        paths = outputs[relative]
        for path in [paths] if isinstance(paths, os.PathLike) else paths:
            key = os.path.normpath(os.path.abspath(path))
            other = first.setdefault(key, relative)
            if other != relative:
                clashes.setdefault(relative, other)
                clashes.setdefault(other, relative)
    return clashes
