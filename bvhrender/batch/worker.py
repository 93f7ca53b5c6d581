"""A batch worker process: one GL renderer, then jobs from the parent over a pipe, one at a time.

Messages to the parent: ("ready", None) or ("fatal", message) once, then per job any number of
("frames", n) and one ("done", Record). A file's failure is its record; only a renderer that
cannot start is fatal, as every file would fail the same way.

Stopping: Ctrl-C is the parent's (SIGINT never reaches a worker); the parent's SIGTERM, or a closed
terminal's SIGHUP, raises ``KeyboardInterrupt`` at the render's next frame, inside the
encoder's sink, which removes its temporaries. A parent that has gone (killed, say) is noticed
at the next message and handled the same way: quietly, with no traceback.
"""

from __future__ import annotations

import signal
import time
from multiprocessing.connection import Connection

from .. import contacts, poster, signals
from ..encode import GIF_MAX_FPS
from ..errors import BVHRenderError
from ..gl import Renderer
from ..info import describe
from ..options import ReadOptions, RenderOptions
from ..pipeline import render
from ..readers import Samples, load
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


def _render(job: Job, options: RenderOptions, read: ReadOptions, renderer: Renderer, conn: Connection) -> Record:
    """One file to its record (with what ``info`` says of it), and its poster when the job has
    one; for a job that only ``describes`` (its output is up to date), the details and poster
    alone. Nothing is removed first: the sink replaces the output only once the new one is
    complete, so a failed re-render leaves the old output as it was."""
    started = time.perf_counter()
    try:
        if job.targets is not None:  # a targets file of the wrong shape fails this file alone
            options = options.replace(targets=job.targets)
        clip = load(job.input, read)
        several = isinstance(clip, Samples)  # rendered as ``render`` renders them, an output each: none to describe
        stats = None if job.describes else render(job.input if several else clip, job.output, options, read=read,
                                                 renderer=renderer, progress=_FrameReporter(conn))
        about = {} if several else details(describe(clip))
        made = None if several else job.poster
        if made is not None:
            poster.write(made, clip, options, renderer, GIF_MAX_FPS if job.output.endswith(".gif") else None)
        measures = (contacts.of_clip(clip.select(options.start, options.end)).summary()
                    if options.contacts and stats is not None and not several else None)
    except Exception as e:  # one bad file never stops the rest
        if job.describes:  # its output stands: still skipped, saying why its details are missing
            error = failure(job.input, job.output, e).error
            return Record(job.input, job.output, SKIPPED, f"{error} (no details for the gallery)")
        return failure(job.input, job.output, e, time.perf_counter() - started)
    seconds = round(time.perf_counter() - started, 3)
    if stats is None:
        return Record(job.input, job.output, SKIPPED, None, 0, seconds, **about, poster=made)
    return Record(job.input, job.output, RENDERED, None, stats.frames, seconds, **about, camera=options.camera,
                  poster=made, contacts=measures)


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
