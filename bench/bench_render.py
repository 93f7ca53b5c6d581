"""Rendering speed and memory, printed (``make bench``; never a pass/fail test).

For a real 1,000+-frame capture at 640x480 and 1280x720, interleaved and repeated because the
machine is noisy, for the still camera (``fit``) and the moving one (``follow``) side by side:
frames/s of render-only (draw + GPU yuv readback, no encoder), encode-only (the same frames
pre-rendered, rgb24 through the same x264 settings), end to end, and the ratio end-to-end /
encode-only; end to end with the overlays ``--trail root --trail feet --contacts`` and the
skinned ``--style body`` (render-only, end to end, and its ratio to the still camera's
encode-only and, at 640x480, to its own frames'); at 640x480, a follow camera over a floor
without grid lines (``--no-grid``), two captures ``--layout side`` and ``overlay``, each against
their own encode-only, and the whole command from process start on a
3,000-frame capture; where a frame's CPU goes, in this process and in ffmpeg, against what each
target leaves. Then a faithful minimal matplotlib 3-D animation (skipped when matplotlib
is missing), the time of a 10-frame clip from process start, and peak memory for a
100,000-frame 60-joint synthetic clip.

    python bench/bench_render.py [--repeats 3] [--memory-frames 100000] [--quick]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CAPTURE = ROOT.parent / "shared" / "bvh" / "pymo_emotional_walk_120fps_xyz.bvh"
FALLBACK = ROOT / "fixtures" / "bvhtoolbox_walk01_sci_e007.bvh"
SIZES = ((640, 480), (1280, 720))
OVERLAYS = dict(trail=("root", "feet"), contacts=True)  # the overlay benchmark
LAYOUTS = ("side", "overlay")  # two captures in one video (the capture and the fixture walk)
LONG_FRAMES = 3000  # the command from process start is timed on a capture this long


def render_only(clip, opts, renderer) -> float:
    """Frames/s of drawing and the GPU yuv readback alone: the public Scene, no encoder."""
    import bvhrender

    scene = bvhrender.prepare(clip, opts)
    start = time.perf_counter()
    for frame in scene.frames():
        renderer.draw(frame)
        renderer.yuv420p()
    return scene.length / (time.perf_counter() - start)


def encode_only(images, width, height, fps, out) -> float:
    from bvhrender.encode import open_sink

    start = time.perf_counter()
    with open_sink(out, width, height, fps, input_format="rgb24") as sink:
        for im in images:
            sink.write(im)
    return len(images) / (time.perf_counter() - start)


def end_to_end(clip, opts, renderer, out) -> float:
    import bvhrender

    stats = bvhrender.render(clip, out, opts, renderer=renderer)
    return stats.frames / stats.seconds


def cpu_per_frame(frames: int, run, *args) -> tuple[float, float, float]:
    """Milliseconds a frame of this process's CPU (its threads, llvmpipe's included), of its
    children's (the ffmpeg it waited for) and of wall time, over one ``run(*args)`` of ``frames``."""
    def now():
        own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
        return own.ru_utime + own.ru_stime, kids.ru_utime + kids.ru_stime, time.perf_counter()

    before = now()
    run(*args)
    return tuple(1000 * (b - a) / frames for a, b in zip(before, now()))


def print_cpu_budget(name: str, encode: tuple[float, float, float], e2e: tuple[float, float, float],
                     target: float) -> None:
    """One row of where a frame's CPU goes, encode-only against end to end, and what the target
    leaves: at ``target`` times encode-only's frames/s a frame takes encode-only's wall time /
    ``target``; with every CPU busy, that many CPU-milliseconds times the CPUs, of which what
    ffmpeg takes end to end leaves the ``room`` for all this process does."""
    cpus = os.cpu_count() or 1
    left = encode[2] / target * cpus - e2e[1]
    print(f"    {name:10s} {encode[1]:6.2f} {encode[1] / encode[2]:6.2f} | {e2e[0]:6.2f} {e2e[1]:6.2f} {e2e[2]:6.2f}"
          f" | {left:6.2f}   (target {target})")


CPU_HEADER = """CPU a frame in ms, one run each:
      encode-only: ffmpeg's CPU, and the CPUs it keeps busy;
      end to end: this process's CPU (drawing, readback, piping), ffmpeg's, and the wall time;
      room: what this process may use at the target (the target's wall time x the CPUs, less ffmpeg's)
               ffmpeg   CPUs |   ours ffmpeg   wall |   room"""


def long_capture(path: Path, frames: int, out: Path) -> Path:
    """``path``'s motion repeated to ``frames`` frames, as a BVH file (the CLI reads files)."""
    head, motion = path.read_text().split("MOTION", 1)
    lines = motion.strip().splitlines()
    rate, values = lines[1], lines[2:]
    values = (values * (-(-frames // len(values))))[:frames]
    out.write_text(f"{head}MOTION\nFrames: {frames}\n{rate}\n" + "\n".join(values) + "\n")
    return out


def command_fps(path: Path, width: int, height: int, out: str, frames: int) -> float:
    """Frames/s of ``bvhrender CLIP -o out.mp4``, process start and exit included."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "bvhrender", os.fspath(path), "-o", out, "--size", f"{width}x{height}",
                    "--camera", "fit"], check=True, capture_output=True)
    return frames / (time.perf_counter() - start)


def _chains(parents: np.ndarray) -> list[list[int]]:
    """Kinematic chains as research plotting code draws them: a new line at every branch."""
    children: dict[int, list[int]] = {}
    for i, p in enumerate(parents):
        children.setdefault(int(p), []).append(i)
    chains, stack = [], [(r, None) for r in children.get(-1, [])]
    while stack:
        node, parent = stack.pop()
        chain = [parent, node] if parent is not None else [node]
        while len(children.get(chain[-1], [])) == 1:
            chain.append(children[chain[-1]][0])
        chains.append(chain)
        stack.extend((c, chain[-1]) for c in children.get(chain[-1], []))
    return chains


def matplotlib_fps(clip, width, height, out, frames=240) -> float | None:
    """A minimal plot_3d_motion: per frame clear a 3-D axes, draw the floor, the root path and one
    line per kinematic chain, render the canvas, and pipe it through the same x264 sink."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    except ImportError:
        print("matplotlib not installed: skipping its comparison (pip install matplotlib)")
        return None
    from bvhrender.encode import open_sink

    pos = clip.world_positions(slice(0, frames))
    lo, hi = pos.min(axis=(0, 1)), pos.max(axis=(0, 1))
    chains = _chains(clip.parents)
    colors = ["red", "blue", "black", "darkred", "darkblue"]
    fig = plt.figure(figsize=(width / 100, height / 100), dpi=100)
    ax = fig.add_subplot(111, projection="3d")
    start = time.perf_counter()
    with open_sink(out, width, height, clip.fps, input_format="rgb24") as sink:
        for f in range(len(pos)):
            ax.clear()
            ax.set_xlim(lo[0], hi[0])
            ax.set_ylim(lo[2], hi[2])
            ax.set_zlim(lo[1], hi[1])
            ax.view_init(elev=20, azim=-60)
            ax.grid(False)
            ax.set_axis_off()
            floor = [[lo[0], lo[2], lo[1]], [lo[0], hi[2], lo[1]], [hi[0], hi[2], lo[1]], [hi[0], lo[2], lo[1]]]
            ax.add_collection3d(Poly3DCollection([floor], facecolor=(0.5, 0.5, 0.5, 0.5)))
            ax.plot3D(pos[: f + 1, 0, 0], pos[: f + 1, 0, 2], np.full(f + 1, lo[1]), linewidth=1.0, color="blue")
            for i, chain in enumerate(chains):
                p = pos[f, chain]
                ax.plot3D(p[:, 0], p[:, 2], p[:, 1], linewidth=4.0 if i < 5 else 2.0, color=colors[i % len(colors)])
            fig.canvas.draw()
            sink.write(np.asarray(fig.canvas.buffer_rgba())[:, :, :3])
    plt.close(fig)
    return len(pos) / (time.perf_counter() - start)


def ten_frames_from_start(path: Path, out: str) -> float:
    code = f"import bvhrender; bvhrender.render(bvhrender.load({str(path)!r})[:10], {out!r}, width=640, height=480)"
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True)
    return time.perf_counter() - start


def synthetic_clip(frames: int, joints: int):
    """A 60-joint tree (five limbs off a root, all ZXY) swinging sinusoidally."""
    from bvhrender.clip import Clip
    from bvhrender.skeleton import Skeleton

    root_channels = ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")
    names, parents, offsets, channels = ["Hips"], [-1], [(0.0, 90.0, 0.0)], [root_channels]
    limbs = 5
    per = (joints - 1) // limbs
    for limb in range(limbs):
        angle = 2 * np.pi * limb / limbs
        prev = 0
        for k in range(per):
            names.append(f"Limb{limb}_{k}")
            parents.append(prev)
            offsets.append((8 * np.cos(angle), 8 * np.sin(angle), 0.0))
            channels.append(("Zrotation", "Xrotation", "Yrotation"))
            prev = len(names) - 1
    n = len(names)
    index = np.cumsum([0] + [len(c) for c in channels[:-1]])
    skel = Skeleton(tuple(names), np.array(parents, np.int64), np.array(offsets), np.zeros(n, bool),
                    tuple(channels), index.astype(np.int64))
    t = np.arange(frames)[:, None] / 60.0
    phase = np.arange(skel.num_channels)[None, :]
    motion = 10 * np.sin(t * 2.0 + phase)
    motion[:, 0] = t[:, 0] * 50.0  # walk along X
    motion[:, 1] = 90.0
    return Clip(skel, motion, 1 / 60.0, source="synthetic")


def memory_child(frames: int, out: str) -> None:
    import bvhrender

    clip = synthetic_clip(frames, 60)
    stats = bvhrender.render(clip, out, width=320, height=240)
    # VmHWM, not getrusage: Linux carries ru_maxrss over fork and exec from the parent
    with open("/proc/self/status") as status:
        peak = next(int(line.split()[1]) for line in status if line.startswith("VmHWM")) / 1024
    print(f"{stats.frames} {stats.seconds:.1f} {peak:.0f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--memory-frames", type=int, default=100_000)
    ap.add_argument("--quick", action="store_true", help="one repeat, 640x480 only, 20,000-frame memory clip")
    ap.add_argument("--memory-child", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--out", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.memory_child:
        memory_child(args.memory_child, args.out)
        return
    import bvhrender
    from bvhrender import RenderOptions

    sizes = SIZES[:1] if args.quick else SIZES
    repeats = 1 if args.quick else args.repeats
    mem_frames = 20_000 if args.quick else args.memory_frames

    path = CAPTURE if CAPTURE.is_file() else FALLBACK
    clip = bvhrender.load(path)
    print(f"capture: {path.name}, {len(clip)} frames at {clip.fps:g} fps, {len(clip.names)} points; "
          f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}")
    tmp = tempfile.mkdtemp(prefix="bvhrender-bench-")
    out = os.path.join(tmp, "out.mp4")
    renderer = bvhrender.Renderer(*sizes[0])
    print(f"GL: {renderer.renderer}")
    cameras = ("fit", "follow")  # the still camera and the moving one, whatever auto would choose
    images = {(size, cam): list(bvhrender.frames(clip, RenderOptions(width=size[0], height=size[1], camera=cam),
                                                 renderer=renderer))
              for size in sizes for cam in cameras}
    w0, h0 = sizes[0]
    pair = [clip, bvhrender.load(FALLBACK)]
    layouts = {layout: RenderOptions(width=w0, height=h0, camera="fit", layout=layout) for layout in LAYOUTS}
    for layout, opts in layouts.items():
        images[layout] = list(bvhrender.frames(pair, opts, renderer=renderer))
    # at the first size only (the frames are held in memory): overlays, the body, a follow camera
    # over a floor without grid lines
    styled = {"overlays": dict(camera="fit", **OVERLAYS), "body": dict(camera="fit", style="body"),
              "no-grid": dict(camera="follow", grid=False)}
    for name, extra in styled.items():
        images[name] = list(bvhrender.frames(clip, RenderOptions(width=w0, height=h0, **extra), renderer=renderer))
    long = long_capture(path, LONG_FRAMES, Path(tmp, "long.bvh"))
    images["long"] = list(bvhrender.frames(long, RenderOptions(width=w0, height=h0, camera="fit"), renderer=renderer))

    results: dict[tuple, dict[str, list[float]]] = {s: {} for s in sizes}
    for _ in range(repeats):
        for w, h in sizes:
            r = results[(w, h)]
            for cam in cameras:
                opts = RenderOptions(width=w, height=h, camera=cam)
                r.setdefault(f"{cam} render-only", []).append(render_only(clip, opts, renderer))
                r.setdefault(f"{cam} encode-only", []).append(encode_only(images[((w, h), cam)], w, h, clip.fps, out))
                r.setdefault(f"{cam} end-to-end", []).append(end_to_end(clip, opts, renderer, out))
            opts = RenderOptions(width=w, height=h, camera="fit")
            r.setdefault("overlays end-to-end", []).append(end_to_end(clip, opts.replace(**OVERLAYS), renderer, out))
            r.setdefault("overlays render-only", []).append(render_only(clip, opts.replace(**OVERLAYS), renderer))
            r.setdefault("body render-only", []).append(render_only(clip, opts.replace(style="body"), renderer))
            r.setdefault("body end-to-end", []).append(end_to_end(clip, opts.replace(style="body"), renderer, out))
            if (w, h) != (w0, h0):
                continue
            for name in styled:
                r.setdefault(f"{name} encode-only", []).append(encode_only(images[name], w, h, clip.fps, out))
            r.setdefault("no-grid end-to-end", []).append(
                end_to_end(clip, RenderOptions(width=w, height=h, **styled["no-grid"]), renderer, out))
            for layout, lopts in layouts.items():
                r.setdefault(f"{layout} encode-only", []).append(encode_only(images[layout], w, h, clip.fps, out))
                r.setdefault(f"{layout} end-to-end", []).append(end_to_end(pair, lopts, renderer, out))
            r.setdefault("3,000 encode-only", []).append(encode_only(images["long"], w, h, clip.fps, out))
            r.setdefault("3,000 from start", []).append(command_fps(long, w, h, out, LONG_FRAMES))
    w, h = sizes[0]
    print(f"\n{w}x{h}: {CPU_HEADER}")
    cases = [(cam, clip, RenderOptions(width=w, height=h, camera=cam), images[((w, h), cam)], target)
             for cam, target in (("fit", 0.95), ("follow", 0.9))]
    cases += [(layout, pair, lopts, images[layout], 0.95) for layout, lopts in layouts.items()]
    for name, src, opts, frames, target in cases:
        print_cpu_budget(name, cpu_per_frame(len(frames), encode_only, frames, w, h, clip.fps, out),
                         cpu_per_frame(len(frames), end_to_end, src, opts, renderer, out), target)
    del images
    print(f"\nframes/s, median of {repeats} interleaved runs (min-max); encode-only: the same frames, "
          "rendered beforehand, as rgb24 through the same x264:")
    for (w, h), r in results.items():
        print(f"  {w}x{h}")
        for name, vals in r.items():
            print(f"    {name:22s} {statistics.median(vals):7.0f}   ({min(vals):.0f}-{max(vals):.0f})")
        for cam, target in (("fit", 0.95), ("follow", 0.9)):
            ratio = [a / b for a, b in zip(r[f"{cam} end-to-end"], r[f"{cam} encode-only"])]
            still = [a / b for a, b in zip(r[f"{cam} end-to-end"], r["fit encode-only"])]
            print(f"    {cam + ' e2e/encode-only':22s} {statistics.median(ratio):7.2f}   (of the still frames' "
                  f"encode-only: {statistics.median(still):.2f}; target >= {target})")
        for name, target, what in (("overlays", 0.85, "; --trail root --trail feet --contacts"), ("body", 0.75, "")):
            ends = r[f"{name} end-to-end"]
            plain = statistics.median(a / b for a, b in zip(ends, r["fit encode-only"]))
            own = ""
            if f"{name} encode-only" in r:  # its own frames, as encode-only means for the cameras
                ratio = statistics.median(a / b for a, b in zip(ends, r[f"{name} encode-only"]))
                own = f"of its own frames' encode-only: {ratio:.2f}; "
            print(f"    {name + '/encode-only':22s} {plain:7.2f}   ({own}target >= {target}{what})")
        if "no-grid encode-only" in r:
            ratio = [a / b for a, b in zip(r["no-grid end-to-end"], r["no-grid encode-only"])]
            print(f"    {'no-grid e2e/encode-only':22s} {statistics.median(ratio):7.2f}   (--camera follow --no-grid, "
                  "of its own frames' encode-only)")
        for name, what in [(layout, f"--layout {layout}, two captures") for layout in LAYOUTS] + [
                ("3,000", "the command from process start, a 3,000-frame capture")]:
            if f"{name} encode-only" in r:
                ends = r[f"{name} from start" if name == "3,000" else f"{name} end-to-end"]
                ratio = [a / b for a, b in zip(ends, r[f"{name} encode-only"])]
                print(f"    {name + ' e2e/encode-only':22s} {statistics.median(ratio):7.2f}   (target >= 0.95; {what})")
    renderer.release()

    mpl = matplotlib_fps(clip, 640, 480, out)
    if mpl:
        e2e = statistics.median(results[(640, 480)]["fit end-to-end"])
        print(f"\nmatplotlib 3-D animation 640x480: {mpl:.0f} frames/s; "
              f"bvhrender is {e2e / mpl:.1f}x (target >= 4x of ~55)")

    times = [ten_frames_from_start(FALLBACK, out) for _ in range(5)]
    print(f"\n10-frame clip from process start: median {statistics.median(times):.2f} s, "
          f"best {min(times):.2f} s (target < 0.5 s)")

    child = subprocess.run([sys.executable, __file__, "--memory-child", str(mem_frames), "--out", out],
                           check=True, capture_output=True, text=True)
    frames, seconds, peak = child.stdout.split()
    print(f"\npeak memory (RSS of the Python process) rendering a {int(frames):,}-frame 60-joint clip "
          f"at 320x240: {peak} MB in {seconds} s (target < 400 MB; the (F, C) motion array alone is "
          f"{mem_frames * 183 * 8 / 2**20:.0f} MB)")


if __name__ == "__main__":
    main()
