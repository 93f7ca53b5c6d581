"""Frame sinks: stream raw frames into the bundled ffmpeg for MP4, GIF or a PNG sequence.

Every kind is one ffmpeg process fed raw frames on stdin by a writer thread, so the caller
renders frame n+1 while frame n is in the pipe. Output is atomic:

- MP4 and GIF are written to ``.<name>.tmp-<random><ext>`` beside the target and moved onto it
  with ``os.replace`` only once ffmpeg has exited 0.
- A PNG sequence is written into a hidden temporary folder inside the target folder (made,
  with any missing parents, when it does not exist, and removed again on failure); on success
  each frame is moved into place with ``os.replace``. So no partial frame file is ever visible,
  and on failure no new file remains. Files of an earlier, longer sequence beyond the new last
  frame are left as they are.

On an exception inside the ``with`` block (Ctrl-C included) or an ffmpeg failure, ffmpeg is
killed, the temporary file or folder removed and any existing target left untouched.

Paths: ``*.mp4``, ``*.gif``, ``*.png``. A PNG path whose file name holds a printf pattern
(``frames/%05d.png``, ``f%d.png``) is a sequence numbered from 0; a plain ``still.png`` takes
exactly one frame (a second ``write`` is an ``OutputError``; check ``is_sequence`` up front).

YUV input (the MP4 default, made by the renderer on the GPU): one frame is the Y plane (W*H
bytes, rows top first) then the U and V planes ((W/2)*(H/2) bytes each), BT.601 limited range,
each chroma sample the mean of its 2x2 block. With R, G, B in [0, 1]::

    Y = 16 + 219 * (0.299 R + 0.587 G + 0.114 B)
    U = 128 + 224 * (B - Y') / 1.772       (Y' = 0.299 R + 0.587 G + 0.114 B)
    V = 128 + 224 * (R - Y') / 1.402

that is ``YUV_OFFSET + YUV_MATRIX @ rgb`` for rgb in 0..255 (constants below), rounded;
``rgb_to_yuv420p`` is the reference. The MP4 is tagged the same way (``-colorspace smpte170m
-color_range tv``), and ffmpeg's own conversion of rgb24/rgba input uses the same matrix (with a
wider chroma filter than the 2x2 mean, which only shows at sharp colour edges).
"""

from __future__ import annotations

import contextlib
import os
import queue
import re
import secrets
import shutil
import signal
import subprocess
import threading
from fractions import Fraction
from typing import Literal, NoReturn

import imageio_ffmpeg
import numpy as np

from .errors import OutputError
from .options import PRESETS

Kind = Literal["mp4", "gif", "png"]
KINDS: tuple[Kind, ...] = ("mp4", "gif", "png")
INPUT_FORMATS = {"mp4": ("yuv420p", "rgb24", "rgba"), "gif": ("rgb24", "rgba"), "png": ("rgb24", "rgba")}

# BT.601 limited range on 8-bit RGB: yuv = YUV_OFFSET + YUV_MATRIX @ rgb (rgb in 0..255).
YUV_MATRIX = np.array(
    [
        [0.299, 0.587, 0.114],
        [-0.299 / 1.772, -0.587 / 1.772, 0.886 / 1.772],
        [0.701 / 1.402, -0.587 / 1.402, -0.114 / 1.402],
    ]
) * (np.array([[219.0], [224.0], [224.0]]) / 255.0)
YUV_OFFSET = np.array([16.0, 128.0, 128.0])

_QUEUE_FRAMES = 3  # frames in flight between the caller and the writer thread
_STDERR_KEEP = 4096  # bytes kept of the start of ffmpeg's stderr, where the cause is
_LOG_PREFIX = re.compile(r"^(\[[^\]]* @ 0x[0-9a-f]+\] *)+")  # "[libx264 @ 0x55d...] "
_PATTERN = re.compile(r"%0?\d*d")


def output_kind(path: str | os.PathLike) -> Kind:
    """The output kind from the file extension; ``OutputError`` for anything else."""
    name = os.path.basename(os.fspath(path))
    ext = os.path.splitext(name)[1].lower().lstrip(".")
    if ext not in KINDS:
        raise OutputError(
            f"unknown output type {os.fspath(path)!r}: use .mp4, .gif or .png "
            "(a PNG sequence is a pattern such as frames/%05d.png)"
        )
    if ext == "png" and "%" in name and not is_sequence(path):
        raise OutputError(f"bad frame pattern in {name!r}: use one %d or %05d-style number")
    return ext  # type: ignore[return-value]


def is_sequence(path: str | os.PathLike) -> bool:
    """Whether a PNG path's file name holds one printf frame number such as ``%05d``."""
    name = os.path.basename(os.fspath(path))
    return len(_PATTERN.findall(name)) == 1 and "%" not in _PATTERN.sub("", name)


def check_writable(path: str | os.PathLike) -> None:
    """Fail early, before any rendering, when the output's folder cannot take the file."""
    folder = os.path.dirname(os.fspath(path)) or "."
    if is_sequence(path):  # a sequence's folder is part of the output: the sink makes it
        while folder and not os.path.exists(folder) and os.path.dirname(folder) != folder:
            folder = os.path.dirname(folder) or "."
    if not os.path.isdir(folder):
        raise OutputError(f"output folder {folder!r} does not exist")
    if not is_sequence(path) and os.path.isdir(path):
        raise OutputError(f"output {os.fspath(path)!r} is a folder")
    probe = os.path.join(folder, f".bvhrender-probe-{secrets.token_hex(4)}")
    try:
        # Actually creating a file is the only honest test (read-only mounts, ACLs, root).
        os.close(os.open(probe, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600))
        os.remove(probe)
    except OSError as e:
        raise OutputError(f"cannot write to output folder {folder!r}: {e.strerror}") from None


def check_frame_size(kind: Kind, width: int, height: int) -> None:
    """Fail early for a frame size the output cannot take (H.264 in yuv420p needs even sides)."""
    if width < 1 or height < 1:
        raise OutputError(f"bad frame size {width}x{height}")
    if kind == "mp4" and (width % 2 or height % 2):
        raise OutputError(f"MP4 needs an even width and height, not {width}x{height}")


def rgb_to_yuv420p(rgb: np.ndarray) -> np.ndarray:
    """Reference conversion of an (H, W, 3|4) uint8 frame to yuv420p bytes as an mp4 sink takes them.

    Returns a flat uint8 array: Y plane, then U, then V (H and W must be even).
    """
    h, w = rgb.shape[:2]
    yuv = rgb[..., :3].astype(np.float32) @ YUV_MATRIX.T.astype(np.float32) + YUV_OFFSET.astype(np.float32)
    y = yuv[..., 0]
    uv = yuv[..., 1:].reshape(h // 2, 2, w // 2, 2, 2).mean(axis=(1, 3))
    planes = (y, uv[..., 0], uv[..., 1])
    return np.concatenate([np.clip(np.rint(p), 0, 255).astype(np.uint8).ravel() for p in planes])


@contextlib.contextmanager
def _interrupts_held():
    """Hold Ctrl-C back while the block runs, then deliver it to the previous handler."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if caught:
            signal.raise_signal(signal.SIGINT)


def _frame_rate(fps: float) -> str:
    """fps as a fraction for ffmpeg, snapped to n or n*1000/1001 when within 0.01%.

    BVH frame times are rounded (``0.008333``), and 120.0048 fps would be an odd rate to store.
    """
    if not fps > 0:
        raise OutputError(f"frame rate must be positive, not {fps}")
    for rate in (Fraction(round(fps)), Fraction(round(fps * 1.001) * 1000, 1001)):
        if rate and abs(rate - Fraction(fps)) < fps * 1e-4:
            return str(rate)
    return str(Fraction(fps).limit_denominator(1001))


class Sink:
    """Takes frames with ``write`` and produces the output file(s) on ``close``.

    Use as a context manager (``open_sink`` builds one): a clean exit closes it, an exception
    aborts it. ``input_format`` says what ``write`` takes: for ``"yuv420p"`` a bytes-like object
    or uint8 array of W*H*3/2 bytes; for ``"rgb24"``/``"rgba"`` an (H, W, 3|4) uint8 array, top
    row first (or the same bytes). ``write`` copies the frame, so the caller may reuse its buffer.
    """

    def __init__(self, path: str | os.PathLike, kind: Kind, width: int, height: int,
                 input_format: str, args: list[str]):
        self.path = os.fspath(path)
        self.kind = kind
        self.width, self.height = width, height
        self.input_format = input_format
        self.frames_written = 0
        self._sequence = kind == "png" and is_sequence(self.path)
        self._channels = {"yuv420p": None, "rgb24": 3, "rgba": 4}[input_format]
        self._frame_bytes = int(width * height * (self._channels or 1.5))  # yuv420p: 1.5 bytes a pixel
        self._closed = False
        self._feed_error: BaseException | None = None
        self._stderr = bytearray()

        # Absolute, so ffmpeg never reads a "name:" prefix as a protocol.
        folder, name = os.path.split(os.path.abspath(self.path))
        self._folder, self._name = folder, name
        self._made = make_folders(folder) if self._sequence else []
        if kind == "png":
            # No '%' from the user's pattern here: image2 would expand it in the folder name too.
            self._temp = os.path.join(folder, f".bvhrender-png.tmp-{secrets.token_hex(4)}")
            os.mkdir(self._temp)
            target = os.path.join(self._temp, "%08d.png")
        else:
            # Created by ffmpeg itself, so the file gets the usual umask permissions.
            self._temp = os.path.join(folder, f".{name}.tmp-{secrets.token_hex(4)}.{kind}")
            target = self._temp
        try:
            self._proc = subprocess.Popen(
                args + [target],
                stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                start_new_session=True,  # Ctrl-C reaches only us; we stop ffmpeg ourselves
            )
        except OSError as e:
            self._remove_temp()
            raise OutputError(f"cannot start ffmpeg ({args[0]}): {e.strerror}") from None
        except BaseException:
            self._remove_temp()
            raise
        try:
            self._queue: queue.Queue[bytes | None] = queue.Queue(maxsize=_QUEUE_FRAMES)
            self._writer = threading.Thread(target=self._feed, name="bvhrender-encode", daemon=True)
            self._reader = threading.Thread(target=self._drain, name="bvhrender-ffmpeg-log", daemon=True)
            self._writer.start()
            self._reader.start()
        except BaseException:  # Ctrl-C before the caller's `with` owns us: nobody else cleans up
            with _interrupts_held():
                self._proc.kill()
                self._proc.wait()
                self._remove_temp()
            raise

    # -- caller side ------------------------------------------------------------------------
    def write(self, frame: np.ndarray | bytes | bytearray | memoryview) -> None:
        """Queue one frame; blocks only while the small queue is full."""
        if self._closed:
            raise ValueError("write to a closed sink")
        if self._feed_error is not None:
            self._fail()
        if self.kind == "png" and not self._sequence and self.frames_written:
            raise OutputError(
                f"{self.path!r} holds one frame; for several use a pattern such as "
                f"{os.path.splitext(self.path)[0]}_%05d.png"
            )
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
            if self._proc.wait() != 0 or self._feed_error is not None:
                self._fail()
            self._reader.join()
            self._commit()
        except BaseException:
            self.abort()
            raise
        self._closed = True

    def abort(self) -> None:
        """Stop ffmpeg and remove every temporary file; the target stays as it was."""
        if self._closed:
            return
        self._closed = True
        with _interrupts_held():  # a second Ctrl-C must not stop the clean-up half way
            self._proc.kill()  # SIGKILL: ffmpeg writes nothing more
            self._stop_writer()
            self._proc.wait()
            self._reader.join(timeout=5)
            self._remove_temp()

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
                raise ValueError(f"frames must be uint8, not {frame.dtype}")
            if self._channels is not None and frame.shape != (self.height, self.width, self._channels):
                raise ValueError(
                    f"{self.input_format} frame must have shape "
                    f"{(self.height, self.width, self._channels)}, not {frame.shape}"
                )
            data = frame.tobytes()
        else:
            data = bytes(frame)  # a copy, except for bytes, which are immutable anyway
        if len(data) != self._frame_bytes:
            raise ValueError(f"{self.input_format} frame must be {self._frame_bytes} bytes, not {len(data)}")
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
        while self._writer.is_alive():
            try:
                self._queue.put(None, timeout=0.1)
                break
            except queue.Full:
                continue
        self._writer.join()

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

    def _commit(self) -> None:
        if self.kind != "png":
            os.replace(self._temp, self.path)
            return
        names = sorted(os.listdir(self._temp))
        if len(names) != self.frames_written:
            raise OutputError(f"ffmpeg wrote {len(names)} of {self.frames_written} frames for {self.path!r}")
        if not self._sequence:
            os.replace(os.path.join(self._temp, names[0]), self.path)
        else:
            for i, name in enumerate(names):
                os.replace(os.path.join(self._temp, name), os.path.join(self._folder, self._name % i))
        os.rmdir(self._temp)

    def _remove_temp(self) -> None:
        if os.path.isdir(self._temp):
            shutil.rmtree(self._temp, ignore_errors=True)
        else:
            try:
                os.remove(self._temp)
            except FileNotFoundError:
                pass
        remove_empty(self._made)


def make_folders(folder: str | os.PathLike) -> list[str]:
    """Create ``folder`` and any missing parents; the ones created, deepest first (for
    ``remove_empty`` to take back if what goes in them fails)."""
    folder = os.path.abspath(folder)
    missing = []
    while not os.path.isdir(folder) and os.path.dirname(folder) != folder:
        missing.append(folder)
        folder = os.path.dirname(folder)
    if missing:
        try:
            os.makedirs(missing[0])
        except OSError as e:
            raise OutputError(f"cannot create output folder {missing[0]!r}: {e.strerror}") from None
    return missing


def remove_empty(folders: list[str]) -> None:
    """Remove ``folders`` (deepest first), stopping at the first that is not empty."""
    for folder in folders:
        try:
            os.rmdir(folder)
        except OSError:
            break


def open_sink(
    path: str | os.PathLike,
    width: int,
    height: int,
    fps: float,
    *,
    crf: int = 23,
    preset: str = "veryfast",
    input_format: str | None = None,
) -> Sink:
    """Start ffmpeg for ``path`` and return a ``Sink`` that takes frames of ``width`` x ``height``.

    ``input_format`` defaults to ``"yuv420p"`` for MP4 (the cheapest to pipe) and ``"rgb24"``
    for GIF and PNG. MP4 is H.264 (libx264, ``preset``/``crf``), yuv420p, ``+faststart``; it
    needs even dimensions. GIF gets one palette made for the whole clip and loops forever.
    """
    kind = output_kind(path)
    check_writable(path)
    fmt = input_format or ("yuv420p" if kind == "mp4" else "rgb24")
    if fmt not in INPUT_FORMATS[kind]:
        raise OutputError(f"{kind} output takes {', '.join(INPUT_FORMATS[kind])} frames, not {fmt!r}")
    check_frame_size("mp4" if fmt == "yuv420p" else kind, width, height)

    args = [imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-loglevel", "error", "-nostats", "-y",
            "-f", "rawvideo", "-pix_fmt", fmt, "-s", f"{width}x{height}", "-framerate", _frame_rate(fps)]
    if fmt == "yuv420p":
        args += ["-colorspace", "smpte170m", "-color_range", "tv"]
    args += ["-i", "pipe:0", "-an"]
    if kind == "mp4":
        if preset not in PRESETS:
            raise OutputError(f"unknown x264 preset {preset!r}; choose from {', '.join(PRESETS)}")
        if not 0 <= crf <= 51:
            raise OutputError(f"crf must be between 0 and 51, not {crf}")
        args += ["-c:v", "libx264", "-preset", preset, "-crf", str(crf), "-pix_fmt", "yuv420p",
                 "-colorspace", "smpte170m", "-color_range", "tv", "-movflags", "+faststart", "-f", "mp4"]
    elif kind == "gif":
        # Alpha is dropped first: a frame's alpha says nothing about transparency (GL leaves
        # whatever the blending made), and palettegen would turn low alpha into holes.
        args += ["-vf", "format=rgb24,split[a][b];[a]palettegen[p];[b][p]paletteuse", "-loop", "0", "-f", "gif"]
    else:
        args += ["-c:v", "png", "-pix_fmt", "rgb24", "-start_number", "0", "-f", "image2"]
    return Sink(path, kind, width, height, fmt, args)
