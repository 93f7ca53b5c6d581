"""The flags commands share, declared once: what a picture looks like, how video is encoded,
how files are read, and the common ``-q`` and ``--device``. A command decorated with
``@shared(...)`` gets them parsed into one ``RenderOptions`` and one ``ReadOptions``.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from typing import Any

import click

from ..errors import OptionError
from ..options import CAMERAS, LAYOUTS, PRESETS, READINGS, STYLES, UPS, VIEWS, ReadOptions, RenderOptions
from . import params

_DEFAULTS = RenderOptions()
Spec = tuple[tuple[str, ...], dict[str, Any]]

PICTURE: list[Spec] = [
    (("--style",), dict(type=click.Choice(STYLES), default=_DEFAULTS.style, show_default=True,
                        help="bones: shaded capsules and joints; points: a sphere per joint; "
                             "sticks: a line per bone; body: a smooth skinned figure.")),
    (("--size",), dict(type=params.SIZE, default=f"{_DEFAULTS.width}x{_DEFAULTS.height}", show_default=True,
                       help="Frame size WIDTHxHEIGHT in pixels.")),
    (("--fps",), dict(type=float, default=None,
                      help="Output frame rate [default: the clip's]; another rate resamples by time.")),
    (("--start",), dict(type=params.TIME, default=None, help="First frame: a frame number (120) or seconds (2.5s).")),
    (("--end",), dict(type=params.TIME, default=None,
                      help="Stop before this frame number or time (seconds with 's').")),
    (("--camera",), dict(type=click.Choice(CAMERAS), default=_DEFAULTS.camera, show_default=True,
                         help="auto: fit, unless the figure would be under a third of the frame tall, then "
                              "follow; fit: frame the whole clip; follow: track the root; "
                              "fixed: --azimuth/--elevation/--distance.")),
    (("--azimuth",), dict(type=float, default=None, help="Camera angle about the up axis, degrees.")),
    (("--elevation",), dict(type=float, default=None, help="Camera angle above the ground, degrees.")),
    (("--distance",), dict(type=float, default=None,
                           help="Camera distance from the target, file units [default: fit].")),
    (("--view",), dict(type=click.Choice(VIEWS), default=None,
                       help="Where to look from [default: three-quarter]; side is from the left.")),
    (("--views",), dict(type=params.VIEW_LIST, default=None,
                        help="Several views, a tile each, e.g. front,side,top (a row per clip).")),
    (("--floor",), dict(type=params.FLOOR, default=_DEFAULTS.floor, show_default=True,
                        help="auto: the level the feet stand on; lowest: under the clip's lowest point; "
                             "or a height along the up axis, in the first clip's units.")),
    (("--grid/--no-grid",), dict(default=_DEFAULTS.grid, show_default=True,
                                 help="Grid lines on the floor (without them the floor under a moving camera "
                                      "is drawn once, as under a still one).")),
    (("--rescale/--no-rescale",), dict(default=_DEFAULTS.rescale, show_default=True,
                                       help="Several clips in different units: bring them to the first clip's "
                                            "(by the unit their heights suggest, else by height).")),
    (("--up",), dict(type=click.Choice(UPS), default=_DEFAULTS.up, show_default=True,
                     help="The up axis of the capture; -y or -z: its head points down that axis "
                          "(camera coordinates), and it is drawn upright.")),
    (("--bg", "background"), dict(type=params.COLOR, default=_DEFAULTS.background, show_default=True,
                                  help="Background colour (#rrggbb, #rgb or a name).")),
    (("--color",), dict(type=params.COLOR, default=_DEFAULTS.color, show_default=True,
                        help="Skeleton colour (#rrggbb, #rgb or a name).")),
    (("--texture",), dict(type=click.Path(dir_okay=False), default=None,
                          help="An image (PNG, JPEG) wrapped around each limb of --style body.")),
    (("--title",), dict(default=None, help="A caption across the top of the frames, word-wrapped.")),
    (("--label/--no-label",), dict(default=_DEFAULTS.label, show_default=True,
                                   help="Draw the clip name and frame/time on the frames.")),
    (("--msaa",), dict(type=click.Choice(["0", "2", "4", "8"]), default=str(_DEFAULTS.msaa), show_default=True,
                       help="Multisampling on top of the built-in anti-aliasing (slow on CPUs).")),
]
OVERLAYS: list[Spec] = [
    (("--contacts",), dict(is_flag=True, default=False,
                           help="Planted feet coloured and marked on the floor, sliding ones as skating "
                                "(batch --report: the foot-skating measures too).")),
    (("--trail",), dict(multiple=True, metavar="root|feet|hands|JOINT[,JOINT...]",
                        help="A fading path of past positions: the root's on the floor, others in 3-D; repeatable.")),
    (("--trail-length",), dict(type=params.SPAN, default="1s", show_default=True,
                               help="How far back trails reach: frames (30), seconds (1s) or all.")),
    (("--highlight",), dict(multiple=True, metavar="JOINT[,JOINT...]",
                            help="Joints (names or indices) and their bones in the highlight colour; repeatable.")),
    (("--highlight-frames",), dict(type=params.RANGES, default=None, metavar="START:END[,...]",
                                   help="The whole figure in the highlight colour on these half-open ranges of the "
                                        "capture: frames (0:20,150:196) or times (0s:1.5s).")),
    (("--highlight-color",), dict(type=params.COLOR, default=_DEFAULTS.highlight_color, show_default=True,
                                  help="The highlight colour (#rrggbb, #rgb or a name).")),
    (("--targets",), dict(type=click.Path(dir_okay=False), default=None, metavar="FILE.npy",
                          help="Target points drawn as markers: (K, 3), or per frame (F, K, 3) with NaN rows for "
                               "none, in the clip's file units.")),
    (("--targets-path",), dict(is_flag=True, default=False, help="Join the targets with a line.")),
]
PICTURE += OVERLAYS
VIDEO: list[Spec] = [
    (("--crf",), dict(type=click.IntRange(0, 51), default=_DEFAULTS.crf, show_default=True,
                      help="H.264 quality: lower is better and larger.")),
    (("--preset",), dict(type=click.Choice(PRESETS), default=_DEFAULTS.preset, show_default=True,
                         help="x264 speed against file size.")),
    (("--layout",), dict(type=click.Choice(LAYOUTS), default=_DEFAULTS.layout, show_default=True,
                         help="Several clips: side by side, overlaid in one scene, or in a grid (a file of "
                              "samples: a row per repetition, a column per sample).")),
    (("--columns",), dict(type=click.IntRange(1, 1024), default=None,
                          help="Grid columns [default: a file of samples' own, else about square].")),
]
OFFSET: Spec = (("--audio-offset",), dict(type=params.OFFSET, default=str(_DEFAULTS.audio_offset), show_default=True,
                                           help="Where the sound starts on the capture's clock, seconds (0.5s) or "
                                                "frames; positive delays it, negative starts it early."))
SOUND: list[Spec] = [
    (("--audio",), dict(type=click.Path(dir_okay=False), default=None,
                        help="A sound file (wav, mp3, m4a, flac) muxed into the MP4 as AAC, on the capture's clock, "
                             "cut or padded to the video's length.")),
    OFFSET,
]
READ: list[Spec] = [
    (("--positions",), dict(type=click.Choice(READINGS), default="auto", show_default=True,
                            help="How position channels of joints with a non-zero OFFSET are read: added to the "
                                 "OFFSET, replacing it, or decided per joint from the data.")),
    (("--skeleton",), dict(default=None, metavar="NAME|rig.json",
                           help="Joint arrays: t2m (humanml3d, 22 joints), kit (21), smpl (24), h36m (17), or a "
                                "rig.json with names and parents [default: the preset with that many joints].")),
    (("--key",), dict(default=None, metavar="NAME", help="Joint arrays: the array of an .npz to read "
                                                         "[default: its one array shaped like motion].")),
    (("--mean",), dict(type=click.Path(dir_okay=False), default=None,
                       help="Feature vectors: the dataset's Mean.npy, to de-normalise a model's output.")),
    (("--std",), dict(type=click.Path(dir_okay=False), default=None, help="Feature vectors: the dataset's Std.npy.")),
    (("--input-fps",), dict(type=float, default=None,
                            help="Joint arrays: their frame rate [default: the preset dataset's, else 30].")),
    (("--sample",), dict(type=click.IntRange(min=0), default=None,
                         help="A file of several samples (MDM's results.npy): render only sample N.")),
]
QUIET: Spec = (("-q", "--quiet"), dict(is_flag=True, help="No progress bar and no summary line."))


def _device(allow_all: bool) -> Spec:
    more = "; 'all' spreads the workers over every device" if allow_all else ""
    return (("--device",), dict(type=params.DeviceType(allow_all), default=None,
                                help=f"EGL device to render on [default: $BVHRENDER_DEVICE, else EGL's]{more}."))


def _dest(decls: tuple[str, ...]) -> str:
    """The keyword click passes for an option: its explicit name, else its first flag's."""
    named = [d for d in decls if not d.startswith("-")]
    return named[0] if named else max(decls, key=len).lstrip("-").split("/")[0].replace("-", "_")


def usage(error: OptionError) -> click.BadParameter:
    """A library ``OptionError`` as the usage error of the flag that set the field."""
    return click.BadParameter(error.reason, param_hint=f"'{params.flag(error.field)}'")


def shared(*groups: list[Spec], device: bool = True, device_all: bool = False, quiet: bool = True) -> Callable:
    """Add ``groups`` of options (``PICTURE``, ``VIDEO``, ``READ``), ``-q`` and ``--device`` to a
    command; it is called with ``options`` (when PICTURE is among them), ``read``, ``quiet`` and
    ``device`` instead of the separate flags."""
    specs = [spec for group in groups for spec in group]
    extra = ([_device(device_all)] if device else []) + ([QUIET] if quiet else [])

    def decorate(f: Callable) -> Callable:
        names = [_dest(decls) for decls, _ in specs]

        @functools.wraps(f)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            values = {name: kwargs.pop(name) for name in names}
            read_fields = {k: values.pop(k) for k in [f.name for f in dataclasses.fields(ReadOptions)] if k in values}
            try:
                kwargs["read"] = ReadOptions(**read_fields)
                if "size" in values:
                    values["width"], values["height"] = values.pop("size")
                    values["msaa"] = int(values["msaa"])
                    kwargs["options"] = RenderOptions(**values)
            except OptionError as e:
                raise usage(e) from None
            return f(*args, **kwargs)

        for decls, attrs in reversed(specs + extra):
            wrapper = click.option(*decls, **attrs)(wrapper)
        return wrapper

    return decorate


def requires(field: str, given: object, needed: str, does: str) -> None:
    """A usage error for the flag of ``field`` given on the command line with nothing to act on
    (``given`` None or False; ``needed``: the flag that gives it), which would be ignored."""
    if not given and field in explicit_fields(click.get_current_context()):
        raise click.BadParameter(f"{does}; give {needed} too", param_hint=f"'{params.flag(field)}'")


def explicit_fields(ctx: click.Context) -> set[str]:
    """The option fields given on the command line rather than by default (``--size`` is width
    and height)."""
    given = {name for name in ctx.params if ctx.get_parameter_source(name) is click.core.ParameterSource.COMMANDLINE}
    return given - {"size"} | ({"width", "height"} if "size" in given else set())
