"""The ``bvhrender`` command: click commands, and errors turned into one line and an exit code.

Exit status: 0 success, 1 bad input or a failed render, 2 wrong usage (click's own), 130 on
Ctrl-C. No traceback unless ``--debug`` is given anywhere on the command line.
"""

from __future__ import annotations

import functools
import json
import signal
import sys
import time
from collections.abc import Callable
from typing import Any

import click

from .errors import BVHRenderError
from .options import CAMERAS, LAYOUTS, PRESETS, STYLES, UPS, VIEWS, RenderOptions, parse_size

_DEFAULTS = RenderOptions()


class _DefaultRenderGroup(click.Group):
    """A group whose first argument, when it names no command, starts ``render``:
    ``bvhrender clip.bvh -o clip.mp4`` is ``bvhrender render clip.bvh -o clip.mp4``."""

    def resolve_command(self, ctx: click.Context, args: list[str]):  # type: ignore[override]
        if args and args[0] in self.commands:
            return super().resolve_command(ctx, args)
        return "render", self.commands["render"], args

    def format_usage(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        formatter.write("Usage: bvhrender CLIP.bvh [CLIP.bvh ...] -o OUTPUT [OPTIONS]\n"
                        "       bvhrender COMMAND [ARGS]...\n")


def _positions_option(f: Callable) -> Callable:
    return click.option(
        "--positions",
        type=click.Choice(["auto", "add", "replace"]),
        default="auto",
        show_default=True,
        help="How position channels of joints with a non-zero OFFSET are read: added to the "
        "OFFSET, replacing it, or decided per joint from the data.",
    )(f)


def _size(ctx: click.Context, param: click.Parameter, value: str) -> tuple[int, int]:
    try:
        return parse_size(value)
    except BVHRenderError as e:
        raise click.BadParameter(str(e)) from None


_PICTURE_OPTIONS: list[tuple[tuple[str, ...], dict[str, Any]]] = [
    (("--style",), dict(type=click.Choice(STYLES), default=_DEFAULTS.style, show_default=True,
                        help="bones: shaded capsules and joints; points: a sphere per joint; sticks: a line per bone.")),
    (("--size",), dict(default=f"{_DEFAULTS.width}x{_DEFAULTS.height}", show_default=True,
                       callback=_size, help="Frame size WIDTHxHEIGHT in pixels.")),
    (("--fps",), dict(type=float, default=None, help="Output frame rate [default: the clip's]; another rate resamples by time.")),
    (("--start",), dict(default=None, help="First frame: a frame number (120) or seconds (2.5s).")),
    (("--end",), dict(default=None, help="Stop before this frame number or time (seconds with 's').")),
    (("--camera",), dict(type=click.Choice(CAMERAS), default=_DEFAULTS.camera, show_default=True,
                         help="fit: frame the whole clip; follow: track the root; fixed: --azimuth/--elevation/--distance.")),
    (("--azimuth",), dict(type=float, default=None, help="Camera angle about the up axis, degrees.")),
    (("--elevation",), dict(type=float, default=None, help="Camera angle above the ground, degrees.")),
    (("--distance",), dict(type=float, default=None, help="Camera distance from the target, file units [default: fit].")),
    (("--view",), dict(type=click.Choice(VIEWS), default=None, help="Look from the front, the side or the top.")),
    (("--up",), dict(type=click.Choice(UPS), default=_DEFAULTS.up, show_default=True, help="The up axis of the capture.")),
    (("--bg", "background"), dict(default=_DEFAULTS.background, show_default=True, help="Background colour (#rrggbb or a name).")),
    (("--color",), dict(default=_DEFAULTS.color, show_default=True, help="Skeleton colour (#rrggbb or a name).")),
    (("--label/--no-label",), dict(default=_DEFAULTS.label, show_default=True, help="Draw the clip name and frame/time on the frames.")),
    (("--msaa",), dict(type=click.Choice(["0", "2", "4", "8"]), default=str(_DEFAULTS.msaa), show_default=True,
                       help="Multisampling on top of the built-in anti-aliasing (slow on CPUs).")),
]

_VIDEO_OPTIONS: list[tuple[tuple[str, ...], dict[str, Any]]] = [
    (("--crf",), dict(type=click.IntRange(0, 51), default=_DEFAULTS.crf, show_default=True, help="H.264 quality: lower is better and larger.")),
    (("--preset",), dict(type=click.Choice(PRESETS), default=_DEFAULTS.preset, show_default=True,
                         help="x264 speed against file size.")),
    (("--layout",), dict(type=click.Choice(LAYOUTS), default=_DEFAULTS.layout, show_default=True,
                         help="Several clips: side by side, or overlaid in one scene.")),
]


def _dest(decls: tuple[str, ...]) -> str:
    """The keyword click passes for an option: its explicit name, else its first flag's."""
    named = [d for d in decls if not d.startswith("-")]
    return named[0] if named else decls[0].lstrip("-").split("/")[0].replace("-", "_")


def _with_options(f: Callable, specs: list[tuple[tuple[str, ...], dict[str, Any]]]) -> Callable:
    """Add the options in ``specs`` to a command and hand it one ``options: RenderOptions``."""
    names = [_dest(decls) for decls, _ in specs]

    @functools.wraps(f)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        values = {name: kwargs.pop(name) for name in names}
        width, height = values.pop("size")
        values["msaa"] = int(values["msaa"])
        try:
            kwargs["options"] = RenderOptions(width=width, height=height, **values)
        except BVHRenderError as e:
            raise click.UsageError(str(e)) from None
        return f(*args, **kwargs)

    for decls, attrs in reversed(specs):
        wrapper = click.option(*decls, **attrs)(wrapper)
    return wrapper


def render_options(f: Callable) -> Callable:
    """Every render option, the encoder's included (render, batch)."""
    return _with_options(f, _PICTURE_OPTIONS + _VIDEO_OPTIONS)


def picture_options(f: Callable) -> Callable:
    """The options that decide what a frame looks like (check, sheet: they write PNGs)."""
    return _with_options(f, _PICTURE_OPTIONS)


@click.group(
    cls=_DefaultRenderGroup,
    context_settings=dict(help_option_names=["-h", "--help"], ignore_unknown_options=True, max_content_width=100),
)
@click.version_option(package_name="bvhrender")
def cli() -> None:
    """Render BVH motion capture to MP4, GIF or PNG frames, headless.

    \b
      bvhrender clip.bvh -o clip.mp4          render one capture
      bvhrender a.bvh b.bvh -o cmp.mp4        several, side by side (--layout overlay: one scene)
      bvhrender info clip.bvh                 what is in a file
      bvhrender batch IN_DIR -o OUT_DIR       a whole dataset, in parallel
      bvhrender check clip.bvh --golden DIR   golden-image test for CI
      bvhrender sheet clip.bvh -o sheet.png   key frames in one image

    Add --debug anywhere to see a traceback instead of a one-line error.
    """


@cli.command("render")
@click.argument("clips", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option("-o", "--output", required=True, type=click.Path(), help="Output: .mp4, .gif, or a PNG pattern such as frames/%05d.png.")
@render_options
@_positions_option
@click.option("-q", "--quiet", is_flag=True, help="No progress bar and no summary line.")
def render_command(clips: tuple[str, ...], output: str, options: RenderOptions, positions: str, quiet: bool) -> None:
    """Render CLIPS (one or more .bvh files) to OUTPUT; the default command, so
    ``bvhrender clip.bvh -o clip.mp4`` needs no ``render``."""
    from .clip import load
    from .encode import check_writable, output_kind
    from .render import render

    output_kind(output)
    check_writable(output)
    started = time.perf_counter()
    loaded = [load(path, positions) for path in clips]
    stats = render(loaded if len(loaded) > 1 else loaded[0], output, options, progress=False if quiet else None)
    if not quiet:
        click.echo(f"wrote {output}: {stats.frames} frames in {time.perf_counter() - started:.2f} s", err=True)


@cli.command("info")
@click.argument("clip", type=click.Path(dir_okay=False))
@_positions_option
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object for machines.")
def info_command(clip: str, positions: str, as_json: bool) -> None:
    """Describe CLIP: joints, channels, frames, frame rate, bounds, up axis and units."""
    from .clip import load
    from .info import describe, format_text

    summary = describe(load(clip, positions))
    click.echo(json.dumps(summary, indent=2) if as_json else format_text(summary))


# --- dataset commands (batch, check, sheet) ---


def _shard(ctx: click.Context, param: click.Parameter, value: str | None) -> tuple[int, int] | None:
    from .batch import parse_shard

    try:
        return parse_shard(value) if value is not None else None
    except BVHRenderError as e:
        raise click.BadParameter(str(e).removeprefix(f"--shard {value!r}: ")) from None


@cli.command("batch")
@click.argument("in_dir", type=click.Path(file_okay=False, exists=True))
@click.option("-o", "--output", "out_dir", required=True, type=click.Path(file_okay=False),
              help="Folder for the renders; IN_DIR's sub-folders are mirrored in it.")
@click.option("--format", "fmt", type=click.Choice(["mp4", "gif", "png"]), default="mp4", show_default=True,
              help="png: a folder of frames per file, NAME/%05d.png.")
@click.option("--glob", "pattern", default="**/*.bvh", show_default=True, help="Which files, relative to IN_DIR.")
@click.option("-j", "--jobs", type=click.IntRange(min=1), default=None,
              help="Worker processes, each with its own GL context [default: the CPUs this process may use].")
@click.option("--shard", default=None, metavar="K/N", callback=_shard,
              help="Render only shard K of N (K from 0 to N-1), chosen by a hash of each relative path.")
@click.option("--skip-existing", is_flag=True, help="Skip files whose output exists and is newer than the BVH.")
@click.option("--report", type=click.Path(dir_okay=False), default=None, help="Write one JSON record per file here.")
@render_options
@_positions_option
@click.option("-q", "--quiet", is_flag=True, help="No progress bar and no summary line.")
def batch_command(in_dir: str, out_dir: str, fmt: str, pattern: str, jobs: int | None,
                  shard: tuple[int, int] | None, skip_existing: bool, report: str | None, options: RenderOptions,
                  positions: str, quiet: bool) -> None:
    """Render every BVH file under IN_DIR into OUT_DIR, in parallel; exit 1 if any failed."""
    from . import batch
    from .encode import check_frame_size

    try:
        check_frame_size(fmt, options.width, options.height)  # wrong usage, before any work
    except BVHRenderError as e:
        raise click.BadParameter(str(e), param_hint="'--size'") from None
    summary = batch.run(in_dir, out_dir, options, fmt=fmt, pattern=pattern, jobs=jobs,
                        shard=shard, skip_existing=skip_existing,
                        report=report, positions=positions, quiet=quiet)
    if summary.failed:
        sys.exit(1)


def _explicit_options(ctx: click.Context) -> set[str]:
    """RenderOptions fields (and ``positions``) given on the command line, not defaulted."""
    given = {name for name in ctx.params if ctx.get_parameter_source(name) is click.core.ParameterSource.COMMANDLINE}
    return given - {"size"} | ({"width", "height"} if "size" in given else set())


@cli.command("check")
@click.argument("clips", type=click.Path(exists=True))
@click.option("--golden", required=True, type=click.Path(file_okay=False),
              help="Golden folder: for one clip its PNGs and options.json; for a folder of clips, a tree mirroring it.")
@click.option("--frames", default=None,
              help="Output frame numbers, e.g. 0,50,100 [default: the golden set's, else 4 evenly spaced].")
@click.option("--update", is_flag=True, help="Write or refresh the golden PNGs and options.json instead of comparing.")
@click.option("--out", "failures", default="check-failures", show_default=True, type=click.Path(file_okay=False),
              help="Where a mismatch's rendered frame, difference image and golden|rendered|difference strip go.")
@click.option("--junit", type=click.Path(dir_okay=False), default=None, help="Write a JUnit XML report here.")
@click.option("--glob", "pattern", default="**/*.bvh", show_default=True, help="Which files, when CLIPS is a folder.")
@click.option("--tolerance", type=click.FloatRange(0, 1), default=None,
              help="Fraction of pixels that may differ [default: the golden set's, else imagediff.MAX_BAD].")
@picture_options
@_positions_option
def check_command(clips: str, golden: str, frames: str | None, update: bool, failures: str, junit: str | None,
                  pattern: str, tolerance: float | None, options: RenderOptions, positions: str) -> None:
    """Render key frames of CLIPS (a .bvh file or a folder of them) and compare them with golden
    images; exit 1 on any mismatch. Stored options.json settings apply unless given here."""
    from pathlib import Path

    from . import check

    given = check.Settings(options, positions, tuple(check.parse_frames(frames)) if frames else None, tolerance)
    explicit = _explicit_options(click.get_current_context())
    if Path(clips).is_dir():
        results = check.check_tree(clips, golden, given, explicit, failures=failures, update=update, pattern=pattern)
    else:
        results = [check.check_clip(clips, golden, given, explicit, failures=Path(failures) / Path(clips).stem,
                                    update=update)]
    for result in results:
        if result.error:
            click.echo(f"ERROR {result.name}: {result.error}")
        for frame in result.frames:
            click.echo(check.format_line(result, frame))
    if junit:
        check.write_junit(junit, results)
    failed = sum(not r.passed for r in results)
    click.echo(f"{len(results) - failed} of {len(results)} clips {'written' if update else 'passed'}", err=True)
    if failed:
        sys.exit(1)


@cli.command("sheet")
@click.argument("clip", type=click.Path(dir_okay=False, exists=True))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False), help="The sheet, a .png file.")
@click.option("--frames", default="4", show_default=True,
              help="How many key frames, spread evenly; or a list of output frame numbers, e.g. 0,40,80.")
@click.option("--every", default=None, help="One key frame every interval instead: 0.5s (seconds) or 30 (frames).")
@click.option("--columns", type=click.IntRange(min=1), default=None, help="Panels per row [default: all in one row].")
@click.option("--styles", default=None,
              help="Several styles, one block of rows each, e.g. points,sticks [default: --style].")
@picture_options
@_positions_option
def sheet_command(clip: str, output: str, frames: str, every: str | None, columns: int | None, styles: str | None,
                  options: RenderOptions, positions: str) -> None:
    """Put key frames of CLIP side by side (or in a grid) in one labelled PNG."""
    from . import sheet

    ctx = click.get_current_context()
    if every is not None and ctx.get_parameter_source("frames") is not click.core.ParameterSource.DEFAULT:
        raise click.UsageError("--frames and --every are mutually exclusive: give one or the other", ctx)
    count, picks = sheet.parse_frame_choice(frames)
    width, height = sheet.write_sheet(clip, output, options, positions=positions, count=count, every=every,
                                      frames=picks, columns=columns,
                                      styles=[s.strip() for s in styles.split(",")] if styles else None)
    click.echo(f"wrote {output}: {width}x{height}", err=True)


def _raise_interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> None:
    """Entry point: run the command line, one line on stderr for any error."""
    args = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in args
    args = [a for a in args if a != "--debug"]
    # A job scheduler's SIGTERM unwinds like Ctrl-C, so sinks remove their temporary files.
    signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        cli.main(args=args, prog_name="bvhrender", standalone_mode=False)
    except click.exceptions.Exit as e:
        sys.exit(e.exit_code)
    except click.ClickException as e:
        e.show()
        sys.exit(e.exit_code)
    except click.exceptions.Abort:
        click.echo("interrupted", err=True)
        sys.exit(130)
    except KeyboardInterrupt:
        if debug:
            raise
        click.echo("interrupted", err=True)
        sys.exit(130)
    except BVHRenderError as e:
        if debug:
            raise
        click.echo(str(e), err=True)
        sys.exit(1)
    except OSError as e:  # a missing file, a full disk: say which and why
        if debug:
            raise
        where = f"{e.filename}: " if e.filename else ""
        click.echo(f"{where}{e.strerror or e}", err=True)
        sys.exit(1)
    except Exception as e:  # a bug, or an OS error we did not foresee: still one line
        if debug:
            raise
        click.echo(f"error: {type(e).__name__}: {e} (run with --debug for the traceback)", err=True)
        sys.exit(1)
