"""``bvhrender batch``: discovery, shards, skips and the report as functions; then real runs
through the CLI (EGL on llvmpipe, the bundled ffmpeg) over tiny synthetic captures."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bvhrender import batch
from bvhrender.batch import Job, Record
from bvh_synth import write_bvh

SIZE = ["--size", "96x72"]


def bvhrender(*args: str, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "bvhrender", *args], capture_output=True, text=True, **kwargs)


# -- pure parts -----------------------------------------------------------------------------------
def test_discover_is_recursive_sorted_and_relative(tmp_path):
    for name in ["b.bvh", "a/z.bvh", "a/b/c.bvh", "notes.txt", "a/skip.BVH.txt"]:
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text("x")
    (tmp_path / "folder.bvh").mkdir()
    assert batch.discover(tmp_path) == [Path("a/b/c.bvh"), Path("a/z.bvh"), Path("b.bvh")]
    assert batch.discover(tmp_path, "a/*.bvh") == [Path("a/z.bvh")]


@pytest.mark.parametrize("n", [1, 2, 3, 7, 16])
def test_shards_cover_every_file_exactly_once(n):
    names = [Path(f"subject_{i // 40:02d}/take_{i:04d}.bvh") for i in range(1000)]
    shards = [[p for p in names if batch.in_shard(p, k, n)] for k in range(n)]
    assert sorted(p for s in shards for p in s) == sorted(names)
    assert sum(len(s) for s in shards) == len(names)
    assert min(len(s) for s in shards) > 0.7 * len(names) / n  # CRC-32 spreads them evenly


def test_shard_depends_on_the_name_only():
    p = Path("a/b.bvh")
    assert batch.in_shard(p, 3, 8) == batch.in_shard(Path("a") / "b.bvh", 3, 8)
    k = [k for k in range(8) if batch.in_shard(p, k, 8)]
    assert len(k) == 1


@pytest.mark.parametrize("text, expected", [("0/4", (0, 4)), ("3/4", (3, 4)), ("0/1", (0, 1))])
def test_parse_shard(text, expected):
    assert batch.parse_shard(text) == expected


@pytest.mark.parametrize("text", ["4/4", "-1/4", "1", "a/b", "1/0", "1/2/3"])
def test_parse_shard_rejects(text):
    with pytest.raises(batch.RenderError, match="--shard"):
        batch.parse_shard(text)


def test_output_paths_mirror_the_tree(tmp_path):
    rel = Path("walks/01.bvh")
    assert batch.output_path(rel, tmp_path, "mp4") == tmp_path / "walks/01.mp4"
    assert batch.output_path(rel, tmp_path, "gif") == tmp_path / "walks/01.gif"
    png = batch.output_path(rel, tmp_path, "png")
    assert png == tmp_path / "walks/01/%05d.png"
    assert batch.completion_path(png) == tmp_path / "walks/01" / batch.DONE_MARKER


def test_up_to_date_needs_a_complete_output_newer_than_the_bvh(tmp_path):
    bvh = tmp_path / "a.bvh"
    bvh.write_text("x")
    video, frames = tmp_path / "a.mp4", tmp_path / "a" / "%05d.png"
    assert not batch.is_up_to_date(bvh, video)
    video.write_text("x")
    os.utime(bvh, ns=(1_000_000_000, 1_000_000_000))
    assert batch.is_up_to_date(bvh, video)
    os.utime(bvh, ns=(video.stat().st_mtime_ns,) * 2)  # same time: not newer, render again
    assert not batch.is_up_to_date(bvh, video)
    frames.parent.mkdir()
    (frames.parent / "00000.png").write_text("x")  # frames without the marker: incomplete
    assert not batch.is_up_to_date(tmp_path / "a.bvh", frames)
    os.utime(bvh, ns=(1_000_000_000, 1_000_000_000))
    batch.completion_path(frames).touch()
    assert batch.is_up_to_date(bvh, frames)


def test_plan_orders_longest_first_and_skips(tmp_path):
    for name, size in [("small.bvh", 10), ("big.bvh", 1000), ("mid/m.bvh", 100), ("done.bvh", 500)]:
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text("x" * size)
        os.utime(tmp_path / name, ns=(1_000_000_000, 1_000_000_000))
    out = tmp_path / "out"
    out.mkdir()
    (out / "done.mp4").write_text("video")
    todo, skipped = batch.plan(tmp_path, batch.discover(tmp_path), out, "mp4", skip_existing=True)
    assert [Path(j.input).name for j in todo] == ["big.bvh", "m.bvh", "small.bvh"]
    assert skipped == [Job(str(tmp_path / "done.bvh"), str(out / "done.mp4"))]
    todo, skipped = batch.plan(tmp_path, batch.discover(tmp_path), out, "mp4", skip_existing=False)
    assert len(todo) == 4 and not skipped


def test_report_and_summary(tmp_path):
    records = [Record("a.bvh", "a.mp4", "rendered", None, 100, 1.5),
               Record("b.bvh", "b.mp4", "failed", "b.bvh:3: bad", 0, 0.1),
               Record("c.bvh", "c.mp4", "skipped")]
    summary = batch.summarize(records, seconds=2.0)
    assert (summary.rendered, summary.failed, summary.skipped, summary.frames) == (1, 1, 1, 100)
    assert summary.fps == 50.0
    assert "rendered 1, skipped 1, failed 1" in summary.line()
    batch.write_report(tmp_path / "run.json", records, summary)
    doc = json.loads((tmp_path / "run.json").read_text())
    assert doc["files"][1] == {"input": "b.bvh", "output": "b.mp4", "status": "failed",
                               "error": "b.bvh:3: bad", "frames": 0, "seconds": 0.1}
    assert doc["summary"]["failed"] == 1 and doc["summary"]["frames_per_second"] == 50.0
    assert [p.name for p in tmp_path.iterdir()] == ["run.json"]


# -- real runs ------------------------------------------------------------------------------------
def dataset(root: Path, count: int, frames: int = 5) -> list[Path]:
    """``count`` good captures spread over nested folders."""
    return [write_bvh(root / f"s{i % 3}" / ("deep" if i % 2 else "") / f"take{i}.bvh", frames + i)
            for i in range(count)]


def outputs(root: Path) -> dict[str, int]:
    """Every file under ``root`` (hidden temporaries included) and its mtime."""
    return {p.relative_to(root).as_posix(): p.stat().st_mtime_ns for p in root.rglob("*") if p.is_file()}


def test_batch_with_bad_files_renders_the_rest(tmp_path):
    src, out = tmp_path / "in", tmp_path / "out"
    good = dataset(src, 3)
    (src / "s1" / "broken.bvh").write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n}\n")
    write_bvh(src / "empty.bvh", rows=[])
    result = bvhrender("batch", str(src), "-o", str(out), "--jobs", "2", "--report", str(tmp_path / "run.json"), *SIZE)
    assert result.returncode == 1, result.stderr
    assert f"{src / 's1' / 'broken.bvh'}:4:" in result.stderr  # file:line: reason
    assert "rendered 3, skipped 0, failed 2" in result.stderr
    assert "Traceback" not in result.stderr
    assert sorted(outputs(out)) == sorted(str(p.relative_to(src).with_suffix(".mp4").as_posix()) for p in good)
    doc = json.loads((tmp_path / "run.json").read_text())
    by_name = {Path(r["input"]).name: r for r in doc["files"]}
    assert by_name["broken.bvh"]["status"] == "failed" and ":4:" in by_name["broken.bvh"]["error"]
    assert by_name["empty.bvh"]["status"] == "failed" and "no frames" in by_name["empty.bvh"]["error"]
    for p in good:
        r = by_name[p.name]
        assert r["status"] == "rendered" and r["error"] is None and r["seconds"] > 0
        assert r["frames"] == int(p.read_text().split("Frames: ")[1].split()[0])
        assert Path(r["output"]).is_file()
    assert doc["summary"]["rendered"] == 3 and doc["summary"]["failed"] == 2


def test_shards_cover_the_dataset_then_resume_skips_them(tmp_path):
    """Shard 0/2, then shard 1/2 with ``--skip-existing`` (which would skip a file rendered by
    both, so none is), then the whole set with ``--skip-existing``: nothing left to do, and no
    output touched again (mtimes)."""
    src, out = tmp_path / "in", tmp_path / "out"
    files = {p.relative_to(src) for p in dataset(src, 6)}

    def run(*args: str) -> dict[Path, str]:
        report = tmp_path / "run.json"
        result = bvhrender("batch", str(src), "-o", str(out), "--jobs", "2", "--format", "png", "--skip-existing",
                           "--report", str(report), *SIZE, *args)
        assert result.returncode == 0, result.stderr
        return {Path(r["input"]).relative_to(src): r["status"] for r in json.loads(report.read_text())["files"]}

    shard0 = run("--shard", "0/2")
    assert set(shard0.values()) == {"rendered"} and 0 < len(shard0) < len(files)
    assert {Path(name).parent for name in outputs(out)} == {f.with_suffix("") for f in shard0}
    first = outputs(out)
    shard1 = run("--shard", "1/2")
    assert set(shard1.values()) == {"rendered"} and set(shard0) | set(shard1) == files
    second = outputs(out)
    assert {k: second[k] for k in first} == first  # shard 1 did not touch shard 0's frames
    assert run() == {f: "skipped" for f in files}
    assert outputs(out) == second
    frames = sorted(name for name in second if name.startswith("s0/take0/"))
    assert frames == [f"s0/take0/{batch.DONE_MARKER}"] + [f"s0/take0/{i:05d}.png" for i in range(5)]


def test_edited_capture_renders_again(tmp_path):
    src, out = tmp_path / "in", tmp_path / "out"
    a, b = dataset(src, 2)
    assert bvhrender("batch", str(src), "-o", str(out), "--jobs", "1", *SIZE).returncode == 0
    before = outputs(out)
    edited = max(before.values()) + 1_000_000_000  # as if saved a second after the renders
    os.utime(a, ns=(edited, edited))
    result = bvhrender("batch", str(src), "-o", str(out), "--skip-existing", "--jobs", "1", *SIZE)
    assert "rendered 1, skipped 1, failed 0" in result.stderr
    after = outputs(out)
    changed = {k for k in after if after[k] != before[k]}
    assert changed == {a.relative_to(src).with_suffix(".mp4").as_posix()}


def test_ctrl_c_leaves_only_complete_outputs(tmp_path):
    """SIGINT to the whole process group, as a terminal sends it, mid-run: exit 130, no
    temporary files; a resumed run finishes the rest without touching what was done."""
    src, out = tmp_path / "in", tmp_path / "out"
    files = dataset(src, 8, frames=120)
    proc = subprocess.Popen([sys.executable, "-m", "bvhrender", "batch", str(src), "-o", str(out), "--jobs", "2",
                             *SIZE],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not any(p.suffix == ".mp4" and not p.name.startswith(".")
                                                  for p in out.rglob("*")):
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGINT)
    _, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 130, stderr
    done = outputs(out)
    assert 0 < len(done) < len(files), "interrupt came too late to test anything"
    assert all(not Path(name).name.startswith(".") for name in done), done  # no temporaries
    assert all(Path(name).suffix == ".mp4" for name in done)
    resumed = bvhrender("batch", str(src), "-o", str(out), "--skip-existing", "--jobs", "2", *SIZE)
    assert f"rendered {len(files) - len(done)}, skipped {len(done)}, failed 0" in resumed.stderr
    after = outputs(out)
    assert {k: after[k] for k in done} == done
    assert len(after) == len(files)


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="finds the worker through Linux's /proc")
def test_a_worker_that_dies_fails_only_its_file(tmp_path):
    """SIGKILL the worker while it renders the longest file: that file is reported failed, a
    fresh worker renders the others."""
    src, out = tmp_path / "in", tmp_path / "out"
    write_bvh(src / "big.bvh", 3000)
    small = dataset(src, 2)
    report = tmp_path / "run.json"
    proc = subprocess.Popen([sys.executable, "-m", "bvhrender", "batch", str(src), "-o", str(out), "--jobs", "1",
                             "--report", str(report), *SIZE], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not list(out.glob(".big.mp4.tmp-*")) and time.monotonic() < deadline:  # the encoder has started
        time.sleep(0.01)
    children = Path(f"/proc/{proc.pid}/task/{proc.pid}/children").read_text().split()
    workers = [pid for pid in children if b"spawn_main" in Path(f"/proc/{pid}/cmdline").read_bytes()]
    assert len(workers) == 1
    os.kill(int(workers[0]), signal.SIGKILL)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 1, stderr
    records = {Path(r["input"]).name: r for r in json.loads(report.read_text())["files"]}
    assert records["big.bvh"]["status"] == "failed" and "worker process died" in records["big.bvh"]["error"]
    assert all(records[p.name]["status"] == "rendered" for p in small)
    assert not (out / "big.mp4").exists()


# -- folders, usage errors, the report --------------------------------------------------------------
def empty_folders(root: Path) -> list[str]:
    return sorted(d.relative_to(root).as_posix() for d in root.rglob("*") if d.is_dir() and not any(d.iterdir()))


@pytest.mark.parametrize("fmt", ["png", "mp4"])
def test_failed_files_leave_no_empty_folders(tmp_path, fmt):
    src, out = tmp_path / "in", tmp_path / "out"
    write_bvh(src / "ok" / "good.bvh", 4)
    (src / "a").mkdir(parents=True)
    (src / "a" / "bad.bvh").write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n}\n")
    write_bvh(src / "zero.bvh", rows=[])
    result = bvhrender("batch", str(src), "-o", str(out), "--format", fmt, "--jobs", "2", *SIZE)
    assert result.returncode == 1, result.stderr
    assert "rendered 1, skipped 0, failed 2" in result.stderr
    assert empty_folders(out) == []
    assert sorted(p.name for p in out.iterdir()) == ["ok"]


def test_a_failed_render_removes_the_folder_batch_made(tmp_path, monkeypatch):
    clip = write_bvh(tmp_path / "take.bvh", 4)
    out = tmp_path / "out" / "deep" / "take.mp4"
    (tmp_path / "out").mkdir()

    def broken(*args, **kwargs):
        assert out.parent.is_dir()  # made before rendering
        raise batch.OutputError("ffmpeg said no")

    monkeypatch.setattr(batch, "render", broken)
    record = batch._render_job(Job(str(clip), str(out)), batch.RenderOptions(), "auto", None, None)
    assert record.status == "failed" and "ffmpeg said no" in record.error
    assert [p.name for p in (tmp_path / "out").iterdir()] == []  # out/deep removed, out (not batch's) kept


@pytest.mark.parametrize("args, option", [(["--shard", "2/2"], "--shard"), (["--shard", "x"], "--shard"),
                                          (["--size", "161x120"], "--size")])
def test_usage_errors_exit_2(tmp_path, args, option):
    write_bvh(tmp_path / "in" / "take.bvh", 4)
    result = bvhrender("batch", str(tmp_path / "in"), "-o", str(tmp_path / "out"), *args)
    assert result.returncode == 2, result.stderr
    errors = [line for line in result.stderr.splitlines() if line.startswith("Error:")]
    assert len(errors) == 1 and f"'{option}'" in errors[0], result.stderr
    assert "Traceback" not in result.stderr and not (tmp_path / "out").exists()


def test_odd_size_is_fine_for_png(tmp_path):
    write_bvh(tmp_path / "in" / "take.bvh", 3)
    result = bvhrender("batch", str(tmp_path / "in"), "-o", str(tmp_path / "out"), "--format", "png",
                       "--size", "33x21")
    assert result.returncode == 0, result.stderr


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="needs /proc, where nobody can create files")
def test_unwritable_report_fails_before_any_work(tmp_path):
    write_bvh(tmp_path / "in" / "take.bvh", 4)
    result = bvhrender("batch", str(tmp_path / "in"), "-o", str(tmp_path / "out"),
                       "--report", "/proc/bvhrender-run.json", *SIZE)
    assert result.returncode == 1
    assert "/proc" in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "out").exists()
