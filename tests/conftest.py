"""Shared test helpers: the fixtures' and the real-world corpus's paths, one GL renderer for the
session, the command line in-process (click's CliRunner) and as a real process, video decoding."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest
from click.testing import CliRunner

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "fixtures"
GOLDEN = FIXTURES / "golden"
SHARED_BVH = ROOT.parent / "shared" / "bvh"
WALK = FIXTURES / "bvhtoolbox_walk01_sci_e007.bvh"  # 101 frames, 24 fps, Y up
ZOMBIE = FIXTURES / "makehuman_zombie_walk_75j.bvh"  # 31 frames, 75 joints, Z up
CHAIN = FIXTURES / "fairmotion_sinusoidal_4j_no_endsite.bvh"  # 120 frames, not a human


def shared_bvh_files() -> list[Path]:
    """The real exporters' files beside the checkout; empty in a user's clone."""
    return sorted(SHARED_BVH.glob("*.bvh")) if SHARED_BVH.is_dir() else []


def shared_params():
    """pytest parameters over the shared corpus, or one skipped case saying why there are none."""
    files = shared_bvh_files()
    if not files:
        why = f"no real-world corpus at {SHARED_BVH} (only in the team's checkout)"
        return [pytest.param(None, marks=pytest.mark.skip(reason=why))]
    return [pytest.param(p, id=p.stem) for p in files]


@pytest.fixture(scope="session")
def renderer():
    """One GL context for the whole session; each frame drawn sets its own size."""
    from bvhrender.gl import Renderer

    with Renderer(160, 120) as r:
        yield r


@pytest.fixture(scope="session")
def walk():
    import bvhrender

    return bvhrender.load(WALK)


@pytest.fixture
def cli():
    """The command line in-process: ``cli("info", path)`` returns click's Result, with
    ``exit_code``, ``stdout`` and ``stderr`` apart."""
    from bvhrender.cli import cli as command

    runner = CliRunner()

    def invoke(*args: object):
        return runner.invoke(command, [str(a) for a in args], prog_name="bvhrender")

    return invoke


def run_bvhrender(*args: object, timeout: float = 300, **kwargs) -> subprocess.CompletedProcess:
    """``bvhrender ARGS`` as a real process (``python -m bvhrender``), its output captured as text."""
    return subprocess.run([sys.executable, "-m", "bvhrender", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, **kwargs)


def assert_one_line_error(result, *fragments: str, status: int = 1) -> str:
    """A failed run: exit ``status``, no traceback, one line on stderr holding every fragment."""
    assert result.returncode == status, (result.returncode, result.stderr)
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    return lines[0]


def decode(path: str | Path) -> tuple[dict, list[np.ndarray]]:
    """A video's metadata and its frames as (H, W, 3) uint8 arrays, through the bundled ffmpeg."""
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    w, h = meta["size"]
    return meta, [np.frombuffer(f, np.uint8).reshape(h, w, 3).copy() for f in reader]
