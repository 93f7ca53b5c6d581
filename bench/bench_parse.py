"""Parser speed and memory on a 100,000-frame, 60-joint file (about 180 MB of text).

Compares `bvh.parse_file` with NumPy alone converting the same numbers, each measured in a
fresh process so that its peak RSS is its own. Prints figures; asserts nothing.
Run with `make bench` or `python bench/bench_parse.py [frames] [joints]`.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

PARSE = """
import json, resource, sys, time
from bvhrender.bvh import parse_file
start, cpu = time.perf_counter(), time.process_time()
skeleton, frames, _ = parse_file(sys.argv[1])
seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"seconds": seconds, "cpu": cpu, "rss": rss, "shape": frames.shape}))
"""

# The same numbers, already split from the header, straight through NumPy: the floor.
BARE = """
import json, resource, sys, time
import numpy as np
start, cpu = time.perf_counter(), time.process_time()
with open(sys.argv[1], "rb") as file:
    motion = file.read().split(b"Frame Time:", 1)[1].split(b"\\n", 1)[1]
read = time.perf_counter()
values = np.fromstring(motion, sep=" ")
end, cpu = time.perf_counter(), time.process_time() - cpu
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"seconds": end - start, "cpu": cpu, "convert": end - read, "rss": rss,
                  "shape": values.shape}))
"""

IDLE = """
import json, resource
import numpy as np, bvhrender.bvh
print(json.dumps({"rss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}))
"""


def write_clip(path: Path, num_frames: int, num_joints: int) -> int:
    """A chain of joints (root 6 channels, others 3) with 1,000 distinct frames repeated."""
    rng = np.random.default_rng(0)
    lines = ["HIERARCHY", "ROOT j0", "{", "OFFSET 0 0 0",
             "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"]
    for j in range(1, num_joints):
        lines += [f"JOINT j{j}", "{", "OFFSET 0 1.5 0", "CHANNELS 3 Zrotation Xrotation Yrotation"]
    lines += ["End Site", "{", "OFFSET 0 1 0", "}"] + ["}"] * num_joints
    lines += ["MOTION", f"Frames: {num_frames}", "Frame Time: 0.0083333", ""]
    channels = 6 + 3 * (num_joints - 1)
    block = rng.uniform(-180, 180, (1000, channels))
    text = "\n".join(" ".join(f"{v:.6f}" for v in row) for row in block) + "\n"
    with open(path, "w") as file:
        file.write("\n".join(lines))
        for start in range(0, num_frames, 1000):
            rows = min(1000, num_frames - start)
            file.write(text if rows == 1000 else "".join(text.splitlines(True)[:rows]))
    return channels


def run(code: str, path: Path, repeat: int = 5) -> dict:
    """The fastest of `repeat` fresh processes (its RSS included): the least disturbed run."""
    results = []
    for _ in range(repeat):
        out = subprocess.run([sys.executable, "-c", code, str(path)], check=True,
                             capture_output=True, text=True).stdout
        results.append(json.loads(out))
    return min(results, key=lambda r: r.get("seconds", 0))


def main() -> None:
    num_frames = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
    num_joints = int(sys.argv[2]) if len(sys.argv) > 2 else 60
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "long.bvh"
        channels = write_clip(path, num_frames, num_joints)
        size = path.stat().st_size / 2**20
        array = num_frames * channels * 8 / 2**20
        print(f"== {num_frames} frames x {num_joints} joints ({channels} channels): "
              f"{size:.0f} MiB of text, {array:.0f} MiB array ==")
        idle = run(IDLE, path, 1)["rss"] / 1024
        parse = run(PARSE, path)
        bare = run(BARE, path)
    assert parse["shape"] == [num_frames, channels] and bare["shape"] == [num_frames * channels]
    print(f"parse_file          {parse['seconds']:6.2f} s ({parse['cpu']:.2f} s CPU)   "
          f"peak RSS {parse['rss'] / 1024:6.0f} MiB")
    print(f"numpy read+convert  {bare['seconds']:6.2f} s ({bare['cpu']:.2f} s CPU)   "
          f"peak RSS {bare['rss'] / 1024:6.0f} MiB   (conversion alone {bare['convert']:.2f} s)")
    print(f"python + numpy idle                 RSS {idle:6.0f} MiB")
    print(f"parse_file / numpy: {parse['seconds'] / bare['seconds']:.2f}x the time "
          f"({parse['cpu'] / bare['cpu']:.2f}x the CPU time); "
          f"memory above idle {parse['rss'] / 1024 - idle:.0f} MiB for a {array:.0f} MiB array")


if __name__ == "__main__":
    main()
