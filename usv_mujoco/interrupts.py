"""Interrupts that never land where Python would lose them.

Python runs a signal handler between bytecodes of the main thread, which can
be inside an object's destructor (``__del__``, e.g. llvmlite's while numba
loads its cache). An exception raised there cannot propagate: Python prints
"Exception ignored in ..." with a traceback and the interrupt is gone. The
handlers here look at the interrupted frames first: inside a destructor they
send the same signal again a moment later (from a timer thread, so it is
handled after the destructor returns) instead of raising.
"""

from __future__ import annotations

import os
import signal
import threading

__all__ = ["in_destructor", "keyboard_interrupt", "send_again"]

#: delay before a deferred signal is sent again [s]
RETRY_DELAY = 0.02


def in_destructor(frame) -> bool:
    """Whether ``frame`` (a signal handler's) or a caller of it is an object's ``__del__``."""
    while frame is not None:
        if frame.f_code.co_name == "__del__":
            return True
        frame = frame.f_back
    return False


def send_again(signum: int) -> None:
    """Send ``signum`` to this process again after :data:`RETRY_DELAY`."""
    timer = threading.Timer(RETRY_DELAY, os.kill, (os.getpid(), signum))
    timer.daemon = True
    timer.start()


def keyboard_interrupt(signum, frame) -> None:
    """SIGINT handler: KeyboardInterrupt, deferred out of destructors (module docstring)."""
    if in_destructor(frame):
        send_again(int(signum))
        return
    raise KeyboardInterrupt


def redeliver_unraisable(unraisable) -> None:
    """``sys.unraisablehook``: an interrupt that still ended up in a destructor is sent again, not printed."""
    import sys

    exc = unraisable.exc_value
    if isinstance(exc, KeyboardInterrupt):
        send_again(int(signal.SIGINT))
    elif isinstance(exc, SystemExit) and isinstance(exc.code, int) and exc.code - 128 in _SIGNALS:
        send_again(exc.code - 128)
    else:
        sys.__unraisablehook__(unraisable)


_SIGNALS = (int(signal.SIGINT), int(signal.SIGTERM))
