"""Encode-only speed: pre-rendered frames through the MP4 sink, rgb24 against yuv420p input.

Prints frames/s and ffmpeg's CPU time a frame for each size and input format, runs interleaved
and repeated because the machine is noisy. Asserts nothing. Usage:
    python bench/bench_encode.py [--frames 300] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import tempfile
import time

import numpy as np

from bvhrender.encode import open_sink
from bvhrender.yuv import from_rgb as rgb_to_yuv420p

SIZES = ((640, 480), (1280, 720))


def synthetic_frames(width: int, height: int, count: int) -> list[np.ndarray]:
    """A drifting gradient with a moving disc and bar: motion and edges for x264 to work on."""
    y, x = np.mgrid[0:height, 0:width].astype(np.float32)
    frames = []
    for i in range(count):
        t = i / count
        r = 0.5 + 0.5 * np.sin(x / width * 6.0 + t * 12.0)
        g = 0.5 + 0.5 * np.cos(y / height * 4.0 - t * 9.0)
        frame = np.stack([r * 160, g * 160, (r + g) * 60 + 40], axis=-1)
        cx, cy = width * (0.2 + 0.6 * t), height * (0.5 + 0.3 * np.sin(t * 20.0))
        frame[(x - cx) ** 2 + (y - cy) ** 2 < (height / 8) ** 2] = (230, 220, 200)
        bar = int(width * (1 - t)) % width
        frame[:, bar : bar + width // 40] = (40, 40, 60)
        frames.append(frame.astype(np.uint8))
    return frames


def encode(frames, width: int, height: int, fmt: str, folder: str) -> tuple[float, float]:
    """Seconds of wall time and seconds of ffmpeg CPU to encode ``frames`` to an MP4."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    with open_sink(os.path.join(folder, f"bench-{fmt}.mp4"), width, height, 30, input_format=fmt) as sink:
        for frame in frames:
            sink.write(frame)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(f"encode-only, libx264 veryfast crf 23, {args.frames} synthetic frames, "
          f"{args.repeats} interleaved runs, median (best) frames/s; ffmpeg CPU ms/frame")
    with tempfile.TemporaryDirectory() as folder:
        for width, height in SIZES:
            rgb = synthetic_frames(width, height, args.frames)
            inputs = {"rgb24": rgb, "yuv420p": [rgb_to_yuv420p(f) for f in rgb]}
            runs: dict[str, list[tuple[float, float]]] = {fmt: [] for fmt in inputs}
            for _ in range(args.repeats):
                for fmt, frames in inputs.items():
                    runs[fmt].append(encode(frames, width, height, fmt, folder))
            for fmt, results in runs.items():
                fps = [args.frames / wall for wall, _ in results]
                cpu = statistics.median(c for _, c in results) / args.frames * 1000
                print(f"  {width}x{height} {fmt:8s} {statistics.median(fps):7.1f} ({max(fps):7.1f}) frames/s"
                      f"   {cpu:5.2f} ms CPU/frame")
            del rgb, inputs


if __name__ == "__main__":
    main()
