"""The console entry point. Stop signals are taken over before anything else is imported, so
Ctrl-C, SIGTERM or SIGHUP at any moment ends with one line, "interrupted", and exit status 130.

While the program is still importing there is nothing to clean up, so a stop signal ends it at
once; from then on it becomes ``KeyboardInterrupt`` (``signals``), which unwinds through every
``with`` block that holds a temporary file.
"""

from __future__ import annotations

import os
import signal
import sys

_STOPS = [getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name)]


def _quit_while_importing(signum: int, frame: object) -> None:
    os.write(2, b"interrupted\n")
    os._exit(130)


def main() -> None:
    for signum in _STOPS:
        signal.signal(signum, _quit_while_importing)
    from . import signals
    from .cli import cli

    signals.stop_on_signals()
    try:
        cli.main(prog_name="bvhrender")
    except SystemExit as e:
        # Leave without the interpreter's own exit: after a KeyboardInterrupt raised inside an
        # exec() (dataclasses make their methods so), CPython would re-kill itself with SIGINT.
        if e.code is not None and not isinstance(e.code, int):
            print(e.code, file=sys.stderr)
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(e.code if isinstance(e.code, int) else 0 if e.code is None else 1)
