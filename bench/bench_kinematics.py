"""Parse + forward kinematics timings: the longest real captures and a 100,000-frame synthetic clip.

Prints figures; asserts nothing. Run with `make bench`.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

import bvhrender
from bvhrender.clip import Clip
from bvhrender.skeleton import Skeleton

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "bvh"


def best_of(fn, repeat: int = 5) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def synthetic_clip(num_frames: int, num_joints: int, seed: int = 0) -> Clip:
    """A random tree of ``num_joints`` joints (root 6 channels, others 3, ZXY) with smooth motion."""
    rng = np.random.default_rng(seed)
    parents = np.array([-1] + [int(rng.integers(0, j)) for j in range(1, num_joints)])
    channels = [("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")] + [
        ("Zrotation", "Xrotation", "Yrotation")
    ] * (num_joints - 1)
    index = np.cumsum([0] + [len(c) for c in channels[:-1]])
    skeleton = Skeleton(
        names=tuple(f"j{i}" for i in range(num_joints)),
        parents=parents,
        offsets=rng.normal(0, 10, (num_joints, 3)),
        is_end_site=np.zeros(num_joints, bool),
        channels=tuple(channels),
        channel_index=index,
    )
    t = np.arange(num_frames)[:, None] / 120.0
    phase = rng.uniform(0, 2 * np.pi, skeleton.num_channels)
    frames = 30 * np.sin(2 * np.pi * 0.5 * t + phase)
    return Clip(skeleton, frames, 1 / 120)


def main() -> None:
    print("== parse + FK of the longest real captures (all frames, world positions), best of 5 ==")
    if SHARED.is_dir():
        clips = {path: bvhrender.load(path) for path in SHARED.glob("*.bvh")}
        longest = sorted(clips, key=lambda p: (len(clips[p]), p.stat().st_size), reverse=True)[:3]
        for path in longest:
            clip = clips[path]
            parse = best_of(lambda path=path: bvhrender.load(path))
            fk = best_of(clip.world_positions)
            print(f"{path.name:45s} {clip.num_frames:5d} frames x {len(clip.names):3d} points: "
                  f"parse {parse * 1e3:7.1f} ms, FK {fk * 1e3:7.1f} ms")
    else:
        print(f"(no corpus at {SHARED})")
    clip = synthetic_clip(100_000, 60)
    fk = best_of(clip.world_positions, repeat=3)
    print(f"synthetic 100,000 frames x 60 joints: FK {fk:.2f} s ({fk * 1e3 / 100:.1f} ms per 1,000 frames)")
    resample = best_of(lambda: clip[:10_000].resample(60.0), repeat=3)
    print(f"resample 10,000 frames 120 -> 60 fps (slerp): {resample * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
