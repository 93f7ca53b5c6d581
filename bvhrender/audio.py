"""A sound track for an MP4: checked with the bundled ffmpeg before any rendering, then placed on
the capture's clock and muxed as AAC by the video's encoder (``encode.open_sink``).

Placement: the sound's time 0 is the capture's time ``offset`` (a positive offset delays the
sound), so a render that starts at capture time T0 (``--start``) begins the sound at T0 - offset
(silence first when that is negative), and the track is cut or padded with silence to the video's
length exactly.
"""

from __future__ import annotations

import os
import re
import subprocess
from dataclasses import dataclass

import imageio_ffmpeg

from .errors import BVHRenderError

EXTENSIONS = (".wav", ".mp3", ".m4a", ".flac")  # what batch --audio-dir looks for, in this order
_PROBE_SECONDS = "0.5"  # decoded by the probe: enough to find a broken stream, quick for any file
_LOG_PREFIX = re.compile(r"^(\[[^\]]* @ 0x[0-9a-f]+\] *)+")
_ERROR = re.compile(r"^\[(?:error|fatal|panic)\](.*)")
_DURATION = re.compile(r"^\[info\]\s+Duration: (\d+):(\d\d):(\d\d(?:\.\d+)?)")


class AudioError(BVHRenderError):
    """A sound file that cannot be used: missing, unreadable, or with no audio ffmpeg can decode."""


def probe(path: str | os.PathLike) -> float | None:
    """The length in seconds of the sound in ``path`` (None where the file does not say);
    ``AudioError`` (one line naming the file) unless ffmpeg decodes an audio stream from it."""
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise AudioError(f"{path}: {'not a file' if os.path.exists(path) else 'no such sound file'}")
    # level+info tags each line with its level: the length is an info line, the cause an error one
    cmd = [imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-nostdin", "-loglevel", "level+info", "-xerror",
           "-i", path, "-map", "0:a:0", "-t", _PROBE_SECONDS, "-f", "null", "-"]
    try:
        done = subprocess.run(cmd, capture_output=True, timeout=60, check=False)
    except (OSError, subprocess.TimeoutExpired) as e:
        raise AudioError(f"{path}: cannot read it with ffmpeg ({e})") from None
    lines = [_LOG_PREFIX.sub("", ln).strip() for ln in done.stderr.decode(errors="replace").splitlines()]
    if done.returncode != 0:
        errors = [m.group(1).strip() for ln in lines if (m := _ERROR.match(ln))]
        why = next((ln for ln in errors if ln), f"ffmpeg stopped with exit status {done.returncode}")
        if "matches no streams" in why:
            why = "it has no audio stream"
        raise AudioError(f"{path}: not a sound file bvhrender can read ({why.removeprefix(path + ': ')})")
    length = next((m for ln in lines if (m := _DURATION.search(ln))), None)
    return None if length is None else int(length[1]) * 3600 + int(length[2]) * 60 + float(length[3])


def find(folder: str | os.PathLike, relative: str) -> str | None:
    """The track for a capture at ``relative`` (its path under the input folder): the first of
    ``folder/<relative without its extension>`` + each of ``EXTENSIONS`` (or in capitals, as
    some recorders write them) that exists, or None."""
    stem = os.path.join(os.fspath(folder), os.path.splitext(relative)[0])
    return next((stem + e for ext in EXTENSIONS for e in (ext, ext.upper()) if os.path.isfile(stem + e)), None)


@dataclass(frozen=True)
class Track:
    """The sound of one render: ``path``, where in it the video's first frame falls (``start``
    seconds; negative: that much silence first) and the video's length in seconds."""

    path: str
    start: float
    duration: float

    @classmethod
    def placed(cls, path: str | os.PathLike, first_time: float, offset: float, duration: float) -> Track:
        """The track of a video whose first frame shows capture time ``first_time``, with the
        sound's start ``offset`` seconds into the capture."""
        return cls(os.fspath(path), first_time - offset, duration)

    def outside(self, seconds: float) -> str | None:
        """Where the video falls wholly outside a track ``seconds`` long (so it is silent), a
        warning saying so; else None."""
        if -self.duration < self.start < seconds:
            return None
        return (f"silent: the video spans seconds {self.start:.2f} to {self.start + self.duration:.2f} of the sound "
                f"track {os.path.basename(self.path)}, which is {seconds:.2f} s long (--audio-offset places it)")

    def input_args(self) -> list[str]:
        return ["-i", self.path]

    def output_args(self, index: int) -> list[str]:
        """ffmpeg output options taking the sound from input ``index``: trimmed or delayed onto
        the video's clock, padded and cut to its length, AAC."""
        placed = (f"atrim=start={self.start:.6f},asetpts=PTS-STARTPTS" if self.start >= 0
                  else f"adelay=delays={-self.start * 1000:.3f}:all=1")
        chain = f"[{index}:a:0]{placed},apad=whole_dur={self.duration:.6f},atrim=end={self.duration:.6f}[sound]"
        return ["-filter_complex", chain, "-map", "0:v", "-map", "[sound]", "-c:a", "aac", "-b:a", "160k"]
