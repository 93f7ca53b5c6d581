"""Named skeletons for joint arrays, which carry positions but no hierarchy: the joint layouts of
the datasets motion-generation models are trained on, or a rig described in a JSON file.

A preset gives joint names (so left and right are tinted and the head and feet are found), the
parent of every joint and the dataset's frame rate. ``choose`` picks one by joint count when
exactly one fits, and says why.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass

import numpy as np

from .errors import InputError, OptionError

DEFAULT_FPS = 30.0  # arrays whose skeleton names no dataset
_MAX_RIG_BYTES = 1 << 24  # a rig.json of 100,000 named joints is ~3 MB


@dataclass(frozen=True)
class Rig:
    """Joint ``names`` and ``parents`` (-1 for the root; a parent precedes its children), the
    dataset's ``fps`` where it has one, and what the rig is called."""

    name: str
    names: tuple[str, ...]
    parents: tuple[int, ...]
    fps: float | None = None

    def __len__(self) -> int:
        return len(self.names)


def _from_chains(chains: list[list[int]]) -> tuple[int, ...]:
    """Parents from kinematic chains as research code writes them: each chain starts at a
    joint already placed (or the root) and runs outwards."""
    n = max(max(c) for c in chains) + 1
    parents = [-1] * n
    for chain in chains:
        for parent, child in zip(chain, chain[1:]):
            parents[child] = parent
    return tuple(parents)


_SMPL = ("pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2", "left_ankle",
         "right_ankle", "spine3", "left_foot", "right_foot", "neck", "left_collar", "right_collar", "head",
         "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist",
         "left_hand", "right_hand")
# KIT-ML's MMM joints (root, pelvis, torso, lower and upper neck, then arms and legs, right first).
_KIT = ("root", "pelvis", "torso", "neck", "head", "right_shoulder", "right_elbow", "right_wrist",
        "left_shoulder", "left_elbow", "left_wrist", "right_hip", "right_knee", "right_ankle", "right_foot",
        "right_toe", "left_hip", "left_knee", "left_ankle", "left_foot", "left_toe")
# Human3.6M's 17 joints in the order 3-D pose estimators (VideoPose3D and its kin) write them.
_H36M = ("hip", "right_hip", "right_knee", "right_foot", "left_hip", "left_knee", "left_foot", "spine",
         "thorax", "nose", "head", "left_shoulder", "left_elbow", "left_wrist", "right_shoulder", "right_elbow",
         "right_wrist")

T2M_CHAINS = [[0, 2, 5, 8, 11], [0, 1, 4, 7, 10], [0, 3, 6, 9, 12, 15], [9, 14, 17, 19, 21], [9, 13, 16, 18, 20]]
KIT_CHAINS = [[0, 11, 12, 13, 14, 15], [0, 16, 17, 18, 19, 20], [0, 1, 2, 3, 4], [3, 5, 6, 7], [3, 8, 9, 10]]

PRESETS: dict[str, Rig] = {
    "t2m": Rig("t2m", _SMPL[:22], _from_chains(T2M_CHAINS), 20.0),
    "kit": Rig("kit", _KIT, _from_chains(KIT_CHAINS), 12.5),
    "smpl": Rig("smpl", _SMPL, (-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21)),
    "h36m": Rig("h36m", _H36M, (-1, 0, 1, 2, 0, 4, 5, 0, 7, 8, 9, 8, 11, 12, 8, 14, 15), 50.0),
}
ALIASES = {"humanml3d": "t2m", "humanml": "t2m", "kit-ml": "kit", "kitml": "kit", "human36m": "h36m"}


def listing() -> str:
    """The presets and their joint counts, for messages."""
    return ", ".join(f"{name} ({len(rig)} joints)" for name, rig in PRESETS.items())


def check_parents(names: tuple[str, ...], parents: tuple[int, ...], where: str) -> None:
    """``InputError`` unless ``parents`` is a forest in order: one per name, each -1 or earlier."""
    if len(parents) != len(names):
        raise InputError(f"{len(names)} names but {len(parents)} parents", where)
    for j, p in enumerate(parents):
        if not -1 <= p < j:
            raise InputError(f"joint {j} ({names[j]!r}) has parent {p}: a parent must be -1 or an earlier joint",
                             where)


def rig_file(path: str) -> Rig:
    """A rig from ``{"names": [...], "parents": [...], "fps": 30}`` (``fps`` optional)."""
    try:
        with open(path, "rb") as f:
            data = f.read(_MAX_RIG_BYTES + 1)  # /dev/zero, or a stream, never ends
    except OSError as e:
        raise InputError(f"cannot read the skeleton file: {e.strerror}", path) from None
    if len(data) > _MAX_RIG_BYTES:
        raise InputError(f"not a skeleton file: over {_MAX_RIG_BYTES >> 20} MiB", path)
    try:
        doc = json.loads(data.decode("utf-8"))
    except (ValueError, RecursionError) as e:  # not UTF-8 or not JSON, a 5,000-digit number, nested too deep
        raise InputError(f"not a JSON skeleton file ({e})", path) from None
    if not isinstance(doc, dict) or not isinstance(doc.get("parents"), list):
        raise InputError('expected {"names": [...], "parents": [...]}', path)
    parents = doc["parents"]
    if not all(isinstance(p, int) and not isinstance(p, bool) for p in parents):
        raise InputError("parents must be whole numbers (-1 for a root)", path)
    names = doc.get("names", [f"joint{j}" for j in range(len(parents))])
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise InputError("names must be a list of strings", path)
    fps = doc.get("fps")
    if fps is not None and (not isinstance(fps, (int, float)) or isinstance(fps, bool) or not 0 < fps <= 1000):
        raise InputError(f"fps must be a number from 0 to 1000, got {fps!r}", path)
    check_parents(tuple(names), tuple(parents), path)
    return Rig(os.path.basename(path), tuple(names), tuple(parents), None if fps is None else float(fps))


def named(spec: str) -> Rig:
    """The preset called ``spec`` (or one of its aliases), else the rig in the JSON file ``spec``."""
    if not isinstance(spec, str):
        raise OptionError("skeleton", f"must be a preset's name or a rig.json path, got {type(spec).__name__}")
    key = ALIASES.get(spec.lower(), spec.lower())
    if key in PRESETS:
        return PRESETS[key]
    if spec.lower().endswith(".json") or os.path.sep in spec or "/" in spec:
        return rig_file(spec)
    raise OptionError("skeleton", f"unknown skeleton {spec!r}: use one of {listing()}, or a rig.json file "
                                  '({"names": [...], "parents": [...]})')


def choose(joints: int, spec: str | None, where: str) -> tuple[Rig, str]:
    """The rig for arrays of ``joints`` joints, and why it was chosen: ``spec`` (a preset name or
    a rig file) when given, else the one preset with that many joints."""
    if spec is not None:
        rig = named(spec)
        if len(rig) != joints:
            raise InputError(f"has {joints} joints but the skeleton {rig.name!r} has {len(rig)}", where)
        return rig, "given with --skeleton"
    fits = [rig for rig in PRESETS.values() if len(rig) == joints]
    if len(fits) != 1:
        raise InputError(f"no skeleton preset has {joints} joints (presets: {listing()}); pass a rig.json with "
                         '{"names": [...], "parents": [...]} (--skeleton, or skeleton= from Python)', where)
    return fits[0], f"the only preset with {joints} joints"


def bone_offsets(parents: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """A rest pose's offsets (N, 3) from joint positions (F, N, 3): each bone along its
    direction in the first frame, at its median length over all frames (generated motion
    stretches bones from frame to frame)."""
    offsets = np.zeros((positions.shape[1], 3))
    child = np.flatnonzero(parents >= 0)
    if len(child) == 0:
        return offsets
    bones = positions[:, child] - positions[:, parents[child]]
    length = np.median(np.linalg.norm(bones, axis=2), axis=0)
    first = bones[0]
    norm = np.linalg.norm(first, axis=1, keepdims=True)
    direction = np.divide(first, norm, out=np.zeros_like(first), where=norm > 0)
    offsets[child] = direction * length[:, None]
    return offsets
