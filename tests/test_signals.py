"""Stop signals: noted inside ``deferred()``, raised at ``check()`` or when the block ends."""

import signal

import pytest

from bvhrender import signals


def test_a_signal_inside_deferred_waits_for_check():
    reached = []
    with pytest.raises(KeyboardInterrupt):
        with signals.deferred():
            signal.raise_signal(signal.SIGINT)
            reached.append("after the signal")
            signals.check()
            reached.append("after check")
    assert reached == ["after the signal"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_leaving_the_block_delivers_a_pending_signal_to_the_handler_it_found():
    finished = []
    with pytest.raises(KeyboardInterrupt):
        with signals.deferred():
            signal.raise_signal(signal.SIGINT)
            finished.append(True)  # the clean-up the block protects runs to its end
    assert finished


def test_nested_blocks_hand_the_signal_outwards():
    order = []
    with pytest.raises(KeyboardInterrupt):
        with signals.deferred():
            with signals.deferred():
                signal.raise_signal(signal.SIGINT)
                order.append("inner")
            order.append("outer, still running")
            signals.check()
    assert order == ["inner", "outer, still running"]


@pytest.mark.parametrize("name", ["SIGTERM", "SIGHUP"])
def test_stop_signals_become_keyboard_interrupt(name):
    signum = getattr(signal, name)
    previous = signal.getsignal(signum)
    try:
        signals.stop_on_signals((signum,))
        with pytest.raises(KeyboardInterrupt):
            signal.raise_signal(signum)
        with pytest.raises(KeyboardInterrupt):
            with signals.deferred():
                signal.raise_signal(signum)
    finally:
        signal.signal(signum, previous)


def test_check_outside_is_quiet():
    signals.check()


def test_an_ignored_signal_stays_ignored_inside_deferred():
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with signals.deferred():
            signal.raise_signal(signal.SIGINT)
            signals.check()  # nothing was noted: the process ignores it
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)
