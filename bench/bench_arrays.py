"""Joint-array speed, printed (``make bench``; never a pass/fail test).

1. The array path against the BVH path on the same motion: a real capture, and its FK positions
   as a joint array on the same tree, rendered end to end at 640x480 (target >= 0.9).
2. A 10-sample grid of 196-frame samples (an MDM results file) at 640x480, end to end against
   encode-only of the same frames (target >= 0.8), and where its CPU goes (``bench_render``'s table).
3. ``bvhrender.plot_3d_motion`` against a faithful matplotlib ``plot_3d_motion`` (the research
   code's: Axes3D, a floor plane, one line per chain, FuncAnimation saved through ffmpeg) on the
   same 196-frame HumanML3D-style motion at the same 300x300 size (target >= 10x).

    python bench/bench_arrays.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from bench_render import CAPTURE, CPU_HEADER, FALLBACK, cpu_per_frame, encode_only, end_to_end, print_cpu_budget

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))


def matplotlib_plot_3d_motion(save_path, kinematic_tree, joints, title, fps=20, figsize=(3, 3), radius=3) -> None:
    """The research code's function as it behaves, written for matplotlib >= 3.5 (whose
    ``ax.lines = []`` fails): axis limits from ``radius``, a grey floor under the root, the
    figure centred on its root, orange chains, saved with FuncAnimation."""
    import matplotlib

    matplotlib.use("Agg")
    import imageio_ffmpeg
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    plt.rcParams["animation.ffmpeg_path"] = imageio_ffmpeg.get_ffmpeg_exe()
    data = np.array(joints, np.float64) * 1.3
    mins, maxs = data.min(axis=(0, 1)), data.max(axis=(0, 1))
    data[:, :, 1] -= mins[1]
    trajectory = data[:, 0, [0, 2]].copy()
    data[..., 0] -= data[:, 0:1, 0]
    data[..., 2] -= data[:, 0:1, 2]
    colors = ["#DD5A37", "#D69E00", "#B75A39", "#FF6D00", "#DDB50E"]
    fig = plt.figure(figsize=figsize)
    ax = fig.add_subplot(111, projection="3d")
    fig.suptitle("\n".join(title[i : i + 20] for i in range(0, len(title), 20)), fontsize=10)

    def update(index):
        for artist in list(ax.lines) + list(ax.collections):
            artist.remove()
        ax.set_xlim3d([-radius / 2, radius / 2])
        ax.set_ylim3d([0, radius])
        ax.set_zlim3d([-radius / 3.0, radius * 2 / 3.0])
        ax.view_init(elev=120, azim=-90)
        ax.grid(False)
        ax.set_axis_off()
        x0, x1 = mins[0] - trajectory[index, 0], maxs[0] - trajectory[index, 0]
        z0, z1 = mins[2] - trajectory[index, 1], maxs[2] - trajectory[index, 1]
        plane = Poly3DCollection([[[x0, 0, z0], [x0, 0, z1], [x1, 0, z1], [x1, 0, z0]]])
        plane.set_facecolor((0.5, 0.5, 0.5, 0.5))
        ax.add_collection3d(plane)
        for i, (chain, color) in enumerate(zip(kinematic_tree, colors)):
            ax.plot3D(data[index, chain, 0], data[index, chain, 1], data[index, chain, 2],
                      linewidth=4.0 if i < 5 else 2.0, color=color)

    FuncAnimation(fig, update, frames=len(data), interval=1000 / fps, repeat=False).save(save_path, fps=fps)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    import bvhrender
    from bvhrender import RenderOptions
    from bvhrender.skeletons import T2M_CHAINS

    from motion_synth import mdm_results, t2m_walk

    tmp = tempfile.mkdtemp(prefix="bvhrender-bench-")
    out = os.path.join(tmp, "out.mp4")
    opts = RenderOptions(width=640, height=480)
    renderer = bvhrender.Renderer(640, 480)
    print(f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}; GL: {renderer.renderer}")

    path = CAPTURE if CAPTURE.is_file() else FALLBACK
    clip = bvhrender.load(path)
    rig = os.path.join(tmp, "rig.json")
    with open(rig, "w") as f:
        json.dump({"names": list(clip.names), "parents": clip.parents.tolist()}, f)
    joints = bvhrender.from_joints(clip.world_positions(), skeleton=rig, fps=clip.fps)
    bvh_fps, array_fps = [], []
    for _ in range(args.repeats):
        bvh_fps.append(end_to_end(clip, opts, renderer, out))
        array_fps.append(end_to_end(joints, opts, renderer, out))
    ratio = statistics.median(a / b for a, b in zip(array_fps, bvh_fps))
    print(f"\n1. {path.name} ({len(clip)} frames) end to end at 640x480: BVH {statistics.median(bvh_fps):.0f} "
          f"frames/s, joint array {statistics.median(array_fps):.0f}; ratio {ratio:.2f} (target >= 0.9)")

    results = os.path.join(tmp, "results.npy")
    np.save(results, mdm_results(samples=5, repetitions=2, frames=196))
    grid = opts.replace(layout="grid")
    images = list(bvhrender.frames(results, grid, renderer=renderer))
    e2e, enc = [], []
    for _ in range(args.repeats):
        enc.append(encode_only(images, 640, 480, 20, out))
        e2e.append(end_to_end(results, grid, renderer, out))
    ratio = statistics.median(a / b for a, b in zip(e2e, enc))
    print(f"2. 10-sample grid of 196-frame samples at 640x480: end to end {statistics.median(e2e):.0f} frames/s, "
          f"encode-only {statistics.median(enc):.0f}; ratio {ratio:.2f} (target >= 0.8)")
    print(f"   {CPU_HEADER}")
    print_cpu_budget("grid", cpu_per_frame(len(images), encode_only, images, 640, 480, 20, out),
                     cpu_per_frame(len(images), end_to_end, results, grid, renderer, out), 0.8)
    renderer.release()

    motion = t2m_walk(196)
    start = time.perf_counter()
    bvhrender.plot_3d_motion(out, T2M_CHAINS, motion, "a person walks forward", dataset="humanml", fps=20)
    ours = len(motion) / (time.perf_counter() - start)
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print("3. matplotlib not installed: skipping its comparison (pip install matplotlib)")
        return
    start = time.perf_counter()
    matplotlib_plot_3d_motion(os.path.join(tmp, "mpl.mp4"), T2M_CHAINS, motion, "a person walks forward")
    theirs = len(motion) / (time.perf_counter() - start)
    print(f"3. plot_3d_motion, 196 frames at 300x300: bvhrender {ours:.0f} frames/s (process already warm), "
          f"matplotlib {theirs:.0f}; {ours / theirs:.1f}x (target >= 10x)")


if __name__ == "__main__":
    main()
