"""A Ctrl-C that comes while a solver call is being set up (its output redirected) stays a Ctrl-C:
exit 130, not an internal error (seen once in tests/base/test_interrupts.py on a loaded machine)."""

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
