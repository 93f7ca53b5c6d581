"""``--audio``: a sound track muxed into the MP4 on the capture's clock, through the real ffmpeg;
bad sound files fail before any rendering and leave the target alone."""

import json
import os
import subprocess
import wave
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest

import bvhrender
from bvhrender import audio
from bvhrender.errors import OptionError
from bvhrender.options import RenderOptions

from bvh_synth import write_bvh
from conftest import WALK, assert_one_line_error, run_bvhrender

RATE = 22050
AAC_FRAME = 1024  # samples in one AAC frame
SMALL = RenderOptions(width=160, height=120)


def write_wav(path: Path, seconds: float, beep: tuple[float, float] | None = None) -> Path:
    """Mono 16-bit silence of ``seconds``, loud between ``beep`` (start, end) seconds."""
    t = np.arange(round(seconds * RATE)) / RATE
    samples = np.zeros_like(t)
    if beep is not None:
        on = (t >= beep[0]) & (t < beep[1])
        samples[on] = 0.5 * np.sin(2 * np.pi * 440 * t[on])
    with wave.open(str(path), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(RATE)
        w.writeframes((samples * 32767).astype("<i2").tobytes())
    return path


def streams(path: Path) -> list[str]:
    """The stream lines ffmpeg prints for a file."""
    done = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-i", str(path)], capture_output=True,
                          text=True, check=False)
    return [ln.strip() for ln in done.stderr.splitlines() if ln.strip().startswith("Stream #")]


def decoded(path: Path, kind: str) -> np.ndarray:
    """The file's video frames (count only: one byte a frame) or its sound as mono float samples at RATE."""
    args = (["-map", "0:v", "-vf", "scale=1:1", "-pix_fmt", "gray", "-f", "rawvideo"] if kind == "video"
            else ["-map", "0:a", "-ac", "1", "-ar", str(RATE), "-f", "s16le"])
    out = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-i", str(path), *args, "-"],
                         capture_output=True, check=True).stdout
    return np.frombuffer(out, np.uint8 if kind == "video" else "<i2").astype(float) / (1 if kind == "video" else 32767)


def onset(samples: np.ndarray) -> float:
    """When the sound first gets loud, in seconds."""
    return float(np.flatnonzero(np.abs(samples) > 0.1)[0]) / RATE


@pytest.mark.parametrize("sound_seconds", [1.0, 9.0], ids=["padded", "cut"])
def test_the_mp4_has_one_video_and_one_audio_stream_of_the_videos_length(tmp_path, walk, renderer, sound_seconds):
    track = write_wav(tmp_path / "t.wav", sound_seconds)
    stats = bvhrender.render(walk, tmp_path / "a.mp4", SMALL, audio=track, renderer=renderer)
    kinds = [ln.split(": ")[1] for ln in streams(tmp_path / "a.mp4")]
    assert kinds == ["Video", "Audio"]
    frames = len(decoded(tmp_path / "a.mp4", "video"))
    assert frames == stats.frames == len(walk)
    video_seconds = frames * walk.frame_time
    assert abs(len(decoded(tmp_path / "a.mp4", "audio")) - video_seconds * RATE) <= AAC_FRAME


@pytest.mark.parametrize("start, offset, expected", [
    (None, "0", 1.0),  # the sound as it is: its beep at 1 s
    (None, "0.5s", 1.5),  # delayed by half a second
    ("12", "-0.25s", 0.75 - 0.5),  # --start 0.5 s (frame 12 at 24 fps) cuts the sound too; it starts early
    ("12", "6", 1.25 - 0.5),  # an offset in frames: 6 frames of 1/24 s
])
def test_the_sound_is_on_the_captures_clock(tmp_path, walk, renderer, start, offset, expected):
    track = write_wav(tmp_path / "t.wav", 6.0, beep=(1.0, 1.3))
    bvhrender.render(walk, tmp_path / "a.mp4", SMALL, audio=track, audio_offset=offset, start=start, renderer=renderer)
    assert onset(decoded(tmp_path / "a.mp4", "audio")) == pytest.approx(expected, abs=0.03)


@pytest.mark.parametrize("offset, silent", [("-0.5s", False), ("3.9s", False), ("-2s", True), ("4.5s", True)])
def test_a_track_placed_wholly_outside_the_video_is_a_warning(tmp_path, walk, offset, silent):
    """The walk's 4.2 s against a 2 s track: any overlap plays; none renders silent, and says so
    (with -q too), in the API's record of the output and in a batch's report."""
    track = write_wav(tmp_path / "t.wav", 2.0)
    stats = bvhrender.render(walk, tmp_path / "a.mp4", SMALL, audio=track, audio_offset=offset)
    assert (stats.each[0].warning is not None) == silent
    result = run_bvhrender(WALK, "-o", tmp_path / "b.mp4", "--audio", track, "--audio-offset", offset, "-q",
                           "--size", "96x72")
    assert result.returncode == 0 and [ln.split(": ")[1] for ln in streams(tmp_path / "b.mp4")] == ["Video", "Audio"]
    if silent:
        assert result.stderr == f"warning: {stats.each[0].warning}\n"
        assert stats.each[0].warning.startswith("silent: the video spans seconds ") and "t.wav, which is 2.00 s" in (
            stats.each[0].warning)
    else:
        assert result.stderr == ""
    if silent:
        (tmp_path / "in").mkdir()
        write_bvh(tmp_path / "in" / "t.bvh", 30)
        result = run_bvhrender("batch", tmp_path / "in", "-o", tmp_path / "out", "--size", "96x72", "--audio-dir",
                               tmp_path, "--audio-offset", offset, "--jobs", "1", "--report", tmp_path / "r.json")
        record, = json.loads((tmp_path / "r.json").read_text())["files"]
        assert record["status"] == "rendered" and record["warning"].startswith("silent: "), record
        assert f"warning: {tmp_path / 'in' / 't.bvh'}: silent: " in result.stderr


def test_sound_is_refused_for_gif_and_png_before_any_work(tmp_path, walk):
    track = write_wav(tmp_path / "t.wav", 1.0)
    for name in ("a.gif", "f_%03d.png"):
        with pytest.raises(OptionError) as e:
            bvhrender.render(walk, tmp_path / name, SMALL, audio=track)
        assert e.value.field == "audio"
    result = run_bvhrender(WALK, "-o", tmp_path / "a.gif", "--audio", track)
    assert_one_line_error(result, "--audio", "only into MP4", status=2)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.wav"]


@pytest.mark.parametrize("content, fragment", [
    (None, "no such sound file"),
    ("pipe", "bad.wav: not a file"),  # it is there, but no regular file (nor is /dev/zero)
    (b"not a sound at all\n" * 50, "not a sound file bvhrender can read"),
    (b"RIFF\x24\x00\x00\x00WAVEfmt ", "not a sound file bvhrender can read"),  # a WAV cut off in its header
])
def test_a_bad_sound_file_is_one_line_before_any_rendering_and_the_target_is_untouched(tmp_path, content, fragment):
    track = tmp_path / "bad.wav"
    if content == "pipe":
        os.mkfifo(track)
    elif content is not None:
        track.write_bytes(content)
    target = tmp_path / "a.mp4"
    target.write_bytes(b"the old video")
    result = run_bvhrender(WALK, "-o", target, "--audio", track, "--size", "160x120")
    assert_one_line_error(result, str(track), fragment)
    assert target.read_bytes() == b"the old video"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["a.mp4"] + (["bad.wav"] if content else []))


def test_the_output_may_not_be_the_sound_track(tmp_path, walk, renderer):
    """A camera video given as the sound of its own render: refused before any work, kept."""
    video = tmp_path / "take.mp4"
    bvhrender.render(walk[:5], tmp_path / "v.mp4", SMALL, audio=write_wav(tmp_path / "t.wav", 1.0), renderer=renderer)
    (tmp_path / "v.mp4").rename(video)
    before = video.read_bytes()
    result = run_bvhrender(WALK, "-o", video, "--audio", video, "--size", "160x120")
    assert_one_line_error(result, "would overwrite the sound track")
    assert video.read_bytes() == before


def test_a_video_only_file_is_not_a_sound_file(tmp_path, walk, renderer):
    bvhrender.render(walk[:5], tmp_path / "v.mp4", SMALL, renderer=renderer)
    with pytest.raises(audio.AudioError, match="has no audio stream"):
        audio.probe(tmp_path / "v.mp4")


def test_batch_finds_each_captures_track_and_reports_a_missing_one(tmp_path):
    src, sounds, out = tmp_path / "in", tmp_path / "sounds", tmp_path / "out"
    write_bvh(src / "a.bvh", 8)
    write_bvh(src / "deep" / "b.bvh", 8)
    write_bvh(src / "c.bvh", 8)
    (sounds / "a").mkdir(parents=True)  # a folder named like the capture is not its track
    write_wav(sounds / "c.WAV", 1.0)  # as some recorders name them
    write_wav(sounds / "a.flac.wav", 1.0)  # nor is a file whose stem differs
    write_wav(sounds / "a.wav", 1.0)
    result = run_bvhrender("batch", src, "-o", out, "--size", "96x72", "--audio-dir", sounds, "--jobs", "1",
                           "--report", tmp_path / "r.json")
    assert result.returncode == 0, result.stderr
    assert [ln.split(": ")[1] for ln in streams(out / "a.mp4")] == ["Video", "Audio"]
    assert [ln.split(": ")[1] for ln in streams(out / "deep" / "b.mp4")] == ["Video"]
    assert [ln.split(": ")[1] for ln in streams(out / "c.mp4")] == ["Video", "Audio"]
    records = {Path(r["input"]).name: r for r in json.loads((tmp_path / "r.json").read_text())["files"]}
    assert records["a.bvh"]["warning"] is None and records["a.bvh"]["status"] == "rendered"
    assert records["b.bvh"]["status"] == "rendered"
    assert records["b.bvh"]["warning"].startswith(f"no sound track: none of {sounds / 'deep' / 'b'}{{.wav,")
    assert f"warning: {src / 'deep' / 'b.bvh'}: no sound track" in result.stderr


def test_batch_skip_existing_renders_again_for_a_replaced_track(tmp_path):
    src, sounds, out = tmp_path / "in", tmp_path / "sounds", tmp_path / "out"
    write_bvh(src / "a.bvh", 8)
    sounds.mkdir()
    write_wav(sounds / "a.wav", 1.0)
    args = ("batch", src, "-o", out, "--size", "96x72", "--audio-dir", sounds, "--jobs", "1", "--skip-existing")
    assert run_bvhrender(*args).returncode == 0
    assert "up to date" in run_bvhrender(*args).stderr
    later = (out / "a.mp4").stat().st_mtime_ns + 10**9
    os.utime(write_wav(sounds / "a.wav", 2.0), ns=(later, later))  # a new track, after the render
    result = run_bvhrender(*args)
    assert result.returncode == 0 and "up to date" not in result.stderr, result.stderr
    assert (out / "a.mp4").stat().st_mtime_ns > later - 10**9


def test_an_audio_offset_with_no_sound_to_place_is_a_usage_error(tmp_path):
    write_bvh(tmp_path / "in" / "a.bvh", 3)
    one, batch = (tmp_path / "in" / "a.bvh", "-o", tmp_path / "a.mp4"), ("batch", tmp_path / "in", "-o", tmp_path / "o")
    for args in (one, batch):
        assert_one_line_error(run_bvhrender(*args, "--audio-offset", "0.5s"), "--audio-offset", "give --audio",
                              status=2)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in"]


def test_batch_audio_dir_is_for_mp4_and_must_be_a_folder(tmp_path):
    write_bvh(tmp_path / "in" / "a.bvh", 3)
    result = run_bvhrender("batch", tmp_path / "in", "-o", tmp_path / "o", "--format", "gif", "--audio-dir", tmp_path)
    assert_one_line_error(result, "--audio-dir", "only into MP4", status=2)
    result = run_bvhrender("batch", tmp_path / "in", "-o", tmp_path / "o", "--audio-dir", tmp_path / "none")
    assert_one_line_error(result, "--audio-dir", "not a folder", status=2)
    assert not (tmp_path / "o").exists()
