"""``check``: stored settings (untrusted input), golden sets written as one step, JUnit; then real
runs in-process (EGL on llvmpipe): an unchanged clip passes, a joint turned a few degrees fails
with evidence, a folder of clips keeps its golden sets and evidence inside the folders given."""

from __future__ import annotations

import contextlib
import json
import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from bvhrender import check, golden
from bvhrender.check import ClipResult, FrameResult, Settings
from bvhrender.errors import BVHRenderError, OptionError, OutputError, RenderError
from bvhrender.options import ReadOptions, RenderOptions

from bvh_synth import column, motion, write_bvh
from conftest import assert_one_line_error, run_bvhrender

W, H = 160, 120  # the size the moved-joint test is calibrated at (the foot moves a few pixels)
FRAMES = 40  # walking in place, so the figure fills the frame
SIZE = {"width", "height"}


def in_place(joint: str | None = None, degrees: float = 0.0) -> list[list[float]]:
    rows = motion(FRAMES, stride=0.0)
    for row in rows:
        if joint:
            row[column(joint, "Z")] += degrees
    return rows


def turned(path: Path, joint: str = "LeftUpLeg", degrees: float = 4.0) -> Path:
    """The capture with one joint turned sideways by ``degrees`` in every frame."""
    return write_bvh(path, rows=in_place(joint, degrees))


def given(frames: tuple[int, ...] | None = None, tolerance: float | None = None, **fields) -> Settings:
    """Settings as the command line gives them: small, plus ``fields``."""
    return Settings(RenderOptions(width=W, height=H, **fields), ReadOptions(), frames, tolerance)


def run(clips: Path, gdir: Path, settings: Settings | None = None, explicit: set[str] = SIZE, *,
        failures: Path, **kw) -> list[ClipResult]:
    return check.run(clips, gdir, settings or given(), explicit, failures=failures, **kw)


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder``, hidden ones too, by relative path."""
    return {os.path.relpath(os.path.join(d, n), folder): Path(d, n).read_bytes()
            for d, _, names in os.walk(folder) for n in names}


@contextlib.contextmanager
def disk_full_after(size: int):
    """Writes past ``size`` bytes fail with EFBIG, as on a full disk (a real failure, no mocks)."""
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    old = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (size, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))
        signal.signal(signal.SIGXFSZ, old)


# -- stored settings -----------------------------------------------------------------------------
def test_stored_settings_yield_only_to_explicit_options():
    stored = Settings(RenderOptions(style="points", width=320, height=240), ReadOptions("add"), (0, 10), 0.01)
    other = Settings(RenderOptions(style="sticks", width=64, height=48), ReadOptions("auto"), None, 0.5)
    assert stored.merged(other, set()) == stored
    assert stored.merged(other, {"style", "positions", "tolerance"}) == Settings(
        RenderOptions(style="sticks", width=320, height=240), ReadOptions("auto"), (0, 10), 0.5)
    assert stored.merged(Settings(frames=(5,)), set()).frames == (5,)


def test_settings_round_trip_through_the_folder(tmp_path):
    settings = Settings(RenderOptions(style="points", width=16, height=16, start="0.5s", fps=24), ReadOptions("add"),
                        (3, 0), 0.01)
    assert settings.frames == (0, 3)  # sorted, as the file lists them
    golden.write(tmp_path / "g", settings, [np.zeros((16, 16, 3), np.uint8)] * 2)
    assert sorted(os.listdir(tmp_path / "g")) == ["frame_00000.png", "frame_00003.png", "options.json"]
    assert golden.read(tmp_path / "g") == settings
    assert golden.read(tmp_path / "nowhere") is None


def test_an_older_file_holding_only_positions_is_read_with_default_readings(tmp_path):
    (tmp_path / golden.OPTIONS_FILE).write_text(json.dumps(older(positions="add")))
    assert golden.read(tmp_path).read == ReadOptions(positions="add")


def test_one_view_given_replaces_several_stored_and_back():
    stored = Settings(RenderOptions(views="front,side"), frames=(0,))
    one = stored.merged(Settings(RenderOptions(view="top")), {"view"})
    assert (one.options.view, one.options.views) == ("top", None)
    assert one.merged(Settings(RenderOptions(views="front,top")), {"views"}).options.views == ("front", "top")


@pytest.mark.parametrize("field, value", [("frames", (-1,)), ("frames", ()), ("frames", (1.5,)),
                                          ("tolerance", 1.5), ("tolerance", "high"), ("tolerance", float("nan"))])
def test_given_settings_are_validated_naming_the_field(field, value):
    with pytest.raises(OptionError) as e:
        Settings(**{field: value})
    assert e.value.field == field


GOOD = Settings(RenderOptions(width=W, height=H), frames=(0, 13)).to_dict()


def doc(**changes) -> dict:
    """A good stored file with ``changes`` (``options_width`` changes an option, ``read_key``
    a reading option)."""
    out = json.loads(json.dumps(GOOD))
    for key, value in changes.items():
        part, _, name = key.partition("_")
        if part in ("options", "read") and name:
            out[part][name] = value
        else:
            out[key] = value
    return out


def older(**changes) -> dict:
    """A good stored file as written before ``read``: only its ``positions``, as a key of its own."""
    out = {k: v for k, v in doc(**changes).items() if k != "read"}
    return {"positions": "auto", **out}


BAD_FILES = {
    "negative frame": (doc(frames=[-5]), "frames"),
    "frames as text": (doc(frames="0,13"), "frames"),
    "frame as a flag": (doc(frames=[True]), "frames"),
    "no frames": (doc(frames=[]), "frames"),
    "tolerance as text": (doc(tolerance="high"), "tolerance"),
    "tolerance over one": (doc(tolerance=2), "tolerance"),
    "width as text": (doc(options_width="160"), "options.width"),
    "unknown option": (doc(options_sytle="bones"), "did you mean 'style'"),
    "unknown reading": (doc(read_positions="sideways"), "read.positions"),
    "unknown reading, older file": (older(positions="sideways"), "positions"),
    "reading as text": (doc(read="auto"), "read: expected a mapping"),
    "reading of a sample as text": (doc(read_sample="two"), "read.sample"),
    "reading missing": ({k: v for k, v in GOOD.items() if k != "read"}, "read: missing"),
    "options missing": ({k: v for k, v in GOOD.items() if k != "options"}, "options: missing"),
    "unknown key": (doc(extra=1), "extra: unknown key"),
    "not an object": ([0, 13], "JSON object"),
}


@pytest.mark.parametrize("content, fragment", BAD_FILES.values(), ids=BAD_FILES.keys())
def test_a_bad_stored_value_is_one_line_naming_the_file(tmp_path, content, fragment):
    (tmp_path / golden.OPTIONS_FILE).write_text(json.dumps(content))
    with pytest.raises(golden.StoredError) as e:
        golden.read(tmp_path)
    message = str(e.value)
    assert message.startswith(str(tmp_path / golden.OPTIONS_FILE)) and "\n" not in message
    assert fragment in message and message.endswith("rewrite it with --update")


@pytest.mark.parametrize("data, fragment", [
    (b'{"frames": [0,\n', "options.json:2: not JSON"),
    (b"\xff\xfe\xfa", "not JSON"),
    (b"[" * 100_000, "not JSON"),  # nested past the recursion limit
    (b'{"frames": [1' + b"0" * 5000 + b"]}", "not JSON"),  # a number Python will not convert
])
def test_a_stored_file_that_is_not_json(tmp_path, data, fragment):
    (tmp_path / golden.OPTIONS_FILE).write_bytes(data)
    with pytest.raises(golden.StoredError, match=re.escape(fragment) + ".*rewrite it with --update$"):
        golden.read(tmp_path)


# -- JUnit ---------------------------------------------------------------------------------------
RESULTS = [
    ClipResult("walks/a", "a.bvh", [FrameResult(0, True, 0.0, 0.01), FrameResult(9, False, 0.5, 0.01, "see x")],
               seconds=1.0),
    ClipResult("b\udcff", "b.bvh", error="b.bvh:3: bad & <broken> \x01 byte"),  # an undecodable name, a control byte
]


def test_junit_parses(tmp_path):
    path = tmp_path / "report.xml"
    check.write_junit(path, RESULTS)
    suite = ET.parse(path).getroot().find("testsuite")
    assert (suite.get("tests"), suite.get("failures"), suite.get("errors")) == ("3", "1", "1")
    cases = suite.findall("testcase")
    assert [(c.get("classname"), c.get("name")) for c in cases] == [
        ("walks/a", "frame 0"), ("walks/a", "frame 9"), ("b\ufffd", "render")]
    assert cases[1].find("failure").get("message").startswith("FAIL  walks/a frame 9")
    assert cases[2].find("error").get("message") == "b.bvh:3: bad & <broken> \ufffd byte"


def test_junit_replaces_the_old_report_whole_or_not_at_all(tmp_path):
    path = tmp_path / "report.xml"
    path.write_text("old report")
    with disk_full_after(200), pytest.raises(OutputError, match="report.xml"):
        check.write_junit(path, RESULTS)
    assert os.listdir(tmp_path) == ["report.xml"] and path.read_text() == "old report"
    check.write_junit(path, RESULTS[:1])
    assert ET.parse(path).getroot().find("testsuite").get("tests") == "2"
    assert os.listdir(tmp_path) == ["report.xml"]


# -- real runs -----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def made(tmp_path_factory) -> tuple[Path, Path]:
    """A clip and its golden set, written once by an update with non-default options."""
    root = tmp_path_factory.mktemp("golden")
    clip = write_bvh(root / "walk.bvh", rows=in_place())
    [result] = run(clip, root / "g", given(background="#303840"), SIZE | {"background"}, failures=root / "f",
                   update=True)
    assert result.passed, result.error
    return clip, root / "g"


@pytest.fixture
def gdir(made, tmp_path) -> Path:
    """A copy of the golden set to change."""
    return Path(shutil.copytree(made[1], tmp_path / "g"))


def test_update_writes_pngs_and_options(made):
    _, gdir = made
    assert sorted(os.listdir(gdir)) == [
        "frame_00000.png", "frame_00013.png", "frame_00026.png", "frame_00039.png", "options.json"]
    stored = json.loads((gdir / "options.json").read_text())
    assert (stored["frames"], stored["read"]["positions"], stored["tolerance"]) == ([0, 13, 26, 39], "auto", None)
    assert [stored["options"][k] for k in ("background", "width", "height")] == ["#303840", W, H]
    assert iio.imread(gdir / "frame_00013.png").shape == (H, W, 3)


def test_an_unchanged_clip_passes_with_the_stored_options(made, tmp_path):
    clip, gdir = made
    [result] = run(clip, gdir, Settings(), set(), failures=tmp_path / "f")  # defaults, none explicit: stored ones
    assert result.passed and [f.frame for f in result.frames] == [0, 13, 26, 39]
    assert all("of pixels differ" in check.format_line(result, f) for f in result.frames)
    assert not (tmp_path / "f").exists()  # nothing to show, no folder


def test_a_joint_turned_a_few_degrees_fails_with_evidence_that_goes_once_it_passes(made, tmp_path):
    clip, gdir = made
    failures = tmp_path / "failures"
    [result] = run(turned(tmp_path / "walk.bvh"), gdir, Settings(), set(), failures=failures)
    failed = [f for f in result.frames if not f.passed]
    assert failed and result.error is None
    stem = failures / "walk" / f"frame_{failed[0].frame:05d}"
    assert failed[0].note == f"see {stem}.strip.png"
    assert iio.imread(f"{stem}.rendered.png").shape == iio.imread(f"{stem}.diff.png").shape == (H, W, 3)
    assert iio.imread(f"{stem}.strip.png").shape[1] > 3 * W
    assert sorted(os.listdir(failures / "walk")) == sorted(
        f"frame_{f.frame:05d}.{kind}.png" for f in failed for kind in ("diff", "rendered", "strip"))
    [again] = run(clip, gdir, Settings(), set(), failures=failures)
    assert again.passed and os.listdir(failures / "walk") == []  # stale evidence would mislead


def test_explicit_options_win_over_the_stored_ones(made, tmp_path):
    clip, gdir = made
    [result] = run(clip, gdir, given(style="points"), {"style"}, failures=tmp_path / "f")
    assert not result.passed and result.error is None
    [result] = run(turned(tmp_path / "walk.bvh"), gdir, given(tolerance=0.05), {"tolerance"}, failures=tmp_path / "f")
    assert result.passed and "(limit 5.000%)" in check.format_line(result, result.frames[0])


def test_a_folder_of_clips_with_junit(made, tmp_path):
    clip, _ = made
    src, gtree, failures = tmp_path / "clips", tmp_path / "g", tmp_path / "failures"
    (src / "nested").mkdir(parents=True)
    shutil.copy(clip, src / "nested" / "a.bvh")
    shutil.copy(clip, src / "b.bvh")
    first = run(src, gtree, given(frames=(0, 26)), failures=failures, update=True)
    assert [r.name for r in first] == ["b", "nested/a"] and all(r.passed for r in first)
    assert sorted(os.listdir(gtree / "nested" / "a")) == ["frame_00000.png", "frame_00026.png", "options.json"]
    turned(src / "b.bvh")
    (src / "broken.bvh").write_text("HIERARCHY\nROOT x\n{\n")
    results = run(src, gtree, Settings(), set(), failures=failures)
    by_name = {r.name: r for r in results}
    assert "broken.bvh:" in by_name["broken"].error and not by_name["broken"].frames
    assert by_name["nested/a"].passed and not by_name["b"].passed
    check.write_junit(junit := tmp_path / "report.xml", results)
    cases = {(c.get("classname"), c.get("name")): c for c in ET.parse(junit).getroot().iter("testcase")}
    assert set(cases) == {("b", "frame 0"), ("b", "frame 26"), ("nested/a", "frame 0"), ("nested/a", "frame 26"),
                          ("broken", "render")}
    assert cases[("nested/a", "frame 26")].find("failure") is None
    assert cases[("b", "frame 26")].find("failure") is not None
    assert sorted(os.listdir(failures)) == ["b"]  # evidence only where something failed


def test_a_junit_report_may_not_replace_a_clip_or_the_checks_own_files(made, tmp_path):
    clip, _ = made
    src, gtree = tmp_path / "clips", tmp_path / "g"
    src.mkdir()
    shutil.copy(clip, src / "a.bvh")
    assert run(src, gtree, given(frames=(0,)), failures=tmp_path / "f", update=True)[0].passed
    kept = {path: path.read_bytes() for path in (src / "a.bvh", gtree / "a" / "frame_00000.png")}
    for report in (*kept, gtree / "a" / "options.json", gtree / "new.xml", tmp_path / "f" / "a" / "j.xml"):
        result = run_bvhrender("check", src, "--golden", gtree, "--out", tmp_path / "f", "--junit", report)
        assert_one_line_error(result, "--junit", status=2)
    assert all(path.read_bytes() == data for path, data in kept.items()) and not (gtree / "new.xml").exists()
    result = run_bvhrender("check", src, "--golden", gtree, "--out", tmp_path / "f", "--junit", tmp_path / "j.xml")
    assert result.returncode == 0 and (tmp_path / "j.xml").is_file(), result.stderr


def test_a_bad_options_json_fails_only_its_clip_and_update_repairs_it(made, tmp_path):
    clip, gdir = made
    src, gtree = tmp_path / "clips", tmp_path / "g"
    for name in ("a", "b"):
        write_bvh(src / f"{name}.bvh", rows=in_place())
        shutil.copytree(gdir, gtree / name)
    bad = gtree / "a" / "options.json"
    bad.write_text(bad.read_text().replace('"tolerance": null', '"tolerance": "high"'))
    a, b = run(src, gtree, Settings(), set(), failures=tmp_path / "f")
    assert b.passed and not a.frames
    assert a.error.startswith(f"{bad}: tolerance: ") and a.error.endswith("rewrite it with --update")
    cli = run_bvhrender("check", src, "--golden", gtree, "--out", tmp_path / "f")
    assert cli.returncode == 1 and "Traceback" not in cli.stderr
    assert cli.stdout.splitlines() == [f"ERROR a: {a.error}"] + [check.format_line(b, f) for f in b.frames]
    a, b = run(src, gtree, given(background="#303840"), SIZE | {"background"}, failures=tmp_path / "f", update=True)
    assert a.passed and b.passed
    assert golden.read(gtree / "a") == golden.read(gtree / "b")  # rewritten from the given options
    assert all(r.passed for r in run(src, gtree, Settings(), set(), failures=tmp_path / "f"))


def test_update_replaces_the_whole_set(made, gdir, tmp_path):
    clip, _ = made
    (gdir / "notes.txt").write_text("not part of the set")
    assert run(clip, gdir, given(frames=(0, 5)), failures=tmp_path / "f", update=True)[0].passed
    assert sorted(os.listdir(gdir)) == ["frame_00000.png", "frame_00005.png", "notes.txt", "options.json"]
    stored = json.loads((gdir / "options.json").read_text())
    assert stored["frames"] == [0, 5] and stored["options"]["background"] == "#303840"  # kept: not given


def _failing_update(kind: str, clip: Path, gdir: Path, tmp_path: Path) -> str:
    """An update that fails in one of several ways; the error it reports."""
    if kind == "broken clip":
        broken = tmp_path / "walk.bvh"
        broken.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
        [result] = run(broken, gdir, Settings(), set(), failures=tmp_path / "f", update=True)
        return result.error
    if kind == "frames past the end":
        [result] = run(clip, gdir, given(frames=(0, 99)), failures=tmp_path / "f", update=True)
        return result.error
    if kind == "killed while staging":  # a real crash: the process dies with a frame staged
        code = ("import os, signal, numpy as np\nfrom bvhrender import golden\n"
                "def images():\n    yield np.zeros((8, 8, 3), np.uint8)\n    os.kill(os.getpid(), signal.SIGKILL)\n"
                f"golden.write({str(gdir)!r}, golden.read({str(gdir)!r}), images())\n")
        assert subprocess.run([sys.executable, "-c", code]).returncode == -signal.SIGKILL
        assert [n for n in os.listdir(gdir) if n.startswith(".bvhrender-set.")]  # its staging, left behind
        golden.read(gdir)  # the next run's read cleans up after the dead one
        return "killed"
    settings = golden.read(gdir)
    images = [255 - iio.imread(gdir / golden.frame_file(i)) for i in settings.frames]  # unlike the old set
    if kind == "error while staging":
        def failing():
            yield from images[:2]
            raise RenderError("the renderer went away")

        source, limit = failing(), None
    else:  # the disk fills up at the third frame, which does not compress
        noise = np.random.default_rng(0).integers(0, 256, images[0].shape, np.uint8)
        source = images[:2] + [noise] + images[3:]
        limit = 2 * max(len((gdir / golden.frame_file(i)).read_bytes()) for i in settings.frames)
    with pytest.raises(BVHRenderError) as e, disk_full_after(limit) if limit else contextlib.nullcontext():
        golden.write(gdir, settings.merged(given(style="points"), {"style"}), source)
    return str(e.value)


@pytest.mark.parametrize("kind", ["broken clip", "frames past the end", "error while staging", "disk full",
                                  "killed while staging"])
def test_a_failing_update_leaves_the_old_set_byte_identical(made, gdir, tmp_path, kind):
    clip, _ = made
    before = snapshot(gdir)
    error = _failing_update(kind, clip, gdir, tmp_path)
    assert error and "\n" not in error
    assert snapshot(gdir) == before  # no temporaries, no staging folder, not one byte changed


def test_golden_sets_and_evidence_stay_inside_their_folders(made, tmp_path):
    clip, _ = made
    src, gtree, failures, outside = tmp_path / "clips", tmp_path / "g", tmp_path / "f", tmp_path / "outside"
    for name in ("a", "escape/b"):
        write_bvh(src / f"{name}.bvh", rows=in_place())
    with pytest.raises(OptionError) as e:
        run(src, gtree, failures=failures, pattern="../clips/*.bvh", update=True)
    assert e.value.field == "glob"
    for folder in (outside, gtree):
        folder.mkdir()
    (gtree / "escape").symlink_to(outside)  # a link inside the golden folder, leading out
    a, b = run(src, gtree, failures=failures, update=True)
    assert a.passed and "outside" in b.error and not b.frames
    (gtree / "escape").unlink()
    assert all(r.passed for r in run(src, gtree, failures=failures, update=True))
    failures.mkdir()
    (failures / "escape").symlink_to(outside)  # and one inside the evidence folder
    turned(src / "escape" / "b.bvh")
    a, b = run(src, gtree, Settings(), set(), failures=failures)
    assert a.passed and "outside" in b.error
    assert os.listdir(outside) == []


def test_clips_that_would_share_a_golden_set_both_fail_before_any_work(tmp_path):
    src = tmp_path / "clips"
    shutil.copy(write_bvh(src / "x.bvh", rows=in_place()), src / "x.BVH")
    results = run(src, tmp_path / "g", failures=tmp_path / "f", pattern="*.*", update=True)
    assert len(results) == 2 and all("would share the golden set" in r.error for r in results)
    assert not (tmp_path / "g").exists()
    with pytest.raises(BVHRenderError, match="no files match"):
        run(src, tmp_path / "g", failures=tmp_path / "f", pattern="*.txt")


def test_an_unreadable_or_resized_golden_image_fails_only_its_frame(made, gdir, tmp_path):
    clip, _ = made
    truncated, resized = gdir / "frame_00013.png", gdir / "frame_00026.png"
    truncated.write_bytes(truncated.read_bytes()[:200])
    iio.imwrite(resized, iio.imread(resized)[:60, :80])
    (gdir / "frame_00039.png").unlink()
    (gdir / "frame_00000.png").write_text("merge conflict <<<<<<<\n")  # no image at all
    [result] = run(clip, gdir, Settings(), set(), failures=tmp_path / "f")
    assert result.error is None
    notes = {f.frame: f.note for f in result.frames if not f.passed}
    assert sorted(notes) == [0, 13, 26, 39]
    assert notes[0] == f"{gdir / 'frame_00000.png'}: not a PNG image; rewrite it with --update"
    assert notes[13].startswith(f"{truncated}: unreadable golden image (")
    assert "sizes differ" in notes[26] and "80x60" in notes[26] and f"{W}x{H}" in notes[26]
    shown = tmp_path / "f" / "walk" / "frame_00026.rendered.png"  # the render, for CI to show (no diff: other sizes)
    assert f"(see {shown})" in notes[26] and iio.imread(shown).shape == (H, W, 3)
    assert notes[39] == f"{gdir / 'frame_00039.png'}: no golden image; write it with --update"


# -- the command line ----------------------------------------------------------------------------
def test_command_line_refuses_a_pattern_reaching_outside(made, tmp_path):
    clip, _ = made
    shutil.copy(clip, tmp_path / "walk.bvh")
    (tmp_path / "clips").mkdir()
    result = run_bvhrender("check", tmp_path / "clips", "--golden", tmp_path / "g", "--glob", "../*.bvh", "--update")
    assert_one_line_error(result, "--glob", "reaches outside", status=2)
    assert sorted(os.listdir(tmp_path)) == ["clips", "walk.bvh"]


def test_a_field_missing_from_an_older_options_json_means_the_default_of_its_day(tmp_path):
    stored = doc()
    del stored["options"]["camera"]  # written before --camera auto became the default
    (tmp_path / golden.OPTIONS_FILE).write_text(json.dumps(stored))
    assert golden.read(tmp_path).options.camera == golden.FORMER_DEFAULTS["camera"] == "fit"
    (tmp_path / golden.OPTIONS_FILE).write_text(json.dumps(doc()))
    assert golden.read(tmp_path).options.camera == RenderOptions().camera == "auto"


def test_a_golden_set_made_before_a_default_changed_still_passes(tmp_path):
    """A long walk: today's default camera (auto) follows it, the set was made with the fitted
    view and its options.json has no camera field."""
    clip = write_bvh(tmp_path / "far.bvh", rows=motion(60, stride=25.0))
    gdir = tmp_path / "g"
    [made] = run(clip, gdir, given(camera="fit"), SIZE | {"camera"}, failures=tmp_path / "f", update=True)
    assert made.passed, made.error
    stored = json.loads((gdir / golden.OPTIONS_FILE).read_text())
    del stored["options"]["camera"]
    (gdir / golden.OPTIONS_FILE).write_text(json.dumps(stored))
    [old] = run(clip, gdir, Settings(), set(), failures=tmp_path / "f")
    assert old.passed, [check.format_line(old, f) for f in old.frames]
    [today] = run(clip, gdir, given(), SIZE | {"camera"}, failures=tmp_path / "f2")  # auto: another picture
    assert not today.passed


def test_a_stored_set_without_a_floor_field_keeps_the_lowest_rule(tmp_path):
    stored = doc()
    del stored["options"]["floor"]
    (tmp_path / golden.OPTIONS_FILE).write_text(json.dumps(stored))
    assert golden.read(tmp_path).options.floor == "lowest" != RenderOptions().floor


def test_how_an_array_was_read_is_stored_and_read_again_the_same_way(tmp_path):
    """Reading options (here the sample of a results file and a rig's skeleton) belong to the
    golden set: a later check without them reads the file as the update did."""
    from bvhrender.skeletons import PRESETS

    from motion_synth import mdm_results, t2m_walk

    np.save(tmp_path / "results.npy", mdm_results(samples=2, repetitions=1, frames=12))
    rig = PRESETS["t2m"]
    (tmp_path / "rig.json").write_text(json.dumps({"names": list(rig.names), "parents": list(rig.parents)}))
    np.save(tmp_path / "walk.npy", t2m_walk(12))
    for name, reading in (("results.npy", ("--sample", "1")), ("walk.npy", ("--skeleton", tmp_path / "rig.json"))):
        folder = tmp_path / f"golden_{name}"
        result = run_bvhrender("check", tmp_path / name, "--golden", folder, "--update", "--size", "96x72",
                               "--frames", "0,5", *reading)
        assert result.returncode == 0, result.stderr
        stored = json.loads((folder / golden.OPTIONS_FILE).read_text())["read"]
        assert str(stored[reading[0][2:]]) == str(reading[1])
        result = run_bvhrender("check", tmp_path / name, "--golden", folder)
        assert result.returncode == 0, result.stdout + result.stderr
