"""Clips to an output file, or to images: ``render`` and ``frames``, the public API's two ends.

Both build a ``Scene`` (``scene.py``), let a ``gl.Renderer`` draw its frames and, for
``render``, stream them to an encoder sink (``encode.py``). The output is checked before any
work: its kind, size, rate and folder, and that it is not one of the inputs.
"""

from __future__ import annotations

import os
import time
import weakref
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import audio, camera, signals
from .encode import GIF_MAX_FPS, Output, frame_rate, open_sink
from .errors import OptionError, OutputError
from .gl import Renderer, shared
from .motion import Motion
from .options import ReadOptions, RenderOptions, build
from .readers import TOGETHER, Samples, load
from .scene import ClipLike, Scene, load_all

Progress = Callable[[int, int], None]  # progress(frames done, frames in all)


@dataclass(frozen=True)
class Written:
    """One output of a render (a file of samples makes one per sample): where, the frames it
    holds, the seconds its frames took, the camera it took and anything amiss that did not stop
    it (a sound track placed wholly outside the video)."""

    path: str
    frames: int
    seconds: float
    camera: str | None
    warning: str | None = None


@dataclass(frozen=True)
class RenderStats:
    """What a render did: frames written, wall seconds, where, the camera it took (what
    ``auto`` chose) and what else was decided for the user (``Scene.notes``)."""

    frames: int
    seconds: float
    output: str | None = None  # the one output, if there was one
    outputs: tuple[str, ...] = ()  # every output, in order
    camera: str | None = None  # the first output's
    notes: tuple[str, ...] = ()  # every output's, each once (several outputs' cameras as one count)
    each: tuple[Written, ...] = ()  # every output's own figures, in order

    @property
    def fps(self) -> float:
        return self.frames / self.seconds if self.seconds > 0 else 0.0


def _renderer(renderer: Renderer | None, options: RenderOptions, device: int | None) -> Renderer:
    """The renderer to draw with (the thread's kept one, ``gl.shared``, when none is given),
    sized, so a bad ``msaa`` fails now."""
    r = shared(device) if renderer is None else renderer
    r.resize(options.width, options.height, options.msaa)
    return r


def frames(
    clips: ClipLike | Sequence[ClipLike],
    options: RenderOptions | None = None,
    *,
    read: ReadOptions | None = None,
    indices: Sequence[int] | None = None,
    renderer: Renderer | None = None,
    device: int | None = None,
    **fields: Any,
) -> Iterator[np.ndarray]:
    """Rendered frames as (H, W, 3) uint8 arrays, top row first; each array is the caller's.

    ``indices``: output frame numbers to render, in that order (default all). ``renderer``: a
    ``gl.Renderer`` to reuse (each frame sets its size, so other renders may share it).
    ``fields``: ``RenderOptions`` and ``ReadOptions`` fields as keywords. Bad input fails here,
    before the first frame is asked for.
    """
    options, read = build(options, read, fields)
    scene = Scene(load_all(clips, read), options)
    order = scene.check_indices(indices) if indices is not None else None
    r = _renderer(renderer, options, device)
    images = _images(scene, order, r)
    weakref.finalize(images, r.trim)  # an iterator dropped before its first frame never runs its clean-up
    return images


def _images(scene: Scene, order, renderer: Renderer) -> Iterator[np.ndarray]:
    try:
        for frame in scene.frames(order):
            renderer.draw(frame)
            yield renderer.rgb()
    finally:
        renderer.trim()


def render(
    clips: ClipLike | Sequence[ClipLike],
    output: str | os.PathLike,
    options: RenderOptions | None = None,
    *,
    read: ReadOptions | None = None,
    renderer: Renderer | None = None,
    device: int | None = None,
    progress: Progress | None = None,
    **fields: Any,
) -> RenderStats:
    """Render ``clips`` to ``output`` (.mp4, .gif, or a PNG pattern such as ``frames/%05d.png``;
    a single ``still.png`` takes one frame: the only one, or with ``start`` and no ``end`` the
    frame at ``start``).

    A file of several samples (MDM's results.npy, or the ``Samples`` ``load`` read from one) is
    rendered one output per sample beside ``output`` (``out.mp4`` -> ``out_00.mp4``,
    ``out_01.mp4``, ...; see ``Output.numbered``), or with ``layout="grid"`` into one (a row per
    repetition, a column per sample), or with ``layout="overlay"`` into one scene.

    Every output is checked before any work; each appears atomically when done, and on any
    error (Ctrl-C included) an existing target is left as it was. ``progress(done, total)`` is
    called after each frame. ``fields``: ``RenderOptions`` and ``ReadOptions`` fields as keywords.
    """
    started = time.perf_counter()
    options, read = build(options, read, fields)
    target = Output.parse(output)
    target.check(options.width, options.height, options.fps)  # before anything is loaded
    if options.audio is not None and target.kind != "mp4":
        raise OptionError("audio", f"sound goes only into MP4 output, not {target.kind.upper()} ({target.path})")
    target.check_writable()
    track_seconds = None if options.audio is None else audio.probe(options.audio)
    loaded = [c if isinstance(c, (Motion, Samples)) else load(c, read) for c in _items(clips)]
    samples = [c for c in loaded if isinstance(c, Samples)]
    if samples and options.layout not in TOGETHER:
        if len(loaded) > 1:
            raise OptionError("layout", f"{samples[0][0].source} holds {len(samples[0])} samples, rendered one per "
                                        "output: render it alone, or all in one with --layout grid or overlay")
        jobs = [_Job(target.numbered(c.part or str(i)), [c]) for i, c in enumerate(samples[0])]
    else:
        together = loaded[0] if samples and len(loaded) == 1 else [
            c for group in loaded for c in (group if isinstance(group, list) else [group])]
        jobs = [_Job(target, together)]
    plans = [_plan(job, options) for job in jobs]  # every output and clip checked before any frame
    total = sum(count for _, _, count in plans)
    r = _renderer(renderer, options, device)
    done, each = 0, []
    try:
        for job, (scene, order, count) in zip(jobs, plans):
            step = None if progress is None else (lambda n, _t, before=done: progress(before + n, total))
            begun = time.perf_counter()
            warning = _encode(scene, order, job.target, r, options, step, track_seconds)
            each.append(Written(job.target.path, count, time.perf_counter() - begun, scene.camera_mode, warning))
            done += count
    finally:
        r.trim()
    outputs = tuple(job.target.path for job in jobs)
    return RenderStats(total, time.perf_counter() - started, outputs[0] if len(outputs) == 1 else None, outputs,
                       plans[0][0].camera_mode, _notes([scene for scene, _, _ in plans]), tuple(each))


def _notes(scenes: list[Scene]) -> tuple[str, ...]:
    """Every output's notes, each once; several outputs' cameras as one count of what ``auto``
    took (each output's own is in ``RenderStats.each``)."""
    notes = dict.fromkeys(note for scene in scenes for note in scene.notes)
    chosen = [scene.camera_mode for scene in scenes if any(n.startswith("camera:") for n in scene.notes)]
    if len(chosen) < 2:
        return tuple(notes)
    modes = dict.fromkeys(chosen)
    counts = (f"{chosen[0]} for all" if len(modes) == 1 else
              ", ".join(f"{mode} for {chosen.count(mode)}" for mode in modes) + " of")
    return (f"camera: {counts} {len(chosen)} outputs (auto: follow where the figure would be under "
            f"{camera.MIN_FILL:.0%} of the frame's height in the fitted view)",
            *(n for n in notes if not n.startswith("camera:")))


@dataclass(frozen=True)
class _Job:
    target: Output
    clips: list[Motion]


def _items(clips: ClipLike | Sequence[ClipLike]) -> list:
    """The things to render; a file's ``Samples``, as ``load`` gave them, are one (rendered as the file would be)."""
    return list(clips) if isinstance(clips, (list, tuple)) and not isinstance(clips, Samples) else [clips]


def _plan(job: _Job, options: RenderOptions) -> tuple[Scene, list[int] | None, int]:
    """The scene of one output, the frames it takes (None: all) and how many: every check that
    needs no rendering, done now."""
    target = job.target
    target.check(options.width, options.height, options.fps)
    target.check_writable()
    for clip in job.clips:
        if clip.source != "<string>" and target.overwrites(clip.source):
            raise OutputError(f"output {target.path!r} would overwrite the input {clip.source!r}")
    if options.audio is not None and target.overwrites(options.audio):
        raise OutputError(f"output {target.path!r} would overwrite the sound track {os.fspath(options.audio)!r}")
    scene = Scene(job.clips, options, max_fps=GIF_MAX_FPS if target.kind == "gif" else None)
    if target.kind == "png" and not target.sequence and scene.length > 1:
        if options.start is None or options.end is not None:
            stem = os.path.splitext(target.path)[0]
            raise OutputError(f"{target.path!r} is one image but the render has {scene.length} frames: use a "
                              f"pattern such as {stem}_%05d.png, or choose one frame with start (--start) and no end")
        return scene, [0], 1
    return scene, None, scene.length


def _encode(scene: Scene, order: list[int] | None, target: Output, r: Renderer, options: RenderOptions,
            progress: Progress | None, track_seconds: float | None = None) -> str | None:
    """Draw ``scene``'s frames ``order`` and stream them into ``target``'s sink, with the sound
    track ``options.audio`` (``track_seconds`` long, where known) on the capture's clock; a
    warning when that track falls wholly outside the video."""
    total = scene.length if order is None else len(order)
    # yuv420p made on the GPU is the cheapest to pipe: a still camera converts only the figure's
    # rectangle, and even a whole frame (a moving grid) costs llvmpipe less than ffmpeg's own
    # conversion of the RGBA readback (at 640x480 0.6 against 1.1 ms of CPU), in a third of the bytes
    fmt = "yuv420p" if target.kind == "mp4" and r.yuv_ok else "rgba"
    sound = None if options.audio is None else audio.Track.placed(
        options.audio, scene.timelines[0].capture_time(0)[1],
        options.audio_offset.seconds(scene.clips[0].frame_time), float(total / frame_rate(scene.fps)))
    warning = None if sound is None or track_seconds is None else sound.outside(track_seconds)
    with signals.deferred(), open_sink(target, options.width, options.height, scene.fps, crf=options.crf,
                                       preset=options.preset, input_format=fmt, audio=sound) as sink:
        for n, frame in enumerate(scene.frames(order), 1):
            signals.check()  # Ctrl-C lands here, inside the sink's with: it cleans up
            r.draw(frame)
            sink.write(r.yuv420p() if fmt == "yuv420p" else r.rgba())
            if progress is not None:
                progress(n, total)
    return warning
