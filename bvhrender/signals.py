"""Stop signals as the program handles them: Ctrl-C (SIGINT), a scheduler's SIGTERM and a closed
terminal's SIGHUP all end a run the same way, as ``KeyboardInterrupt``, so every ``with`` block
on the way out removes its temporary files.

Where an exception must not land (while a sink or a GL context is being built, while a set of
files is being swapped), ``deferred()`` only takes note of a signal; ``check()`` raises it at a
safe point inside the block (a render checks once a frame), and leaving the block raises one
that is still pending.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name))

_pending: list[int] = []  # signals noted inside deferred() blocks, not yet raised


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _note(signum: int, frame: object) -> None:
    _pending.append(signum)


def stop_on_signals(signals: tuple[int, ...] = STOP_SIGNALS) -> None:
    """Make ``signals`` raise ``KeyboardInterrupt`` in the main thread (SIGINT does by default)."""
    for signum in signals:
        signal.signal(signum, _interrupt)


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Note stop signals instead of acting on them while the block runs (see the module)."""
    if not _main_thread():
        yield
        return
    previous = {signum: signal.signal(signum, _note) for signum in STOP_SIGNALS
                if signal.getsignal(signum) is not signal.SIG_IGN}  # an ignored signal stays ignored
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        if _pending:
            signum = _pending[0]
            _pending.clear()
            signal.raise_signal(signum)  # to the handler the block found: it decides what it means


def check() -> None:
    """Raise ``KeyboardInterrupt`` here if a stop signal arrived inside ``deferred()``."""
    if _pending:
        _pending.clear()
        raise KeyboardInterrupt
