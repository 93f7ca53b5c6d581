"""What a run did: one ``Record`` per file, a ``Summary`` of them, and the JSON report."""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import asdict, dataclass

from .. import files
from ..errors import BVHRenderError, OptionError

RENDERED, SKIPPED, FAILED = "rendered", "skipped", "failed"


@dataclass(frozen=True)
class Record:
    """One file's line of the report. ``output`` is None when no output name could be made."""

    input: str
    output: str | None
    status: str  # RENDERED | SKIPPED | FAILED
    error: str | None = None
    frames: int = 0
    seconds: float = 0.0
    contacts: dict | None = None  # with --contacts: the foot-skating measures (contacts.Contacts.summary); only
    # then in the report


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
    """The counts of a run, and its wall time."""

    rendered: int
    skipped: int
    failed: int
    frames: int
    seconds: float

    @classmethod
    def of(cls, records: Iterable[Record], seconds: float) -> Summary:
        records = list(records)
        count = {status: sum(r.status == status for r in records) for status in (RENDERED, SKIPPED, FAILED)}
        return cls(**count, frames=sum(r.frames for r in records), seconds=seconds)

    @property
    def fps(self) -> float:
        return self.frames / self.seconds if self.seconds > 0 else 0.0

    def line(self) -> str:
        return (f"rendered {self.rendered}, skipped {self.skipped}, failed {self.failed} in "
                f"{self.seconds:.1f} s ({self.frames} frames, {self.fps:.1f} frames/s)")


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


def write_report(path: str | os.PathLike, records: list[Record], summary: Summary) -> None:
    """``{"summary": {...}, "files": [record, ...]}``, atomically: a reader sees the old report or
    the new one, and a full disk is an ``OutputError`` naming the report, with no temporary left."""
    doc = {"summary": {**asdict(summary), "frames_per_second": round(summary.fps, 3)},
           "files": [{k: v for k, v in asdict(r).items() if v is not None or k != "contacts"} for r in records]}
    files.write_json(path, doc)
