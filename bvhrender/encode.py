"""Frame sinks: stream raw frames into the bundled ffmpeg for MP4, GIF or PNG.

Every kind is one ffmpeg process fed raw frames on stdin by a writer thread, so the caller
renders frame n+1 while frame n is in the pipe. Output is atomic (``files``):

- MP4, GIF and a single PNG are written to a temporary name beside the target and moved onto
  it only once ffmpeg has exited 0.
- A PNG sequence is staged in a hidden folder inside its folder (made, with any missing parents,
  when it does not exist, and removed again on failure) and swapped in as one set: the frames
  the pattern names are the target, so a re-render replaces them all, a shorter one too, and an
  interrupted one leaves the old set whole.

On an exception inside the ``with`` block (Ctrl-C included) or an ffmpeg failure, ffmpeg is
killed, the temporaries removed and any existing target left untouched.

Paths: ``*.mp4``, ``*.gif``, ``*.png``. A PNG path whose file name holds a printf pattern
(``frames/%05d.png``, ``f%d.png``) is a sequence numbered from 0; a plain ``still.png`` takes
exactly one frame. MP4 input may be yuv420p as ``yuv.py`` lays it out (what the renderer makes
on the GPU), or RGB(A); ffmpeg converts RGB with the same matrix.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import queue
import re
import subprocess
import threading
from dataclasses import dataclass
from fractions import Fraction
from typing import Literal, NoReturn

import imageio_ffmpeg
import numpy as np

from . import files, signals, yuv
from .audio import Track
from .errors import OptionError, OutputError

Kind = Literal["mp4", "gif", "png"]
KINDS: tuple[Kind, ...] = ("mp4", "gif", "png")
INPUT_FORMATS = {"mp4": ("yuv420p", "rgb24", "rgba"), "gif": ("rgb24", "rgba"), "png": ("rgb24", "rgba")}
GIF_MAX_FPS = 50.0  # browsers play GIF delays under 2 centiseconds as 10: a faster clip would crawl

_QUEUE_FRAMES = 3  # frames in flight between the caller and the writer thread
# ffmpeg's stdin pipe, grown from Linux's 64 KiB to a 640x480 RGBA frame and more (1 MiB is what
# an unprivileged process may ask by default): each 64 KiB of a frame waited for costs both
# processes a wake-up (measured at 640x480, follow camera: ~0.3 ms of this process's CPU a frame)
_PIPE_BYTES = 1 << 20
_STDERR_KEEP = 4096  # bytes kept of the start of ffmpeg's stderr, where the cause is
_LOG_PREFIX = re.compile(r"^(\[[^\]]* @ 0x[0-9a-f]+\] *)+")  # "[libx264 @ 0x55d...] "
_PATTERN = re.compile(r"%(0?)(\d*)d")
_CONVERSION = re.compile(r"%[-+#0-9.]*[a-zA-Z]")  # what reads as a printf pattern: "%s", "%5d", "%05i"
_MAX_DIGITS = 10  # a frame number's printf width: 2**31 frames fit in 10 digits


def check_frame_size(kind: Kind, width: int, height: int) -> None:
    """``OptionError`` for a frame size the output cannot take (H.264 in yuv420p needs even sides)."""
    if kind == "mp4" and (width % 2 or height % 2):
        raise OptionError("size", f"MP4 needs an even width and height, not {width}x{height}")


@dataclass(frozen=True)
class Output:
    """Where a render goes, checked once: its kind from the extension, and for a PNG sequence
    (a file name with one ``%d``/``%05d``) the pattern naming its frames."""

    path: str
    kind: Kind
    sequence: bool = False

    @classmethod
    def parse(cls, path: str | os.PathLike) -> Output:
        """The output ``path`` names; ``OutputError`` for an unknown extension or a bad pattern."""
        if not isinstance(path, (str, os.PathLike)) or isinstance(os.fspath(path), bytes):
            raise OptionError("output", f"must be a file path (str or os.PathLike), got {type(path).__name__}")
        path = os.fspath(path)
        name = os.path.basename(path)
        ext = os.path.splitext(name)[1].lower().lstrip(".")
        if ext not in KINDS:
            raise OutputError(f"unknown output type {path!r}: use .mp4, .gif or .png "
                              "(a PNG sequence is a pattern such as frames/%05d.png)")
        patterns = _PATTERN.findall(name)
        sequence = ext == "png" and len(patterns) == 1 and "%" not in _PATTERN.sub("", name)
        if ext == "png" and not sequence and _CONVERSION.search(name):  # else a "%" is itself: "50% done.png"
            raise OutputError(f"bad frame pattern in {name!r}: use one %d or %05d-style number in a .png name")
        if sequence:
            width = int(patterns[0][1] or 0)
            if width > _MAX_DIGITS:
                raise OutputError(f"frame numbers {width} digits wide in {name!r}: use at most {_MAX_DIGITS}")
            longest = name % (10**_MAX_DIGITS - 1)
            if len(os.fsencode(longest)) > files.NAME_MAX:
                raise OutputError(f"frame file names from {name!r} would be longer than {files.NAME_MAX} bytes")
        elif len(os.fsencode(name)) > files.NAME_MAX:
            raise OutputError(f"file name {name!r} is longer than {files.NAME_MAX} bytes")
        return cls(path, ext, sequence)  # type: ignore[arg-type]

    @property
    def folder(self) -> str:
        return os.path.dirname(os.path.abspath(self.path))

    def numbered(self, tag: str) -> Output:
        """The output of one of several samples, beside this one: ``out.mp4`` -> ``out_03.mp4``;
        a PNG sequence gets its own folder, ``frames/%05d.png`` -> ``frames_03/%05d.png`` (with
        no folder named, ``f%05d.png`` -> ``f_03_%05d.png``, and a name that ends in a separator
        keeps it single: ``frame_%05d.png`` -> ``frame_03_%05d.png``)."""
        folder, name = os.path.split(self.path)
        if self.sequence and folder and os.path.basename(folder) not in ("", ".", ".."):
            return Output.parse(os.path.join(f"{folder}_{tag}", name))
        if self.sequence:
            prefix, rest = name.split("%", 1)
            joined = prefix if not prefix or prefix[-1] in "_-." else f"{prefix}_"
            return Output.parse(os.path.join(folder, f"{joined}{tag}_%{rest}"))
        stem, ext = os.path.splitext(name)
        return Output.parse(os.path.join(folder, f"{stem}_{tag}{ext}"))

    def frame_name(self, index: int) -> str:
        """The file name of frame ``index`` of a sequence."""
        return os.path.basename(self.path) % index

    def belongs(self, name: str) -> bool:
        """Whether a file name is one the sequence's pattern makes (so part of the target)."""
        prefix, suffix = _PATTERN.split(os.path.basename(self.path), maxsplit=1)[::3]
        digits = name[len(prefix) : len(name) - len(suffix)]
        return (name.startswith(prefix) and name.endswith(suffix) and digits.isdigit() and digits.isascii()
                and self.frame_name(int(digits)) == name)

    def check(self, width: int, height: int, fps: float | None) -> None:
        """``OptionError`` for a size or an asked rate this output cannot take."""
        check_frame_size(self.kind, width, height)
        if self.kind == "gif" and fps is not None and fps > GIF_MAX_FPS:
            raise OptionError("fps", f"GIF plays at most {GIF_MAX_FPS:g} fps (browsers slow shorter frame delays); "
                                     f"use {GIF_MAX_FPS:g} or less, or .mp4")

    def check_writable(self) -> None:
        """``OutputError`` now, before any rendering, when the output's folder cannot take it."""
        folder = self.folder
        if self.sequence:  # a sequence's folder is part of the output: the sink makes it
            while not os.path.exists(folder) and os.path.dirname(folder) != folder:
                folder = os.path.dirname(folder)
        if not os.path.isdir(folder):
            what = "is a file, not a folder" if os.path.exists(folder) else "does not exist"
            raise OutputError(f"output folder {os.path.dirname(self.path) or '.'!r} {what}")
        if not self.sequence and os.path.isdir(self.path):
            raise OutputError(f"output {self.path!r} is a folder")
        try:
            files.check_writable(folder)
        except OSError as e:
            raise OutputError(f"cannot write to output folder {folder!r}: {e.strerror}") from None

    def overwrites(self, path: str | os.PathLike) -> bool:
        """Whether writing this output would replace the file at ``path`` (an input, say)."""
        if not self.sequence:
            return files.same_file(self.path, path) or os.path.realpath(self.path) == os.path.realpath(path)
        folder, name = os.path.split(os.path.realpath(path))
        return os.path.realpath(self.folder) == folder and self.belongs(name)


def frame_rate(fps: float) -> Fraction:
    """The rate ffmpeg is given for ``fps`` (``_frame_rate``), as a number."""
    return Fraction(_frame_rate(fps))


def _frame_rate(fps: float) -> str:
    """fps as a fraction for ffmpeg, snapped to n or n*1000/1001 when within 0.01%.

    BVH frame times are rounded (``0.008333``), and 120.0048 fps would be an odd rate to store.
    """
    for rate in (Fraction(round(fps)), Fraction(round(fps * 1.001) * 1000, 1001)):
        if rate and abs(rate - Fraction(fps)) < fps * 1e-4:
            return str(rate)
    return str(Fraction(fps).limit_denominator(1001))


def _widen(pipe) -> None:
    """Grow ``pipe`` to ``_PIPE_BYTES`` where the system has the call and allows the size."""
    grow = getattr(fcntl, "F_SETPIPE_SZ", None)  # Linux only
    if grow is not None:
        with contextlib.suppress(OSError):  # over /proc/sys/fs/pipe-max-size: keep what it has
            fcntl.fcntl(pipe.fileno(), grow, _PIPE_BYTES)


class Sink:
    """Takes frames with ``write`` and produces the output file(s) on ``close``.

    Use as a context manager (``open_sink`` builds one): a clean exit closes it, an exception
    aborts it. ``input_format`` says what ``write`` takes: for ``"yuv420p"`` a bytes-like object
    or uint8 array of ``yuv.frame_bytes`` bytes; for ``"rgb24"``/``"rgba"`` an (H, W, 3|4) uint8
    array, top row first (or the same bytes). ``write`` copies the frame, so the caller may
    reuse its buffer.
    """

    def __init__(self, output: Output, width: int, height: int, input_format: str, args: list[str]):
        self.output = output
        self.path = output.path
        self.width, self.height = width, height
        self.input_format = input_format
        self.frames_written = 0
        self._channels = {"yuv420p": None, "rgb24": 3, "rgba": 4}[input_format]
        self._frame_bytes = (yuv.frame_bytes(width, height) if self._channels is None
                             else width * height * self._channels)
        self._closed = False
        self._feed_error: BaseException | None = None
        self._stderr = bytearray()
        self._staging = contextlib.ExitStack()  # what close() commits and abort() takes back
        self._writer = self._reader = None
        try:
            with signals.deferred():  # a stop signal waits until the sink can clean up after itself
                self._open(args)
        except BaseException:
            self.abort()
            raise

    def _open(self, args: list[str]) -> None:
        folder = self.output.folder
        self._made = files.make_folders(folder) if self.output.sequence else []
        self._staging.callback(files.remove_empty, self._made)
        files.sweep(folder)
        if self.output.sequence:
            self._temp = self._staging.enter_context(files.replace_set(folder, self.output.belongs))
            # ffmpeg reads the whole path as a pattern: a "%" in the folders is written "%%"
            target = os.path.join(os.fspath(self._temp).replace("%", "%%"), "%08d.png")
        else:
            self._temp = self._staging.enter_context(files.atomic(self.path, f".{self.output.kind}"))
            target = os.fspath(self._temp)
        try:
            self._proc = subprocess.Popen(
                args + [target],
                stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                start_new_session=True,  # Ctrl-C reaches only us; we stop ffmpeg ourselves
            )
        except OSError as e:
            raise OutputError(f"cannot start ffmpeg ({args[0]}): {e.strerror}") from None
        _widen(self._proc.stdin)
        self._queue: queue.Queue[bytes | None] = queue.Queue(maxsize=_QUEUE_FRAMES)
        self._staging.callback(self._stop_ffmpeg)
        self._writer = threading.Thread(target=self._feed, name="bvhrender-encode", daemon=True)
        self._reader = threading.Thread(target=self._drain, name="bvhrender-ffmpeg-log", daemon=True)
        self._writer.start()
        self._reader.start()

    # -- caller side ------------------------------------------------------------------------
    def write(self, frame: np.ndarray | bytes | bytearray | memoryview) -> None:
        """Queue one frame; blocks only while the small queue is full."""
        if self._closed:
            raise OutputError(f"write to the closed sink of {self.path!r}")
        if self._feed_error is not None:
            self._fail()
        if self.output.kind == "png" and not self.output.sequence and self.frames_written:
            raise OutputError(f"{self.path!r} holds one frame; for several use a pattern such as "
                              f"{os.path.splitext(self.path)[0]}_%05d.png")
        self._queue.put(self._own(frame))
        self.frames_written += 1

    def close(self) -> None:
        """Finish encoding and move the output into place; ``OutputError`` if ffmpeg failed."""
        if self._closed:
            return
        try:
            if self.frames_written == 0:
                raise OutputError(f"no frames to write to {self.path!r}")
            self._stop_writer()
            if self._finish() != 0 or self._feed_error is not None:
                self._fail()
            self._reader.join()
            if self.output.sequence:
                self._name_frames()
            signals.check()  # a stop that came while ffmpeg finished: the target stays as it was
            self._closed = True
            self._staging.close()  # the temporary file or staged set onto the target
        except BaseException:
            self.abort()
            raise

    def abort(self) -> None:
        """Stop ffmpeg and remove every temporary file; the target stays as it was."""
        self._closed = True
        with signals.deferred():  # a second Ctrl-C must not stop the clean-up half way
            self._staging.__exit__(KeyboardInterrupt, KeyboardInterrupt(), None)

    def __enter__(self) -> Sink:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()

    # -- internals --------------------------------------------------------------------------
    def _own(self, frame) -> bytes:
        """A private copy of the frame's bytes, checked against the sink's size and format."""
        if isinstance(frame, np.ndarray):
            if frame.dtype != np.uint8:
                raise OptionError("frame", f"frames must be uint8, not {frame.dtype}")
            if self._channels is not None and frame.shape != (self.height, self.width, self._channels):
                raise OptionError("frame", f"{self.input_format} frames must have shape "
                                           f"{(self.height, self.width, self._channels)}, not {frame.shape}")
            data = frame.tobytes()
        else:
            data = bytes(frame)  # a copy, except for bytes, which are immutable anyway
        if len(data) != self._frame_bytes:
            raise OptionError("frame", f"{self.input_format} frames must be {self._frame_bytes} bytes, not {len(data)}")
        return data

    def _feed(self) -> None:
        """Writer thread: pipe queued frames to ffmpeg; after a failure keep draining the queue."""
        stdin = self._proc.stdin
        while (data := self._queue.get()) is not None:
            if self._feed_error is None:
                try:
                    stdin.write(data)
                except (OSError, ValueError) as e:  # BrokenPipeError: ffmpeg has gone
                    self._feed_error = e
        try:
            stdin.close()
        except OSError as e:
            self._feed_error = self._feed_error or e

    def _drain(self) -> None:
        """Reader thread: read all of ffmpeg's stderr (so it never blocks), keep its start."""
        with self._proc.stderr as stream:
            while chunk := stream.read1(65536):
                self._stderr += chunk[: _STDERR_KEEP - len(self._stderr)]

    def _stop_writer(self) -> None:
        """Send the end marker and wait for the writer thread to close ffmpeg's stdin."""
        if self._writer is None:
            return
        while self._writer.is_alive():
            try:
                self._queue.put(None, timeout=0.1)
                break
            except queue.Full:
                continue
        self._writer.join()

    def _finish(self) -> int:
        """Wait for ffmpeg to finish the file (a GIF's palette takes it seconds after the last
        frame) and return its exit status; a stop signal meanwhile ends the wait at once."""
        while True:
            signals.check()
            with contextlib.suppress(subprocess.TimeoutExpired):
                return self._proc.wait(timeout=0.05)

    def _stop_ffmpeg(self) -> None:
        """Kill ffmpeg (SIGKILL: it writes nothing more) and wait for it and both threads."""
        if self._proc.poll() is None:
            self._proc.kill()
        self._stop_writer()
        self._proc.wait()
        if self._reader is not None:
            self._reader.join(timeout=5)

    def _fail(self) -> NoReturn:
        """Raise ffmpeg's first error lines as an ``OutputError`` (after cleaning up)."""
        try:
            rc = self._proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            rc = None
        self.abort()
        text = self._stderr.decode(errors="replace")
        lines = [_LOG_PREFIX.sub("", ln).strip() for ln in text.splitlines()]
        why = " | ".join([ln for ln in lines if ln][:2]) or f"it stopped with exit status {rc}"
        raise OutputError(f"ffmpeg could not write {self.path!r}: {why}")

    def _name_frames(self) -> None:
        """The staged frames (ffmpeg's own numbering) renamed to the pattern's names."""
        names = sorted(os.listdir(self._temp))
        if len(names) != self.frames_written:
            raise OutputError(f"ffmpeg wrote {len(names)} of {self.frames_written} frames for {self.path!r}")
        for i, name in enumerate(names):
            os.replace(os.path.join(self._temp, name), os.path.join(self._temp, self.output.frame_name(i)))


def open_sink(
    output: Output | str | os.PathLike,
    width: int,
    height: int,
    fps: float,
    *,
    crf: int = 23,
    preset: str = "veryfast",
    input_format: str | None = None,
    audio: Track | None = None,
) -> Sink:
    """Start ffmpeg for ``output`` and return a ``Sink`` that takes frames of ``width`` x ``height``.

    ``input_format`` defaults to ``"yuv420p"`` for MP4 (the cheapest to pipe) and ``"rgb24"``
    for GIF and PNG. MP4 is H.264 (libx264, ``preset``/``crf``, as ``RenderOptions`` checks
    them), yuv420p, ``+faststart``; it needs even dimensions. GIF gets one palette made for the
    whole clip and loops forever. ``audio``: a sound track muxed into an MP4 as AAC.
    """
    output = output if isinstance(output, Output) else Output.parse(output)
    kind = output.kind
    output.check_writable()
    fmt = input_format or ("yuv420p" if kind == "mp4" else "rgb24")
    if fmt not in INPUT_FORMATS[kind]:
        raise OptionError("input_format", f"{kind} output takes {', '.join(INPUT_FORMATS[kind])} frames, not {fmt!r}")
    check_frame_size("mp4" if fmt == "yuv420p" else kind, width, height)
    if not fps > 0:
        raise OptionError("fps", f"must be positive, not {fps}")

    # One filter thread: ffmpeg's RGB to yuv420p conversion split across threads cost more CPU
    # than it saved, and x264 or the renderer wants the other CPUs anyway (measured on 2 CPUs,
    # ffmpeg's CPU a 640x480 frame: RGBA 6.7 -> 5.7 ms, wall time 13% less; rgb24 6.1 -> 5.8;
    # yuv420p, which needs no conversion, the same; GIF and PNG a little less).
    args = [imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-loglevel", "error", "-nostats", "-y",
            "-filter_threads", "1", "-f", "rawvideo", "-pix_fmt", fmt, "-s", f"{width}x{height}",
            "-framerate", _frame_rate(fps)]
    if fmt == "yuv420p":
        args += ["-colorspace", yuv.COLORSPACE, "-color_range", yuv.RANGE]
    args += ["-i", "pipe:0"]
    if audio is not None and kind != "mp4":
        raise OptionError("audio", f"sound goes only into MP4 output, not {kind.upper()}")
    args += ["-an"] if audio is None else audio.input_args() + audio.output_args(1)
    if kind == "mp4":
        args += ["-c:v", "libx264", "-preset", preset, "-crf", str(crf), "-pix_fmt", "yuv420p",
                 "-colorspace", yuv.COLORSPACE, "-color_range", yuv.RANGE, "-movflags", "+faststart", "-f", "mp4"]
    elif kind == "gif":
        # Alpha is dropped first: a frame's alpha says nothing about transparency (GL leaves
        # whatever the blending made), and palettegen would turn low alpha into holes.
        args += ["-vf", "format=rgb24,split[a][b];[a]palettegen[p];[b][p]paletteuse", "-loop", "0", "-f", "gif"]
    elif output.sequence:
        args += ["-c:v", "png", "-pix_fmt", "rgb24", "-start_number", "0", "-f", "image2"]
    else:
        args += ["-c:v", "png", "-pix_fmt", "rgb24", "-frames:v", "1", "-update", "1", "-f", "image2"]
    return Sink(output, width, height, fmt, args)
