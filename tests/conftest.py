"""Shared test helpers: where the real-world corpus lives, and the project's fixtures."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "fixtures"
SHARED_BVH = ROOT.parent / "shared" / "bvh"


def shared_bvh_files() -> list[Path]:
    """The real exporters' files beside the checkout; empty in a user's clone."""
    return sorted(SHARED_BVH.glob("*.bvh")) if SHARED_BVH.is_dir() else []


def shared_params():
    """pytest parameters over the shared corpus, or one skipped case saying why there are none."""
    files = shared_bvh_files()
    if not files:
        return [pytest.param(None, marks=pytest.mark.skip(reason=f"no real-world corpus at {SHARED_BVH} (only in the team's checkout)"))]
    return [pytest.param(p, id=p.stem) for p in files]
