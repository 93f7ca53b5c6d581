"""``bvhrender check``: golden-image tests of renders, for CI.

Each clip's key frames are rendered (output frame numbers, after ``start``/``fps``) and compared
with its golden set (``golden.py``), or, with ``update``, stored as the new set. Precedence: the
stored settings are the base and what is given explicitly replaces them (``update`` stores the
result, which is how a set's settings change). Frames: those given, else the stored ones, else
four evenly spaced.

A frame passes when ``imagediff.compare``'s score, the fraction of pixels with no pixel of
nearly the same colour within one pixel in the other image, is at most the tolerance. On a
mismatch the clip's evidence folder gets ``frame_00050.rendered.png``, ``.diff.png`` and
``.strip.png`` (golden | rendered | difference), so a reviewer sees what moved.

A folder of clips: every clip's golden set and evidence folder mirror its path inside the
golden and evidence folders (``dataset.target``), never outside them. A clip that cannot be
checked (a bad file, a bad stored set, frames past its end) is that clip's error; the run goes on.
"""

from __future__ import annotations

import contextlib
import os
import re
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field, replace
from pathlib import Path, PurePosixPath

import numpy as np

from . import dataset, files, golden, imagediff
from .dataset import DEFAULT_GLOB
from .errors import BVHRenderError, OptionError, RenderError
from .gl import Renderer, lent
from .golden import Settings, frame_file
from .readers import load
from .scene import Scene
from .timeline import evenly_spaced

__all__ = ["DEFAULT_GLOB", "ClipResult", "FrameResult", "Settings", "format_line", "run", "write_junit"]

KEY_FRAMES = 4  # frames checked when neither given nor stored
_EVIDENCE = re.compile(r"frame_\d+\.(rendered|diff|strip)\.png")
_NOT_XML = re.compile("[^\t\n\r\x20-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")  # XML 1.0 has no way to write these


@dataclass(frozen=True)
class FrameResult:
    frame: int
    passed: bool
    score: float | None = None  # imagediff's fraction of differing pixels; None: not compared
    limit: float | None = None  # the tolerance it was held to
    note: str = ""  # why it failed, or what the update did


@dataclass
class ClipResult:
    name: str  # the clip's path relative to the checked folder, without its extension
    source: str
    frames: list[FrameResult] = field(default_factory=list)
    error: str | None = None  # the clip could not be checked at all
    seconds: float = 0.0

    @property
    def passed(self) -> bool:
        return self.error is None and all(f.passed for f in self.frames)


def format_line(clip: ClipResult, frame: FrameResult) -> str:
    """One line per frame: verdict, clip, frame, the difference measure, and why."""
    verdict = "ok" if frame.passed else "FAIL"
    score = "" if frame.score is None else f": {frame.score:.3%} of pixels differ (limit {frame.limit:.3%})"
    note = f"  {frame.note}" if frame.note else ""
    return f"{verdict:4}  {clip.name} frame {frame.frame}{score}{note}"


# -- what to check -------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Job:
    name: str
    source: Path
    golden: Path | None = None  # None: no place for it (``error`` says why)
    evidence: Path | None = None
    error: str | None = None


def _check_report(report: str | os.PathLike, jobs: list[_Job], golden_root: Path) -> None:
    """``OptionError`` for a report that would replace a clip, or lie in the golden sets or a
    clip's evidence folder (both the check's own)."""
    for job in jobs:
        if files.same_file(report, job.source) or os.path.realpath(report) == os.path.realpath(job.source):
            raise OptionError("junit", f"{os.fspath(report)!r} would replace the clip {os.fspath(job.source)!r}")
    for folder in [golden_root, *(job.evidence for job in jobs if job.evidence is not None)]:
        if files.inside(report, folder):
            raise OptionError("junit", f"{os.fspath(report)!r} lies in {os.fspath(folder)!r}, which the check "
                                       "writes: choose a place outside it")


def _job(relative: PurePosixPath, source: Path, golden_root: Path, failures: Path, single: bool) -> _Job:
    """One clip's places: its golden set (``golden_root`` itself for a single clip) and its
    evidence folder, both inside the folders given."""
    name = source.stem if single else relative.with_suffix("").as_posix()
    try:
        gold = golden_root if single else dataset.target(relative, golden_root, "")
        return _Job(name, source, gold, dataset.target(relative, failures, ""))
    except BVHRenderError as e:
        return _Job(name, source, error=str(e))


def _jobs(source: Path, golden_root: Path, failures: Path, pattern: str) -> list[_Job]:
    if source.is_file():
        return [_job(PurePosixPath(source.name), source, golden_root, failures, single=True)]
    if not source.is_dir():
        raise BVHRenderError(f"{os.fspath(source)}: no such file or folder")
    found = dataset.discover(source, pattern)
    if not found:
        raise BVHRenderError(f"no files match {pattern!r} under {os.fspath(source)}")
    jobs = {rel: _job(rel, source / rel, golden_root, failures, single=False) for rel in found}
    clashes = dataset.collisions({rel: job.golden for rel, job in jobs.items() if job.golden is not None})
    for rel, other in clashes.items():
        jobs[rel] = replace(jobs[rel], error=f"{rel} and {other} would share the golden set "
                                             f"{os.fspath(jobs[rel].golden)!r}; rename one")
    return list(jobs.values())


# -- checking ------------------------------------------------------------------------------------
def run(
    clips_path: str | os.PathLike,
    golden_root: str | os.PathLike,
    given: Settings,
    explicit: set[str],
    *,
    failures: str | os.PathLike,
    update: bool = False,
    pattern: str = DEFAULT_GLOB,
    device: int | None = None,
    report: str | os.PathLike | None = None,
) -> list[ClipResult]:
    """Check (or with ``update``, store) the golden frames of one clip, whose golden set is the
    folder ``golden_root``, or of every clip under a folder (``pattern``), whose sets mirror it
    inside ``golden_root``. ``explicit``: the names of the settings given on purpose, which
    replace the stored ones. One GL context draws every clip. ``report``: where a report of the
    results will be written (``write_junit``), refused before any work if it would replace a
    clip or lie among the golden sets or the evidence."""
    jobs = _jobs(Path(clips_path), Path(golden_root), Path(failures), pattern)
    if report is not None:
        _check_report(report, jobs, Path(golden_root))
    with lent(device=device) as renderer:
        return [_check_clip(job, given, explicit, update, renderer) for job in jobs]


def _check_clip(job: _Job, given: Settings, explicit: set[str], update: bool, renderer: Renderer) -> ClipResult:
    result = ClipResult(job.name, os.fspath(job.source), error=job.error)
    if job.error is not None:
        return result
    started = time.perf_counter()
    try:
        settings = _settings(job.golden, given, explicit, update)
        scene = Scene(load(job.source, settings.read), settings.options)
        frames = list(settings.frames or evenly_spaced(scene.length, KEY_FRAMES))
        if frames[-1] >= scene.length:
            raise RenderError(f"{os.fspath(job.source)}: frame {frames[-1]} is past the end of its "
                              f"{scene.length}-frame render (choose other --frames)")
        images = _images(scene, frames, renderer)
        if update:
            golden.write(job.golden, replace(settings, frames=tuple(frames)), images)
            result.frames = [FrameResult(index, True, note="written") for index in frames]
        else:
            result.frames = _compare(job, frames, images, settings.tolerance)
    except BVHRenderError as e:
        result.error = str(e)
    except OSError as e:  # a folder that cannot be read or made: this clip's, not the run's
        result.error = f"{e.filename}: {e.strerror}" if e.filename else str(e)
    result.seconds = time.perf_counter() - started
    return result


def _settings(folder: Path, given: Settings, explicit: set[str], update: bool) -> Settings:
    """The stored settings with the explicit ones over them. A stored file that cannot be used
    fails the clip, unless this is the update that replaces it (from ``given``)."""
    try:
        stored = golden.read(folder)
    except golden.StoredError:
        if not update:
            raise
        stored = None
    return given if stored is None else stored.merged(given, explicit)


def _images(scene: Scene, frames: list[int], renderer: Renderer):
    for frame in scene.frames(frames):
        renderer.draw(frame)
        yield renderer.rgb()


def _compare(job: _Job, frames: list[int], images, tolerance: float | None) -> list[FrameResult]:
    limit = imagediff.MAX_BAD if tolerance is None else tolerance
    with _Evidence(job.evidence) as evidence:
        return [_compare_frame(index, job.golden / frame_file(index), image, limit, evidence)
                for index, image in zip(frames, images)]


def _compare_frame(index: int, path: Path, image: np.ndarray, limit: float, evidence: _Evidence) -> FrameResult:
    """One frame against its golden image: a golden image that is missing, unreadable or of
    another size fails this frame alone."""
    try:
        expected = golden.image(path)
    except golden.StoredError as e:
        return FrameResult(index, False, note=str(e))
    if expected.shape != image.shape:
        (gh, gw), (rh, rw) = expected.shape[:2], image.shape[:2]
        shown = evidence.add(index, expected, image, None)
        return FrameResult(index, False, note=f"sizes differ: golden image {path} is {gw}x{gh}, the render {rw}x{rh} "
                                              f"(see {shown})")
    comparison = imagediff.compare(expected, image, max_bad=limit)
    if comparison.passed:
        return FrameResult(index, True, comparison.score, limit)
    shown = evidence.add(index, expected, image, comparison.diff_image)
    return FrameResult(index, False, comparison.score, limit, note=f"see {shown}")


def strip(*images: np.ndarray, gap: int = 4) -> np.ndarray:
    """Images side by side on white, top-aligned, ``gap`` pixels apart."""
    height = max(im.shape[0] for im in images)
    out = np.full((height, sum(im.shape[1] for im in images) + gap * (len(images) - 1), 3), 255, np.uint8)
    x = 0
    for im in images:
        out[: im.shape[0], x : x + im.shape[1]] = im[..., :3]
        x += im.shape[1] + gap
    return out


class _Evidence:
    """One clip's failure images, swapped in as one set for those an earlier run left (a stale
    strip would show a failure that is gone). The folder is made only when there is something
    to show, and only evidence names are ever replaced in it."""

    def __init__(self, folder: Path):
        self.folder = folder
        self._stack = contextlib.ExitStack()
        self._staged: Path | None = None
        self._made: list[Path] = []

    def __enter__(self) -> _Evidence:
        return self

    def add(self, index: int, expected: np.ndarray, rendered: np.ndarray, diff: np.ndarray | None) -> Path:
        """Stage one frame's images; the path its strip will have (with no ``diff``, frames of
        two sizes: the rendered frame alone, and its path)."""
        if self._staged is None:
            self._made = files.make_folders(self.folder)
            self._staged = self._stack.enter_context(self._replace())
        stem = frame_file(index).removesuffix(".png")
        images = [("rendered", rendered)]
        if diff is not None:
            images += [("diff", diff), ("strip", strip(expected, rendered, diff))]
        for kind, image in images:
            files.write_png(self._staged / f"{stem}.{kind}.png", image)
        return self.folder / f"{stem}.{images[-1][0]}.png"

    def _replace(self):
        files.sweep(self.folder)
        return files.replace_set(self.folder, _EVIDENCE.fullmatch)

    def __exit__(self, *exc) -> None:
        try:
            if exc[0] is None and self._staged is None and self.folder.is_dir() \
                    and any(_EVIDENCE.fullmatch(name) for name in os.listdir(self.folder)):
                self._stack.enter_context(self._replace())  # an empty set: all pass now, the old evidence goes
            self._stack.__exit__(*exc)
        finally:
            files.remove_empty(self._made)  # only folders this run made, and only if left empty


# -- reports -------------------------------------------------------------------------------------
def write_junit(path: str | os.PathLike, results: list[ClipResult]) -> None:
    """JUnit XML, atomically: one testcase per clip and frame (a ``failure``), or per clip that
    could not be checked (an ``error``). Characters XML cannot hold (control bytes quoted from
    a broken file, undecodable file names) are written as U+FFFD, so the report always parses."""
    suite = ET.Element("testsuite", name="bvhrender check")
    cases = failures = errors = 0

    def case(clip: ClipResult, name: str, seconds: float) -> ET.Element:
        return ET.SubElement(suite, "testcase", classname=_xml(clip.name), name=name, time=f"{seconds:.3f}")

    for clip in results:
        if clip.error is not None:
            message = _xml(clip.error)
            ET.SubElement(case(clip, "render", clip.seconds), "error", message=message).text = message
            cases, errors = cases + 1, errors + 1
        for frame in clip.frames:
            element = case(clip, f"frame {frame.frame}", clip.seconds / len(clip.frames))
            if not frame.passed:
                message = _xml(format_line(clip, frame))
                ET.SubElement(element, "failure", message=message).text = message
                failures += 1
            cases += 1
    suite.set("tests", str(cases))
    suite.set("failures", str(failures))
    suite.set("errors", str(errors))
    suite.set("time", f"{sum(c.seconds for c in results):.3f}")
    root = ET.Element("testsuites")
    root.append(suite)
    files.write_bytes(path, ET.tostring(root, encoding="utf-8", xml_declaration=True))


def _xml(text: str) -> str:
    return _NOT_XML.sub("\ufffd", text)
