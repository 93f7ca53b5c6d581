"""Foot contacts and foot skating, as numbers: which points are the feet, when each foot touches
the floor, when it is planted (touching and still) and when it slides (skating).

The measures follow the motion-generation literature: a foot is *in contact* while its height
above the floor is under a threshold (5 cm where the file's units are known, else a fraction of
the figure's height); *skating* is its horizontal speed while in contact, reported as a mean
speed and as the share of contact frames sliding faster than a threshold.

A foot is the points of one leg's foot (ankle, foot, toe and heel joints by name; else the
lowest end effector of each leg and its parent), all coloured when drawn; its top point (the
ankle) is the one measured. It is measured against its own resting height, the lowest it comes
around that frame (an ankle sits some centimetres above the sole, and a capture's feet drift
over a take): toes, which skim the floor mid-swing, would count the swing as contact. The first
and last frames of a contact that still move faster than the skating speed (at most
``LANDING_S`` each) are the foot landing and leaving, not sliding. Everything is vectorised over
frames; ``of_clip`` reads a clip in chunks so memory stays bounded however long it is.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import figure
from .info import guess_units

# Metres per file unit, for the unit guesses a contact threshold in centimetres can trust.
_METRES = {"metres": 1.0, "centimetres": 0.01, "millimetres": 0.001, "inches": 0.0254}

CONTACT_M = 0.05  # in contact under this height above the floor (the literature's 5 cm)
SKATE_M_S = 0.5  # sliding faster than this while in contact is skating (2.5 cm/frame at 20 fps)
SPEED_SPAN_S = 0.05  # speeds are measured over this, the frame time that threshold is stated at
CONTACT_H = 0.03  # the same two thresholds where the units are unknown, in figure heights
SKATE_H_S = 0.3
_FOOT_WORDS = ("foot", "toe", "ankle", "heel")
_REST_PERCENTILE = 2.0  # a point's resting height: this low percentile of its heights (noise-proof)
_REST_WINDOW_S = 0.75  # ...or, where higher, its lowest within this long either side (feet drift;
# a walk's step is ~1 s, so every stance falls in the window)
_REST_REACH = 2.0  # ...but at most this many contact heights above the percentile
LANDING_S = 0.15  # at most this long at each end of a contact, a still-fast foot is landing or leaving
_SAMPLE = 4096  # frames looked at for the floor and the resting heights (evenly spread)


@dataclass(frozen=True)
class Foot:
    """One foot: its name (the foot's top joint, ``LeftFoot``), its side and its points."""

    name: str
    side: int  # figure.LEFT or figure.RIGHT
    points: tuple[int, ...]


@dataclass(frozen=True)
class Thresholds:
    """The contact height and the skating speed, in file units (and units per second), with
    the unit they were set in (``metres`` and kin, or None: a fraction of the figure height)."""

    contact: float
    skate: float
    units: str | None


def thresholds(figure_height: float, contact: float | None = None, skate: float | None = None) -> Thresholds:
    """The defaults for a figure ``figure_height`` file units tall (5 cm and 0.5 m/s in known
    units, else fractions of the height); ``contact`` and ``skate`` override them (file units)."""
    units = guess_units(figure_height)
    metres = _METRES.get(units)
    if metres is None:
        base = Thresholds(CONTACT_H * figure_height, SKATE_H_S * figure_height, None)
    else:
        base = Thresholds(CONTACT_M / metres, SKATE_M_S / metres, units)
    return Thresholds(base.contact if contact is None else contact, base.skate if skate is None else skate,
                      base.units)


def find_feet(names, parents, positions: np.ndarray | None = None, up: np.ndarray | None = None) -> tuple[Foot, ...]:
    """The feet of a skeleton: its left and right foot points by name, else (with a sample of
    ``positions`` (F, N, 3) and the ``up`` vector) the lowest end effector of each side and its
    parent. Empty when neither finds a pair."""
    parents = np.asarray(parents)
    side = figure.sides(list(names), parents)
    words = np.array([any(w in n.rsplit(":", 1)[-1].lower() for w in _FOOT_WORDS) for n in names], bool)
    feet = []
    for s in (figure.LEFT, figure.RIGHT):
        pts = np.flatnonzero(words & (side == s))
        if not len(pts) and positions is not None and up is not None:
            pts = _lowest_leaf(parents, side == s, positions, up)
        if len(pts):
            feet.append(Foot(names[pts[0]], s, tuple(int(p) for p in pts)))
    return tuple(feet) if len(feet) == 2 else ()


def _lowest_leaf(parents: np.ndarray, on_side: np.ndarray, positions: np.ndarray, up: np.ndarray) -> np.ndarray:
    """The lowest leaf point (median height) among ``on_side`` and its parent."""
    leaves = np.setdiff1d(np.flatnonzero(on_side), parents[parents >= 0])
    if not len(leaves):
        return leaves
    lowest = int(leaves[np.argmin(np.median(positions[:, leaves] @ up, axis=0))])
    return np.array([parents[lowest], lowest] if parents[lowest] >= 0 else [lowest])


@dataclass(frozen=True)
class Contacts:
    """Per-frame states of each foot: ``contact``, ``planted`` (in contact and no faster than
    the skating speed) and ``skating`` (in contact and faster), all (F, K) bool; ``speed`` (F, K),
    the horizontal speed of the foot's top point in file units per second, and ``height`` (F, K),
    its height over its resting height."""

    feet: tuple[Foot, ...]
    fps: float
    figure_height: float
    limits: Thresholds
    height: np.ndarray = field(repr=False)
    speed: np.ndarray = field(repr=False)
    contact: np.ndarray = field(repr=False)

    @property
    def planted(self) -> np.ndarray:
        return self.contact & (self.speed <= self.limits.skate)

    @property
    def skating(self) -> np.ndarray:
        return self.contact & (self.speed > self.limits.skate)

    def intervals(self, k: int, states: np.ndarray | None = None) -> np.ndarray:
        """(M, 2) half-open frame ranges where foot ``k``'s state (default: contact) holds."""
        return intervals((self.contact if states is None else states)[:, k])

    def summary(self) -> dict:
        """The skate measures per foot and over both, JSON-ready (see the module)."""
        per_foot = [{"foot": f.name, **self._measure(self.contact[:, k], self.speed[:, k]),
                     "contacts": self.intervals(k).tolist()} for k, f in enumerate(self.feet)]
        return {"contact_height": self.limits.contact, "skate_speed_threshold": self.limits.skate,
                "threshold_units": self.limits.units or "file units (from the figure height)",
                **self._measure(self.contact.reshape(-1), self.speed.reshape(-1)), "feet": per_foot}

    def _measure(self, contact: np.ndarray, speed: np.ndarray) -> dict:
        n = int(contact.sum())
        mean = float(speed[contact].mean()) if n else 0.0
        return {"contact_frames": n, "skate_speed": mean, "skate_speed_heights": mean / self.figure_height,
                "skating_share": float((speed[contact] > self.limits.skate).mean()) if n else 0.0}


def intervals(mask: np.ndarray) -> np.ndarray:
    """(M, 2) half-open ranges [start, end) where the 1-D bool ``mask`` is True."""
    edges = np.diff(np.concatenate([[0], np.asarray(mask, np.int8), [0]]))
    return np.stack([np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)], axis=1)


def detect(tops: np.ndarray, feet: tuple[Foot, ...], up: np.ndarray, fps: float, figure_height: float,
           limits: Thresholds | None = None) -> Contacts:
    """Contacts from the positions (F, K, 3) of each foot's top point (``Foot.points[0]``)."""
    limits = limits or thresholds(figure_height)
    up = np.asarray(up, float)
    height = tops @ up  # (F, K)
    clearance = height - _resting(height, fps, _REST_REACH * limits.contact)
    speed = _speed(tops - height[:, :, None] * up, fps)
    near = clearance < limits.contact
    landing = max(1, round(LANDING_S * fps))
    fast = speed > limits.skate
    contact = near & ~_moving_ends(near, fast, landing) & ~_moving_ends(near[::-1], fast[::-1], landing)[::-1]
    return Contacts(feet, fps, figure_height, limits, clearance, speed, contact)


def _resting(height: np.ndarray, fps: float, reach: float) -> np.ndarray:
    """(F, K) each frame's resting height of each foot: the lowest it comes within
    ``_REST_WINDOW_S`` either side (a capture's feet drift over a take: its later steps must not
    float above the first ones' rest), held between the whole clip's resting height (a low
    percentile, as a glitch frame must not sink the rest) and ``reach`` above it (a foot held up
    that long is not resting)."""
    pick = np.unique(np.linspace(0, len(height) - 1, min(len(height), _SAMPLE)).astype(int))
    base = np.percentile(height[pick], _REST_PERCENTILE, axis=0)
    block = max(1, round(fps / 4))  # lows taken per quarter second, then over the window
    blocks = -(-len(height) // block)
    lows = np.pad(height, ((0, blocks * block - len(height)), (0, 0)), mode="edge").reshape(blocks, block, -1).min(1)
    w = max(1, round(_REST_WINDOW_S * fps / block))
    padded = np.pad(lows, ((w, w), (0, 0)), mode="edge")
    around = np.lib.stride_tricks.sliding_window_view(padded, 2 * w + 1, axis=0).min(axis=-1)
    at = np.clip((np.arange(len(height)) + 0.5) / block - 0.5, 0, blocks - 1)  # in blocks, from their middles
    lo = np.floor(at).astype(int)
    share = (at - lo)[:, None]
    local = (1 - share) * around[lo] + share * around[np.minimum(lo + 1, blocks - 1)]
    return np.clip(local, base, base + reach)


def _moving_ends(near: np.ndarray, fast: np.ndarray, most: int) -> np.ndarray:
    """(F, K) the frames that open a run of ``near`` frames while still ``fast``, up to ``most``
    of them per run: a foot landing, whose speed is its swing, not a slide."""
    f = np.arange(len(near))[:, None]
    begins = near & ~np.concatenate([np.zeros_like(near[:1]), near[:-1]])
    run_start = np.maximum.accumulate(np.where(begins, f, 0), axis=0)
    slow = np.cumsum(near & ~fast, axis=0)
    slow_before = np.where(run_start > 0, np.take_along_axis(slow, np.maximum(run_start - 1, 0), axis=0), 0)
    return near & (slow == slow_before) & (f - run_start < most)


def _speed(flat: np.ndarray, fps: float) -> np.ndarray:
    """Speed (F, K) of points (F, K, 3) over ``SPEED_SPAN_S`` centred on each frame (shorter at
    the ends), the span the skating threshold is stated at: between neighbouring frames of a
    120 fps capture, millimetres of marker jitter on a planted foot read as a slide."""
    if len(flat) < 2:
        return np.zeros(flat.shape[:2])
    k = max(1, round(SPEED_SPAN_S * fps / 2))
    f = np.arange(len(flat))
    ahead, behind = np.minimum(f + k, len(flat) - 1), np.maximum(f - k, 0)
    return np.linalg.norm(flat[ahead] - flat[behind], axis=2) * (fps / (ahead - behind))[:, None]


_CHUNK = 2048


def of_positions(positions: np.ndarray, names, parents, up: np.ndarray, fps: float, figure_height: float,
                 limits: Thresholds | None = None) -> Contacts:
    """Contacts of a whole motion given as world positions (F, N, 3)."""
    feet = find_feet(names, parents, positions[:: max(1, len(positions) // 256)], up)
    return detect(positions[:, [f.points[0] for f in feet]], feet, up, fps, figure_height, limits)


def of_clip(clip, limits: Thresholds | None = None) -> Contacts:
    """Contacts of a clip (anything with names, parents, ``world_positions``, ``up_vector``,
    ``figure_height`` and ``fps``), read in chunks of frames."""
    up = clip.up_vector()
    n = len(clip)
    sample = clip.world_positions(np.unique(np.linspace(0, n - 1, min(n, 64)).astype(int)))
    feet = find_feet(clip.names, clip.parents, sample, up)
    tops = [f.points[0] for f in feet]
    points = (np.concatenate([clip.world_positions(slice(s, s + _CHUNK))[:, tops] for s in range(0, n, _CHUNK)])
              if n else np.zeros((0, len(tops), 3)))
    return detect(points, feet, up, clip.fps, clip.figure_height(), limits)
