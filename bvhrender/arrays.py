"""NumPy files read safely: ``.npy`` and ``.npz`` arrays, and the pickled dicts that research code
saves with ``np.save`` (MDM's ``results.npy``).

A pickle is a program, so an object array is never handed to ``pickle.load``: ``SafeUnpickler``
builds only NumPy arrays and dtypes, lists, tuples, dicts, strings and numbers, and refuses any
other global before anything in the file has run.
"""

from __future__ import annotations

import io
import os
import pickle
import zipfile
from typing import Any, BinaryIO

import numpy as np

from .errors import InputError

# The globals a pickle of plain NumPy data needs, and nothing that acts on the world.
_ALLOWED = {
    ("numpy.core.multiarray", "_reconstruct"), ("numpy._core.multiarray", "_reconstruct"),
    ("numpy.core.multiarray", "scalar"), ("numpy._core.multiarray", "scalar"),
    ("numpy.core.numeric", "_frombuffer"), ("numpy._core.numeric", "_frombuffer"),
    ("numpy", "ndarray"), ("numpy", "dtype"),
    ("_codecs", "encode"),  # how protocol-2 pickles spell bytes
}
MAX_HEADER = 1 << 16  # an .npy header longer than this is not one numpy wrote


class RefusedPickle(InputError):
    """A pickle asked for something other than plain data."""


class SafeUnpickler(pickle.Unpickler):
    """An unpickler that resolves only the globals in ``_ALLOWED``."""

    def __init__(self, file: BinaryIO, where: str):
        super().__init__(file)
        self.where = where

    def find_class(self, module: str, name: str) -> Any:
        if (module, name) in _ALLOWED:
            return super().find_class(module, name)
        raise RefusedPickle(f"refused to unpickle {module}.{name}: a pickle is code, and only NumPy arrays, "
                            "lists, dicts, strings and numbers are read from one", self.where)


def _header(f: BinaryIO) -> tuple[tuple[int, ...], np.dtype] | None:
    """The shape and dtype an ``.npy`` stream's header gives, read from its start (None for a
    version of the format that only numpy's own reader knows)."""
    version = np.lib.format.read_magic(f)
    headers = {(1, 0): np.lib.format.read_array_header_1_0, (2, 0): np.lib.format.read_array_header_2_0}
    if version not in headers:
        return None
    shape, _, dtype = headers[version](f, max_header_size=MAX_HEADER)
    return shape, dtype


def _read_npy(f: BinaryIO, where: str, data: bool = True, unpickle: bool = True) -> Any:
    """One ``.npy`` stream: its array, or for an object array the data its pickle holds; with
    ``data=False`` a plain array's header alone, read into a stand-in (``read``), and with
    ``unpickle=False`` too an object array's."""
    try:
        start = f.tell()
        header = _header(f)
        dtype = None if header is None else header[1]
        if dtype is not None and dtype.hasobject and unpickle:
            found = SafeUnpickler(f, where).load()
            return found.item() if isinstance(found, np.ndarray) and found.shape == () else found
        if header is not None and not data:
            return np.broadcast_to(np.zeros((), dtype), header[0])  # its shape and dtype, no memory
        f.seek(start)  # the magic again, for numpy's own reader
        return np.lib.format.read_array(f, allow_pickle=False)
    except InputError:
        raise
    except Exception as e:  # a malformed file fails in many ways (deep nesting too); each is one line
        reason = " ".join(str(e).split()) or type(e).__name__
        raise InputError(f"not a readable .npy array ({reason})", where) from None


def read(path: str | os.PathLike, data: bool = True, key: str | None = None) -> Any:
    """The content of an ``.npy`` file (an array, or a pickled object's plain data) or of an
    ``.npz`` archive (a dict of name to array or data). ``data=False``: each plain array's data
    is left unread, a read-only stand-in of its shape and dtype in its place (no memory; a
    pickle is read whole), enough to survey a dataset at the cost of its headers. ``key``: of
    an archive only that member is read, the others are stand-ins (pickles too, so one that
    would be refused does not refuse the member asked for)."""
    where = os.fspath(path)
    try:
        with open(path, "rb") as f:
            head = f.read(6)
            f.seek(0)
            if head.startswith(b"PK"):
                return _read_npz(f, where, data, key)
            if head != b"\x93NUMPY":
                raise InputError("not a NumPy .npy or .npz file", where)
            return _read_npy(f, where, data)
    except OSError as e:
        raise InputError(f"cannot read: {e.strerror}", where) from None


def _read_npz(f: BinaryIO, where: str, data: bool = True, key: str | None = None) -> dict[str, Any]:
    try:
        with zipfile.ZipFile(f) as archive:
            out = {}
            for member in archive.namelist():
                if member.endswith(".npy"):
                    name = member[:-4]
                    wanted = key is None or name == key
                    with archive.open(member) as m:  # a header is read from the stream, an array from its bytes
                        stream = io.BytesIO(m.read()) if data and wanted else m
                        out[name] = _read_npy(stream, f"{where}[{name}]", data and wanted, wanted)
            return out
    except InputError:
        raise
    except Exception as e:  # a bad archive, an unknown compression, a truncated member
        raise InputError(f"not a readable .npz archive ({' '.join(str(e).split()) or type(e).__name__})",
                         where) from None
