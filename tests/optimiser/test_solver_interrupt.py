"""A Ctrl-C that comes while a solver call is set up or runs stays a Ctrl-C:
exit 130 (or 143), not an internal error nor an abort (each seen in tests/base/test_interrupts.py on a
loaded machine)."""

from __future__ import annotations

import contextlib

import pytest

from wyfiwyg_cli.base import interrupt
from wyfiwyg_cli.optimiser import solver


def test_an_interrupt_while_the_output_is_redirected_is_raised_as_it_came(monkeypatch):
    @contextlib.contextmanager
    def interrupted():
        raise KeyboardInterrupt
        yield  # a generator, as native_output is

    monkeypatch.setattr(interrupt, "native_output", interrupted)
    with pytest.raises(KeyboardInterrupt):
        solver._native("test", lambda: None)


def test_a_solver_left_running_by_an_interrupt_from_pythons_handler_is_abandoned(monkeypatch):
    """A thread the signal mask missed (a BLAS pool's) may take a Ctrl-C into Python's handler, which
    raises it in the wait: the solver's thread, still in native code, must be left as abandoned, so
    that the process ends at once and is not aborted ("terminate called without an active
    exception", exit -6, seen in tests/base/test_interrupts.py under load)."""
    import signal
    import threading

    release = threading.Event()
    real_wait = signal.sigtimedwait
    calls = []

    def from_pythons_handler(*args):
        calls.append(args)
        if len(calls) == 1:  # the wait; then the clean-up's own, which restores the mask
            raise KeyboardInterrupt
        return real_wait(*args)

    monkeypatch.setattr(signal, "sigtimedwait", from_pythons_handler)
    monkeypatch.setattr(interrupt, "_ABANDONED", [])
    try:
        with pytest.raises(KeyboardInterrupt):
            interrupt.in_worker(release.wait, 10)
        assert [w.is_alive() for w in interrupt._ABANDONED] == [True]
        assert signal.SIGINT not in signal.pthread_sigmask(signal.SIG_BLOCK, [])  # the mask restored
    finally:
        release.set()
