"""What a run will do: a job per file of its shard, or a failed record where a file must not be
rendered, decided over the whole dataset before sharding so every machine of a sharded run
agrees.

A file is not rendered when no output name inside the output folder can be made from its name
(``..bvh``), when another file's output is the same (``x.bvh`` and ``x.BVH``: both would be
lost to whichever finished last), or when its output would replace an input. Files under the
output folder, when that lies inside the input folder, are renders, not captures: left out.
"""

from __future__ import annotations

import os
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from .. import dataset, files, poster
from ..encode import Output
from ..errors import OutputError
from .report import SKIPPED, Record, failure

PNG_PATTERN = "%05d.png"
SUFFIXES = {"mp4": ".mp4", "gif": ".gif", "png": ""}  # png: a folder of frames per file


@dataclass(frozen=True)
class Job:
    """One file to render. ``output``: the video, or the PNG pattern inside the file's own folder."""

    input: str
    output: str
    size: int  # the BVH's bytes: its length, near enough to balance the workers
    poster: str | None = None  # where its poster goes (``batch --gallery``), beside the output
    describes: bool = False  # up to date: only its details and poster are wanted (``batch --gallery``)
    targets: str | None = None  # --targets-dir: this capture's targets file, where there is one

    @property
    def sequence(self) -> bool:
        return os.path.basename(self.output) == PNG_PATTERN

    @property
    def folder(self) -> Path:
        """Where the output and its temporaries go: the video's folder, the sequence's own."""
        return Path(os.path.abspath(os.path.dirname(self.output)))

    @property
    def holder(self) -> Path:
        """The folder holding the output: the video's folder, the sequence folder's parent."""
        return self.folder.parent if self.sequence else self.folder

    def up_to_date(self) -> bool:
        """Whether the output (a sequence's first frame: sets are swapped in whole) is strictly
        newer than the BVH, so an edited capture renders again."""
        done = self.folder / (PNG_PATTERN % 0) if self.sequence else Path(self.output)
        try:
            return done.stat().st_mtime_ns > os.stat(self.input).st_mtime_ns
        except OSError:
            return False


class _Places:
    """Files by real folder and name, and PNG sequences by real folder: what a write would
    replace (a dict lookup per file, where comparing each output with each input would not scale)."""

    def __init__(self) -> None:
        self._files: dict[str, dict[str, str]] = defaultdict(dict)
        self._sequences: dict[str, list[tuple[Output, str]]] = defaultdict(list)
        self._real: dict[str, str] = {}

    def _split(self, path: str | os.PathLike) -> tuple[str, str]:
        folder, name = os.path.split(os.path.abspath(path))
        if folder not in self._real:
            self._real[folder] = os.path.realpath(folder)
        return self._real[folder], name

    def add_file(self, path: str | os.PathLike, what: str) -> None:
        folder, name = self._split(path)
        self._files[folder][name] = what

    def add_sequence(self, output: Output, what: str) -> None:
        self._sequences[self._split(output.path)[0]].append((output, what))

    def replaced_by(self, target: Output | str | os.PathLike) -> str | None:
        """What writing ``target`` would replace: a file (a video, a report), or with a PNG
        sequence every file its pattern names."""
        if isinstance(target, Output) and target.sequence:
            folder, _ = self._split(target.path)
            return next((what for name, what in self._files.get(folder, {}).items() if target.belongs(name)), None)
        folder, name = self._split(target.path if isinstance(target, Output) else target)
        return self._files.get(folder, {}).get(name) or next(
            (what for sequence, what in self._sequences.get(folder, ()) if sequence.belongs(name)), None)


@dataclass
class Plan:
    """A shard's jobs (longest first) and the files it fails without rendering; ``replaces``
    knows every input and output of the whole dataset."""

    jobs: list[Job]
    failed: list[Record]
    _inputs: _Places
    _outputs: _Places

    def replaces(self, path: str | os.PathLike) -> str | None:
        """The input or output a file written at ``path`` (a report, say) would replace, in words."""
        if (found := self._inputs.replaced_by(path)) is not None:
            return f"the input {found!r}"
        if (found := self._outputs.replaced_by(path)) is not None:
            return f"the output {found!r}"
        return None


def _captures(in_dir: str | os.PathLike, out_dir: str | os.PathLike, pattern: str) -> list[PurePosixPath]:
    """The files ``pattern`` picks, less those under an output folder inside the input folder."""
    found = dataset.discover(in_dir, pattern)
    nested = files.inside(out_dir, in_dir) and os.path.realpath(out_dir) != os.path.realpath(in_dir)
    return [rel for rel in found if not (nested and files.inside(Path(in_dir, rel), out_dir))]


def _size(path: str) -> int:
    try:
        return os.path.getsize(path)
    except OSError:
        return 0  # gone since it was listed: its render says so


def make(in_dir: str | os.PathLike, out_dir: str | os.PathLike, fmt: str, pattern: str = dataset.DEFAULT_GLOB,
         shard: tuple[int, int] | None = None, posters: bool = False,
         targets_dir: str | os.PathLike | None = None) -> Plan:
    """The plan for shard ``shard`` (K, N) of the files under ``in_dir`` (all with None), each
    job with a poster beside its output when ``posters`` and its targets from ``targets_dir``
    (``a/b.bvh``: ``a/b.npy`` there, if it exists). Reads only: nothing is written or removed."""
    relatives = _captures(in_dir, out_dir, pattern)
    inputs, outputs = _Places(), _Places()
    targets: dict[PurePosixPath, Path] = {}  # a video, or a sequence's folder
    places: dict[PurePosixPath, Output | OutputError] = {}
    for rel in relatives:
        inputs.add_file(Path(in_dir, rel), os.fspath(Path(in_dir, rel)))
        try:
            target = dataset.target(rel, out_dir, SUFFIXES[fmt])
            places[rel] = output = Output.parse(target / PNG_PATTERN if fmt == "png" else target)
        except OutputError as e:  # a name that leaves the folder, too long, a '%' in a video's
            places[rel] = e
            continue
        targets[rel] = target
        if output.sequence:
            outputs.add_sequence(output, os.fspath(target))
        else:
            outputs.add_file(target, output.path)
    clashes = dataset.collisions(targets)

    def poster_of(rel: PurePosixPath) -> str:
        return poster.path_for(targets[rel], SUFFIXES[fmt])

    jobs, failed = [], []
    for rel in relatives:
        if shard is not None and not dataset.in_shard(rel, *shard):
            continue
        source, output = os.fspath(Path(in_dir, rel)), places[rel]
        if isinstance(output, OutputError):
            failed.append(failure(source, None, output))
        elif rel in clashes:
            other = os.fspath(Path(in_dir, clashes[rel]))
            failed.append(failure(source, output.path, f"its output {output.path!r} is also the output of "
                                                       f"{other!r}; rename one"))
        elif (replaced := inputs.replaced_by(output)) is not None:
            failed.append(failure(source, output.path, f"its output {output.path!r} would replace the input "
                                                       f"{replaced!r}"))
        elif posters and (replaced := inputs.replaced_by(poster_of(rel))) is not None:
            failed.append(failure(source, output.path, f"its poster {poster_of(rel)!r} would replace the input "
                                                       f"{replaced!r}"))
        else:
            aims = None if targets_dir is None else Path(targets_dir, rel).with_suffix(".npy")
            jobs.append(Job(source, output.path, _size(source), poster_of(rel) if posters else None,
                            targets=os.fspath(aims) if aims and aims.is_file() else None))
    jobs.sort(key=lambda job: (-job.size, os.fsencode(job.input)))
    return Plan(jobs, failed, inputs, outputs)


def settle(jobs: list[Job], skip_existing: bool) -> tuple[list[Job], list[Record]]:
    """Sweep each output folder once (dead runs' temporaries go, a set a dead run was swapping
    is made whole again: before its age is judged), then the jobs still to do and the records
    of those skipped as up to date."""
    for folder in dict.fromkeys(f for job in jobs for f in (job.folder, job.holder)):
        files.sweep(folder)
    if not skip_existing:
        return jobs, []
    todo, skipped = [], []
    for job in jobs:
        (skipped if job.up_to_date() else todo).append(job)
    return todo, [Record(job.input, job.output, SKIPPED, poster=job.poster if _exists(job.poster) else None)
                  for job in skipped]


def _exists(path: str | None) -> bool:
    return path is not None and os.path.isfile(path)


def make_folders(jobs: list[Job], out_dir: str | os.PathLike) -> tuple[list[Job], list[Record], list[Path]]:
    """Make the output folder (``OutputError`` if it cannot be), then each folder holding an
    output, here and once, so that no worker removes a folder another is about to write in.
    Returns the jobs whose folder is there, failed records for the others, and the folders
    made (with the sequence folders not yet there, which their sinks make), for
    ``remove_empty`` to take back what is left empty."""
    made = files.make_folders(out_dir)
    refused: dict[Path, OutputError] = {}
    for holder in dict.fromkeys(job.holder for job in jobs):
        try:
            made += files.make_folders(holder)
        except OutputError as e:
            refused[holder] = e
    ready = [job for job in jobs if job.holder not in refused]
    made += [job.folder for job in ready if job.sequence and not job.folder.is_dir()]
    return ready, [failure(j.input, j.output, refused[j.holder]) for j in jobs if j.holder in refused], made


def remove_empty(folders: list[Path]) -> None:
    """Remove those of ``folders`` left empty (only failed files' went in them), deepest first."""
    for folder in sorted(set(folders), key=lambda p: len(p.parts), reverse=True):
        files.remove_empty([folder])
