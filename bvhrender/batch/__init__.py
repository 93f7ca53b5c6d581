"""``bvhrender batch``: render every BVH file under a folder, in parallel, resumably.

    plan     which files, where each output goes, which must not be rendered, which are done
    pool     the parent's side: spawned workers, one job each at a time, deaths survived
    worker   a worker process: one GL renderer, a file at a time
    report   a record per output (a file's, or each sample's), the summary, the JSON report

Every output appears atomically (a PNG sequence as a whole set), so whatever stops a run (a
file's failure, Ctrl-C, SIGTERM, a killed worker or parent) leaves each output either as it was
or complete, and no temporary behind. Library code never prints: ``run`` reports through
callbacks. Workers are spawned, so a script calling ``run`` must do so under
``if __name__ == "__main__":``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import time
from collections.abc import Callable
from pathlib import Path

from .. import audio, dataset, files
from ..encode import KINDS, check_frame_size
from ..errors import OptionError
from ..options import ReadOptions, RenderOptions, build
from ..readers import TOGETHER
from . import plan
from .plan import Job, poster_of
from .pool import Pool, stoppable
from .report import (
    FAILED,
    FOLDER,
    PAGE,
    RENDERED,
    SKIPPED,
    Record,
    Summary,
    check_writable,
    kept_report,
    key_of,
    read_kept,
    write_report,
)

__all__ = ["FAILED", "RENDERED", "SKIPPED", "Record", "Summary", "default_jobs", "run", "write_report"]


def default_jobs() -> int:
    """The CPUs this process may run on: a Slurm allocation or a taskset, not the whole node."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # macOS, Windows
        return os.cpu_count() or 1


def _shard(shard: tuple[int, int] | str | None) -> tuple[int, int] | None:
    """``(K, N)`` or ``"K/N"``, checked by the one parser either way."""
    if shard is None:
        return None
    if isinstance(shard, str):
        return dataset.parse_shard(shard)
    if not isinstance(shard, (tuple, list)) or not all(isinstance(v, int) and not isinstance(v, bool) for v in shard):
        raise OptionError("shard", f"expected (K, N) or 'K/N', got {shard!r}")
    return dataset.parse_shard("/".join(map(str, shard)))


def _check_device(device: int | str | None) -> None:
    if device in (None, "all"):
        return
    if not isinstance(device, int) or isinstance(device, bool) or device < 0:
        raise OptionError("device", f"must be a device number (0, 1, ...) or 'all', got {device!r}")
    from ..gl import device_count

    count = device_count()
    if count and device >= count:
        raise OptionError("device", f"no device {device}: EGL lists {count} (0 to {count - 1})")


def _devices(device: int | str | None, workers: int) -> list[int | None]:
    """The device of each worker: all on ``device`` (None: the default), or with ``"all"``
    worker i on device i modulo the devices EGL lists."""
    if device != "all":
        return [device] * workers  # type: ignore[list-item]
    from ..gl import device_count

    count = max(1, device_count())
    return [i % count for i in range(workers)]


def _check_usage(out_dir: str | os.PathLike, fmt: str, pattern: str, shard: tuple[int, int] | str | None,
                 options: RenderOptions, jobs: int | None, device: int | str | None,
                 report: str | os.PathLike | None, audio_dir: str | os.PathLike | None) -> tuple[int, int] | None:
    """``OptionError`` for any wrong usage, before any work; the shard as (K, N)."""
    if fmt not in KINDS:
        raise OptionError("format", f"unknown format {fmt!r}; choose from {', '.join(KINDS)}")
    dataset.check_pattern(pattern)
    shard = _shard(shard)
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise OptionError("output", f"{os.fspath(out_dir)!r} is not a folder")
    check_frame_size(fmt, options.width, options.height)
    if jobs is not None and (not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1):
        raise OptionError("jobs", f"must be a whole number of at least 1, got {jobs!r}")
    _check_device(device)
    if report is not None:
        check_writable(report)
    if audio_dir is not None:
        if fmt != "mp4":
            raise OptionError("audio_dir", f"sound goes only into MP4 output, not {fmt.upper()}")
        if not os.path.isdir(audio_dir):
            raise OptionError("audio_dir", f"{os.fspath(audio_dir)!r} is not a folder")
    return shard


def _with_sound(todo: list[Job], in_dir: str | os.PathLike, audio_dir: str | os.PathLike) -> tuple[list[Job], dict]:
    """Each job with its track from ``audio_dir`` (``audio.find``), and a warning per input
    that has none (it renders silent)."""
    jobs, missing = [], {}
    for job in todo:
        if job.describes:  # not rendered: no sound wanted
            jobs.append(job)
            continue
        relative = os.path.relpath(job.input, in_dir)
        track = audio.find(audio_dir, relative)
        if track is None:
            stem = os.path.join(os.fspath(audio_dir), os.path.splitext(relative)[0])
            missing[job.input] = f"no sound track: none of {stem}{{{','.join(audio.EXTENSIONS)}}}"
        jobs.append(dataclasses.replace(job, audio=track))
    return jobs, missing


def run(
    in_dir: str | os.PathLike,
    out_dir: str | os.PathLike,
    options: RenderOptions,
    read: ReadOptions | None = None,
    *,
    fmt: str = "mp4",
    pattern: str = dataset.DEFAULT_GLOB,
    jobs: int | None = None,
    shard: tuple[int, int] | str | None = None,
    skip_existing: bool = False,
    report: str | os.PathLike | None = None,
    device: int | str | None = None,
    audio_dir: str | os.PathLike | None = None,
    gallery: bool = False,
    targets_dir: str | os.PathLike | None = None,
    on_record: Callable[[Record], None] | None = None,
    on_frames: Callable[[int], None] | None = None,
    on_plan: Callable[[int], None] | None = None,
) -> Summary:
    """Render the (shard's) files under ``in_dir`` into ``out_dir``, mirroring its folders
    (``a/b.bvh`` to ``OUT/a/b.mp4``, or with ``fmt="png"`` to ``OUT/a/b/%05d.png``).

    Wrong usage is an ``OptionError`` before any work: the format, ``pattern``, ``shard`` (K, N)
    or ``"K/N"``, the frame size for the format, ``jobs``, ``device`` (an index, or ``"all"`` to
    spread the workers over every device) and a ``report`` path that cannot be written or would
    replace an input or an output. A file's failure is its record, never raised.
    ``audio_dir``: each capture's sound track is ``audio_dir/<its relative path>`` with the
    extension ``.wav``, ``.mp3``, ``.m4a`` or ``.flac`` (``audio.find``); one without renders silent,
    its record's ``warning`` saying so.

    ``gallery``: a poster beside each output (``poster.py``), the run's report kept inside
    ``out_dir`` (``report.kept_report``; files skipped by ``skip_existing`` take their details
    from the reports kept there before, or are read and described, not rendered, where none
    has them) and, at the end, the page ``OUT/index.html`` of every report kept there
    (``gallery.py``).

    ``targets_dir``: a folder of target points per capture (``a/b.bvh`` takes ``a/b.npy`` there
    where there is one; see ``--targets``); one of the wrong shape fails that file alone.

    A file of several samples (MDM's results.npy) is rendered as ``render`` renders it, an
    output per sample (``a/r.mp4`` -> ``a/r_00.mp4``, ...), each with a record, a poster and a
    card of its own, and skipped only when every one is up to date; its failure is one record.
    With ``layout="grid"`` or ``"overlay"`` it is one output, one record.

    ``on_plan(n)`` once the plan is made: n files are to come, their records through
    ``on_record(record)`` as each file fails or is rendered (files skipped by ``skip_existing``
    are only counted);
    ``on_frames(n)`` as frames are done. Ctrl-C (or SIGTERM, SIGHUP) stops the workers, each
    removing its temporaries, and is raised again.
    """
    started = time.perf_counter()
    options, read = build(options, read)
    shard = _check_usage(out_dir, fmt, pattern, shard, options, jobs, device, report, audio_dir)
    if targets_dir is not None and not os.path.isdir(targets_dir):
        raise OptionError("targets_dir", f"{os.fspath(targets_dir)!r} is not a folder")
    the_plan = plan.make(in_dir, out_dir, fmt, pattern, shard, posters=gallery, targets_dir=targets_dir,
                         read=None if options.layout in TOGETHER else read,
                         aside=tuple(p for p in (read.mean, read.std, read.skeleton) if p is not None))
    if report is not None and (replaced := _replaced_by_report(the_plan, Path(report), Path(out_dir), gallery)):
        raise OptionError("report", f"{os.fspath(report)!r} would replace {replaced}")
    if gallery:
        _check_page(the_plan, Path(out_dir, PAGE))
    kept = read_kept(out_dir) if gallery and os.path.isdir(out_dir) else {}  # a bad one fails now, not at the end

    due, missing = _with_sound(the_plan.jobs, in_dir, audio_dir) if audio_dir is not None else (the_plan.jobs, {})
    todo, records = plan.settle(due, skip_existing)  # a track newer than its render renders again
    records = [r.carried(kept[key_of(r)]) if key_of(r) in kept else r for r in records]
    if gallery:  # a file skipped with no details known (rendered without --gallery): described, not rendered
        unknown = {r.input for r in records if r.joints is None or r.poster is None}
        todo += [dataclasses.replace(job, describes=True) for job in the_plan.jobs if job.input in unknown]
        records = [r for r in records if r.input not in unknown]
    todo, refused, made = plan.make_folders(todo, out_dir) if todo else ([], [], [])
    failed = the_plan.failed + refused
    records += failed
    on_record = on_record or (lambda record: None)
    if on_plan is not None:
        on_plan(len(failed) + len(todo))
    for record in failed:
        on_record(record)

    def settled(record: Record) -> None:
        if record.input in missing:
            record = dataclasses.replace(record, warning=missing[record.input])
        records.append(record)
        on_record(record)

    def reported(stopped: bool = False) -> Summary:
        records.sort(key=lambda r: (os.fsencode(r.input), r.sample or ""))
        summary = Summary.of(records, time.perf_counter() - started, stopped)
        if report is not None:
            write_report(report, records, summary)
        return summary

    try:
        if todo:
            _render(todo, options, read, _devices(device, min(jobs or default_jobs(), len(todo))),
                    on_frames or (lambda n: None), settled)
    except BaseException:  # stopped (Ctrl-C, a signal): the report says what was done, then the stop goes on
        with contextlib.suppress(Exception):
            reported(stopped=True)
        raise
    finally:
        plan.remove_empty(made)
    summary = reported()
    if gallery:
        _keep(out_dir, shard, records, summary)
    return summary


def _replaced_by_report(the_plan: plan.Plan, report: Path, out_dir: Path, gallery: bool) -> str | None:
    """What a report written at ``report`` would replace, in words: an input or an output, a
    poster or the runs' kept reports (``report.FOLDER``), or the page (with ``gallery``, or one
    there from an earlier run)."""
    if (replaced := the_plan.replaces(report)) is not None:
        return replaced
    real = os.path.realpath(report)
    if real == os.path.realpath(out_dir / PAGE) and (gallery or report.is_file()):
        return "the gallery's page"
    if files.inside(report, out_dir / FOLDER):
        return "the gallery's record of the runs"
    posters = (poster_of(output) for job in the_plan.jobs for output in job.outputs)  # this run's or an earlier one's
    return next((f"the poster {p!r}" for p in posters if os.path.realpath(p) == real), None)


def _check_page(the_plan: plan.Plan, page: Path) -> None:
    """``OptionError`` for a gallery page that would replace an input, an output or a file of someone else's."""
    from ..gallery import check_output

    if (replaced := the_plan.replaces(page)) is not None:
        raise OptionError("gallery", f"its page {os.fspath(page)!r} would replace {replaced}")
    if page.parent.is_dir():
        try:
            check_output(page.parent, page)
        except OptionError as e:
            raise OptionError("gallery", e.reason) from None


def _keep(out_dir: str | os.PathLike, shard: tuple[int, int] | None, records: list[Record], summary: Summary) -> None:
    """The run's report kept inside ``out_dir``, then the page of every report kept there."""
    from ..gallery import write_page

    kept = kept_report(out_dir, shard)
    files.make_folders(kept.parent)
    write_report(kept, records, summary, root=out_dir)
    write_page(out_dir)


def _render(todo: list[Job], options: RenderOptions, read: ReadOptions, devices: list[int | None],
            on_frames: Callable[[int], None], on_record: Callable[[Record], None]) -> None:
    """The pool over ``todo``, stopped at once (and the error raised again) on anything unexpected."""
    pool = Pool(options, read)
    with stoppable():
        try:
            pool.run(todo, devices, on_frames, on_record)
        except BaseException:
            pool.terminate()
            raise
    pool.close()
