"""What shape of body a skeleton gets: tapered, optionally flattened capsules ("primitives"), each
owned by the joint whose transform moves it, chosen once from the bind pose and the joint names.

A bone from joint ``j`` to its child ``c`` moves with ``j`` (``c``'s OFFSET turns with ``j``'s
rotation), so the capsule ``j -> c`` belongs to ``j``. Its radii come from ``j``'s *role*, read
from the names the way exporters spell them (``LeftUpLeg``, ``thigh.L``, ``rShldr``, ``UpArm_L``,
``LeftHip``); a name that says nothing takes its parent's role. Subtrees far smaller than the
figure (fingers, toes, faces, End Sites, muscle helpers) get no capsules of their own: a hand or
foot reaches over them as one mitten, a head becomes one ellipsoid, and everything else ignores
them. Rigs whose names show no human get the same round tube on every bone, sized to the figure.
Radii are fractions of ``height`` (the bind pose's largest extent), so units never matter.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ..figure import CENTRE, LEFT, RIGHT

FOLD = 0.07  # a subtree smaller than this (x height) is folded into its parent
BLEND = 0.02  # smooth-union radius (x height) where capsules meet at a right angle: how soft the joint

# role: (radius at the joint, radius at the far end, thickness front to back as a share of width)
ROLES = {
    "pelvis": (0.064, 0.052, 0.72),
    "spine": (0.068, 0.074, 0.68),
    "chest": (0.078, 0.072, 0.66),
    "neck": (0.030, 0.027, 1.0),
    "head": (0.054, 0.054, 1.0),
    "clavicle": (0.040, 0.036, 1.0),
    "upperarm": (0.032, 0.026, 1.0),
    "forearm": (0.027, 0.021, 1.0),
    "hand": (0.022, 0.021, 0.55),
    "thigh": (0.052, 0.036, 1.0),
    "shin": (0.036, 0.023, 1.0),
    "foot": (0.024, 0.021, 1.0),
}
UNIFORM = 0.035  # tube radius (x height) for rigs without usable names
_BRANCH = 0.5  # a nameless bone branching off a named chain: this much of its parent's radii
_LUMPS = ("hand", "foot", "head")  # roles that reach over their folded subtrees
_MEETS = ("pelvis", "clavicle", "upperarm", "forearm", "thigh", "shin", "neck")  # end as the next part starts
_DEFAULT_REACH = {"hand": 0.09, "foot": 0.12, "head": 0.13}  # (x height) for a bare joint

# (role, pattern) tried in order on a name without its namespace and side words.
_PATTERNS = [
    ("finger", r"thumb|index|middle|\bmid\d|ring|pinky|finger|carpal|palm|f_"),
    ("toe", r"toe"),
    ("face", r"eye|jaw|tongue|lip|brow|cheek|nose|ear\b|oris|levator|orbicularis|special|temple|mouth"),
    ("head", r"head|skull"),
    ("neck", r"neck"),
    ("clavicle", r"clavicle|collar"),
    ("shoulder", r"shoulder"),
    ("forearm", r"forearm|lowerarm|lo_?arm|elbow|ulna|radius"),
    ("upperarm", r"upperarm|upper_arm|up_?arm|shldr|humerus|\barm"),
    ("hand", r"hand|wrist"),
    ("foot", r"foot|ankle|sole"),
    ("shin", r"shin|knee|calf|lowerleg|lowleg|lower_leg|lo_?leg|tibia|\bleg"),
    ("thigh", r"upleg|upperleg|upper_leg|up_?leg|thigh|femur"),
    ("pelvis", r"pelvis|hipjoint|hip_joint|buttock|hips\b|\bhip\b|root"),
    ("chest", r"chest|thorax|ribs|upperback|upper_back"),
    ("spine", r"spine|abdomen|back|waist|torso|belly"),
]
_CAMEL_SIDE = re.compile(r"^[lrLR](?=[A-Z])")  # lShldr, RHipJoint (not Root, LowerBack)


def role_of(name: str, side: int) -> str | None:
    """The body part a joint name points to, or None. A hip with a side is the thigh's joint."""
    base = _CAMEL_SIDE.sub("", name.rsplit(":", 1)[-1]).lower().replace("left", " ").replace("right", " ")
    word = " ".join(t for t in re.split(r"[\s_.\-|]+", base) if t not in ("l", "r", ""))
    for role, pattern in _PATTERNS:
        if re.search(pattern, word):
            if role == "pelvis" and side != CENTRE and re.search(r"\bhip\b", word):
                return "thigh"
            return role
    return None


@dataclass(frozen=True)
class Primitives:
    """P tapered capsules ``a -> b`` with radii ``r0 -> r1``; each squashed along ``flat``
    (a unit axis times 1/thickness - 1, or zero), owned by joint ``owner`` and reaching towards
    point ``toward`` (the child, the tip of a folded subtree, or the owner itself), and merged
    into the ones before it over ``blend`` (the smooth union's radius: wide where it meets the
    bone before it at an angle, and small where it carries straight on, which a wide blend
    would swell into a knob)."""

    a: np.ndarray  # (P, 3)
    b: np.ndarray  # (P, 3)
    r0: np.ndarray  # (P,)
    r1: np.ndarray  # (P,)
    flat: np.ndarray  # (P, 3)
    owner: np.ndarray  # (P,) int64
    toward: np.ndarray  # (P,) int64
    blend: np.ndarray  # (P,)

    def __len__(self) -> int:
        return len(self.a)


def _children(parents: np.ndarray) -> list[list[int]]:
    kids: list[list[int]] = [[] for _ in parents]
    for i, p in enumerate(parents):
        if p >= 0:
            kids[p].append(i)
    return kids


def _subtree_points(kids: list[list[int]], n: int) -> list[list[int]]:
    """Every point's subtree (itself included), from the leaves up (parents precede children)."""
    sub = [[i] for i in range(n)]
    for i in range(n - 1, -1, -1):
        for c in kids[i]:
            sub[i].extend(sub[c])
    return sub


def roles(names, parents: np.ndarray, side: np.ndarray, is_end_site: np.ndarray) -> list[str | None]:
    """Each joint's role: its name's, else its parent's; ``shoulder`` is a clavicle unless its
    child is already the forearm (BioVision's LeftShoulder is the upper arm); in a rig with no
    head, the neck's last joint is it (video2bvh's Neck1); a root whose one child is the pelvis
    is a helper on the floor beneath it (Bandai Namco's joint_Root), with no part of its own."""
    out: list[str | None] = []
    kids = _children(parents)
    own = [role_of(n, int(s)) for n, s in zip(names, side)]
    for i, r in enumerate(own):
        if r == "shoulder":
            r = "upperarm" if any(own[c] == "forearm" for c in kids[i]) else "clavicle"
        if r is None:
            r = out[parents[i]] if parents[i] >= 0 else "pelvis"
        out.append(r)
    if "head" not in out:
        for i, r in enumerate(out):
            if r == "neck" and all(is_end_site[c] for c in kids[i]):
                out[i] = "head"
    for i in np.flatnonzero(np.asarray(parents) < 0):
        if len(kids[i]) == 1 and out[kids[i][0]] == "pelvis":
            out[i] = "helper"
    return out


def is_human(role_list: list[str | None]) -> bool:
    """Whether the names found at least a head, an arm and a leg."""
    found = set(role_list)
    return "head" in found and bool(found & {"upperarm", "forearm"}) and bool(found & {"thigh", "shin"})


def front_axis(bind: np.ndarray, side: np.ndarray, up: np.ndarray) -> np.ndarray | None:
    """The direction the figure faces in the bind pose (from its right to its left, crossed with
    up), or None when the rig has no sides."""
    if not (side == LEFT).any() or not (side == RIGHT).any():
        return None
    across = bind[side == LEFT].mean(axis=0) - bind[side == RIGHT].mean(axis=0)
    across = across - (across @ up) * up
    norm = np.linalg.norm(across)
    return None if norm < 1e-9 else np.cross(across / norm, up)


def primitives(names, parents: np.ndarray, bind: np.ndarray, side: np.ndarray, up: np.ndarray,
               is_end_site: np.ndarray | None = None) -> Primitives:
    """The capsules of a body for a skeleton in bind pose ``bind`` (N, 3) (see the module)."""
    parents = np.asarray(parents)
    n = len(parents)
    height = float(np.ptp(bind, axis=0).max()) or 1.0
    kids = _children(parents)
    sub = _subtree_points(kids, n)
    extent = np.array([np.ptp(bind[s], axis=0).max() for s in sub])
    role_list = roles(names, parents, side, np.zeros(n, bool) if is_end_site is None else is_end_site)
    folded = np.zeros(n, bool)
    for i in range(n):  # parents first: a folded joint's whole subtree is folded
        p = parents[i]
        # a named hand, foot or head stays, however small, unless it hangs off another one
        kept = role_list[i] in _LUMPS and p >= 0 and role_list[p] not in _LUMPS
        folded[i] = p >= 0 and (folded[p] or (extent[i] < FOLD * height and not kept))
    human = is_human([r for r, f in zip(role_list, folded) if not f])
    front = front_axis(bind, side, up) if human else None
    lengths = [np.linalg.norm(bind[c] - bind[i]) for i in range(n) for c in kids[i]]
    uniform = min(UNIFORM * height, 0.3 * float(np.median(lengths))) if lengths else UNIFORM * height
    rows: list[tuple] = []

    def add(j, toward, a, b, r0, r1, thickness=1.0):
        flat = np.zeros(3) if front is None or thickness >= 1 else front * (1 / thickness - 1)
        rows.append((a, b, r0, r1, flat, j, toward))

    taper = _tapers(parents, bind, role_list if human else [None] * n, folded)
    named = [role_of(name, int(si)) is not None for name, si in zip(names, side)]
    for j in np.flatnonzero(~folded):
        role = role_list[j] if human else None
        if role == "helper":
            continue
        r0, r1, thick = ROLES.get(role, (0, 0, 1.0))
        r0, r1 = (r0 * height, r1 * height) if role in ROLES else (uniform, uniform)
        p = bind[j]
        if role == "head":
            _head(add, j, p, bind, parents, sub[j], height, up)
            continue
        far_ends = [c for c in kids[j] if not folded[c]]
        lump_ends = [c for c in kids[j] if folded[c]] if role in _LUMPS or not human else []
        for c in far_ends:
            t0, t1 = taper[c]
            start, end = r0 + t0 * (r1 - r0), r0 + t1 * (r1 - r0)
            if t1 >= 1 and role in _MEETS and role_list[c] in ROLES and role_list[c] != "head":
                end = min(end, ROLES[role_list[c]][0] * height)  # into the next part without a bulge
            if human and not named[c] and any(named[k] for k in far_ends if k != c):
                start, end = start * _BRANCH, end * _BRANCH  # a nameless side branch (breasts, helpers)
            add(j, c, p, bind[c], start, end, thick)
        for c in lump_ends:
            pts = bind[sub[c]]
            tip = sub[c][int(np.argmax(np.linalg.norm(pts - p, axis=1)))]
            if np.linalg.norm(bind[tip] - p) > 1e-4 * height:
                add(j, tip, p, p + 0.9 * (bind[tip] - p), r0, r1, thick)
        if not kids[j] and role in _LUMPS and parents[j] >= 0:  # a bare hand or foot
            d = _unit(p - bind[parents[j]] if role == "hand" or front is None else front)
            add(j, j, p, p + _DEFAULT_REACH[role] * height * d, r0, r1, thick)
    rows = [r for r in rows if np.linalg.norm(r[1] - r[0]) > 1e-4 * height]
    if not rows:  # a rig of nothing but tiny bones still gets a ball at its root
        root = int(np.flatnonzero(parents < 0)[0])
        rows = [(bind[root], bind[root], 0.1 * height, 0.1 * height, np.zeros(3), root, root)]
    a, b, r0, r1, flat, owner, toward = (np.array(x) for x in zip(*rows))
    # the bone into each capsule's joint, against the capsule's own direction
    into = np.array([_unit(bind[j] - bind[parents[j]]) if parents[j] >= 0 else np.zeros(3) for j in owner])
    bend = 1 - np.einsum("pk,pk->p", into, np.array([_unit(d) for d in b - a]))
    blend = BLEND * height * np.clip(2 * bend, 0.1, 1.0)
    return Primitives(a.astype(float), b.astype(float), r0.astype(float), r1.astype(float), flat.astype(float),
                      owner.astype(np.int64), toward.astype(np.int64), blend)


def _tapers(parents: np.ndarray, bind: np.ndarray, role_list, folded: np.ndarray) -> np.ndarray:
    """(N, 2): where the bone into each joint starts and ends along its run of bones of one role
    (0 to 1), so a thigh of two bones (MakeHuman's upperleg01, upperleg02) tapers once, not twice."""
    n = len(parents)
    length = np.array([np.linalg.norm(bind[i] - bind[parents[i]]) if parents[i] >= 0 else 0.0 for i in range(n)])
    start = np.zeros(n)  # the run's length up to the bone into i
    grows = np.zeros(n, bool)  # the bone into i continues its parent's run
    for i in range(n):
        p = parents[i]
        if p >= 0 and parents[p] >= 0 and role_list[p] == role_list[parents[p]] and not folded[i]:
            grows[i] = True
            start[i] = start[p] + length[p]
    total = start + length
    for i in range(n - 1, -1, -1):  # the run's whole length, carried back up
        if grows[i] and not folded[i]:
            total[parents[i]] = max(total[parents[i]], total[i])
    for i in range(n):
        if grows[i]:
            total[i] = max(total[i], total[parents[i]])
    span = np.maximum(total, 1e-12)
    return np.stack([start / span, (start + length) / span], axis=1)


def _unit(v: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(v)
    return v / norm if norm > 1e-12 else np.array([0.0, 1.0, 0.0])


def _head(add, j, p, bind, parents, subtree, height, up) -> None:
    """An egg from the head joint up along the neck (or the up axis) to the top of the head (the
    farthest of its folded points along that line, within a typical head's proportions)."""
    d = _unit(p - bind[parents[j]]) if parents[j] >= 0 else up
    along = (bind[subtree] - p) @ d
    reach = float(np.clip(along.max(), 0.6 * _DEFAULT_REACH["head"] * height, 1.3 * _DEFAULT_REACH["head"] * height))
    r = min(ROLES["head"][0] * height, 0.42 * reach)
    half = max(0.5 * reach - r, 0.0) + 0.1 * r  # a little taller than wide
    centre = p + d * 0.55 * reach
    add(j, subtree[int(np.argmax(along))], centre - d * half, centre + d * half, 0.96 * r, r, 1.0)
