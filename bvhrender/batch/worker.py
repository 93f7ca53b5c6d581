"""A batch worker process: one GL renderer, then jobs from the parent over a pipe, one at a time.

Messages to the parent: ("ready", None) or ("fatal", message) once, then per job any number of
("frames", n) and one ("done", [Record, ...]): the file's record, or one per sample of a file of
several. A file's failure is its one record; only a renderer that cannot start is fatal, as
every file would fail the same way.

Stopping: Ctrl-C is the parent's (SIGINT never reaches a worker); the parent's SIGTERM, or a closed
terminal's SIGHUP, raises ``KeyboardInterrupt`` at the render's next frame, inside the
encoder's sink, which removes its temporaries. A parent that has gone (killed, say) is noticed
at the next message and handled the same way: quietly, with no traceback.
"""

from __future__ import annotations

import signal
import time
from dataclasses import replace
from multiprocessing.connection import Connection

from .. import contacts, poster, signals
from ..encode import GIF_MAX_FPS
from ..errors import BVHRenderError, InputError
from ..gl import Renderer
from ..info import describe
from ..motion import Motion
from ..options import ReadOptions, RenderOptions
from ..pipeline import Written, render
from ..readers import TOGETHER, Samples, load
from .plan import Job
from .report import RENDERED, SKIPPED, Record, details, failure

REPORT_EVERY_S = 0.1  # frames are reported at most this often: a message per frame costs more than a frame


class _ParentGone(BaseException):
    """The parent's end of the pipe is closed: stop as a stop signal would (not a file's failure)."""


def _send(conn: Connection, message: tuple) -> None:
    try:
        conn.send(message)
    except OSError:  # BrokenPipeError and kin
        raise _ParentGone from None


def _receive(conn: Connection) -> Job | None:
    try:
        return conn.recv()
    except (EOFError, OSError):
        raise _ParentGone from None


class _FrameReporter:
    """``render``'s progress callback: the frames done since the last report, sent to the parent
    at most every ``REPORT_EVERY_S`` and after the last frame."""

    def __init__(self, conn: Connection):
        self.conn, self.sent, self.at = conn, 0, time.monotonic()

    def __call__(self, done: int, total: int) -> None:
        now = time.monotonic()
        if done == total or now - self.at >= REPORT_EVERY_S:
            _send(self.conn, ("frames", done - self.sent))
            self.sent, self.at = done, now


def _render(job: Job, options: RenderOptions, read: ReadOptions, renderer: Renderer, conn: Connection) -> list[Record]:
    """One file to its records: one, or one per sample of a file of several, each with what
    ``info`` says of its clip and its poster when the job has posters; for a job that only
    ``describes`` (its outputs are up to date), the details and posters alone. A failure is one
    record, the file's. Nothing is removed first: the sink replaces an output only once the new
    one is complete, so a failed re-render leaves the old outputs as they were."""
    started = time.perf_counter()
    try:
        if job.targets is not None:  # a targets file of the wrong shape fails this file alone
            options = options.replace(targets=job.targets)
        loaded = load(job.input, read)
        _check_parts(job, loaded, options)
        options = options if job.audio is None else options.replace(audio=job.audio)
        stats = None if job.describes else render(loaded, job.output, options, read=read, renderer=renderer,
                                                 progress=_FrameReporter(conn))
        clips = list(loaded) if job.parts else [loaded]
        written = (None,) * len(clips) if stats is None else stats.each
        gif = GIF_MAX_FPS if job.output.endswith(".gif") else None
        records = [_record(job.input, clip, output, made, tag, done, options, renderer, gif)
                   for clip, done, (output, made, tag) in zip(clips, written, job.each())]
    except Exception as e:  # one bad file never stops the rest
        if job.describes:  # its outputs stand: still skipped, saying why their details are missing
            error = f"{failure(job.input, job.output, e).error} (no details for the gallery)"
            return [Record(job.input, output, SKIPPED, error, sample=tag) for output, _, tag in job.each()]
        return [failure(job.input, job.output, e, time.perf_counter() - started)]
    if not job.parts:  # a file's one output: its record has the whole time, reading included
        records[0] = replace(records[0], seconds=round(time.perf_counter() - started, 3))
    return records


def _check_parts(job: Job, loaded: Motion | Samples, options: RenderOptions) -> None:
    """``InputError`` when the file no longer holds the samples the run planned outputs for (it
    was replaced meanwhile): other names were checked than it would write."""
    parts = tuple(c.part for c in loaded) if isinstance(loaded, Samples) and options.layout not in TOGETHER else ()
    if parts != job.parts:
        raise InputError(f"holds {_held(parts)} now but held {_held(job.parts)} when the run began (it changed "
                         "meanwhile): run again", job.input)


def _held(parts: tuple[str, ...]) -> str:
    return f"{len(parts)} samples" if parts else "one motion"


def _record(source: str, clip: Motion | Samples, output: str, made: str | None, tag: str | None,
            written: Written | None, options: RenderOptions, renderer: Renderer, max_fps: float | None) -> Record:
    """The record of one output: ``clip``'s details (none for samples drawn as one grid), its
    poster ``made`` (None: none wanted), and what its render did (``written``; None: not
    rendered, only described)."""
    started = time.perf_counter()
    if isinstance(clip, Samples):
        about, made, measures = {}, None, None
    else:
        about = details(describe(clip))
        if made is not None:
            poster.write(made, clip, options, renderer, max_fps)
        measures = (contacts.of_clip(clip.select(options.start, options.end)).summary()
                    if options.contacts and written is not None else None)
    seconds = time.perf_counter() - started + (written.seconds if written is not None else 0.0)
    if written is None:
        return Record(source, output, SKIPPED, None, 0, round(seconds, 3), **about, poster=made, sample=tag)
    return Record(source, output, RENDERED, None, written.frames, round(seconds, 3), **about, camera=written.camera,
                  poster=made, contacts=measures, sample=tag, warning=written.warning)


def serve(conn: Connection, options: RenderOptions, read: ReadOptions, device: int | None) -> None:
    """The worker's main function (the target of a spawned process, which ``pool`` starts with
    SIGINT ignored and blocked)."""
    try:
        signals.stop_on_signals(tuple(s for s in signals.STOP_SIGNALS if s != signal.SIGINT))
        try:
            renderer = Renderer(options.width, options.height, options.msaa, device=device)
        except BVHRenderError as e:
            _send(conn, ("fatal", str(e)))
            return
        except Exception as e:  # a driver's own failure: still one line
            _send(conn, ("fatal", f"cannot start a renderer: {type(e).__name__}: {e}"))
            return
        with renderer:
            _send(conn, ("ready", None))
            while (job := _receive(conn)) is not None:
                _send(conn, ("done", _render(job, options, read, renderer, conn)))
    except (KeyboardInterrupt, _ParentGone):
        pass  # told to stop, or nobody left to tell: the sink has cleaned up
