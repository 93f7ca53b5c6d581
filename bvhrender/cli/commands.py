"""The commands: each parses its flags (``common``), calls the library and prints what happened.
Heavy modules are imported inside the commands, so ``--help`` and usage errors stay instant."""

from __future__ import annotations

import json
import os
import sys
import time

import click

from ..errors import OptionError
from ..options import ReadOptions, RenderOptions
from . import cli, params
from .common import OFFSET, PICTURE, QUIET, READ, SOUND, VIDEO, explicit_fields, requires, shared, usage


def _progress(quiet: bool, unit: str = "frames", label: str = ""):
    """A progress bar (shown on a terminal unless ``quiet``) and ``render``'s callback driving it."""
    from ..progress import Bar

    bar = Bar(0, unit, label, enabled=not quiet)

    def update(done: int, total: int) -> None:
        bar.total = total
        bar.advance(done - bar.done, done - bar.frames)

    return bar, update


@cli.command("render")
@click.argument("clips", nargs=-1, required=True, type=params.ClipPath())
@click.option("-o", "--output", required=True, type=click.Path(),
              help="Output: .mp4, .gif, a PNG pattern such as frames/%05d.png, or one still.png.")
@shared(PICTURE, VIDEO, SOUND, READ)
def render_command(clips: tuple[str, ...], output: str, options: RenderOptions, read: ReadOptions, quiet: bool,
                   device: int | None) -> None:
    """Render CLIPS (.bvh files, or .npy/.npz joint arrays) to OUTPUT; the default command, so
    ``bvhrender clip.bvh -o clip.mp4`` needs no ``render``. A file of several samples (MDM's
    results.npy) writes one output per sample, OUTPUT_00.mp4, OUTPUT_01.mp4, ... (or one grid
    with --layout grid)."""
    from ..pipeline import render

    requires("audio_offset", options.audio, "--audio", "places a sound track")
    requires("targets_path", options.targets, "--targets", "joins the targets")
    started = time.perf_counter()
    bar, update = _progress(quiet, label=os.path.basename(output))
    try:
        stats = render(list(clips), output, options, read=read, device=device, progress=update)
    finally:
        bar.close()
    if not quiet:
        frames = f"{stats.frames} frame{'s' if stats.frames != 1 else ''}"
        names = stats.outputs
        wrote = names[0] if len(names) == 1 else (f"{len(names)} outputs, {', '.join(names)}" if len(names) <= 4
                                                  else f"{len(names)} outputs, {names[0]} to {names[-1]}")
        notes = "".join(f"; {note}" for note in stats.notes)
        click.echo(f"wrote {wrote}: {frames} in {time.perf_counter() - started:.2f} s{notes}", err=True)
    for warning in dict.fromkeys(w.warning for w in stats.each if w.warning):  # said even with -q
        click.echo(f"warning: {warning}", err=True)


@cli.command("info")
@click.argument("clip", type=click.Path(dir_okay=False))
@shared(READ, device=False, quiet=False)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object for machines.")
@click.option("--contacts", "with_contacts", is_flag=True,
              help="Also each foot's contact intervals and the foot-skating measures.")
@click.option("--size", type=params.SIZE, default=f"{RenderOptions.width}x{RenderOptions.height}", show_default=True,
              help="The frame size the render's camera is judged at (--camera auto depends on it).")
def info_command(clip: str, read: ReadOptions, as_json: bool, with_contacts: bool, size: tuple[int, int]) -> None:
    """Describe CLIP (.bvh, .npy or .npz): joints, channels or skeleton, frames, frame rate,
    bounds, up axis, units and the camera a render takes; every sample of a file of several, each named.
    ``--contacts``: the feet too."""
    from ..info import camera_choice, contacts, describe, format_contacts, format_text
    from ..readers import load

    try:
        options = RenderOptions(width=size[0], height=size[1])
    except OptionError as e:
        raise usage(e) from None
    found = load(clip, read)
    summaries = []
    for c in found if isinstance(found, list) else [found]:
        summaries.append(describe(c) | camera_choice(c, options) | ({"contacts": contacts(c)} if with_contacts else {}))
    if as_json:
        click.echo(json.dumps(summaries if isinstance(found, list) else summaries[0], indent=2))
    else:
        extra = (lambda s: "\n" + format_contacts(s["contacts"], s["fps"])) if with_contacts else (lambda s: "")
        click.echo("\n\n".join(format_text(s) + extra(s) for s in summaries))


@cli.command("batch")
@click.argument("in_dir", type=click.Path(file_okay=False, exists=True))
@click.option("-o", "--output", "out_dir", required=True, type=click.Path(file_okay=False),
              help="Folder for the renders; IN_DIR's sub-folders are mirrored in it.")
@click.option("--format", "fmt", type=click.Choice(["mp4", "gif", "png"]), default="mp4", show_default=True,
              help="png: a folder of frames per file, NAME/%05d.png.")
@click.option("--glob", "pattern", default="**/*.bvh", show_default=True, help="Which files, relative to IN_DIR.")
@click.option("-j", "--jobs", type=click.IntRange(min=1), default=None,
              help="Worker processes, each with its own GL context [default: the CPUs this process may use].")
@click.option("--shard", type=params.SHARD, default=None,
              help="Render only shard K of N (K from 0 to N-1), chosen by a hash of each relative path.")
@click.option("--skip-existing", is_flag=True,
              help="Skip files whose output exists and is newer than the file (and its sound track).")
@click.option("--report", type=click.Path(dir_okay=False), default=None, help="Write one JSON record per file here.")
@click.option("--gallery", is_flag=True,
              help="Also a poster per clip, the run's report in OUT_DIR/.bvhrender/ and the page OUT_DIR/index.html.")
@click.option("--targets-dir", type=click.Path(file_okay=False, exists=True), default=None,
              help="Targets per capture by relative path: IN_DIR/a/b.bvh takes DIR/a/b.npy where there is one.")
@click.option("--audio-dir", type=click.Path(file_okay=False), default=None,
              help="Sound tracks: AUDIO_DIR/<the capture's relative path>.{wav,mp3,m4a,flac} (MP4 only); "
                   "a capture without one renders silent, with a warning.")
@shared(PICTURE, VIDEO, [OFFSET], READ, device_all=True)
def batch_command(in_dir: str, out_dir: str, fmt: str, pattern: str, jobs: int | None, shard: tuple[int, int] | None,
                  skip_existing: bool, report: str | None, gallery: bool, targets_dir: str | None,
                  audio_dir: str | None, options: RenderOptions, read: ReadOptions, quiet: bool,
                  device: int | str | None) -> None:
    """Render every BVH file under IN_DIR into OUT_DIR, in parallel; exit 1 if any failed.

    A file of several samples (MDM's results.npy, with --glob '**/*.npy') renders an output per
    sample, NAME_00.mp4, NAME_01.mp4, ..., each with its own record and gallery card."""
    from .. import batch
    from ..progress import Bar

    requires("audio_offset", audio_dir, "--audio-dir", "places a sound track")
    requires("targets_path", options.targets or targets_dir, "--targets or --targets-dir", "joins the targets")
    bar = Bar(0, "files", enabled=not quiet)

    def planned(total: int) -> None:
        bar.total = total
        if not total and not quiet:
            in_shard = f" in shard {shard[0]}/{shard[1]}" if shard else ""  # the files may match, in other shards
            bar.say(f"no files to render: none match {pattern} under {in_dir}{in_shard}" if not skip_existing
                    else "nothing to render: every output is up to date")

    last: str | None = None  # the file of the last record: a file of samples has one per sample, in a row

    def recorded(record) -> None:
        nonlocal last
        if record.input == last:
            return  # another sample of the same file: the same messages, the file already counted
        last = record.input
        if record.error:
            bar.say(record.error)
        if record.warning:
            bar.say(f"warning: {record.input}: {record.warning}")
        bar.advance(1)

    try:
        summary = batch.run(in_dir, out_dir, options, read, fmt=fmt, pattern=pattern, jobs=jobs, shard=shard,
                            skip_existing=skip_existing, report=report, device=device, gallery=gallery,
                            targets_dir=targets_dir, audio_dir=audio_dir, on_plan=planned,
                            on_frames=lambda n: bar.advance(frames=n), on_record=recorded)
    finally:
        bar.close()
    if not quiet:
        click.echo(summary.line(), err=True)
        if gallery:
            click.echo(f"wrote {os.path.join(out_dir, batch.PAGE)}", err=True)
    if summary.failed:
        sys.exit(1)


@cli.command("gallery")
@click.argument("folder", type=click.Path(file_okay=False, exists=True))
@click.option("-o", "--output", default=None, type=click.Path(dir_okay=False),
              help="The page, an .html file [default: FOLDER/index.html].")
@click.option(*QUIET[0], **QUIET[1])
def gallery_command(folder: str, output: str | None, quiet: bool) -> None:
    """Write one self-contained HTML page of the clips rendered into FOLDER by ``batch --gallery``
    (every report kept under it, merged: shards, reruns), without rendering again."""
    from ..gallery import check_output, write_page

    page = check_output(folder, output)
    count = write_page(folder, page)
    if not quiet:
        click.echo(f"wrote {page}: {count} clip{'s' if count != 1 else ''}", err=True)


@cli.command("check")
@click.argument("clips", type=click.Path(exists=True))
@click.option("--golden", required=True, type=click.Path(file_okay=False),
              help="Golden folder: for one clip its PNGs and options.json; for a folder of clips, a tree mirroring it.")
@click.option("--frames", type=params.FRAME_LIST, default=None,
              help="Output frame numbers, e.g. 0,50,100 [default: the golden set's, else 4 evenly spaced].")
@click.option("--update", is_flag=True, help="Write or refresh the golden PNGs and options.json instead of comparing.")
@click.option("--out", "failures", default="check-failures", show_default=True, type=click.Path(file_okay=False),
              help="Where a mismatch's rendered frame, difference image and golden|rendered|difference strip go.")
@click.option("--junit", type=click.Path(dir_okay=False), default=None, help="Write a JUnit XML report here.")
@click.option("--glob", "pattern", default="**/*.bvh", show_default=True, help="Which files, when CLIPS is a folder.")
@click.option("--tolerance", type=click.FloatRange(0, 1), default=None,
              help="Fraction of pixels that may differ [default: the golden set's, else imagediff.MAX_BAD].")
@shared(PICTURE, READ)
def check_command(clips: str, golden: str, frames: tuple[int, ...] | None, update: bool, failures: str,
                  junit: str | None, pattern: str, tolerance: float | None, options: RenderOptions,
                  read: ReadOptions, quiet: bool, device: int | None) -> None:
    """Render key frames of CLIPS (a .bvh file or a folder of them) and compare them with golden
    images; exit 1 on any mismatch. Stored options.json settings apply unless given here."""
    from .. import check
    from ..golden import Settings

    given = Settings(options, read, frames, tolerance)
    explicit = explicit_fields(click.get_current_context())
    results = check.run(clips, golden, given, explicit, failures=failures, update=update, pattern=pattern,
                        device=device, report=junit)
    for result in results:
        if result.error:
            click.echo(f"ERROR {result.name}: {result.error}")
        for frame in result.frames:
            click.echo(check.format_line(result, frame))
    if junit:
        check.write_junit(junit, results)
    failed = sum(not r.passed for r in results)
    if not quiet:
        click.echo(f"{len(results) - failed} of {len(results)} clips {'written' if update else 'passed'}", err=True)
    if failed:
        sys.exit(1)


def _frames_or_every(frames: int | tuple[int, ...], every) -> tuple[int | None, list[int] | None]:
    """``--frames`` as (a count, None) or (None, the frames listed); a usage error when
    ``--every`` is given with it."""
    ctx = click.get_current_context()
    if every is not None and ctx.get_parameter_source("frames") is not click.core.ParameterSource.DEFAULT:
        raise click.UsageError("--frames and --every are mutually exclusive: give one or the other", ctx)
    return (frames, None) if isinstance(frames, int) else (None, list(frames))


@cli.command("sheet")
@click.argument("clip", type=click.Path(dir_okay=False, exists=True))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False), help="The sheet, a .png file.")
@click.option("--frames", type=params.FRAME_CHOICE, default="4", show_default=True,
              help="How many key frames, spread evenly; or a list of output frame numbers, e.g. 0,40,80.")
@click.option("--every", type=params.TIME, default=None,
              help="One key frame every interval instead: 0.5s (seconds) or 30 (frames).")
@click.option("--columns", type=click.IntRange(min=1), default=None,
              help="Panels per row [default: all in one row, up to 8; more wrap into even rows].")
@click.option("--styles", type=params.STYLE_LIST, default=None,
              help="Several styles, one block of rows each, e.g. points,sticks [default: --style].")
@shared(PICTURE, READ)
def sheet_command(clip: str, output: str, frames: int | tuple[int, ...], every, columns: int | None,
                  styles: tuple[str, ...] | None, options: RenderOptions, read: ReadOptions, quiet: bool,
                  device: int | None) -> None:
    """Put key frames of CLIP side by side (or in a grid) in one labelled PNG."""
    from .. import sheet

    requires("targets_path", options.targets, "--targets", "joins the targets")
    count, picks = _frames_or_every(frames, every)
    width, height = sheet.write_sheet(clip, output, options, read, count=count, frames=picks,
                                      every=every, columns=columns, styles=list(styles) if styles else None,
                                      device=device)
    if not quiet:
        click.echo(f"wrote {output}: {width}x{height}", err=True)


@cli.command("onion")
@click.argument("clip", type=click.Path(dir_okay=False, exists=True))
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False), help="The still, a .png file.")
@click.option("--frames", type=params.FRAME_CHOICE, default="6", show_default=True,
              help="How many poses, spread evenly; or a list of output frame numbers, e.g. 0,40,80.")
@click.option("--every", type=params.TIME, default=None,
              help="One pose every interval instead: 0.5s (seconds) or 30 (frames).")
@click.option("--fade", type=click.Choice(["linear", "none"]), default="linear", show_default=True,
              help="Older poses fade into the background, or not.")
@shared(PICTURE, READ)
def onion_command(clip: str, output: str, frames: int | tuple[int, ...], every, fade: str, options: RenderOptions,
                  read: ReadOptions, quiet: bool, device: int | None) -> None:
    """Several poses of CLIP in one scene and one PNG, older ones fading: the teaser still
    (add --trail root for the path walked)."""
    from ..onionskin import onion

    requires("targets_path", options.targets, "--targets", "joins the targets")
    count, picks = _frames_or_every(frames, every)
    image = onion(clip, output, options, read=read, count=None if every is not None else count, frames=picks,
                  every=every, fade=fade, device=device)
    if not quiet:
        click.echo(f"wrote {output}: {image.shape[1]}x{image.shape[0]}", err=True)
