"""``load``: any supported file to clips, by its extension and, failing that, its first bytes.

- ``.bvh``: a ``Clip`` (``clip.py``).
- ``.npy`` / ``.npz`` joint positions (F, J, 3) or (F, J*3), MDM's per-sample (J, 3, F), or
  HumanML3D/KIT feature vectors (F, 263 | 251): a ``JointClip``.
- MDM's ``results.npy`` (a pickled dict with ``motion`` (N, J, 3, F), ``text``, ``lengths``), or a
  stack of samples, MDM's (N, J, 3, F) or a batch (N, F, J, 3) as T2M-GPT saves ``pred_xyz`` (or
  of feature vectors, (N, F, 263 | 251), as a model's decoder gives them): a list of clips, one
  per sample, each trimmed to its length and captioned with its prompt (a batch of one is that
  one clip).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from . import arrays, features, joints
from .clip import read_bvh
from .errors import InputError, OptionError
from .joints import JointClip
from .motion import Motion
from .options import ReadOptions

ARRAY_SUFFIXES = (".npy", ".npz")
SUFFIXES = (".bvh",) + ARRAY_SUFFIXES
_SAMPLES = "samples (N, joints, 3, frames) as MDM's, (N, frames, joints, 3) or (N, frames, 263 | 251)"
_EXPECTED = f"{joints.POSITION_LAYOUTS}, HumanML3D/KIT feature vectors (frames, 263 | 251), or {_SAMPLES}"
_STACKS = ("samples", "batch")  # the layouts of several samples in one array


# Files that research code and pipelines keep motion in, which bvhrender does not read: what each
# is and what to give instead (any other name is read as BVH, as some exporters name theirs .txt).
_TORCH = ("a PyTorch file (reading one can run code)", "save the tensor with np.save(path, tensor.cpu().numpy())")
_PICKLE = ("a pickle (reading one can run code)", "save the arrays with np.save or np.savez")
_FOREIGN = {
    ".pt": _TORCH, ".pth": _TORCH, ".pkl": _PICKLE, ".pickle": _PICKLE, ".joblib": _PICKLE,
    ".ckpt": ("a model checkpoint, not motion", "give the motion the model generates"),
    ".fbx": ("FBX", "export the animation as BVH (Blender, MotionBuilder and Maya do)"),
    ".c3d": ("C3D marker data", "solve it onto a skeleton and export BVH"),
}


TOGETHER = ("grid", "overlay")  # layouts that draw a file's samples into one output, not one each


class Samples(list):
    """The clips of a file of generated samples, in its order; ``columns`` samples per
    repetition (MDM stores repetition r of sample i at ``r * columns + i``)."""

    def __init__(self, clips: list[JointClip], columns: int):
        super().__init__(clips)
        self.columns = columns


def load(path: str | os.PathLike, read: ReadOptions | None = None, **fields: Any) -> Motion | Samples:
    """Read a file into a clip: a BVH ``Clip``, a ``JointClip`` of an array, or for a file of
    several samples (MDM's ``results.npy``) ``Samples``, a list of them (one, with ``sample``).
    Errors are one line naming the file (and the line, for BVH). ``read`` (or its fields as
    keywords): see ``ReadOptions``."""
    if not isinstance(path, (str, os.PathLike)):
        hint = "; to parse BVH text use loads()" if isinstance(path, (bytes, bytearray)) else ""
        raise OptionError("path", f"load() takes a file path (str or os.PathLike), got {type(path).__name__}{hint}")
    read = (read or ReadOptions()).replace(**fields)
    foreign = _FOREIGN.get(os.path.splitext(os.fspath(path))[1].lower())
    if foreign is not None:
        raise InputError(f"{foreign[0]}; bvhrender reads .bvh, .npy and .npz: {foreign[1]}", os.fspath(path))
    if not is_array_file(path):
        return read_bvh(path, read)
    found = motions(arrays.read(path, key=read.key), read, os.fspath(path))
    if read.sample is None:
        return found
    if not isinstance(found, Samples):
        raise OptionError("sample", f"{os.fspath(path)} holds one motion, not several samples: drop --sample")
    return found[0]


def load_one(path: str | os.PathLike, read: ReadOptions) -> Motion:
    """``load`` for commands that take one motion: a file of several samples needs ``sample``."""
    found = load(path, read)
    if isinstance(found, Samples):
        raise InputError(f"holds {len(found)} samples: choose one with --sample N (0 to {len(found) - 1})",
                         os.fspath(path))
    return found


def is_array_file(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a NumPy file: by its extension, else by its first bytes (of a
    regular file only: those of a pipe, ``/dev/stdin`` or ``<(...)``, would be gone for the
    reader, so a pipe is read as BVH)."""
    suffix = os.path.splitext(os.fspath(path))[1].lower()
    if suffix in SUFFIXES:
        return suffix in ARRAY_SUFFIXES
    if not os.path.isfile(path):
        return False
    try:
        with open(path, "rb") as f:
            head = f.read(6)
    except OSError:
        return False  # the BVH reader says why it cannot be read
    return head == b"\x93NUMPY" or head.startswith(b"PK\x03\x04")


def motions(data: Any, read: ReadOptions, where: str) -> JointClip | Samples:
    """Clips from what a NumPy file held (see the module)."""
    found = _motion_data(data, read, where)
    if isinstance(found, Mapping):
        return _samples(found, read, where)
    if _layout(found.shape) in _STACKS:
        return _samples({"motion": found}, read, where, name="shape")
    return _clip(found, read, where)


def _motion_data(data: Any, read: ReadOptions, where: str) -> Mapping | np.ndarray:
    """What of a NumPy file's content is its motion: a dict of samples (MDM's), or one array (a
    batch of one sample: that sample; of one-frame samples: one motion, an axis of one person)."""
    if isinstance(data, Mapping):
        if "motion" in data and read.key is None:
            return data
        data = _pick(data, read.key, where)
    elif read.key is not None:
        raise OptionError("key", f"{where} is a single array, not an .npz archive or dict: drop --key")
    array = _numeric(data, where)
    if _layout(array.shape) != "batch":
        return array
    if len(array) == 1:
        return array[0]
    return array[:, 0] if array.shape[1] == 1 else array  # (F, 1, J, 3): one person, not F one-frame samples


def count_samples(path: str | os.PathLike, read: ReadOptions) -> int | None:
    """How many samples ``load(path, read)`` gives, so their outputs can be named before any is
    read in full: None for one motion (a BVH, an array, a file with ``sample`` chosen) and for
    a file that cannot be read as either (``load`` says why). Only the arrays' headers are
    read (a pickle whole), and no clip is made."""
    if read.sample is not None or not is_array_file(path):
        return None
    try:
        found = _motion_data(arrays.read(path, data=False, key=read.key), read, os.fspath(path))
    except (InputError, OptionError):
        return None
    shape = getattr(found.get("motion") if isinstance(found, Mapping) else found, "shape", None)
    return shape[0] if shape is not None and _layout(shape) in _STACKS and shape[0] > 0 else None


def part_tags(count: int) -> list[str]:
    """The names of ``count`` samples, as their outputs are numbered: ``00``, ``01``, ... (wider
    from 100 on, so they sort)."""
    digits = max(2, len(str(count - 1)))
    return [f"{i:0{digits}d}" for i in range(count)]


def _numeric(data: Any, where: str) -> np.ndarray:
    if not isinstance(data, np.ndarray) or data.dtype.kind not in "fiu":
        kind = f"dtype {data.dtype}" if isinstance(data, np.ndarray) else type(data).__name__
        raise InputError(f"holds {kind}, not numbers; expected {_EXPECTED}", where)
    return data


def _pick(data: Mapping, key: str | None, where: str) -> Any:
    """The array ``key`` of an archive, else its one array shaped like motion."""
    shapes = ", ".join(f"{k} {getattr(v, 'shape', type(v).__name__)}" for k, v in data.items()) or "nothing"
    if key is not None:
        if key not in data:
            raise InputError(f"has no array {key!r} (it holds {shapes})", where)
        return data[key]
    fits = [k for k, v in data.items() if isinstance(v, np.ndarray) and v.dtype.kind in "fiu" and _layout(v.shape)]
    if len(fits) != 1:
        problem = "no array shaped like motion" if not fits else "several arrays that could be motion"
        raise InputError(f"holds {problem} ({shapes}): choose one with --key NAME", where)
    return data[fits[0]]


def _layout(shape: tuple[int, ...]) -> str | None:
    """How an array of ``shape`` holds motion: "positions", "flat", "mdm", "features", "samples"
    (MDM's (N, J, 3, F)) or "batch" (N, F, J, 3; also where both last axes are 3; or feature
    vectors (N, F, 263 | 251), where F is not 3: (J, 3, 263) is MDM's)."""
    if len(shape) == 2 and features.joints_of(shape[1]):  # (263 and 251 are no multiple of 3: never "flat")
        return "features"
    if len(shape) == 4 and shape[3] == 3:
        return "batch"
    if len(shape) == 4 and shape[2] == 3:
        return "samples"
    found = joints.layout(shape)
    return "batch" if found is None and len(shape) == 3 and features.joints_of(shape[2]) else found


def _clip(array: np.ndarray, read: ReadOptions, where: str, *, caption: str | None = None,
          part: str | None = None) -> JointClip:
    layout = _layout(array.shape)
    if layout is None or layout in _STACKS:
        raise InputError(f"shape {array.shape}: expected {_EXPECTED}", where)
    if layout != "features" and read.mean is not None:
        raise OptionError("mean", f"{where} holds joint positions {array.shape}; --mean/--std de-normalise "
                                  "feature vectors only")
    doubt = None
    if layout == "features":
        joints.check_frames(array, where)  # what the file holds, not what it decodes to
        doubt = features.normalised_doubt(array) if read.mean is None else None
        array = features.decode(_denormalised(array, read, where))
    return joints.make(array, skeleton=read.skeleton, fps=read.input_fps, source=where, caption=caption,
                       part=part, doubt=doubt)


def _denormalised(array: np.ndarray, read: ReadOptions, where: str) -> np.ndarray:
    """``array * std + mean`` for feature vectors, with ``mean``/``std`` read from their files."""
    if read.mean is None:
        return array
    width = array.shape[-1]
    stats = []
    for path in (read.mean, read.std):
        value = arrays.read(path)
        if (not isinstance(value, np.ndarray) or value.dtype.kind not in "fiu" or value.shape != (width,)
                or not (np.abs(value) <= joints.MAX_REACH).all()):  # NaN too, so the decode warns of nothing
            shape = getattr(value, "shape", type(value).__name__)
            raise InputError(f"shape {shape}: expected ({width},) numbers within ±1e15 to match "
                             f"the features of {where}", path)
        stats.append(value.astype(np.float64))
    return array * stats[1] + stats[0]


def _samples(data: Mapping, read: ReadOptions, where: str, name: str = "'motion' has shape") -> Samples:
    """Every sample of an MDM-style dict: ``motion`` (N, J, 3, F) or (N, F, J, 3), ``lengths`` and
    ``text`` optional; ``name`` says in errors what the motion is."""
    motion = _numeric(data.get("motion"), where)
    layout = _layout(motion.shape)
    if layout not in _STACKS or motion.shape[0] == 0:
        raise InputError(f"{name} {motion.shape}: expected {_SAMPLES}", where)
    stack = motion if layout == "batch" else motion.transpose(0, 3, 1, 2)  # (N, F, ...), a view
    n, frames = stack.shape[:2]
    if frames == 0:
        raise InputError(f"{name} {motion.shape}: the file holds no frames", where)
    lengths = _lengths(data.get("lengths", [frames] * n), frames, where)
    texts = _texts(data.get("text", [None] * n), n, where)
    if len(lengths) != n or len(texts) != n:
        raise InputError(f"has {n} samples but {len(lengths)} lengths and {len(texts)} texts", where)
    picks = range(n)
    if read.sample is not None:
        if read.sample >= n:
            raise InputError(f"has {n} samples, so --sample must be from 0 to {n - 1}, not {read.sample}", where)
        picks = [read.sample]
    tags = part_tags(n)
    clips = [_sample(stack[i, : lengths[i]], read, where, i, texts[i], tags[i]) for i in picks]
    columns = data.get("num_samples")
    valid = isinstance(columns, (int, np.integer)) and 0 < columns <= n and n % columns == 0
    return Samples(clips, int(columns) if valid else n)


def _lengths(value: Any, frames: int, where: str) -> np.ndarray:
    """Each sample's frame count: whole numbers (floats too, as some forks save them) from 1 up,
    cut to the ``frames`` stored, as MDM's own ``motion[..., :length]`` cuts them."""
    lengths = np.asarray(value).reshape(-1)
    whole = lengths.dtype.kind in "iuf" and (np.isfinite(lengths) & (lengths == np.floor(lengths))
                                             & (lengths >= 1)).all()
    if not whole:
        raise InputError(f"lengths must be whole numbers from 1 up, got {lengths.tolist()[:8]}", where)
    return np.minimum(lengths, frames).astype(np.int64)


def _texts(value: Any, n: int, where: str) -> list:
    """Each sample's prompt: ``text`` a list (or array) of them, or for a file of one sample a
    single string (a single string for several would be counted per character)."""
    value = value.tolist() if isinstance(value, np.ndarray) else value  # an .npz's, or a 0-d string
    if isinstance(value, (str, bytes)):
        if n != 1:
            raise InputError(f"'text' is one string for {n} samples: expected a list of {n} prompts", where)
        value = [value]
    if not isinstance(value, (list, tuple)):
        raise InputError(f"'text' holds {type(value).__name__}: expected a list of {n} prompts", where)
    # prompts saved as bytes (an array of dtype "S") are UTF-8 text
    return [t.decode("utf-8", "replace") if isinstance(t, bytes) else t for t in value]


def _sample(motion: np.ndarray, read: ReadOptions, where: str, index: int, text: Any, part: str) -> JointClip:
    """Sample ``index`` (F, J, 3) as a clip; what is wrong with it says which sample it is."""
    try:
        return _clip(motion, read, where, caption=text if isinstance(text, str) else None, part=part)
    except InputError as e:
        raise InputError(f"sample {index}: {e.reason}", where) from None
