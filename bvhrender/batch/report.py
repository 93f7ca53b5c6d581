"""What a run did: one ``Record`` per output (a file's, or each sample's of a file of several), a
``Summary`` of them, and the JSON report."""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from .. import files
from ..errors import BVHRenderError, OptionError

RENDERED, SKIPPED, FAILED = "rendered", "skipped", "failed"


# What ``info`` says about a capture, kept per file for the gallery: Record field -> ``describe`` key.
DETAILS = {"clip_frames": "frames", "fps": "fps", "duration": "duration", "joints": "joints",
           "up_axis": "up_axis", "units": "units_guess", "caption": "caption", "skeleton": "skeleton"}


@dataclass(frozen=True)
class Record:
    """One output's line of the report: a file's, or one sample's of a file of several (whose
    failure is one record, for the file). ``output`` is None when no output name could be made.
    ``frames`` and ``seconds``: what this run rendered, in how long. The rest describe the
    capture as ``info`` does (None where unknown: a failure, or a file skipped with no earlier
    report to take them from), the camera the render used, and the poster, when one was made."""

    input: str
    output: str | None
    status: str  # RENDERED | SKIPPED | FAILED
    error: str | None = None
    frames: int = 0
    seconds: float = 0.0
    clip_frames: int | None = None
    fps: float | None = None
    duration: float | None = None
    joints: int | None = None
    up_axis: str | None = None
    units: str | None = None
    camera: str | None = None
    poster: str | None = None
    caption: str | None = None
    contacts: dict | None = None  # with --contacts: the foot-skating measures (contacts.Contacts.summary); only
    # then in the report
    warning: str | None = None  # something amiss that did not stop the file (no sound track, or one outside the video)
    skeleton: str | None = None  # a joint array's: which preset it was read with, and why (``info`` says the same)
    sample: str | None = None  # a file of samples (MDM's results.npy): which one ("00", "01", ...), a record each

    def carried(self, earlier: Mapping[str, Any]) -> Record:
        """This skipped record with an earlier report's details of the same file (its rendered
        frames, description, camera, caption) where it has none of its own."""
        return replace(self, **_missing(asdict(self), earlier, CARRIED))


CARRIED = ("frames", *DETAILS, "camera")  # what a skipped file takes from its earlier record


def _missing(own: Mapping[str, Any], earlier: Mapping[str, Any], fields: Iterable[str]) -> dict[str, Any]:
    """The ``fields`` that ``own`` lacks (None, or no frames) and ``earlier`` has."""
    return {f: earlier[f] for f in fields if own.get(f) in (None, 0) and earlier.get(f) is not None}


def details(summary: Mapping[str, Any]) -> dict[str, Any]:
    """The Record fields taken from ``info.describe``'s dict."""
    return {field: summary.get(key) for field, key in DETAILS.items()}


def failure(input: str, output: str | None, error: BaseException | str, seconds: float = 0.0) -> Record:
    """A failed record whose message is one line naming the file: ``file:line: reason`` as
    ``BVHError`` writes it, the file put in front of any other message (and an unexpected
    error's type)."""
    text = str(error) if isinstance(error, (str, BVHRenderError)) else f"{type(error).__name__}: {error}"
    text = " ".join(text.split())
    return Record(input, output, FAILED, text if text.startswith(input) else f"{input}: {text}",
                  seconds=round(seconds, 3))


@dataclass(frozen=True)
class Summary:
    """The counts of a run, its wall time, and whether it was stopped before the end (Ctrl-C, a
    signal: then the counts are of what it heard was done)."""

    rendered: int
    skipped: int
    failed: int
    frames: int
    seconds: float
    stopped: bool = False

    @classmethod
    def of(cls, records: Iterable[Record], seconds: float, stopped: bool = False) -> Summary:
        records = list(records)
        count = {status: sum(r.status == status for r in records) for status in (RENDERED, SKIPPED, FAILED)}
        frames = sum(r.frames for r in records if r.status == RENDERED)  # a skipped file's are an earlier run's
        return cls(**count, frames=frames, seconds=seconds, stopped=stopped)

    @property
    def fps(self) -> float:
        return self.frames / self.seconds if self.seconds > 0 else 0.0

    def line(self) -> str:
        return (f"{'stopped after: ' if self.stopped else ''}rendered {self.rendered}, skipped {self.skipped}, "
                f"failed {self.failed} in {self.seconds:.1f} s ({self.frames} frames, {self.fps:.1f} frames/s)")


def check_writable(path: str | os.PathLike) -> None:
    """``OptionError`` now, before any work, when the report could not be written there: a
    report that fails after hours of rendering would lose the run's account."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    if os.path.isdir(path):
        raise OptionError("report", f"{path!r} is a folder")
    if not os.path.isdir(folder):
        raise OptionError("report", f"the folder of {path!r} does not exist")
    try:
        files.check_writable(folder)
    except OSError as e:
        raise OptionError("report", f"cannot write {path!r}: {e.strerror}") from None


def write_report(path: str | os.PathLike, records: list[Record], summary: Summary,
                 root: str | os.PathLike | None = None) -> None:
    """``{"summary": {...}, "files": [record, ...]}``, atomically: a reader sees the old report or
    the new one, and a full disk is an ``OutputError`` naming the report, with no temporary left.

    ``root``: the output folder, for a report kept inside it (the gallery's). The report then
    says where that folder is from its own (``"root"``) and each file's output and poster
    relative to it (``"rel_output"``, ``"rel_poster"``), so the folder can be moved."""
    doc: dict[str, Any] = {"summary": {**asdict(summary), "frames_per_second": round(summary.fps, 3)},
                           "files": [{k: v for k, v in asdict(r).items() if v is not None or k != "contacts"}
                                     for r in records]}
    if root is not None:
        doc["root"] = _relative(root, os.path.dirname(os.path.abspath(path)))
        for entry in doc["files"]:
            for field in ("output", "poster"):
                entry["rel_" + field] = _relative(entry[field], root) if entry[field] else None
    files.write_json(path, doc)


def _relative(path: str | os.PathLike, start: str | os.PathLike) -> str:
    return Path(os.path.relpath(os.path.abspath(path), os.path.abspath(start))).as_posix()


# -- reports kept inside an output folder (``batch --gallery``), read back by the gallery ------
FOLDER = ".bvhrender"  # inside the output folder: the reports of the runs into it
PAGE = "index.html"  # the gallery's page, by default, inside the folder it shows


def kept_report(out_dir: str | os.PathLike, shard: tuple[int, int] | None) -> Path:
    """Where a run into ``out_dir`` keeps its report: one per shard, so shards never overwrite
    each other's (``report.json``; ``report-3-of-16.json`` for shard 3 of 16)."""
    return Path(out_dir, FOLDER, "report.json" if shard is None else f"report-{shard[0]}-of-{shard[1]}.json")


def _key(entry: Mapping[str, Any]) -> str:
    return os.path.normpath(entry["output_path"] or os.path.abspath(entry["input"]))


def _entries(report: Path) -> list[dict[str, Any]]:
    """The files of one kept report, each with ``output_path`` and ``poster_path`` resolved
    from where the report lies (None where it has none); ``BVHRenderError`` naming the report
    when it is not one."""
    def refused(why: str) -> BVHRenderError:
        return BVHRenderError(f"{report}: not a bvhrender batch report ({why})")

    try:
        doc = json.loads(report.read_bytes())
    except OSError as e:
        raise BVHRenderError(f"{report}: cannot read the report: {e.strerror or e}") from None
    except (ValueError, RecursionError) as e:  # not UTF-8 or not JSON
        raise refused(f"not JSON: {' '.join(str(e).split())}") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("files"), list):
        raise refused('expected an object with a "files" list')
    root = doc.get("root", "..")
    if not isinstance(root, str):
        raise refused('"root" is not a path')
    found = []
    for entry in doc["files"]:
        if not isinstance(entry, dict) or not isinstance(entry.get("input"), str) or entry.get("status") not in (
                RENDERED, SKIPPED, FAILED):
            raise refused("a file without its input or status")
        entry = dict(entry)
        for field in ("output", "poster"):
            rel = entry.get("rel_" + field)
            entry[field + "_path"] = os.path.abspath(report.parent / root / rel) if isinstance(rel, str) else None
        found.append(entry)
    return found


def kept_reports(folder: str | os.PathLike) -> list[Path]:
    """The reports kept under ``folder`` (``FOLDER/report*.json`` at any depth), oldest first."""
    found = Path(folder).glob(f"**/{FOLDER}/report*.json")
    return sorted(found, key=lambda p: (p.stat().st_mtime_ns, os.fsencode(p)))


def read_kept(folder: str | os.PathLike) -> dict[str, dict[str, Any]]:
    """Every kept report under ``folder`` (a sharded run's, runs into sub-folders) merged: one
    entry per file, keyed by its output's absolute path (its input's where it has none). A
    newer report's entry wins; a skipped one takes the details it lacks from the entry it
    replaces, so a ``--skip-existing`` rerun keeps them."""
    merged: dict[str, dict[str, Any]] = {}
    for report in kept_reports(folder):
        for entry in _entries(report):
            key = _key(entry)
            earlier = merged.get(key)
            if earlier is not None and entry["status"] == SKIPPED:
                entry = {**entry, **_missing(entry, earlier, (*CARRIED, "poster_path"))}
            merged[key] = entry
    return merged


def key_of(record: Record) -> str:
    """The key ``read_kept`` gives this record's file."""
    return _key({"output_path": os.path.abspath(record.output) if record.output else None, "input": record.input})
