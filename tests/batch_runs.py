"""What the batch tests share: tiny synthetic datasets, ``batch.run`` with a report read back,
and views of an output folder."""

from __future__ import annotations

import json
import os
from pathlib import Path

from bvhrender import batch
from bvhrender.options import RenderOptions

from bvh_synth import write_bvh

SMALL = RenderOptions(width=96, height=72)
LATIN1 = os.fsdecode(b"caf\xe9")  # not UTF-8
BROKEN = "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n}\n"  # line 4: two numbers


def run(src: Path, out: Path, **kwargs) -> dict[str, dict]:
    """``batch.run`` at 96x72 with one worker unless told; each file's report record by the
    input's path relative to ``src``, plus the summary under ``"summary"``."""
    report = src.parent / "report.json"
    kwargs.setdefault("jobs", 1)
    batch.run(src, out, kwargs.pop("options", SMALL), report=report, **kwargs)
    doc = json.loads(report.read_text())
    return {"summary": doc["summary"], **{os.path.relpath(r["input"], src): r for r in doc["files"]}}


def statuses(result: dict[str, dict]) -> dict[str, str]:
    return {name: r["status"] for name, r in result.items() if name != "summary"}


def tree(root: Path) -> dict[str, int]:
    """Every file under ``root`` (hidden temporaries included) and its mtime."""
    return {p.relative_to(root).as_posix(): p.stat().st_mtime_ns for p in root.rglob("*") if p.is_file()}


def temporaries(root: Path) -> list[str]:
    return [p.relative_to(root).as_posix() for p in root.rglob("*") if ".bvhrender-" in p.name]


def empty_folders(root: Path) -> list[str]:
    return sorted(d.relative_to(root).as_posix() for d in root.rglob("*") if d.is_dir() and not any(d.iterdir()))


def frames_of(bvh: Path) -> int:
    return int(bvh.read_text().split("Frames: ")[1].split()[0])


def dataset_of(root: Path, count: int, frames: int = 5) -> list[Path]:
    """``count`` good captures over nested folders, each a frame longer than the last."""
    return [write_bvh(root / f"s{i % 3}" / ("deep" if i % 2 else "") / f"take{i}.bvh", frames + i)
            for i in range(count)]
