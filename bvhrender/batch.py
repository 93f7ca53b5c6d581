"""``bvhrender batch``: render every BVH file under a folder, in parallel, resumably.

The parts, in the order a run uses them:
- discovery (``discover``) and sharding (``in_shard``): which files, and which 1/N of them;
- planning (``plan``): the output path of each file, the ones already done (``is_up_to_date``),
  longest first so the pool ends evenly;
- the pool (``_Pool``): worker processes started with "spawn" (a GL context must never cross a
  fork), each opening one ``gl.Renderer`` and reusing it for every file it is handed; the parent
  hands out one file at a time over a pipe per worker, so it always knows which file a worker
  holds and can report a worker that dies as that file's failure;
- the report (``Record``, ``Summary``, ``write_report``).

Ctrl-C reaches only the parent (workers ignore SIGINT; ffmpeg runs in a session of its own); the
parent sends each worker SIGTERM, which a worker turns into KeyboardInterrupt at its next frame
(``_Stop``) so the encoder's sink removes its temporary file. Outputs are atomic, so what is left
is complete.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import os
import signal
import sys
import time
from collections import deque
from dataclasses import asdict, dataclass
from multiprocessing.connection import wait
from pathlib import Path

from .clip import load
from .encode import check_frame_size, check_writable, make_folders, remove_empty
from .errors import BVHRenderError, OutputError, RenderError
from .options import RenderOptions
from .render import render

FORMATS = ("mp4", "gif", "png")
DEFAULT_GLOB = "**/*.bvh"
PNG_PATTERN = "%05d.png"
DONE_MARKER = ".complete"  # written into a PNG sequence folder once every frame is in it
_STOP_GRACE_S = 10.0  # how long a worker may take to clean up after SIGTERM before SIGKILL


# -- which files ---------------------------------------------------------------------------------
def discover(in_dir: str | os.PathLike, pattern: str = DEFAULT_GLOB) -> list[Path]:
    """Files under ``in_dir`` matching ``pattern`` (``Path.glob`` syntax), as paths relative to
    ``in_dir``, sorted so every machine lists a dataset in the same order."""
    root = Path(in_dir)
    if not root.is_dir():
        raise BVHRenderError(f"{root}: not a folder")
    return sorted((p.relative_to(root) for p in root.glob(pattern) if p.is_file()), key=Path.as_posix)


def parse_shard(text: str) -> tuple[int, int]:
    """``"K/N"`` to (K, N), with 0 <= K < N (shards are numbered from 0, as Slurm array and
    Kubernetes completion indices are)."""
    try:
        k, n = (int(part) for part in text.split("/"))
    except ValueError:
        raise RenderError(f"--shard {text!r}: expected K/N, e.g. 0/8") from None
    if not 0 <= k < n:
        raise RenderError(f"--shard {text!r}: need 0 <= K < N (shards are numbered 0 to N-1)")
    return k, n


def in_shard(relative: Path, k: int, n: int) -> bool:
    """Whether a file belongs to shard K of N: the first 8 bytes of the SHA-1 of its relative
    POSIX path (UTF-8), as a big-endian integer, mod N.

    It depends on the file's own name only, so machines agree without a coordinator or even the
    same listing, and adding files to a dataset never moves the others to another shard. (CRC-32
    is not used: its low bits barely change between names like take_0001 and take_0017, which
    left some of 16 shards with half the files of others.)
    """
    digest = hashlib.sha1(relative.as_posix().encode("utf-8")).digest()
    return int.from_bytes(digest[:8], "big") % n == k


# -- what to do with each ------------------------------------------------------------------------
def output_path(relative: Path, out_dir: str | os.PathLike, fmt: str) -> Path:
    """Where a file's render goes: ``OUT/a/b.mp4`` (or ``.gif``), or ``OUT/a/b/%05d.png``."""
    if fmt not in FORMATS:
        raise OutputError(f"unknown --format {fmt!r}; choose from {', '.join(FORMATS)}")
    stem = Path(out_dir) / relative.with_suffix("")
    return stem / PNG_PATTERN if fmt == "png" else stem.with_name(f"{stem.name}.{fmt}")


def completion_path(output: Path) -> Path:
    """The file whose existence says the render is complete: the output itself for a video,
    the marker in the folder for a PNG sequence (its frames are written one by one)."""
    return output.parent / DONE_MARKER if output.name == PNG_PATTERN else output


def is_up_to_date(bvh: Path, output: Path) -> bool:
    """A complete output strictly newer than its BVH: an edited capture renders again."""
    done = completion_path(output)
    try:
        return done.stat().st_mtime_ns > bvh.stat().st_mtime_ns
    except FileNotFoundError:
        return False


@dataclass(frozen=True)
class Job:
    input: str
    output: str


def plan(in_dir: str | os.PathLike, relatives: list[Path], out_dir: str | os.PathLike, fmt: str,
         skip_existing: bool) -> tuple[list[Job], list[Job]]:
    """(to render, longest file first; to skip). File size stands in for length."""
    todo, skipped = [], []
    for rel in relatives:
        job = Job(str(Path(in_dir) / rel), str(output_path(rel, out_dir, fmt)))
        (skipped if skip_existing and is_up_to_date(Path(job.input), Path(job.output)) else todo).append(job)
    todo.sort(key=lambda j: (-os.path.getsize(j.input), j.input))
    return todo, skipped


# -- what happened -------------------------------------------------------------------------------
@dataclass(frozen=True)
class Record:
    """One line of the report."""

    input: str
    output: str
    status: str  # "rendered" | "skipped" | "failed"
    error: str | None = None
    frames: int = 0
    seconds: float = 0.0


@dataclass(frozen=True)
class Summary:
    rendered: int
    skipped: int
    failed: int
    frames: int
    seconds: float  # wall time of the whole run

    @property
    def fps(self) -> float:
        return self.frames / self.seconds if self.seconds > 0 else 0.0

    def line(self) -> str:
        return (f"rendered {self.rendered}, skipped {self.skipped}, failed {self.failed} in "
                f"{self.seconds:.1f} s ({self.frames} frames, {self.fps:.1f} frames/s)")


def summarize(records: list[Record], seconds: float) -> Summary:
    count = {s: sum(r.status == s for r in records) for s in ("rendered", "skipped", "failed")}
    return Summary(**count, frames=sum(r.frames for r in records), seconds=seconds)


def write_report(path: str | os.PathLike, records: list[Record], summary: Summary) -> None:
    """``{"summary": {...}, "files": [record, ...]}``, written atomically."""
    doc = {"summary": {**asdict(summary), "frames_per_second": round(summary.fps, 3)},
           "files": [asdict(r) for r in records]}
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(doc, indent=2) + "\n")
    os.replace(tmp, path)


def _failure_message(input: str, error: BaseException) -> str:
    """``file:line: reason`` as BVHError already writes it; other errors get the file in front."""
    text = str(error) if isinstance(error, BVHRenderError) else f"{type(error).__name__}: {error}"
    return text if text.startswith(input) else f"{input}: {text}"


# -- the worker process --------------------------------------------------------------------------
class _Stop:
    """A worker's SIGTERM handler. Outside a render it raises KeyboardInterrupt at once; inside
    one it only takes note, and the next frame's progress callback raises, from inside the
    encoder's ``with`` block where the sink removes its temporary file. (Raised anywhere, it
    could land while the sink is being built, after ffmpeg started and before the sink can
    clean up, and leave a temporary file behind.)"""

    def __init__(self) -> None:
        self.requested = False
        self.deferring = False

    def __call__(self, signum: int, frame: object) -> None:
        self.requested = True
        if not self.deferring:
            raise KeyboardInterrupt

    def check(self) -> None:
        if self.requested:
            raise KeyboardInterrupt


_STOP = _Stop()


def _serve(conn, options: RenderOptions, positions: str) -> None:
    """A worker: one renderer, then jobs from ``conn`` until it sends None.

    Messages to the parent: ("ready", None) or ("fatal", message) once, then per job any number
    of ("frames", n) and one ("done", Record).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    signal.signal(signal.SIGTERM, _STOP)
    try:
        try:
            from .gl import Renderer  # here, not at the top: the parent never needs moderngl

            renderer = Renderer(options.width, options.height, msaa=options.msaa)
        except Exception as e:  # no EGL, no usable GL: every file would fail the same way
            conn.send(("fatal", str(e) if isinstance(e, BVHRenderError) else f"cannot start a renderer: {e}"))
            return
        conn.send(("ready", None))
        with renderer:
            for job in iter(conn.recv, None):
                conn.send(("done", _render_job(job, options, positions, renderer, conn)))
                _STOP.check()
    except KeyboardInterrupt:
        pass  # told to stop: the parent reports the interruption


class _FrameReporter:
    """``render``'s progress callback in a worker: frames done since the last report, sent to
    the parent at most every 0.1 s (a pipe message per frame would cost more than a frame)."""

    def __init__(self, conn):
        self.conn, self.sent, self.at = conn, 0, time.perf_counter()

    def __call__(self, done: int, total: int) -> None:
        _STOP.check()
        if done == total or time.perf_counter() - self.at > 0.1:
            self.conn.send(("frames", done - self.sent))
            self.sent, self.at = done, time.perf_counter()


def _render_job(job: Job, options: RenderOptions, positions: str, renderer, conn) -> Record:
    started = time.perf_counter()
    output = Path(job.output)
    made: list[Path] = []  # folders this job created, deepest first; removed again (if empty) on failure
    done = False
    _STOP.deferring = True
    try:
        completion_path(output).unlink(missing_ok=True)  # a re-render is incomplete until done
        clip = load(job.input, positions)
        if not len(clip):
            raise OutputError(f"{job.input}: no frames to render (Frames: 0)")
        if output.name != PNG_PATTERN:  # a PNG sequence's sink makes (and on failure removes) its folders
            made = make_folders(output.parent)
        stats = render(clip, job.output, options, renderer=renderer, progress=_FrameReporter(conn))
        if output.name == PNG_PATTERN:
            completion_path(output).touch()
        done = True
    except Exception as e:  # one bad file never stops the rest
        return Record(job.input, job.output, "failed", _failure_message(job.input, e),
                      seconds=round(time.perf_counter() - started, 3))
    finally:
        _STOP.deferring = False
        if not done:
            remove_empty(made)
    return Record(job.input, job.output, "rendered", None, stats.frames, round(time.perf_counter() - started, 3))


# -- the parent's side ---------------------------------------------------------------------------
class _Worker:
    def __init__(self, ctx, options: RenderOptions, positions: str):
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_serve, args=(child, options, positions), daemon=True)
        self.process.start()
        child.close()
        self.ready = False
        self.job: Job | None = None

    def receive(self) -> tuple[str, object]:
        """The next message, or ("died", exit code) once the process is gone."""
        try:
            if self.conn.poll():
                return self.conn.recv()
        except (EOFError, OSError):
            pass
        self.process.join()
        return "died", self.process.exitcode


class _Pool:
    """Worker processes fed one job at a time in the given order; a dead worker's job is a
    failure and a fresh worker takes its place."""

    def __init__(self, size: int, options: RenderOptions, positions: str):
        self._ctx = multiprocessing.get_context("spawn")
        self._args = (options, positions)
        self.workers = [self._start() for _ in range(size)]

    def _start(self) -> _Worker:
        return _Worker(self._ctx, *self._args)

    def run(self, todo: list[Job], on_frames, on_record) -> None:
        """Render ``todo``; ``on_frames(n)`` as frames are done, ``on_record(Record)`` per file."""
        queue = deque(todo)
        while any(not w.ready or w.job for w in self.workers):
            ready = set(wait([w.conn for w in self.workers] + [w.process.sentinel for w in self.workers]))
            for i, w in enumerate(self.workers):
                if w.conn not in ready and w.process.sentinel not in ready:
                    continue
                kind, payload = w.receive()
                if kind == "frames":
                    on_frames(payload)
                    continue
                if kind == "fatal":
                    raise BVHRenderError(payload)
                if kind == "died":
                    if w.job is None:
                        raise BVHRenderError(f"a batch worker exited unexpectedly (exit code {payload})")
                    on_record(Record(w.job.input, w.job.output, "failed",
                                     f"{w.job.input}: worker process died (exit code {payload})"))
                    self.workers[i] = self._start()
                    continue
                if kind == "done":
                    on_record(payload)
                w.ready, w.job = True, None
                if queue:
                    w.job = queue.popleft()
                    w.conn.send(w.job)

    def close(self) -> None:
        """Let the (idle) workers finish and wait for them."""
        for w in self.workers:
            w.conn.send(None)
        for w in self.workers:
            w.process.join()

    def terminate(self) -> None:
        """Stop every worker now; SIGTERM first, so each removes its temporary output."""
        for w in self.workers:
            if w.process.is_alive():
                w.process.terminate()
        deadline = time.monotonic() + _STOP_GRACE_S
        for w in self.workers:
            w.process.join(max(0.0, deadline - time.monotonic()))
            if w.process.is_alive():
                w.process.kill()
                w.process.join()


def default_jobs() -> int:
    """The CPUs this process may run on: a Slurm allocation or a taskset, not the whole node."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # macOS, Windows
        return os.cpu_count() or 1


# -- the run -------------------------------------------------------------------------------------
class _Progress:
    """One status line on stderr (files, frames, frames/s), drawn only on a terminal; failure
    messages go above it."""

    def __init__(self, total: int, enabled: bool):
        self.total, self.enabled = total, enabled
        self.files = self.frames = 0
        self.started = self._drawn = time.perf_counter()

    def add_frames(self, n: int) -> None:
        self.frames += n
        if time.perf_counter() - self._drawn > 0.1:
            self._draw()

    def add_file(self) -> None:
        self.files += 1
        self._draw()

    def say(self, text: str) -> None:
        self._clear()
        print(text, file=sys.stderr, flush=True)
        self._draw()

    def close(self) -> None:
        self._clear()

    def _draw(self) -> None:
        if not self.enabled:
            return
        self._drawn = time.perf_counter()
        width = 30
        filled = width * self.files // max(self.total, 1)
        rate = self.frames / max(self._drawn - self.started, 1e-9)
        sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {self.files}/{self.total} files, "
                         f"{self.frames} frames, {rate:.0f} frames/s\x1b[K")
        sys.stderr.flush()

    def _clear(self) -> None:
        if self.enabled:
            sys.stderr.write("\r\x1b[K")
            sys.stderr.flush()


def run(
    in_dir: str | os.PathLike,
    out_dir: str | os.PathLike,
    options: RenderOptions,
    *,
    fmt: str = "mp4",
    pattern: str = DEFAULT_GLOB,
    jobs: int | None = None,
    shard: tuple[int, int] | None = None,
    skip_existing: bool = False,
    report: str | os.PathLike | None = None,
    positions: str = "auto",
    quiet: bool = False,
) -> Summary:
    """Render the (shard's) files under ``in_dir`` into ``out_dir``; failures are reported on
    stderr as they happen and recorded, never raised. Ctrl-C stops the workers, then re-raises.

    Workers are spawned, so a script calling this must do so under ``if __name__ == "__main__":``.
    """
    started = time.perf_counter()
    check_frame_size(fmt, options.width, options.height)  # once, not as every file's failure
    if report is not None:
        Path(report).parent.mkdir(parents=True, exist_ok=True)  # fail now, not after the work
        check_writable(report)
    relatives = discover(in_dir, pattern)
    if not relatives and not quiet:
        print(f"no files match {pattern} under {in_dir}", file=sys.stderr)
    if shard is not None:
        relatives = [r for r in relatives if in_shard(r, *shard)]
    todo, skipped = plan(in_dir, relatives, out_dir, fmt, skip_existing)
    records = [Record(j.input, j.output, "skipped") for j in skipped]
    progress = _Progress(len(todo), enabled=not quiet and sys.stderr.isatty())

    def on_record(record: Record) -> None:
        records.append(record)
        if record.error:
            progress.say(record.error)
        progress.add_file()

    if todo:
        Path(out_dir).mkdir(parents=True, exist_ok=True)
        pool = _Pool(min(jobs or default_jobs(), len(todo)), options, positions)
        try:
            pool.run(todo, progress.add_frames, on_record)
        except BaseException:
            progress.close()
            pool.terminate()
            raise
        pool.close()
    progress.close()
    records.sort(key=lambda r: r.input)
    summary = summarize(records, time.perf_counter() - started)
    if report is not None:
        write_report(report, records, summary)
    if not quiet:
        print(summary.line(), file=sys.stderr)
    return summary
