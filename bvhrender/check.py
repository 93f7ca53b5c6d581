"""``bvhrender check``: golden-image tests of renders, for CI.

A clip's golden folder holds one ``frame_00050.png`` per checked frame (output frame numbers,
after ``--start``/``--fps``) and ``options.json``::

    {"frames": [0, 50, ...], "positions": "auto", "tolerance": null,
     "options": {every RenderOptions field}}

so a later check renders exactly the same way without repeating the options. Precedence: the
stored settings are the base, and what is given explicitly on the command line replaces them
(``--update`` stores the result, which is how a golden set's settings are changed). Frames: an
explicit ``--frames`` list, else the stored list, else four evenly spaced frames.

Each frame is compared with ``imagediff.compare``: the score is the fraction of pixels with no
pixel of nearly the same colour within one pixel in the other image; the frame passes when it
is at most the tolerance (default ``imagediff.MAX_BAD``). On a mismatch the failures folder gets
``frame_00050.rendered.png``, ``frame_00050.diff.png`` and ``frame_00050.strip.png``
(golden | rendered | difference side by side), so a reviewer sees what moved.

Many clips: the golden tree mirrors the clips' tree, ``GDIR/<relative path without .bvh>/``.
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import imageio.v3 as iio
import numpy as np

from .errors import BVHRenderError, OutputError, RenderError
from .options import RenderOptions

OPTIONS_FILE = "options.json"
DEFAULT_COUNT = 4


def frame_file(index: int) -> str:
    return f"frame_{index:05d}.png"


def evenly_spaced(length: int, count: int = DEFAULT_COUNT) -> list[int]:
    """``count`` frame numbers spread over ``length`` frames, first and last included."""
    if length <= 0:
        return []
    return sorted({int(round(x)) for x in np.linspace(0, length - 1, min(count, length))})


def parse_frames(text: str) -> list[int]:
    """``"0,50,100"`` to sorted, distinct, non-negative frame numbers."""
    try:
        frames = sorted({int(part) for part in text.split(",") if part.strip()})
    except ValueError:
        raise RenderError(f"--frames {text!r}: expected frame numbers separated by commas, e.g. 0,50,100") from None
    if not frames or frames[0] < 0:
        raise RenderError(f"--frames {text!r}: expected non-negative frame numbers, e.g. 0,50,100")
    return frames


def output_length(clip, options: RenderOptions) -> int:
    """How many frames a render of ``clip`` with ``options`` has (after --start/--end/--fps)."""
    clip = clip.select(options.start, options.end)
    return len(clip.resample(options.fps) if options.fps else clip)


# -- the golden folder's settings ----------------------------------------------------------------
@dataclass(frozen=True)
class Settings:
    """What a golden set was made and is judged with: render options, the position reading, the
    frames, and the tolerance (the fraction of pixels that may differ)."""

    options: RenderOptions
    positions: str = "auto"
    frames: tuple[int, ...] | None = None  # None: choose evenly spaced ones
    tolerance: float | None = None  # None: imagediff's MAX_BAD

    @classmethod
    def read(cls, folder: Path) -> "Settings | None":
        path = folder / OPTIONS_FILE
        try:
            doc = json.loads(path.read_text())
            return cls(RenderOptions(**doc["options"]), doc["positions"], tuple(doc["frames"]), doc.get("tolerance"))
        except FileNotFoundError:
            return None
        except (ValueError, KeyError, TypeError) as e:
            raise OutputError(f"{path}: not a golden options file ({e}); rewrite it with --update") from None

    def write(self, folder: Path) -> None:
        doc = {"frames": list(self.frames or ()), "positions": self.positions, "tolerance": self.tolerance,
               "options": dataclasses.asdict(self.options)}
        (folder / OPTIONS_FILE).write_text(json.dumps(doc, indent=2) + "\n")

    def merged(self, given: "Settings", explicit: set[str]) -> "Settings":
        """These stored settings with what was given explicitly taken from ``given``: the
        ``RenderOptions`` fields, ``positions`` and ``tolerance`` named in ``explicit``, and
        ``frames`` when not None."""
        fields = {f.name for f in dataclasses.fields(RenderOptions)} & explicit
        return Settings(
            self.options.replace(**{name: getattr(given.options, name) for name in fields}),
            given.positions if "positions" in explicit else self.positions,
            given.frames if given.frames is not None else self.frames,
            given.tolerance if "tolerance" in explicit else self.tolerance,
        )


# -- results -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FrameResult:
    frame: int
    passed: bool
    score: float | None = None  # imagediff's fraction of differing pixels; None: not compared
    limit: float | None = None  # the tolerance it was held to
    note: str = ""  # why it failed, or what --update did


@dataclass
class ClipResult:
    name: str  # the clip's path relative to the checked folder, without .bvh
    source: str
    frames: list[FrameResult] = field(default_factory=list)
    error: str | None = None  # the clip could not be checked at all (bad BVH, frames out of range)
    seconds: float = 0.0

    @property
    def passed(self) -> bool:
        return self.error is None and all(f.passed for f in self.frames)


def format_line(clip: ClipResult, frame: FrameResult) -> str:
    """One line per frame: verdict, clip, frame, the difference measure, and why."""
    verdict = "ok" if frame.passed else "FAIL"
    score = "" if frame.score is None else f": {frame.score:.3%} of pixels differ (limit {frame.limit:.3%})"
    note = f"  {frame.note}" if frame.note else ""
    return f"{verdict:4}  {clip.name} frame {frame.frame}{score}{note}"


# -- checking ------------------------------------------------------------------------------------
def write_png(path: Path, image: np.ndarray) -> None:
    """One PNG, atomically (the encoder's single-image sink: a temporary name, then a rename)."""
    from .encode import open_sink

    path.parent.mkdir(parents=True, exist_ok=True)
    with open_sink(path, image.shape[1], image.shape[0], 1.0) as sink:
        sink.write(np.ascontiguousarray(image[..., :3]))


def strip(*images: np.ndarray, gap: int = 4) -> np.ndarray:
    """Images side by side on white, top-aligned, ``gap`` pixels apart."""
    height = max(im.shape[0] for im in images)
    width = sum(im.shape[1] for im in images) + gap * (len(images) - 1)
    out = np.full((height, width, 3), 255, np.uint8)
    x = 0
    for im in images:
        out[: im.shape[0], x : x + im.shape[1]] = im[..., :3]
        x += im.shape[1] + gap
    return out


def check_clip(
    source: str | os.PathLike,
    golden: str | os.PathLike,
    given: Settings,
    explicit: set[str],
    *,
    failures: str | os.PathLike,
    update: bool = False,
    name: str | None = None,
    renderer=None,
) -> ClipResult:
    """Render the golden frames of one clip and compare (or, with ``update``, store) them;
    ``renderer``: a ``gl.Renderer`` to reuse."""
    from .clip import load
    from .render import frames as render_frames

    golden, failures = Path(golden), Path(failures)
    result = ClipResult(name or Path(source).stem, str(source))
    started = time.perf_counter()
    for old in failures.glob("frame_*.*.png"):  # an earlier run's evidence would mislead
        old.unlink()
    try:
        stored = Settings.read(golden)
        settings = stored.merged(given, explicit) if stored else given
        clip = load(source, settings.positions)
        length = output_length(clip, settings.options)
        frames = list(settings.frames) if settings.frames is not None else evenly_spaced(length)
        if not frames or frames[-1] >= length:
            raise RenderError(f"{source}: cannot check frame(s) {frames or [0]} of a {length}-frame render")
        images = render_frames(clip, settings.options, indices=frames, renderer=renderer)
        for index, image in zip(frames, images):
            path = golden / frame_file(index)
            if update:
                write_png(path, image)
                result.frames.append(FrameResult(index, True, note="written"))
            elif not path.is_file():
                result.frames.append(FrameResult(index, False, note=f"no golden image {path}; run with --update"))
            else:
                result.frames.append(_check_frame(path, image, index, failures, settings.tolerance))
        if update:
            for stale in set(golden.glob("frame_*.png")) - {golden / frame_file(i) for i in frames}:
                stale.unlink()
            dataclasses.replace(settings, frames=tuple(frames)).write(golden)
    except BVHRenderError as e:
        result.error = str(e)
    result.seconds = time.perf_counter() - started
    return result


def _check_frame(path: Path, image: np.ndarray, index: int, failures: Path,
                 tolerance: float | None) -> FrameResult:
    """One frame against the golden image at ``path``: a golden image that cannot be read, or
    one of another size, fails this frame alone (the rest of the run goes on)."""
    try:
        expected = np.asarray(iio.imread(path))
    except Exception as e:  # noqa: BLE001 - PIL/imageio raise OSError, ValueError, SyntaxError...
        return FrameResult(index, False, note=f"golden image {path} unreadable: {e}")
    if expected.ndim == 2:
        expected = np.stack([expected] * 3, axis=-1)
    if expected.ndim != 3:
        return FrameResult(index, False, note=f"golden image {path} unreadable: shape {expected.shape}")
    if expected.shape[:2] != image.shape[:2]:
        (gh, gw), (rh, rw) = expected.shape[:2], image.shape[:2]
        return FrameResult(index, False,
                           note=f"sizes differ: golden image {path} is {gw}x{gh}, the render {rw}x{rh}")
    return _compare(expected[..., :3], image, index, failures, tolerance)


def _compare(expected: np.ndarray, image: np.ndarray, index: int, failures: Path,
             tolerance: float | None) -> FrameResult:
    """One frame against its golden image; on a mismatch, the images a reviewer needs."""
    from . import imagediff

    limit = imagediff.MAX_BAD if tolerance is None else tolerance
    comparison = imagediff.compare(expected, image, max_bad=limit)
    if comparison.passed:
        return FrameResult(index, True, comparison.score, limit)
    stem = failures / frame_file(index)[:-4]
    write_png(stem.with_name(stem.name + ".rendered.png"), image)
    write_png(stem.with_name(stem.name + ".diff.png"), comparison.diff_image)
    strip_path = stem.with_name(stem.name + ".strip.png")
    write_png(strip_path, strip(expected, image, comparison.diff_image))
    return FrameResult(index, False, comparison.score, limit, note=f"see {strip_path}")


def check_tree(
    folder: str | os.PathLike,
    golden: str | os.PathLike,
    given: Settings,
    explicit: set[str],
    *,
    failures: str | os.PathLike,
    update: bool = False,
    pattern: str = "**/*.bvh",
) -> list[ClipResult]:
    """``check_clip`` for every clip under ``folder``; golden and failure folders mirror it."""
    from .batch import discover
    from .gl import Renderer

    clips = discover(folder, pattern)
    if not clips:
        raise BVHRenderError(f"no files match {pattern} under {folder}")
    with Renderer(given.options.width, given.options.height, msaa=given.options.msaa) as renderer:  # one for all
        return [
            check_clip(Path(folder) / rel, Path(golden) / rel.with_suffix(""), given, explicit,
                       failures=Path(failures) / rel.with_suffix(""), update=update,
                       name=rel.with_suffix("").as_posix(), renderer=renderer)
            for rel in clips
        ]


def write_junit(path: str | os.PathLike, results: list[ClipResult]) -> None:
    """JUnit XML: one testcase per clip and frame (a ``failure``), or per clip that could not be
    checked (an ``error``)."""
    suite = ET.Element("testsuite", name="bvhrender check")
    cases = failures = errors = 0
    for clip in results:
        per_frame = clip.seconds / max(len(clip.frames), 1)
        if clip.error is not None:
            case = ET.SubElement(suite, "testcase", classname=clip.name, name="render", time=f"{clip.seconds:.3f}")
            ET.SubElement(case, "error", message=clip.error).text = clip.error
            cases, errors = cases + 1, errors + 1
        for frame in clip.frames:
            case = ET.SubElement(suite, "testcase", classname=clip.name, name=f"frame {frame.frame}",
                                 time=f"{per_frame:.3f}")
            if not frame.passed:
                message = format_line(clip, frame)
                ET.SubElement(case, "failure", message=message).text = message
                failures += 1
            cases += 1
    suite.set("tests", str(cases))
    suite.set("failures", str(failures))
    suite.set("errors", str(errors))
    suite.set("time", f"{sum(c.seconds for c in results):.3f}")
    root = ET.Element("testsuites")
    root.append(suite)
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)
