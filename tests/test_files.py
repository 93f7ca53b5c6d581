"""Every file the tool writes: atomic single files, sets swapped as one step, and the clean-up of
dead runs' leftovers, with real processes killed at real points."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import imageio.v3 as iio
import numpy as np
import pytest

from bvhrender import files
from bvhrender.errors import OutputError


def listing(folder) -> list[str]:
    return sorted(os.listdir(folder))


def dead_pid() -> int:
    """The id of a process that has ended (and, on a quiet machine, not been reused)."""
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_atomic_writes_land_whole_or_not_at_all(tmp_path):
    target = tmp_path / "report.json"
    files.write_json(target, {"a": 1})
    assert json.loads(target.read_text()) == {"a": 1}
    with pytest.raises(RuntimeError):
        with files.atomic(target) as temp:
            temp.write_text("half a rep")
            raise RuntimeError
    assert json.loads(target.read_text()) == {"a": 1} and listing(tmp_path) == ["report.json"]


def test_a_write_that_fails_names_its_target_and_leaves_nothing(tmp_path):
    with pytest.raises(OutputError, match="missing/x.json"):
        files.write_json(tmp_path / "missing" / "x.json", {})
    assert listing(tmp_path) == []


def test_write_png(tmp_path):
    image = np.random.default_rng(0).integers(0, 256, (12, 16, 4), dtype=np.uint8)
    files.write_png(tmp_path / "a.png", image)
    np.testing.assert_array_equal(iio.imread(tmp_path / "a.png"), image[..., :3])
    assert listing(tmp_path) == ["a.png"]


def test_a_name_near_the_file_systems_limit_is_written(tmp_path):
    """A 250-byte name: its temporary, some 50 bytes longer, cuts the name short instead."""
    target = tmp_path / ("é" * 100 + "a" * 46 + ".png")
    files.write_png(target, np.zeros((4, 4, 3), np.uint8))
    assert listing(tmp_path) == [target.name]
    temp = files.temp_path(target, ".png")
    assert len(os.fsencode(temp.name)) <= files.NAME_MAX and files.is_temporary(temp.name)


def test_inside_resolves_links_and_dots(tmp_path):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "link").symlink_to(tmp_path)
    assert files.inside(tmp_path / "out" / "a" / "b.mp4", tmp_path / "out")
    assert not files.inside(tmp_path / "out" / ".." / "b.mp4", tmp_path / "out")
    assert not files.inside(tmp_path / "out" / "link" / "b.mp4", tmp_path / "out")


def test_sweep_removes_only_dead_runs_temporaries_of_this_host(tmp_path):
    """Temporaries say who wrote them (``.NAME.bvhrender-tmp.HOST.PID.START.TOKEN``): a dead
    process's on this host go; this live process's, another host's and the user's stay."""
    mine = files.temp_path(tmp_path / "clip.mp4", ".mp4")
    head, rest = mine.name.split(".bvhrender-tmp.")
    host, pid, start, tail = rest.split(".", 3)
    dead = tmp_path / f"{head}.bvhrender-tmp.{host}.{dead_pid()}.{start}.{tail}"
    elsewhere = tmp_path / f"{head}.bvhrender-tmp.0badc0de.{dead_pid()}.{start}.{tail}"
    for path in (mine, dead, elsewhere, tmp_path / "clip.mp4.tmp"):
        path.write_text("")
    assert files.sweep(tmp_path) == [dead.name]
    assert listing(tmp_path) == sorted([mine.name, elsewhere.name, "clip.mp4.tmp"])


def _replace_set_child(folder, new: list[str], kill_after: int | None) -> subprocess.CompletedProcess:
    """In a fresh process, swap the f* files of ``folder`` for ``new``; with ``kill_after``, the
    process SIGKILLs itself on that many file moves (a crash at a real point of the swap)."""
    script = textwrap.dedent(f"""
        import os, signal
        from bvhrender import files
        real, moves = os.replace, [0]
        def replace(a, b):
            moves[0] += 1
            if {kill_after!r} is not None and moves[0] > {kill_after!r}:
                os.kill(os.getpid(), signal.SIGKILL)
            real(a, b)
        os.replace = replace
        with files.replace_set({str(folder)!r}, lambda name: name.startswith("f")) as staging:
            for name in {new!r}:
                (staging / name).write_text("new " + name)
    """)
    return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)


def _old_set(folder) -> None:
    for name in ("f0", "f1", "f2", "f3"):
        (folder / name).write_text("old " + name)
    (folder / "notes.txt").write_text("not in the set")


def test_replace_set_swaps_the_whole_set(tmp_path):
    _old_set(tmp_path)
    assert _replace_set_child(tmp_path, ["f0", "f1"], None).returncode == 0
    assert listing(tmp_path) == ["f0", "f1", "notes.txt"]
    assert (tmp_path / "f1").read_text() == "new f1"


def test_a_failed_replace_leaves_the_old_set(tmp_path):
    _old_set(tmp_path)
    with pytest.raises(RuntimeError):
        with files.replace_set(tmp_path, lambda name: name.startswith("f")) as staging:
            (staging / "f0").write_text("new")
            raise RuntimeError
    assert listing(tmp_path) == ["f0", "f1", "f2", "f3", "notes.txt"]
    assert (tmp_path / "f0").read_text() == "old f0"


@pytest.mark.parametrize("kill_after, whole", [(2, "old"), (5, "new")], ids=["moving-aside", "moving-in"])
def test_a_swap_killed_half_way_is_made_whole_by_the_next_run(tmp_path, kill_after, whole):
    """Killed while the old set was being moved aside, the next run restores it; killed while the
    new one was moving in (the old all aside), it finishes the swap. Never a mix."""
    _old_set(tmp_path)
    result = _replace_set_child(tmp_path, ["f0", "f1", "f2"], kill_after)
    assert result.returncode == -9
    assert len(listing(tmp_path)) > 1  # a staging folder is left behind
    files.sweep(tmp_path)
    expected = ["f0", "f1", "f2", "f3"] if whole == "old" else ["f0", "f1", "f2"]
    assert listing(tmp_path) == expected + ["notes.txt"]
    assert {(tmp_path / n).read_text().split()[0] for n in expected} == {whole}


def test_make_folders_and_remove_empty_take_back_only_what_they_made(tmp_path):
    (tmp_path / "a").mkdir()
    made = files.make_folders(tmp_path / "a" / "b" / "c")
    assert made == [tmp_path / "a" / "b" / "c", tmp_path / "a" / "b"]
    files.remove_empty(made)
    assert listing(tmp_path) == ["a"] and listing(tmp_path / "a") == []
