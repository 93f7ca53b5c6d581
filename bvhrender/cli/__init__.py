"""The ``bvhrender`` command: click commands, and every error turned into one line and an exit code.

Exit status: 0 success, 1 bad input or a failed render, 2 wrong usage (a bad flag or value,
including an option that does not fit the input, such as ``--start`` past its end), 130 when
interrupted. No traceback unless ``--debug`` is given anywhere on the command line.

    params     click types for bvhrender's values, and which flag sets which library field
    common     the flags commands share, parsed into RenderOptions and ReadOptions
    commands   render (the default), info, batch, check, sheet, gallery, onion
"""

from __future__ import annotations

import os
import sys
from typing import Any

import click

from ..errors import BVHRenderError, OptionError
from .params import flag


class _Root(click.Group):
    """The top-level group. A first argument that names no command but a file starts
    ``render`` (``bvhrender clip.bvh -o clip.mp4``); ``main`` turns every error into one line."""

    def resolve_command(self, ctx: click.Context, args: list[str]):  # type: ignore[override]
        first = args[0] if args else ""
        if first in self.commands or (first.isidentifier() and not os.path.exists(first)):
            return super().resolve_command(ctx, args)  # a command, or a mistyped one: click says so
        return "render", self.commands["render"], args

    def format_usage(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        formatter.write("Usage: bvhrender CLIP.bvh [CLIP.bvh ...] -o OUTPUT [OPTIONS]\n"
                        "       bvhrender COMMAND [ARGS]...\n")

    def main(self, args: list[str] | None = None, prog_name: str | None = None, **extra: Any) -> None:  # type: ignore[override]
        args = list(sys.argv[1:] if args is None else args)
        debug = "--debug" in args
        args = [a for a in args if a != "--debug"]
        prog = prog_name or "bvhrender"
        try:
            status = super().main(args=args, prog_name=prog, standalone_mode=False, **extra)
        except click.exceptions.Exit as e:
            status = e.exit_code
        except click.UsageError as e:
            where = e.ctx.command_path if e.ctx is not None else prog
            _fail(f"{where}: {e.format_message()}", 2)
        except click.ClickException as e:
            _fail(f"{prog}: {e.format_message()}", e.exit_code)
        except (click.exceptions.Abort, KeyboardInterrupt):
            if debug:
                raise
            _fail("interrupted", 130)
        except OptionError as e:
            if debug:
                raise
            _fail(f"{prog}: {flag(e.field)}: {e.reason}", 2)
        except BVHRenderError as e:
            if debug:
                raise
            _fail(str(e), 1)
        except OSError as e:  # a missing file, a full disk: say which and why
            if debug:
                raise
            where = f"{e.filename}: " if e.filename else ""
            _fail(f"{where}{e.strerror or e}", 1)
        except Exception as e:  # a bug, or an OS error we did not foresee: still one line
            if debug:
                raise
            _fail(f"error: {type(e).__name__}: {e} (run with --debug for the traceback)", 1)
        sys.exit(status if isinstance(status, int) else 0)


def _fail(message: str, status: int) -> None:
    click.echo(" ".join(message.split()), err=True)
    sys.exit(status)


@click.group(
    cls=_Root,
    context_settings=dict(help_option_names=["-h", "--help"], max_content_width=100),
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
      bvhrender gallery OUT_DIR               a browsable page of a batch's renders
      bvhrender onion clip.bvh -o teaser.png  poses in one scene, older ones fading

    Add --debug anywhere to see a traceback instead of a one-line error.
    """


def main() -> None:
    """Run the command line (the console script is ``entry.main``, which takes over stop
    signals first)."""
    cli.main(prog_name="bvhrender")


from . import commands  # noqa: E402,F401 - registers the commands on ``cli``
