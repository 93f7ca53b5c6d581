"""Target points from a ``.npy`` file, or (the Python API) an array in memory: (K, 3) fixed
points, or (F, K, 3) per frame of the capture with NaN rows meaning "no target then", in the
clip's file units and axes.

Read with ``allow_pickle=False``: a file is data, never code. The shape is judged on its own
(``check_file``, ``check_array``: a usage error before any work); whether F fits the clip, once the
clip is read (``load``, that file's error).
"""

from __future__ import annotations

import os

import numpy as np

from .errors import OptionError, RenderError


def _read(path: str | os.PathLike, field: str = "targets", mmap: bool = False) -> np.ndarray:
    name = repr(os.fspath(path))
    try:
        with open(path, "rb") as f:
            magic = f.read(6)
    except FileNotFoundError:
        raise OptionError(field, f"{name}: no such file") from None
    except OSError as e:
        raise OptionError(field, f"{name} cannot be read: {e.strerror}") from None
    if magic != b"\x93NUMPY":
        raise OptionError(field, f"{name} is not a NumPy array file (.npy, as np.save writes)")
    try:
        array = np.load(path, mmap_mode="r" if mmap else None, allow_pickle=False)
    except (OSError, ValueError) as e:
        why = ("it holds Python objects, which are never unpickled; save an array of numbers"
               if "object" in str(e).lower() or "pickle" in str(e).lower() else " ".join(str(e).split()))
        raise OptionError(field, f"{name} cannot be read: {why}") from None
    return array


def check_shape(array: np.ndarray, where: str, field: str = "targets") -> None:
    """``OptionError`` unless ``array`` is (K, 3) or (F, K, 3) of real numbers."""
    if array.ndim not in (2, 3) or array.shape[-1] != 3 or 0 in array.shape:
        raise OptionError(field, f"{where}: expected points (K, 3) or per frame (F, K, 3), got shape {array.shape}")
    if not (np.issubdtype(array.dtype, np.floating) or np.issubdtype(array.dtype, np.integer)):
        raise OptionError(field, f"{where}: expected numbers, got {array.dtype} values")


def check_file(path: str | os.PathLike) -> str:
    """The path as text, once its array's shape and type are checked (the data is not read)."""
    if not isinstance(path, (str, os.PathLike)):
        raise OptionError("targets", f"expected a .npy file path, got {type(path).__name__}")
    check_shape(_read(path, mmap=True), repr(os.fspath(path)))
    return os.fspath(path)


def check_array(points) -> np.ndarray:
    """Targets given in memory (anything ``np.asarray`` takes) as a read-only float64 copy, once
    their shape and type are checked."""
    try:
        array = np.asarray(points)
    except (ValueError, TypeError) as e:  # ragged lists
        raise OptionError("targets", f"the points given are no array of numbers: {' '.join(str(e).split())}") from None
    check_shape(array, "the points given")
    out = np.array(array, np.float64)
    out.flags.writeable = False
    return out


def load(source: str | os.PathLike | np.ndarray, frames: int, where: str) -> np.ndarray:
    """Targets (F, K, 3) or (1, K, 3) (the same for every frame) as float64, from a file or an
    array (``check_array``'s); a per-frame array whose F is not the clip's ``frames`` is a
    ``RenderError`` naming the clip ``where``."""
    if isinstance(source, np.ndarray):
        array, name = source, "the targets given"
        these = name
    else:
        array, name = _read(source), os.fspath(source)
        check_shape(array, repr(name))
        these = f"the targets in {name}"
    if array.ndim == 3 and len(array) != frames:
        raise RenderError(f"{where}: {these} have {len(array)} frames, the clip {frames}")
    out = np.asarray(array, np.float64).reshape(-1, *array.shape[-2:])
    if np.isinf(out).any():  # NaN is "no target"; an infinity is no place
        frame, k = (int(i) for i in np.argwhere(np.isinf(out).any(axis=2))[0])
        where_in = f"target {k}" + (f" of frame {frame}" if array.ndim == 3 else "")
        raise RenderError(f"{name}: {where_in} is infinite (NaN marks no target)")
    return out
