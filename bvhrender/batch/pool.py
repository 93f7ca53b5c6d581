"""The parent's side of a batch: worker processes (``worker.serve``) fed one job at a time.

Workers are started with "spawn": a GL context, or the threads of a library that made one,
must never cross a fork. Each has a pipe of its own and holds one job at a time, so the parent
always knows which file a worker has; a worker that dies (the OOM killer's SIGKILL) fails only
that file: its temporaries are swept here, as it cannot, and a fresh worker takes its place.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import signal
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from multiprocessing import resource_tracker
from multiprocessing.connection import wait

from .. import files, signals
from ..errors import RenderError
from ..options import ReadOptions, RenderOptions
from .plan import Job
from .report import Record, failure
from .worker import serve

STOP_GRACE_S = 10.0  # how long a worker may take to clean up after SIGTERM before SIGKILL
_SWEEPS = 10  # a bound on ``_Slot.sweep``'s repeats, for a temporary that cannot be removed


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextlib.contextmanager
def _sigint_ignored() -> Iterator[None]:
    """Block and ignore SIGINT while a worker is spawned: the child inherits both and keeps
    them, so Ctrl-C never reaches a worker, not even during its start-up (where Python would
    print a traceback), nor through a thread of its own (``signals.deferred`` would take an
    ignored signal over). A Ctrl-C meanwhile reaches the parent once it is unblocked here."""
    if not _main_thread():
        yield
        return
    resource_tracker.ensure_running()  # started by the first spawn, it would unblock SIGINT here
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT}) if hasattr(signal, "pthread_sigmask") else None
    handler = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, handler)
        if mask is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)


@contextlib.contextmanager
def stoppable() -> Iterator[None]:
    """SIGTERM and SIGHUP stop the run as Ctrl-C does (where they would kill the process
    outright), so the workers are told to clean up; the handlers are put back afterwards."""
    if not _main_thread():
        yield
        return
    defaults = [s for s in signals.STOP_SIGNALS if s != signal.SIGINT and signal.getsignal(s) == signal.SIG_DFL]
    signals.stop_on_signals(tuple(defaults))
    try:
        yield
    finally:
        for signum in defaults:
            signal.signal(signum, signal.SIG_DFL)


class _Slot:
    """One worker process, the device it draws on, and the job it holds."""

    def __init__(self, ctx, options: RenderOptions, read: ReadOptions, device: int | None):
        self.device = device
        self.conn, self._child = ctx.Pipe()
        self.process = ctx.Process(target=serve, args=(self._child, options, read, device), daemon=True)
        self.ready = False
        self.job: Job | None = None

    def start(self) -> None:
        try:
            with _sigint_ignored():
                self.process.start()
        finally:
            self._child.close()  # the worker's end, now the worker's alone

    def receive(self) -> tuple[str, object]:
        """The next message, or ("died", exit code) once the process is gone and all it sent is read."""
        try:
            if self.conn.poll():
                return self.conn.recv()
        except (EOFError, OSError):
            pass
        self.process.join()
        return "died", self.process.exitcode

    def hand(self, job: Job | None) -> None:
        """Give the worker ``job``, or None: finish. A worker that has just died is found by the
        caller's next ``wait``, still holding the job."""
        self.job = job
        with contextlib.suppress(OSError):
            self.conn.send(job)

    def sweep(self) -> None:
        """Remove the temporaries of the job this (dead) worker held. Its ffmpeg, left behind,
        may still be writing the last frames into a staging folder as it goes (it can create
        nothing once the folder is gone), so the sweep is repeated until it finds nothing."""
        if self.job is None:
            return
        for _ in range(_SWEEPS):  # the holder too: a poster is written beside a sequence's folder
            if not any([files.sweep(f, pid=self.process.pid) for f in {*self.job.folders, self.job.holder}]):
                break


def _death(exitcode: int | None) -> str:
    if exitcode is not None and exitcode < 0:
        try:
            return f"killed by {signal.Signals(-exitcode).name}"
        except ValueError:
            pass
    return f"exit code {exitcode}"


class Pool:
    """Workers rendering with ``options``; ``terminate`` stops whichever have started."""

    def __init__(self, options: RenderOptions, read: ReadOptions):
        self._ctx = multiprocessing.get_context("spawn")
        self._args = (options, read)
        self.slots: list[_Slot] = []

    def _start(self, device: int | None) -> _Slot:
        slot = _Slot(self._ctx, *self._args, device)
        self.slots.append(slot)  # before it starts: ``terminate`` must find it, whatever happens next
        slot.start()
        return slot

    def run(self, jobs: list[Job], devices: list[int | None], on_frames: Callable[[int], None],
            on_record: Callable[[Record], None]) -> None:
        """Render ``jobs`` in order with a worker per entry of ``devices`` (an EGL device index,
        or None: the default): ``on_frames(n)`` as frames are done, ``on_record`` per record (a
        file's, or each of its samples').
        ``RenderError`` when a worker cannot start its renderer."""
        active = [self._start(device) for device in devices]  # the workers not yet told to finish
        queue = deque(jobs)
        while active:
            ready = set(wait([s.conn for s in active] + [s.process.sentinel for s in active]))
            for slot in [s for s in active if s.conn in ready or s.process.sentinel in ready]:
                kind, payload = slot.receive()
                if kind == "frames":
                    on_frames(payload)
                    continue
                if kind == "fatal":
                    raise RenderError(payload)
                if kind == "died":
                    if not slot.ready:
                        raise RenderError(f"a batch worker exited while starting ({_death(payload)})")
                    slot.sweep()
                    on_record(failure(slot.job.input, slot.job.output,
                                      f"the worker process died ({_death(payload)})"))
                    active.remove(slot)
                    self.slots.remove(slot)
                    if queue:
                        active.append(self._start(slot.device))
                    continue
                if kind == "done":  # a file's records: one, or one per sample
                    for record in payload:
                        on_record(record)
                slot.ready = True
                slot.hand(queue.popleft() if queue else None)
                if slot.job is None:
                    active.remove(slot)

    def close(self) -> None:
        """Wait for the workers, each told to finish."""
        for slot in self.slots:
            slot.process.join()

    def terminate(self) -> None:
        """Stop every worker now: SIGTERM, so each removes its temporaries, and SIGKILL after
        ``STOP_GRACE_S`` (then its temporaries are swept here). A second Ctrl-C waits."""
        with signals.deferred():
            started = [slot for slot in self.slots if slot.process.pid is not None]
            for slot in started:
                if slot.process.is_alive():
                    slot.process.terminate()
            deadline = time.monotonic() + STOP_GRACE_S
            for slot in started:
                slot.process.join(max(0.0, deadline - time.monotonic()))
                if slot.process.is_alive():
                    slot.process.kill()
                    slot.process.join()
                slot.sweep()
