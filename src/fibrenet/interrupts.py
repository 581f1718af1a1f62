"""Graceful interruption of long runs by SIGTERM and SIGINT.

A batch scheduler stops a job at its time limit with SIGTERM, then SIGKILL
after a grace time (SLURM: ``KillWait``, 30 s by default); Ctrl-C sends
SIGINT.  Inside `catch_interrupts` either signal only sets a flag; the time
loops of ``fibrenet shear`` and ``fibrenet generate`` look at it once per
step, write a checkpoint and raise `Interrupted`, which the command line
turns into exit status 128 + signal (143 for SIGTERM, 130 for SIGINT).  A
second signal of the same kind while the checkpoint is written is ignored
until the checkpoint is complete.

Outside the main thread (where Python cannot install handlers) the context
manager does nothing and the default behaviour applies.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

__all__ = ["Interrupted", "catch_interrupts", "interrupt_requested"]

_SIGNALS = (signal.SIGTERM, signal.SIGINT)
_pending: list[int] = []


class Interrupted(BaseException):
    """A run stopped by a signal after writing its checkpoint.

    A `BaseException`, like `KeyboardInterrupt`, so that a script's
    ``except Exception`` does not swallow a request to stop.
    """

    def __init__(self, signum: int, message: str):
        self.signum = int(signum)
        self.exit_code = 128 + self.signum
        super().__init__(message)


def interrupt_requested() -> int:
    """The signal number received inside `catch_interrupts` (0: none)."""
    return _pending[0] if _pending else 0


def _handler(signum, frame):
    if not _pending:
        _pending.append(signum)


@contextmanager
def catch_interrupts():
    """Within the block, SIGTERM and SIGINT set a flag instead of stopping the
    process (see the module docstring); the previous handlers come back on
    exit."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.getsignal(s) for s in _SIGNALS}
    _pending.clear()
    for s in _SIGNALS:
        signal.signal(s, _handler)
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
        _pending.clear()


def signal_name(signum: int) -> str:
    """``15`` -> ``"SIGTERM"``."""
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"
