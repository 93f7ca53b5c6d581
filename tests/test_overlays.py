"""Overlays drawn over the figure: contacts, trails, highlights, targets; their options and errors."""

from __future__ import annotations

import json

from bvhrender import batch
from bvhrender.options import RenderOptions

from conftest import WALK

SMALL = RenderOptions(width=96, height=72)


def test_batch_report_has_the_skate_measures_with_contacts(tmp_path):
    src = tmp_path / "in"
    src.mkdir()
    (src / "walk.bvh").write_bytes(WALK.read_bytes())
    for on in (True, False):
        report = tmp_path / f"report{on}.json"
        batch.run(src, tmp_path / f"out{on}", SMALL.replace(contacts=on, end=10), report=report, jobs=1)
        record = json.loads(report.read_text())["files"][0]
        assert record["status"] == "rendered"
        if on:
            assert [f["foot"] for f in record["contacts"]["feet"]] == ["LeftFoot", "RightFoot"]
            assert all(b <= 10 for f in record["contacts"]["feet"] for _, b in f["contacts"])  # the rendered span
        else:
            assert "contacts" not in record
