"""``bvhrender batch``: real runs (EGL on llvmpipe, the bundled ffmpeg) over tiny synthetic
captures, through ``batch.run`` in-process (signals and killed processes: test_batch_processes.py)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bvhrender import batch, dataset, files
from bvhrender.batch import Record, Summary, plan, worker, write_report
from bvhrender.errors import OptionError, OutputError, RenderError
from bvhrender.options import ReadOptions, RenderOptions

from batch_runs import BROKEN, LATIN1, SMALL, dataset_of, empty_folders, frames_of, run, statuses, temporaries, tree
from bvh_synth import write_bvh
from conftest import assert_one_line_error, decode, run_bvhrender
from motion_synth import mdm_results, t2m_walk


# -- the report ------------------------------------------------------------------------------------
def test_report_and_summary(tmp_path):
    records = [Record("a.bvh", "a.mp4", "rendered", None, 100, 1.5),
               Record("b.bvh", "b.mp4", "failed", "b.bvh:3: bad", 0, 0.1),
               Record("c.bvh", "c.mp4", "skipped")]
    summary = Summary.of(records, seconds=2.0)
    assert (summary.rendered, summary.failed, summary.skipped, summary.frames) == (1, 1, 1, 100)
    assert summary.fps == 50.0
    assert summary.line().startswith("rendered 1, skipped 1, failed 1 in 2.0 s")
    write_report(tmp_path / "run.json", records, summary)
    doc = json.loads((tmp_path / "run.json").read_text())
    old = {"input": "b.bvh", "output": "b.mp4", "status": "failed", "error": "b.bvh:3: bad", "frames": 0,
           "seconds": 0.1}  # the first report's fields, as they were: the gallery's details only add to them
    assert {key: doc["files"][1][key] for key in old} == old
    assert doc["files"][1]["joints"] is None and "rel_output" not in doc["files"][1]
    assert doc["summary"]["failed"] == 1 and doc["summary"]["frames_per_second"] == 50.0
    assert [p.name for p in tmp_path.iterdir()] == ["run.json"]


FULL_DISK = """
import resource, sys
from bvhrender.batch import Record, Summary, write_report
from bvhrender.errors import OutputError
resource.setrlimit(resource.RLIMIT_FSIZE, (200, resource.getrlimit(resource.RLIMIT_FSIZE)[1]))
records = [Record(f"in/{i}.bvh", f"out/{i}.mp4", "rendered", None, 10, 0.1) for i in range(50)]
try:
    write_report(sys.argv[1], records, Summary.of(records, 1.0))
except OutputError as e:
    print(e)
"""


@pytest.mark.parametrize("case", ["full disk", "not a folder"])
def test_a_report_that_cannot_be_written_is_an_output_error(tmp_path, case):
    """A full disk (a file-size limit stands in: the write fails half way) or a path through a
    file: ``OutputError`` naming the report, no temporary left, an old report kept."""
    if case == "full disk":
        report = tmp_path / "run.json"
        report.write_text("old")
        done = subprocess.run([sys.executable, "-c", FULL_DISK, str(report)], capture_output=True, text=True)
        assert str(report) in done.stdout and "Traceback" not in done.stderr, (done.stdout, done.stderr)
        assert report.read_text() == "old"
    else:
        (tmp_path / "file").write_text("x")
        with pytest.raises(OutputError, match="file/run.json"):
            write_report(tmp_path / "file" / "run.json", [], Summary.of([], 1.0))
    assert temporaries(tmp_path) == []


# -- usage errors: before any work -------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, field", [
    ({"pattern": "../*.bvh"}, "glob"), ({"pattern": "/tmp/*.bvh"}, "glob"), ({"pattern": ""}, "glob"),
    ({"shard": "2/2"}, "shard"), ({"shard": (2, 2)}, "shard"), ({"shard": (0,)}, "shard"), ({"shard": "x"}, "shard"),
    ({"options": RenderOptions(width=97, height=72)}, "size"), ({"fmt": "avi"}, "format"),
    ({"jobs": 0}, "jobs"), ({"device": "gpu"}, "device"), ({"device": -1}, "device"), ({"device": 10**6}, "device"),
    ({"report": "IN"}, "report"), ({"report": "IN/missing/run.json"}, "report"),
    ({"report": "IN/take.bvh"}, "report"), ({"report": "OUT/take.mp4"}, "report"),
    # a gallery's page, a poster, the runs' records (a poster or a record an earlier --gallery left)
    ({"report": "OUT/index.html", "gallery": True}, "report"), ({"report": "OUT/take.poster.png"}, "report"),
    ({"report": "OUT/.bvhrender/r.json"}, "report"),
])
def test_usage_errors_come_before_any_work(tmp_path, kwargs, field):
    src, out = tmp_path / "in", tmp_path / "out"
    write_bvh(src / "take.bvh", 3)
    if field == "report" and "OUT" in kwargs["report"]:  # the folder is there; only the report's name is wrong
        Path(kwargs["report"].replace("OUT", str(out))).parent.mkdir(parents=True)
    before = tree(tmp_path)
    kwargs = {k: v.replace("IN", str(src)).replace("OUT", str(out)) if k == "report" else v for k, v in kwargs.items()}
    with pytest.raises(OptionError) as error:
        batch.run(src, out, kwargs.pop("options", SMALL), **kwargs)
    assert error.value.field == field
    assert tree(tmp_path) == before


# -- where outputs go -------------------------------------------------------------------------------
def test_outputs_always_land_inside_the_output_folder(tmp_path):
    """``..bvh`` would have become ``OUT/...mp4`` or ``OUT/..`` plus a suffix: now a failed record."""
    src, out = tmp_path / "in", tmp_path / "out"
    write_bvh(src / "..bvh", 3)
    write_bvh(src / "a" / "..bvh", 3)
    write_bvh(src / "take.bvh", 3)
    outside = tree(tmp_path)
    result = run(src, out)
    assert statuses(result) == {"..bvh": "failed", "a/..bvh": "failed", "take.bvh": "rendered"}
    assert result["..bvh"]["output"] is None and "no output name" in result["..bvh"]["error"]
    after = tree(tmp_path)
    assert {k: v for k, v in after.items() if not k.startswith("out/") and k != "report.json"} == outside
    assert sorted(tree(out)) == ["take.mp4"]


def test_captures_under_an_output_folder_inside_the_input_folder_are_left_out(tmp_path):
    src = tmp_path / "data"
    write_bvh(src / "take.bvh", 3)
    write_bvh(src / "renders" / "copied.bvh", 3)  # in the output folder: not a capture of this dataset
    result = run(src, src / "renders")
    assert statuses(result) == {"take.bvh": "rendered"}
    assert sorted(tree(src / "renders")) == ["copied.bvh", "take.mp4"]


def test_collisions_are_failed_over_the_whole_dataset_and_never_rendered(tmp_path):
    """``x.bvh`` and ``x.BVH`` both make ``x.mp4``: each is a failed record naming the other, in
    an unsharded run and in each shard, though they fall in different shards."""
    src, out = tmp_path / "in", tmp_path / "out"
    for name in ["x.bvh", "x.BVH", "y.bvh"]:
        write_bvh(src / name, 3)
    assert dataset.in_shard("x.bvh", 0, 2) != dataset.in_shard("x.BVH", 0, 2)  # in different shards
    result = run(src, out, pattern="*")
    assert statuses(result) == {"x.BVH": "failed", "x.bvh": "failed", "y.bvh": "rendered"}
    assert str(src / "x.BVH") in result["x.bvh"]["error"] and str(src / "x.bvh") in result["x.BVH"]["error"]
    for k in (0, 1):
        shard = run(src, out, pattern="*", shard=(k, 2))
        assert {name: s for name, s in statuses(shard).items() if name.startswith("x.")} == \
            {name: "failed" for name in ["x.bvh", "x.BVH"] if dataset.in_shard(name, k, 2)}
    assert sorted(tree(out)) == ["y.mp4"]


def test_an_output_that_would_replace_an_input_is_refused(tmp_path):
    """Rendering into the input folder with ``--glob '**/*'``: ``a.bvh``'s frames would replace
    ``a/00000.png``, which is one of the inputs."""
    src = tmp_path / "data"
    write_bvh(src / "a.bvh", 3)
    (src / "a").mkdir()
    (src / "a" / "00000.png").write_bytes(b"an input")
    result = run(src, src, pattern="**/*", fmt="png")
    assert result["a.bvh"]["status"] == "failed" and "would replace the input" in result["a.bvh"]["error"]
    assert str(src / "a" / "00000.png") in result["a.bvh"]["error"]
    assert (src / "a" / "00000.png").read_bytes() == b"an input"
    assert sorted(tree(src)) == ["a.bvh", "a/00000.png"]  # a/00000.png's own failed render left nothing


@pytest.mark.parametrize("fmt", ["mp4", "png"])
def test_a_failing_re_render_never_removes_the_old_output(tmp_path, fmt):
    src, out = tmp_path / "in", tmp_path / "out"
    take = write_bvh(src / "take.bvh", 4)
    assert statuses(run(src, out, fmt=fmt)) == {"take.bvh": "rendered"}
    before = {name: (out / name).read_bytes() for name in tree(out)}
    take.write_text(BROKEN)
    later = max(tree(out).values()) + 10**9
    os.utime(take, ns=(later, later))  # edited after the render: due again even with skip_existing
    result = run(src, out, fmt=fmt, skip_existing=True)
    assert result["take.bvh"]["status"] == "failed" and ":4:" in result["take.bvh"]["error"]
    assert {name: (out / name).read_bytes() for name in tree(out)} == before


def test_a_name_that_is_not_utf8_renders_in_its_shard(tmp_path):
    """Sharding hashes the name's own bytes (it once crashed encoding them as UTF-8); where
    each of these names falls is pinned."""
    src, out = tmp_path / "in", tmp_path / "out"
    for name in [f"{LATIN1}.bvh", "walks/run.bvh", "d.bvh"]:
        write_bvh(src / name, 3)
    shard0, shard1 = run(src, out, shard="0/2"), run(src, out, shard=(1, 2))
    assert statuses(shard0) == {"d.bvh": "rendered"}
    assert statuses(shard1) == {f"{LATIN1}.bvh": "rendered", "walks/run.bvh": "rendered"}
    assert (out / f"{LATIN1}.mp4").is_file()
    assert os.fsencode(f"{LATIN1}.mp4") in os.listdir(os.fsencode(out))


def test_dead_runs_leftovers_are_swept_and_no_one_elses(tmp_path):
    """A temporary of a process that has ended goes, even where the file is skipped as up to
    date; this live process's, and another host's (sixteen shards may share the output
    folder), stay."""
    src, out = tmp_path / "in", tmp_path / "out"
    write_bvh(src / "take.bvh", 3)
    assert statuses(run(src, out)) == {"take.bvh": "rendered"}
    make = "import sys; from bvhrender import files; p = files.temp_path(sys.argv[1], '.mp4'); p.touch(); print(p)"
    dead = Path(subprocess.run([sys.executable, "-c", make, str(out / "take.mp4")], capture_output=True, text=True,
                               check=True).stdout.strip())
    live = files.temp_path(out / "take.mp4", ".mp4")
    live.touch()
    host = dead.name.split(".bvhrender-tmp.")[1].split(".")[0]
    foreign = dead.with_name(dead.name.replace(host, "0" * 8 if host != "0" * 8 else "1" * 8))
    foreign.touch()
    assert dead.is_file()
    assert statuses(run(src, out, skip_existing=True)) == {"take.bvh": "skipped"}
    assert not dead.exists() and live.is_file() and foreign.is_file()
    live.unlink()


# -- the behaviours kept -------------------------------------------------------------------------------
def test_bad_files_are_reported_and_the_rest_rendered(tmp_path):
    src, out = tmp_path / "in", tmp_path / "out"
    good = dataset_of(src, 3)
    (src / "s1" / "broken.bvh").write_text(BROKEN)
    write_bvh(src / "empty.bvh", rows=[])
    write_bvh(src / "50%.bvh", 3)  # a '%' in a name is itself
    settled: list[Record] = []
    planned: list[int] = []
    summary = batch.run(src, out, SMALL, jobs=2, report=tmp_path / "run.json", on_record=settled.append,
                        on_plan=planned.append)
    assert (summary.rendered, summary.failed, summary.skipped) == (4, 2, 0)
    assert planned == [6] and len(settled) == 6
    assert summary.frames == sum(frames_of(p) for p in good) + 3
    by_name = {Path(r["input"]).name: r for r in json.loads((tmp_path / "run.json").read_text())["files"]}
    assert by_name["broken.bvh"]["error"].startswith(f"{src / 's1' / 'broken.bvh'}:4:")  # file:line: reason
    assert "no frames" in by_name["empty.bvh"]["error"]
    assert by_name["50%.bvh"]["output"] == str(out / "50%.mp4") and (out / "50%.mp4").is_file()
    for p in good:
        assert by_name[p.name]["status"] == "rendered" and by_name[p.name]["frames"] == frames_of(p)
    assert sorted(tree(out)) == sorted([*(p.relative_to(src).with_suffix(".mp4").as_posix() for p in good), "50%.mp4"])
    assert empty_folders(out) == []


@pytest.mark.parametrize("fmt", ["mp4", "png"])
def test_skip_existing_renders_only_what_is_new_or_edited(tmp_path, fmt):
    src, out = tmp_path / "in", tmp_path / "out"
    a, b = dataset_of(src, 2)
    assert set(statuses(run(src, out, fmt=fmt, jobs=2)).values()) == {"rendered"}
    before = tree(out)
    edited = max(before.values()) + 10**9  # as if saved a second after the renders
    os.utime(a, ns=(edited, edited))
    result = run(src, out, fmt=fmt, skip_existing=True)
    assert statuses(result) == {a.relative_to(src).as_posix(): "rendered", b.relative_to(src).as_posix(): "skipped"}
    after = tree(out)
    changed = {Path(k).parent.as_posix() if fmt == "png" else k for k in after if after[k] != before.get(k)}
    assert changed == {a.relative_to(src).with_suffix(".mp4" if fmt == "mp4" else "").as_posix()}


def test_odd_sizes_are_fine_for_png(tmp_path):
    src, out = tmp_path / "in", tmp_path / "out"
    write_bvh(src / "take.bvh", 2)
    assert statuses(run(src, out, fmt="png", options=RenderOptions(width=33, height=21))) == {"take.bvh": "rendered"}
    assert sorted(tree(out)) == ["take/00000.png", "take/00001.png"]


def test_a_renderer_that_cannot_start_fails_the_run_in_one_line(tmp_path, monkeypatch):
    src, out = tmp_path / "in", tmp_path / "out"
    dataset_of(src, 2)
    monkeypatch.setenv("BVHRENDER_DEVICE", "99")  # the workers inherit it: there is no such EGL device
    with pytest.raises(RenderError) as error:
        batch.run(src, out, SMALL, jobs=2)
    assert "99" in str(error.value) and "\n" not in str(error.value)
    assert not out.exists()


# -- files of several samples (MDM's results.npy) ------------------------------------------------------
TINY = RenderOptions(width=64, height=48)
LENGTHS = [6, 4, 2]  # mdm_results(frames=6) trims sample i to 6 - 2 * (i % 3) frames


def samples_dataset(src: Path, samples: int = 3) -> Path:
    """``src/gen/results.npy``: an MDM results file of ``samples`` short captioned samples."""
    (src / "gen").mkdir(parents=True)
    np.save(src / "gen" / "results.npy", mdm_results(samples=samples, repetitions=1, frames=6))
    return src / "gen" / "results.npy"


def rows(src: Path, out: Path, **kwargs) -> list[dict]:
    """The report's rows of a ``batch.run`` over ``src``'s NumPy files, in order."""
    report = src.parent / "report.json"
    batch.run(src, out, kwargs.pop("options", TINY), pattern="**/*.npy", jobs=1, report=report, **kwargs)
    return json.loads(report.read_text())["files"]


def test_the_readings_own_files_among_the_motions_are_no_inputs(tmp_path):
    """HumanML3D keeps Mean.npy and Std.npy beside its folders of vectors: given as --mean and
    --std they are the reading's, not two failed captures (the run exited 1)."""
    from motion_synth import encode_features

    src, out = tmp_path / "HumanML3D", tmp_path / "out"
    (src / "new_joint_vecs").mkdir(parents=True)
    feats = encode_features(t2m_walk(6).astype(np.float64), np.zeros(6))
    np.save(src / "new_joint_vecs" / "000001.npy", feats)
    np.save(src / "Mean.npy", np.zeros(263))
    np.save(src / "Std.npy", np.ones(263))
    found = rows(src, out, read=ReadOptions(mean=str(src / "Mean.npy"), std=str(src / "Std.npy")))
    assert [(Path(r["input"]).name, r["status"]) for r in found] == [("000001.npy", "rendered")]


def test_a_samples_file_is_a_record_and_an_output_per_sample(tmp_path):
    src, out = tmp_path / "in", tmp_path / "out"
    results = samples_dataset(src)
    np.save(src / "walk.npy", t2m_walk(5))  # one motion beside it: one record, as before
    np.save(src / "stack.npy", mdm_results(samples=2, repetitions=1, frames=5)["motion"])  # a plain (N, J, 3, F)
    found = rows(src, out, options=TINY.replace(contacts=True))
    assert [(Path(r["input"]).name, r["sample"]) for r in found] == \
        [("results.npy", "00"), ("results.npy", "01"), ("results.npy", "02"), ("stack.npy", "00"),
         ("stack.npy", "01"), ("walk.npy", None)]
    for i, row in enumerate(found[:3]):
        assert row["input"] == str(results) and row["status"] == "rendered"
        assert row["output"] == str(out / "gen" / f"results_{i:02d}.mp4")
        assert row["frames"] == row["clip_frames"] == LENGTHS[i] == len(decode(row["output"])[1])
        assert row["caption"] == f"a person walks forward, take {i}" and row["fps"] == 20
        assert row["joints"] == 22 and row["skeleton"].startswith("t2m") and row["camera"] == "fit"
        assert row["contacts"]["feet"] and row["seconds"] > 0
    assert [(r["frames"], r["caption"]) for r in found[3:]] == [(5, None)] * 3
    assert found[5]["output"] == str(out / "walk.mp4")
    assert sorted(tree(out)) == ["gen/results_00.mp4", "gen/results_01.mp4", "gen/results_02.mp4",
                                 "stack_00.mp4", "stack_01.mp4", "walk.mp4"]


@pytest.mark.parametrize("fmt", ["mp4", "png"])
def test_skip_existing_skips_a_samples_file_only_when_every_output_is_there_and_newer(tmp_path, fmt):
    src, out = tmp_path / "in", tmp_path / "out"
    results = samples_dataset(src)
    assert [r["status"] for r in rows(src, out, fmt=fmt)] == ["rendered"] * 3
    first = "gen/results_01.mp4" if fmt == "mp4" else "gen/results_01/00000.png"
    assert len(tree(out)) == (3 if fmt == "mp4" else sum(LENGTHS)) and first in tree(out)
    before = tree(out)
    again = rows(src, out, fmt=fmt, skip_existing=True)
    assert [(r["status"], r["sample"]) for r in again] == [("skipped", "00"), ("skipped", "01"), ("skipped", "02")]
    assert [r["output"] for r in again] == [str(out / "gen" / (f"results_{i:02d}" + (".mp4" if fmt == "mp4" else
                                            "/%05d.png"))) for i in range(3)]
    assert tree(out) == before  # nothing rendered
    edited = max(before.values()) + 10**9  # as if saved a second after the renders
    os.utime(results, ns=(edited, edited))
    assert [r["status"] for r in rows(src, out, fmt=fmt, skip_existing=True)] == ["rendered"] * 3
    (out / first).unlink()  # one sample's output (a sequence's first frame) gone: the file renders again
    assert [r["status"] for r in rows(src, out, fmt=fmt, skip_existing=True)] == ["rendered"] * 3
    assert (out / first).is_file() and temporaries(out) == []


def test_numbered_outputs_are_checked_for_clashes_before_any_work(tmp_path):
    """``results.npy``'s second sample goes to ``results_01.mp4``, which is ``results_01.npy``'s
    own output: both fail, each naming the other, and neither renders."""
    src, out = tmp_path / "in", tmp_path / "out"
    samples_dataset(src, samples=2)
    np.save(src / "gen" / "results_01.npy", t2m_walk(4))
    np.save(src / "gen" / "other.npy", t2m_walk(4))
    found = {Path(r["input"]).name: r for r in rows(src, out)}
    assert {name: r["status"] for name, r in found.items()} == \
        {"other.npy": "rendered", "results.npy": "failed", "results_01.npy": "failed"}
    assert str(out / "gen" / "results_01.mp4") in found["results.npy"]["error"]
    assert str(src / "gen" / "results_01.npy") in found["results.npy"]["error"]
    assert str(src / "gen" / "results.npy") in found["results_01.npy"]["error"]
    assert sorted(tree(out)) == ["gen/other.mp4"]


def test_a_samples_file_changed_since_the_plan_fails_before_writing(tmp_path):
    """The plan named three outputs; the file now holds one motion, whose output was never
    checked: its worker fails it, before any rendering."""
    results = samples_dataset(tmp_path)
    job = plan.Job(str(results), str(tmp_path / "results.mp4"), 0, parts=("00", "01", "02"))
    np.save(results, t2m_walk(4))
    (record,) = worker._render(job, TINY, ReadOptions(), renderer=None, conn=None)
    assert record.status == "failed" and "holds one motion now but held 3 samples" in record.error
    assert sorted(p.name for p in tmp_path.iterdir()) == ["gen"]


def test_a_samples_file_that_fails_is_one_record_and_in_a_grid_one_output(tmp_path):
    src, out = tmp_path / "in", tmp_path / "out"
    results = samples_dataset(src)
    for layout in ("grid", "overlay"):
        together = rows(src, out / layout, options=TINY.replace(layout=layout))
        assert [(r["status"], r["sample"], r["output"]) for r in together] == \
            [("rendered", None, str(out / layout / "gen" / "results.mp4"))]
    assert sorted(tree(out)) == ["grid/gen/results.mp4", "overlay/gen/results.mp4"]
    data = mdm_results(samples=3, repetitions=1, frames=6)
    np.save(results, {**data, "lengths": np.array([6, 0, 2])})  # a sample of no frames: the file is bad
    (failed,) = rows(src, tmp_path / "out2")
    assert failed["status"] == "failed" and failed["error"].startswith(f"{results}: lengths must be")
    assert not (tmp_path / "out2").exists() or tree(tmp_path / "out2") == {}


# -- the command line ------------------------------------------------------------------------------
def test_cli_batch_reports_failures_and_the_summary(tmp_path):
    src, out = tmp_path / "in", tmp_path / "out"
    write_bvh(src / "take.bvh", 3)
    (src / "broken.bvh").write_text(BROKEN)
    result = run_bvhrender("batch", src, "-o", out, "--size", "96x72", "--jobs", "1")
    assert result.returncode == 1 and "Traceback" not in result.stderr, result.stderr
    assert f"{src / 'broken.bvh'}:4:" in result.stderr and "rendered 1, skipped 0, failed 1" in result.stderr
    assert sorted(tree(out)) == ["take.mp4"]


def test_cli_batch_says_a_samples_files_warning_once_and_counts_its_samples(tmp_path):
    src = tmp_path / "in"
    samples_dataset(src)
    (tmp_path / "music").mkdir()
    result = run_bvhrender("batch", src, "-o", tmp_path / "out", "--glob", "**/*.npy", "--size", "64x48", "-j", 1,
                           "--audio-dir", tmp_path / "music")
    assert result.returncode == 0, result.stderr
    assert result.stderr.count("no sound track") == 1 and "rendered 3, skipped 0, failed 0" in result.stderr


def test_cli_batch_says_which_shard_had_no_files(tmp_path):
    """A shard that none of the matching files falls in says so, not that none match."""
    src = tmp_path / "in"
    write_bvh(src / "take.bvh", 3)
    empty = "1/2" if dataset.in_shard("take.bvh", 0, 2) else "0/2"
    result = run_bvhrender("batch", src, "-o", tmp_path / "out", "--shard", empty, "--size", "64x48")
    assert result.returncode == 0, result.stderr
    assert f"none match **/*.bvh under {src} in shard {empty}" in result.stderr


@pytest.mark.parametrize("args, flag", [(["--glob", "../*.bvh"], "--glob"), (["--shard", "2/2"], "--shard"),
                                        (["--size", "97x72"], "--size")])
def test_cli_batch_usage_errors_exit_2_naming_the_flag(tmp_path, args, flag):
    write_bvh(tmp_path / "in" / "take.bvh", 3)
    result = run_bvhrender("batch", tmp_path / "in", "-o", tmp_path / "out", *args)
    assert_one_line_error(result, flag, status=2)
    assert not (tmp_path / "out").exists()
