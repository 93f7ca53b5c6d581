"""``bvhrender batch`` stopped: signals, killed workers, a killed parent. Each run goes through a
small driver script in a process of its own (and session), which prints the frames it is told
of so a test can act after N frames."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from batch_runs import dataset_of, empty_folders, frames_of, run, statuses, temporaries, tree
from bvh_synth import write_bvh
from conftest import decode

DRIVER = """
import json, sys
from bvhrender import batch
from bvhrender.options import RenderOptions

def say(*words):
    print(*words, flush=True)

if __name__ == "__main__":
    kwargs = json.loads(sys.argv[1])
    try:
        summary = batch.run(kwargs.pop("in"), kwargs.pop("out"), RenderOptions(width=96, height=72), **kwargs,
                            on_frames=lambda n: say("frames", n), on_record=lambda r: say("record", r.status))
    except KeyboardInterrupt:
        sys.exit(130)
    say("summary", summary.line())
"""


class Driver:
    """``batch.run`` in a process of its own (and session, so a test can signal its group as a
    terminal would), killed if it outlives the test's patience."""

    def __init__(self, src: Path, out: Path, **kwargs):
        args = json.dumps({"in": str(src), "out": str(out), **kwargs})
        self.proc = subprocess.Popen([sys.executable, "-c", DRIVER, args], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True, start_new_session=True)
        self.watchdog = threading.Timer(120, self.proc.kill)
        self.watchdog.start()
        self.rendered = 0

    def wait_for(self, frames: int, rendered: int = 0) -> None:
        """Read the driver's reports until it has told of ``frames`` frames after ``rendered``
        files were rendered."""
        counted = 0
        for line in self.proc.stdout:
            kind, value = line.split(maxsplit=1)
            self.rendered += kind == "record" and value.strip() == "rendered"
            if kind == "frames" and self.rendered >= rendered:
                counted += int(value)
                if counted >= frames:
                    return
        raise AssertionError(f"the run ended first: {self.proc.stderr.read()}")

    def workers(self) -> list[int]:
        """The driver's worker processes (Linux /proc)."""
        found = []
        for entry in Path("/proc").iterdir():
            try:
                parent = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
                if parent == self.proc.pid and b"spawn_main" in (entry / "cmdline").read_bytes():
                    found.append(int(entry.name))
            except (OSError, ValueError, IndexError):
                continue
        return found

    def finish(self) -> tuple[int, str, str]:
        stdout, stderr = self.proc.communicate()
        self.watchdog.cancel()
        return self.proc.returncode, stdout, stderr


def assert_complete(out: Path, src: Path) -> None:
    """Every video under ``out`` decodes to all of its capture's frames."""
    for video in out.rglob("*.mp4"):
        _, frames = decode(video)
        assert len(frames) == frames_of(src / video.relative_to(out).with_suffix(".bvh")), video


linux_only = pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="finds processes through /proc")


@linux_only
@pytest.mark.parametrize("fmt, rendered_before", [("mp4", True), ("png", True), ("png", False)])
def test_a_killed_worker_fails_only_its_file_and_leaves_no_temporary(tmp_path, fmt, rendered_before):
    """SIGKILL (the OOM killer's) to the worker mid-render of the longest file: that file is
    failed, its temporaries are swept, its last good render is kept, a fresh worker renders
    the others."""
    src, out = tmp_path / "in", tmp_path / "out"
    write_bvh(src / "big.bvh", 3000)
    small = dataset_of(src, 2)
    old = out / ("big.mp4" if fmt == "mp4" else "big/00000.png")
    if rendered_before:
        old.parent.mkdir(parents=True)
        old.write_bytes(b"the last good render")
    driver = Driver(src, out, jobs=1, fmt=fmt, report=str(tmp_path / "run.json"))
    driver.wait_for(frames=20)
    (worker,) = driver.workers()
    os.kill(worker, signal.SIGINT)  # Ctrl-C is the parent's: alone, it changes nothing
    driver.wait_for(frames=20)
    assert driver.workers() == [worker]
    os.kill(worker, signal.SIGKILL)
    status, stdout, stderr = driver.finish()
    assert status == 0 and "Traceback" not in stderr, stderr
    records = {Path(r["input"]).name: r for r in json.loads((tmp_path / "run.json").read_text())["files"]}
    assert records["big.bvh"]["status"] == "failed"
    assert "worker process died (killed by SIGKILL)" in records["big.bvh"]["error"]
    assert all(records[p.name]["status"] == "rendered" for p in small)
    assert temporaries(out) == [] and empty_folders(out) == []
    assert [name for name in tree(out) if name.startswith("big")] == [old.relative_to(out).as_posix()] * rendered_before
    assert not rendered_before or old.read_bytes() == b"the last good render"
    assert rendered_before or not (out / "big").exists()  # the sequence folder the run made is gone again


@linux_only
def test_a_killed_parent_leaves_workers_that_stop_quietly(tmp_path):
    """The parent SIGKILLed mid-run: each worker notices at its next report, stops its render
    (removing its temporaries) and exits with no traceback."""
    src, out = tmp_path / "in", tmp_path / "out"
    dataset_of(src, 4, frames=600)
    driver = Driver(src, out, jobs=2)
    driver.wait_for(frames=20)
    workers = driver.workers()
    assert len(workers) == 2
    os.kill(driver.proc.pid, signal.SIGKILL)
    _, _, stderr = driver.finish()  # stderr ends once the workers, which share it, have exited
    assert stderr == "", stderr
    assert all(not Path(f"/proc/{pid}").exists() or b"spawn_main" not in Path(f"/proc/{pid}/cmdline").read_bytes()
               for pid in workers)
    assert temporaries(out) == []
    assert_complete(out, src)


@pytest.mark.parametrize("how", ["SIGTERM to the process", "SIGINT to the group"])
def test_a_stop_signal_leaves_only_complete_outputs(tmp_path, how):
    """A scheduler's SIGTERM, or Ctrl-C (SIGINT to the whole process group, workers included),
    after a file is done and more frames are: exit 130, no traceback, no temporary, every output
    complete, and the report says what was heard to be; a resumed run renders the rest without
    touching what was done."""
    src, out, report = tmp_path / "in", tmp_path / "out", tmp_path / "stopped.json"
    captures = dataset_of(src, 4, frames=300)
    driver = Driver(src, out, jobs=2, report=str(report))
    driver.wait_for(frames=10, rendered=1)
    if how.startswith("SIGTERM"):
        os.kill(driver.proc.pid, signal.SIGTERM)
    else:
        os.killpg(driver.proc.pid, signal.SIGINT)
    status, _, stderr = driver.finish()
    assert status == 130 and "Traceback" not in stderr, stderr
    done = tree(out)
    assert 0 < len(done) < len(captures), done
    assert temporaries(out) == [] and empty_folders(out) == []
    doc = json.loads(report.read_text())
    records = doc["files"]  # what the run had heard of (a worker may finish unheard)
    assert doc["summary"]["stopped"] is True
    reported = {os.path.relpath(r["output"], out) for r in records if r["status"] == "rendered"}
    assert reported and reported <= set(done)
    assert_complete(out, src)
    resumed = run(src, out, skip_existing=True, jobs=2)
    assert sorted(statuses(resumed).values()) == sorted(["skipped"] * len(done) + ["rendered"] * (4 - len(done)))
    after = tree(out)
    assert {k: after[k] for k in done} == done and len(after) == len(captures)
