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

from .. import dataset, files, poster, readers
from ..encode import Output
from ..errors import OutputError
from ..options import ReadOptions
from .report import SKIPPED, Record, failure

PNG_PATTERN = "%05d.png"
SUFFIXES = {"mp4": ".mp4", "gif": ".gif", "png": ""}  # png: a folder of frames per file


@dataclass(frozen=True)
class Job:
    """One file to render. ``output``: the video, or the PNG pattern inside the file's own folder;
    for a file of samples rendered one per output (MDM's results.npy), the name theirs are
    numbered from (``parts``: ``a/r.mp4`` -> ``a/r_00.mp4``, ``a/r_01.mp4``, ...)."""

    input: str
    output: str
    size: int  # the file's bytes: its length, near enough to balance the workers
    poster: str | None = None  # where its poster goes (``batch --gallery``), beside the output
    describes: bool = False  # up to date: only its details and poster are wanted (``batch --gallery``)
    audio: str | None = None  # its sound track (batch --audio-dir)
    targets: str | None = None  # --targets-dir: this capture's targets file, where there is one
    parts: tuple[str, ...] = ()  # a file of samples: each one's tag ("00", "01", ...), an output each

    @property
    def sequence(self) -> bool:
        return os.path.basename(self.output) == PNG_PATTERN

    @property
    def outputs(self) -> list[str]:
        """Every output the job writes: its own, or one per sample."""
        return [output.path for output in _written(Output.parse(self.output), self.parts)] if self.parts \
            else [self.output]

    @property
    def posters(self) -> list[str | None]:
        """The poster of each of ``outputs`` (None without ``batch --gallery``)."""
        return [None if self.poster is None else poster_of(output) for output in self.outputs]

    def each(self) -> list[tuple[str, str | None, str | None]]:
        """Each output with its poster and its sample's tag (None for a file's one output)."""
        return list(zip(self.outputs, self.posters, self.parts or (None,)))

    @property
    def folders(self) -> list[Path]:
        """Where the outputs and their temporaries go: the video's folder, each sequence's own."""
        return list(dict.fromkeys(Path(os.path.abspath(os.path.dirname(o))) for o in self.outputs))

    @property
    def holder(self) -> Path:
        """The folder holding the outputs: the videos' folder, the sequence folders' parent."""
        folder = self.folders[0]
        return folder.parent if self.sequence else folder

    def up_to_date(self) -> bool:
        """Whether every output (a sequence's first frame: sets are swapped in whole) is strictly
        newer than the input and its sound track, so an edited capture or a replaced track
        renders again (a file of samples as a whole)."""
        try:
            since = max(os.stat(path).st_mtime_ns for path in (self.input, self.audio) if path is not None)
            return all(Path(_done(output)).stat().st_mtime_ns > since for output in self.outputs)
        except OSError:
            return False


def _target(output: str) -> str:
    """The path an output is known by: the video, or the PNG sequence's folder."""
    return os.path.dirname(output) if os.path.basename(output) == PNG_PATTERN else output


def poster_of(output: str) -> str:
    """Where the poster of ``output`` goes: beside the video, or beside the sequence's folder."""
    target = _target(output)
    return poster.path_for(target, "" if target != output else os.path.splitext(output)[1])


def _done(output: str) -> str:
    """The file whose age is the output's: the video, or the sequence's first frame."""
    target = _target(output)
    return output if target == output else os.path.join(target, PNG_PATTERN % 0)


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


def _captures(in_dir: str | os.PathLike, out_dir: str | os.PathLike, pattern: str,
              aside: tuple[str, ...] = ()) -> list[PurePosixPath]:
    """The files ``pattern`` picks, less those under an output folder inside the input folder
    and the reading's own files (``aside``: HumanML3D's Mean.npy and Std.npy sit among its
    motions, and ``--glob '**/*.npy'`` would pick them)."""
    found = dataset.discover(in_dir, pattern)
    nested = files.inside(out_dir, in_dir) and os.path.realpath(out_dir) != os.path.realpath(in_dir)
    kept = [rel for rel in found if not (nested and files.inside(Path(in_dir, rel), out_dir))]
    taken = {_identity(path) for path in aside} - {None}  # (a preset's name is no file)
    return [rel for rel in kept if _identity(Path(in_dir, rel)) not in taken] if taken else kept


def _identity(path: str | os.PathLike) -> tuple[int, int] | None:
    """What names one file whatever the path (links, case-folding file systems); None for none."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_dev, st.st_ino


def _size(path: str) -> int:
    try:
        return os.path.getsize(path)
    except OSError:
        return 0  # gone since it was listed: its render says so


def _written(base: Output, parts: tuple[str, ...]) -> list[Output]:
    """The outputs a job writes: ``base``, or one per sample beside it (``OutputError`` for a
    numbered name too long to be one)."""
    return [base.numbered(tag) for tag in parts] if parts else [base]


def make(in_dir: str | os.PathLike, out_dir: str | os.PathLike, fmt: str, pattern: str = dataset.DEFAULT_GLOB,
         shard: tuple[int, int] | None = None, posters: bool = False,
         targets_dir: str | os.PathLike | None = None, read: ReadOptions | None = None,
         aside: tuple[str, ...] = ()) -> Plan:
    """The plan for shard ``shard`` (K, N) of the files under ``in_dir`` (all with None), each
    job with a poster beside its output when ``posters`` and its targets from ``targets_dir``
    (``a/b.bvh``: ``a/b.npy`` there, if it exists). With ``read``, a file of several samples
    (``readers.count_samples``, which reads each NumPy file's header, or a pickle whole) is a job
    of an output per sample, each checked as a file's own output is; without (``--layout grid`` or ``overlay``),
    every file is one output. ``aside``: files the reading takes (``--mean``, ``--std``, a rig),
    never inputs. Reads only: nothing is written or removed."""
    relatives = _captures(in_dir, out_dir, pattern, aside)
    inputs, outputs = _Places(), _Places()
    targets: dict[PurePosixPath, list[Path]] = {}  # each output: a video, or a sequence's folder
    places: dict[PurePosixPath, tuple[Output, tuple[str, ...], list[Output]] | OutputError] = {}
    for rel in relatives:
        source = Path(in_dir, rel)
        inputs.add_file(source, os.fspath(source))
        count = None if read is None else readers.count_samples(source, read)
        parts = tuple(readers.part_tags(count)) if count else ()
        try:
            target = dataset.target(rel, out_dir, SUFFIXES[fmt])
            base = Output.parse(target / PNG_PATTERN if fmt == "png" else target)
            written = _written(base, parts)
        except OutputError as e:  # a name that leaves the folder, too long, a '%' in a video's
            places[rel] = e
            continue
        places[rel] = base, parts, written
        targets[rel] = [Path(_target(output.path)) for output in written]
        for output in written:
            if output.sequence:
                outputs.add_sequence(output, _target(output.path))
            else:
                outputs.add_file(output.path, output.path)
    clashes = dataset.collisions(targets)

    jobs, failed = [], []
    for rel in relatives:
        if shard is not None and not dataset.in_shard(rel, *shard):
            continue
        source, place = os.fspath(Path(in_dir, rel)), places[rel]
        if isinstance(place, OutputError):
            failed.append(failure(source, None, place))
            continue
        base, parts, written = place
        if (problem := _problem(rel, written, clashes, targets, in_dir, inputs, posters)) is not None:
            failed.append(failure(source, base.path, problem))
            continue
        aims = None if targets_dir is None else Path(targets_dir, rel).with_suffix(".npy")
        jobs.append(Job(source, base.path, _size(source), poster_of(base.path) if posters else None,
                        targets=os.fspath(aims) if aims and aims.is_file() else None, parts=parts))
    jobs.sort(key=lambda job: (-job.size, os.fsencode(job.input)))
    return Plan(jobs, failed, inputs, outputs)


def _key(path: Path) -> str:
    return os.path.normpath(os.path.abspath(path))


def _problem(rel: PurePosixPath, written: list[Output], clashes: dict[PurePosixPath, PurePosixPath],
             targets: dict[PurePosixPath, list[Path]], in_dir: str | os.PathLike, inputs: _Places,
             posters: bool) -> str | None:
    """Why the file ``rel`` must not be rendered, if it must not: an output another file also
    takes, or an output or poster that would replace an input."""
    if rel in clashes:
        other = clashes[rel]
        theirs = {_key(t) for t in targets[other]}
        shared = next((o.path for o, t in zip(written, targets[rel]) if _key(t) in theirs), written[0].path)
        return f"its output {shared!r} is also the output of {os.fspath(Path(in_dir, other))!r}; rename one"
    for output in written:
        if (replaced := inputs.replaced_by(output)) is not None:
            return f"its output {output.path!r} would replace the input {replaced!r}"
        if posters and (replaced := inputs.replaced_by(poster_of(output.path))) is not None:
            return f"its poster {poster_of(output.path)!r} would replace the input {replaced!r}"
    return None


def settle(jobs: list[Job], skip_existing: bool) -> tuple[list[Job], list[Record]]:
    """Sweep each output folder once (dead runs' temporaries go, a set a dead run was swapping
    is made whole again: before its age is judged), then the jobs still to do and the records
    of those skipped as up to date."""
    for folder in dict.fromkeys(f for job in jobs for f in (*job.folders, job.holder)):
        files.sweep(folder)
    if not skip_existing:
        return jobs, []
    todo, skipped = [], []
    for job in jobs:
        (skipped if job.up_to_date() else todo).append(job)
    return todo, [Record(job.input, output, SKIPPED, poster=made if _exists(made) else None, sample=tag)
                  for job in skipped for output, made, tag in job.each()]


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
    made += [folder for job in ready if job.sequence for folder in job.folders if not folder.is_dir()]
    return ready, [failure(j.input, j.output, refused[j.holder]) for j in jobs if j.holder in refused], made


def remove_empty(folders: list[Path]) -> None:
    """Remove those of ``folders`` left empty (only failed files' went in them), deepest first."""
    for folder in sorted(set(folders), key=lambda p: len(p.parts), reverse=True):
        files.remove_empty([folder])
