"""``bvhrender batch`` throughput on real captures: files/min and frames/s at --jobs 1 and 2.

Copies real captures (../shared/bvh, else fixtures/) into a temporary folder and renders them
through the real command line, each file cut to its first FRAMES frames so one round stays
short. Runs are interleaved and repeated (the machine is noisy); the best of each is reported,
with the scaling ratio jobs=2 / jobs=1. Prints figures; asserts nothing. Run with `make bench`.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SOURCES = [ROOT.parent / "shared" / "bvh", ROOT / "fixtures"]
FRAMES = 300
SIZE = "640x480"
ROUNDS = 2
JOBS = (1, 2)


def captures() -> list[Path]:
    """The real captures with at least FRAMES frames, from the first source that has any."""
    for folder in SOURCES:
        files = [p for p in sorted(folder.glob("*.bvh")) if _frames(p) >= FRAMES]
        if files:
            return files
    sys.exit("no captures found in " + ", ".join(map(str, SOURCES)))


def _frames(path: Path) -> int:
    with path.open(errors="replace") as f:
        for line in f:
            if line.strip().lower().startswith("frames:"):
                return int(line.split(":")[1])
    return 0


def run(src: Path, jobs: int) -> tuple[float, int, int]:
    """(wall seconds from process start, files rendered, frames rendered) of one batch."""
    with tempfile.TemporaryDirectory() as out:
        report = Path(out) / "run.json"
        started = time.perf_counter()
        subprocess.run([sys.executable, "-m", "bvhrender", "batch", str(src), "-o", str(Path(out) / "v"),
                        "--jobs", str(jobs), "--end", str(FRAMES), "--size", SIZE, "-q", "--report", str(report)],
                       check=True)
        wall = time.perf_counter() - started
        summary = json.loads(report.read_text())["summary"]
    return wall, summary["rendered"], summary["frames"]


def main() -> None:
    files = captures()
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp)
        for f in files:
            shutil.copy(f, src / f.name)
        print(f"batch: {len(files)} real captures, first {FRAMES} frames each, {SIZE}, mp4 (veryfast, crf 23)")
        best: dict[int, tuple[float, int, int]] = {}
        for _ in range(ROUNDS):
            for jobs in JOBS:
                result = run(src, jobs)
                if jobs not in best or result[0] < best[jobs][0]:
                    best[jobs] = result
        for jobs in JOBS:
            wall, count, frames = best[jobs]
            print(f"  --jobs {jobs}: {count / wall * 60:6.1f} files/min  {frames / wall:6.1f} frames/s  "
                  f"({wall:.1f} s wall, process start included)")
        print(f"  scaling jobs=2 / jobs=1: {best[1][0] / best[2][0]:.2f}x")


if __name__ == "__main__":
    main()
