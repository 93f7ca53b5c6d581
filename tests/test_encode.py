"""Frame sinks through the real bundled ffmpeg: decode what was written and check it."""

from __future__ import annotations

import fcntl
import os
import time

import imageio.v3 as iio
import imageio_ffmpeg
import numpy as np
import pytest

from bvhrender import yuv
from bvhrender.encode import Output, open_sink
from bvhrender.errors import OptionError, OutputError

from conftest import decode

W, H = 64, 48
rgb_to_yuv420p = yuv.from_rgb


def solid(color, channels=3) -> np.ndarray:
    frame = np.empty((H, W, channels), np.uint8)
    frame[...] = color if channels == 3 else (*color, 255)
    return frame


def listing(folder) -> list[str]:
    return sorted(os.listdir(folder))


def ffmpeg_of(sink) -> int:
    """The pid of the sink's ffmpeg: this process's child running the bundled ffmpeg."""
    exe = os.path.realpath(imageio_ffmpeg.get_ffmpeg_exe())
    for pid in os.listdir("/proc"):
        if pid.isdigit():
            try:
                with open(f"/proc/{pid}/stat") as f:
                    ppid = int(f.read().rsplit(")", 1)[1].split()[1])
                if ppid == os.getpid() and os.path.realpath(f"/proc/{pid}/exe") == exe:
                    return int(pid)
            except OSError:
                continue
    raise AssertionError("no ffmpeg child found")


# -- paths ------------------------------------------------------------------------------------
@pytest.mark.parametrize("path, kind", [
    ("clip.mp4", "mp4"), ("a/b/CLIP.MP4", "mp4"), ("x.Gif", "gif"), ("still.png", "png"),
    ("frames/%05d.png", "png"), ("f_%d.PNG", "png"), ("walk 100%.mp4", "mp4"), ("take%20one.gif", "gif"),
    ("a%d.mp4", "mp4"),  # batch names a capture a%d.bvh's video so
])
def test_output_kind(path, kind):
    assert Output.parse(path).kind == kind


@pytest.mark.parametrize("path", ["clip.avi", "clip", "clip.mp4.part", "frames/%s.png", "%d_%d.png",
                                  "fr%300d.png", "fr%99999999999d.png", "x" * 300 + ".mp4", "x" * 250 + "%05d.png"])
def test_output_kind_rejects(path):
    with pytest.raises(OutputError) as e:
        Output.parse(path)
    assert "\n" not in str(e.value)


def test_an_output_given_as_bytes_is_refused_naming_what_it_takes():
    for path in (b"clip.mp4", 3):
        with pytest.raises(OptionError, match=r"must be a file path \(str or os.PathLike\), got (bytes|int)$"):
            Output.parse(path)


def test_unknown_extension_names_supported_ones():
    with pytest.raises(OutputError, match=r"\.mp4, \.gif or \.png"):
        Output.parse("clip.webm")


def test_sequences_and_the_frames_they_name():
    assert Output.parse("frames/%05d.png").sequence and Output.parse("100%/f%d.png").sequence  # only the name
    assert not Output.parse("still.png").sequence
    seq = Output.parse("out/f_%03d.png")
    assert [n for n in ("f_000.png", "f_999.png", "f_1000.png", "f_12.png", "f_0001.png", "f_abc.png", "g_000.png",
                        "f_000.png.tmp", "f_-01.png", "f_\u0661\u0662\u0663.png") if seq.belongs(n)] == [
        "f_000.png", "f_999.png", "f_1000.png"]
    assert Output.parse("%d.png").belongs("0.png") and not Output.parse("%d.png").belongs("00.png")


def test_check_writable(tmp_path):
    Output.parse(tmp_path / "ok.mp4").check_writable()
    with pytest.raises(OutputError, match="does not exist"):
        Output.parse(tmp_path / "missing" / "clip.mp4").check_writable()
    (tmp_path / "file").write_text("")
    with pytest.raises(OutputError, match="is a file, not a folder"):
        Output.parse(tmp_path / "file" / "clip.mp4").check_writable()
    (tmp_path / "dir.mp4").mkdir()
    with pytest.raises(OutputError, match="is a folder"):
        Output.parse(tmp_path / "dir.mp4").check_writable()
    assert listing(tmp_path) == ["dir.mp4", "file"]  # the probe file is gone


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs Linux /proc")
def test_check_writable_refuses_readonly_folder():
    # /proc takes no new files even for root, unlike a chmod-ed folder.
    with pytest.raises(OutputError, match="cannot write"):
        Output.parse("/proc/clip.mp4").check_writable()


def test_open_sink_rejects_bad_settings(tmp_path):
    with pytest.raises(OptionError, match="even"):
        open_sink(tmp_path / "odd.mp4", 63, 48, 30)
    with pytest.raises(OptionError, match="takes"):
        open_sink(tmp_path / "a.gif", W, H, 30, input_format="yuv420p")
    with pytest.raises(OptionError, match="positive"):
        open_sink(tmp_path / "a.mp4", W, H, 0)
    assert listing(tmp_path) == []


# -- MP4 ---------------------------------------------------------------------------------------
def test_mp4_yuv420p_input_follows_the_documented_matrix(tmp_path):
    out = tmp_path / "clip.mp4"
    planes = np.array([110.0, 100.0, 170.0])
    frame = np.repeat(planes.astype(np.uint8), [W * H, W * H // 4, W * H // 4])  # Y, U, V planes
    with open_sink(out, W, H, 25) as sink:
        assert sink.input_format == "yuv420p"
        for _ in range(10):
            sink.write(frame)
    assert sink.frames_written == 10
    meta, frames = decode(out)
    assert meta["fps"] == 25 and meta["size"] == (W, H) and len(frames) == 10
    expected = np.linalg.solve(yuv.MATRIX, planes - yuv.OFFSET)  # ~ (193, 91, 48)
    assert np.abs(frames[5].reshape(-1, 3).mean(axis=0) - expected).max() < 3
    assert listing(tmp_path) == ["clip.mp4"]


@pytest.mark.parametrize("fmt, channels", [("rgb24", 3), ("rgba", 4)])
def test_mp4_rgb_input(tmp_path, fmt, channels):
    out = tmp_path / "clip.mp4"
    colors = [(30 + 20 * i, 200 - 15 * i, 90) for i in range(10)]
    with open_sink(out, W, H, 30, input_format=fmt) as sink:
        for c in colors:
            sink.write(solid(c, channels))
    meta, frames = decode(out)
    assert meta["fps"] == 30 and meta["size"] == (W, H)
    assert imageio_ffmpeg.count_frames_and_secs(str(out))[0] == 10
    for got, want in zip(frames, colors):
        assert np.abs(got.reshape(-1, 3).mean(axis=0) - want).max() < 4


def test_mp4_reference_conversion_matches_ffmpeg(tmp_path):
    """rgb_to_yuv420p (what the renderer must match) and ffmpeg's own conversion decode alike.

    Only inside flat 16-pixel blocks: ffmpeg's chroma filter is wider than the 2x2 mean, so the
    two differ near colour edges.
    """
    rng = np.random.default_rng(1)
    blocks = rng.integers(0, 256, (H // 16, W // 16, 3), dtype=np.uint8)
    frame = blocks.repeat(16, axis=0).repeat(16, axis=1)
    inside = np.zeros((16, 16), bool)
    inside[4:12, 4:12] = True
    inside = np.tile(inside, (H // 16, W // 16))
    decoded = []
    for name, fmt, data in (("a.mp4", "rgb24", frame), ("b.mp4", "yuv420p", rgb_to_yuv420p(frame))):
        with open_sink(tmp_path / name, W, H, 30, crf=0, input_format=fmt) as sink:
            sink.write(data)
        decoded.append(decode(tmp_path / name)[1][0].astype(int)[inside])
    assert np.abs(decoded[0] - decoded[1]).max() <= 2
    assert np.abs(decoded[1] - frame[inside]).max() <= 3


def test_mp4_is_faststart_h264_yuv420p(tmp_path):
    out = tmp_path / "clip.mp4"
    with open_sink(out, W, H, 30) as sink:
        for i in range(3):
            sink.write(rgb_to_yuv420p(solid((i * 80, 0, 0))))
    data = out.read_bytes()
    assert data.index(b"moov") < data.index(b"mdat")
    meta, _ = decode(out)
    assert meta["codec"] == "h264" and meta["pix_fmt"].startswith("yuv420p")
    assert b"crf=23.0" in data and b"subme=2" in data  # x264's own record: crf 23, veryfast


# -- GIF and PNG -------------------------------------------------------------------------------
def test_gif_loops_and_has_every_frame(tmp_path):
    out = tmp_path / "clip.gif"
    colors = [(250, 30, 30), (30, 250, 30), (30, 30, 250)] * 3
    with open_sink(out, W, H, 10) as sink:
        for c in colors:
            sink.write(solid(c))
    frames = iio.imread(out, index=None)
    assert frames.shape[:3] == (9, H, W)
    assert iio.immeta(out)["loop"] == 0
    for got, want in zip(frames, colors):
        assert np.abs(got[..., :3].reshape(-1, 3).mean(axis=0) - want).max() < 12


def test_a_percent_sign_in_a_folder_or_a_videos_name_is_itself(tmp_path):
    """ffmpeg reads a sequence's whole path as a pattern, and a video's name is a name."""
    frames = [np.full((H, W, 3), v, np.uint8) for v in (0, 255)]
    for target in (tmp_path / "y 50%" / "%05d.png", tmp_path / "x%d" / "%05d.png", tmp_path / "50%.mp4"):
        with open_sink(target, W, H, 30, input_format="rgb24") as sink:
            for f in frames:
                sink.write(f)
    assert listing(tmp_path / "y 50%") == listing(tmp_path / "x%d") == ["00000.png", "00001.png"]
    with open_sink(tmp_path / "50% done.png", W, H, 30, input_format="rgb24") as sink:  # a still: no pattern
        sink.write(frames[1])
    assert iio.imread(tmp_path / "50% done.png").min() == 255
    assert sorted(p.name for p in tmp_path.iterdir()) == ["50% done.png", "50%.mp4", "x%d", "y 50%"]
    for bad in ("f%d_%d.png", "100%_%04d.png"):  # a pattern and more: which number goes where is unclear
        with pytest.raises(OutputError, match="bad frame pattern"):
            Output.parse(tmp_path / bad)


def test_png_sequence(tmp_path):
    (tmp_path / "frames").mkdir()
    rng = np.random.default_rng(0)
    frames = [rng.integers(0, 256, (H, W, 4), dtype=np.uint8) for _ in range(10)]
    with open_sink(tmp_path / "frames" / "f_%03d.png", W, H, 30, input_format="rgba") as sink:
        for f in frames:
            sink.write(f)
    assert listing(tmp_path / "frames") == [f"f_{i:03d}.png" for i in range(10)]
    for i in (0, 9):
        assert np.array_equal(iio.imread(tmp_path / "frames" / f"f_{i:03d}.png"), frames[i][..., :3])


def test_single_png_takes_one_frame(tmp_path):
    frame = solid((1, 2, 3))
    with open_sink(tmp_path / "still.png", W, H, 30) as sink:
        sink.write(frame)
    assert np.array_equal(iio.imread(tmp_path / "still.png"), frame)
    with pytest.raises(OutputError, match="%05d"):
        with open_sink(tmp_path / "two.png", W, H, 30) as sink:
            sink.write(frame)
            sink.write(frame)
    assert listing(tmp_path) == ["still.png"]


@pytest.mark.skipif(not hasattr(fcntl, "F_GETPIPE_SZ"), reason="pipe sizes are Linux's")
def test_ffmpegs_pipe_holds_a_whole_frame(tmp_path):
    """The pipe to ffmpeg is grown past Linux's 64 KiB to 1 MiB where the system allows it, so
    a 640x480 RGBA frame goes in one write instead of waking ffmpeg a dozen times."""
    with open("/proc/sys/fs/pipe-max-size") as f:
        allowed = int(f.read())
    with open_sink(tmp_path / "a.mp4", W, H, 30) as sink:
        size = fcntl.fcntl(sink._proc.stdin.fileno(), fcntl.F_GETPIPE_SZ)
        sink.write(rgb_to_yuv420p(solid((10, 20, 30))))
    assert size >= (1 << 20 if allowed >= 1 << 20 else 1 << 16)
    assert len(decode(tmp_path / "a.mp4")[1]) == 1


def test_write_copies_the_callers_buffer(tmp_path):
    buffer = np.zeros((H, W, 3), np.uint8)
    with open_sink(tmp_path / "%d.png", W, H, 30) as sink:
        for i in range(8):
            buffer[...] = i * 30
            sink.write(buffer)
    for i in range(8):
        assert (iio.imread(tmp_path / f"{i}.png") == i * 30).all()


def test_wrong_frame_shape(tmp_path):
    with open_sink(tmp_path / "clip.mp4", W, H, 30, input_format="rgb24") as sink:
        with pytest.raises(OptionError, match="shape"):
            sink.write(np.zeros((H, W, 4), np.uint8))
        with pytest.raises(OptionError, match="bytes"):
            sink.write(b"\0" * 10)
        sink.write(solid((0, 0, 0)))
    assert imageio_ffmpeg.count_frames_and_secs(str(tmp_path / "clip.mp4"))[0] == 1


# -- atomicity and failures --------------------------------------------------------------------
@pytest.mark.parametrize("name", ["clip.mp4", "clip.gif"])
@pytest.mark.parametrize("exc", [RuntimeError, KeyboardInterrupt])
def test_failed_render_leaves_target_untouched(tmp_path, name, exc):
    target = tmp_path / name
    target.write_bytes(b"a good video from before")
    with pytest.raises(exc):
        with open_sink(target, W, H, 30, input_format="rgb24") as sink:
            for i in range(5):
                sink.write(solid((i, i, i)))
            raise exc()
    assert target.read_bytes() == b"a good video from before"
    assert listing(tmp_path) == [name]


@pytest.mark.parametrize("exc", [RuntimeError, KeyboardInterrupt])
def test_failed_png_sequence_leaves_no_new_files(tmp_path, exc):
    (tmp_path / "f_000.png").write_bytes(b"old frame")
    with pytest.raises(exc):
        with open_sink(tmp_path / "f_%03d.png", W, H, 30) as sink:
            for _ in range(5):
                sink.write(solid((9, 9, 9)))
            raise exc()
    assert listing(tmp_path) == ["f_000.png"]
    assert (tmp_path / "f_000.png").read_bytes() == b"old frame"


def test_encoder_dying_mid_stream(tmp_path):
    target = tmp_path / "clip.mp4"
    target.write_bytes(b"old")
    with pytest.raises(OutputError, match="ffmpeg could not write") as e:
        with open_sink(target, W, H, 30) as sink:
            sink.write(rgb_to_yuv420p(solid((5, 5, 5))))
            os.kill(ffmpeg_of(sink), 9)  # as if ffmpeg crashed or was killed
            for _ in range(100):  # more than the pipe and the queue can hold
                sink.write(bytes(W * H * 3 // 2))
    assert "\n" not in str(e.value)
    assert target.read_bytes() == b"old" and listing(tmp_path) == ["clip.mp4"]


def test_encoder_failure_reports_ffmpeg_message(tmp_path):
    with pytest.raises(OutputError, match=r"invalid width x height"):
        with open_sink(tmp_path / "wide.mp4", 20000, 2, 30) as sink:
            for _ in range(3):
                sink.write(bytes(20000 * 2 * 3 // 2))
    assert listing(tmp_path) == []


def test_no_frames_is_an_error(tmp_path):
    with pytest.raises(OutputError, match="no frames"):
        with open_sink(tmp_path / "empty.mp4", W, H, 30):
            pass
    assert listing(tmp_path) == []


def test_png_sequence_makes_its_folder_and_removes_it_on_failure(tmp_path):
    pattern = tmp_path / "a" / "b" / "%03d.png"
    Output.parse(pattern).check_writable()  # a missing sequence folder is fine: the sink makes it
    frame = np.zeros((48, 64, 3), np.uint8)
    with open_sink(pattern, 64, 48, 24) as sink:
        sink.write(frame)
        sink.write(frame)
    assert sorted(p.name for p in (tmp_path / "a" / "b").iterdir()) == ["000.png", "001.png"]

    failed = tmp_path / "c" / "d" / "%03d.png"
    with pytest.raises(KeyboardInterrupt):
        with open_sink(failed, 64, 48, 24) as sink:
            sink.write(frame)
            raise KeyboardInterrupt
    assert not (tmp_path / "c").exists()


@pytest.mark.parametrize("name", ["clip.gif", "frames_%02d.png"])
def test_alpha_in_rgba_frames_is_ignored(tmp_path, name):
    # GL leaves arbitrary alpha in its framebuffer; it must never become transparency
    frame = np.zeros((48, 64, 4), np.uint8)
    frame[..., :3] = (40, 120, 200)
    with open_sink(tmp_path / name, 64, 48, 10, input_format="rgba") as sink:
        for _ in range(3):
            sink.write(frame)
    first = tmp_path / name.replace("%02d", "00")
    decoded = np.frombuffer(list(imageio_ffmpeg.read_frames(str(first)))[1], np.uint8).reshape(48, 64, 3)
    assert np.abs(decoded.astype(int) - (40, 120, 200)).max() <= 8


def test_a_stop_while_ffmpeg_finishes_leaves_the_target_as_it_was(tmp_path):
    """Every frame sent, ffmpeg still making the GIF's palette and applying it (seconds for these
    noisy frames): a stop signal then, as the CLI defers it, ends the run there, and the old GIF
    is neither replaced nor joined by a temporary. (A stop waited for the rename before.)"""
    import signal
    import threading

    from bvhrender import signals

    out = tmp_path / "walk.gif"
    out.write_bytes(b"the render from yesterday")
    noise = np.random.default_rng(0).integers(0, 256, (8, 240, 320, 3), dtype=np.uint8)  # ~1.5 s to finish
    stopped_in_close = False
    try:
        with signals.deferred():
            sink = open_sink(out, 320, 240, 30, input_format="rgb24")
            for frame in noise:
                sink.write(frame)
            threading.Timer(0.05, os.kill, (os.getpid(), signal.SIGINT)).start()
            started = time.monotonic()
            try:
                sink.close()
            except KeyboardInterrupt:
                stopped_in_close = time.monotonic() - started < 0.5  # at once, not when ffmpeg was done
    except KeyboardInterrupt:  # raised only as the block ended: after the rename
        pass
    assert stopped_in_close
    assert out.read_bytes() == b"the render from yesterday" and os.listdir(tmp_path) == ["walk.gif"]
