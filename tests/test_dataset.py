"""``dataset``: which files a pattern picks, which shard takes each, and where its output goes:
pure functions over real folders (no rendering)."""

from __future__ import annotations

import os
from pathlib import Path, PurePosixPath

import pytest

from bvhrender import dataset
from bvhrender.errors import OptionError, OutputError

LATIN1 = os.fsdecode(b"caf\xe9")  # a name that is not UTF-8, as an old Windows export makes


def touch(root: Path, *names: str) -> None:
    for name in names:
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text("x")


@pytest.mark.parametrize("pattern", ["", "  ", "../*.bvh", "a/../../*.bvh", "..\\*.bvh", "/etc/*.bvh", "~/x/*.bvh"])
def test_patterns_that_reach_outside_are_refused(pattern):
    with pytest.raises(OptionError) as error:
        dataset.check_pattern(pattern)
    assert error.value.field == "glob"


def test_discover_is_recursive_sorted_relative_and_files_only(tmp_path):
    touch(tmp_path, "b.bvh", "a/z.bvh", "a/b/c.bvh", "notes.txt", "a/skip.BVH.txt", f"{LATIN1}.bvh")
    (tmp_path / "folder.bvh").mkdir()
    found = dataset.discover(tmp_path)
    assert found == sorted(found, key=lambda p: os.fsencode(str(p)))
    assert set(found) == {PurePosixPath(p) for p in ["a/b/c.bvh", "a/z.bvh", "b.bvh", f"{LATIN1}.bvh"]}
    assert dataset.discover(tmp_path, "a/*.bvh") == [PurePosixPath("a/z.bvh")]
    with pytest.raises(OptionError):
        dataset.discover(tmp_path, "../*.bvh")


def test_target_mirrors_the_tree(tmp_path):
    assert dataset.target("walks/01.bvh", tmp_path, ".mp4") == tmp_path / "walks" / "01.mp4"
    assert dataset.target("walks/01.bvh", tmp_path, "") == tmp_path / "walks" / "01"
    assert dataset.target("x.tar.bvh", tmp_path, ".gif") == tmp_path / "x.tar.gif"


@pytest.mark.parametrize("name", ["..bvh", "a/..bvh", "../x.bvh", "..", "a/../b.bvh"])
def test_target_refuses_names_with_no_output_inside(tmp_path, name):
    with pytest.raises(OutputError):
        dataset.target(name, tmp_path / "out", "")


def test_target_refuses_a_link_out_of_the_folder(tmp_path):
    (tmp_path / "out").mkdir()
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "out" / "walks").symlink_to(tmp_path / "elsewhere")
    with pytest.raises(OutputError, match="outside"):
        dataset.target("walks/01.bvh", tmp_path / "out", ".mp4")


def test_collisions_name_each_other(tmp_path):
    rels = [PurePosixPath(p) for p in ["x.bvh", "x.BVH", "y.bvh", "a/x.bvh"]]
    clashes = dataset.collisions({rel: dataset.target(rel, tmp_path, ".mp4") for rel in rels})
    assert clashes == {PurePosixPath("x.BVH"): PurePosixPath("x.bvh"), PurePosixPath("x.bvh"): PurePosixPath("x.BVH")}


@pytest.mark.parametrize("n", [1, 2, 3, 7, 16])
def test_shards_cover_every_file_exactly_once_and_evenly(n):
    names = [PurePosixPath(f"subject_{i // 40:02d}/take_{i:04d}.bvh") for i in range(1000)]
    shards = [[p for p in names if dataset.in_shard(p, k, n)] for k in range(n)]
    assert sorted(p for s in shards for p in s) == sorted(names)
    assert sum(len(s) for s in shards) == len(names)
    assert min(len(s) for s in shards) > 0.7 * len(names) / n


@pytest.mark.parametrize("name, n, k", [("subject_01/take_0001.bvh", 16, 15), ("walks/run.bvh", 16, 7),
                                        ("walks/run.bvh", 7, 2), ("café/take.bvh", 16, 13),
                                        (f"{LATIN1}/take.bvh", 16, 10)])
def test_shard_of_a_known_name_is_pinned(name, n, k):
    """Machines of one sharded run (and runs resumed after an upgrade) must agree: a change of
    the hash would render some files twice and others never."""
    assert [j for j in range(n) if dataset.in_shard(name, j, n)] == [k]
    assert dataset.in_shard(PurePosixPath(name), k, n)


@pytest.mark.parametrize("text, expected", [("0/4", (0, 4)), ("3/4", (3, 4)), ("0/1", (0, 1)), (" 1/2", (1, 2))])
def test_parse_shard(text, expected):
    assert dataset.parse_shard(text) == expected


@pytest.mark.parametrize("text", ["4/4", "-1/4", "1", "a/b", "1/0", "1/2/3", ""])
def test_parse_shard_rejects(text):
    with pytest.raises(OptionError) as error:
        dataset.parse_shard(text)
    assert error.value.field == "shard"


def test_discovery_never_lists_the_tools_own_temporaries(tmp_path):
    from bvhrender import files

    (tmp_path / "a.bvh").write_text("x")
    files.temp_path(tmp_path / "a.mp4", ".mp4").write_text("")
    assert dataset.discover(tmp_path, "**/*") == [PurePosixPath("a.bvh")]
