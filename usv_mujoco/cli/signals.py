"""Interrupts that never land where Python would lose them.

Python runs a signal handler between bytecodes of the main thread, which can
be inside an object's destructor (``__del__``, e.g. llvmlite's while numba
loads its cache). An exception raised there cannot propagate: Python prints
"Exception ignored in ..." with a traceback and the interrupt is gone. The
handlers here look at the interrupted frames first: inside a destructor they
send the same signal again a moment later (from a timer thread, so it is
handled after the destructor returns) instead of raising.

An interrupt raised elsewhere can still leave an object half-built (llvmlite's
``ObjectRef`` stopped inside its ``__init__``), whose destructor then fails
when it is collected. Once the program has said it stops on a signal
(:func:`note_stop`), such failures are the interrupted work's debris and are
not printed: the user asked to stop and was told so in one line.
"""

from __future__ import annotations

import os
import signal
import threading

__all__ = [
    "StopFlag",
    "in_destructor",
    "interrupt_behind",
    "keyboard_interrupt",
    "note_stop",
    "redeliver_unraisable",
    "send_again",
]

#: delay before a deferred signal is sent again [s]
RETRY_DELAY = 0.02

_STOPS: list[int] = []  # the signals the program has announced it stops on


def note_stop(signum: int) -> None:
    """Record that the program stops on ``signum`` (its one line is printed, its status decided)."""
    _STOPS.append(int(signum))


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


def _signal_exit(exc: BaseException) -> int | None:
    """The signal of a SIGINT/SIGTERM handler's ``SystemExit(128 + signal)``; None for any other exception."""
    if isinstance(exc, SystemExit) and isinstance(exc.code, int) and exc.code - 128 in _SIGNALS:
        return exc.code - 128
    return None


def interrupt_behind(exc: BaseException) -> BaseException | None:
    """The KeyboardInterrupt, or the SystemExit of a SIGINT/SIGTERM handler (status 130/143), that ``exc``
    was raised from (its ``__cause__`` chain), or None. An interrupt raised into a C extension's
    initialisation comes out as ``ImportError: initialization failed`` raised from it (pybind11)."""
    seen: set[int] = set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        if isinstance(exc, KeyboardInterrupt) or _signal_exit(exc) is not None:
            return exc
        exc = exc.__cause__
    return None


def redeliver_unraisable(unraisable) -> None:
    """``sys.unraisablehook``: an interrupt that still ended up in a destructor is sent again, not printed;
    after :func:`note_stop`, nothing is printed (module docstring)."""
    import sys

    exc = unraisable.exc_value
    if _STOPS:  # stopping on a signal already: the failure is an interrupted object's, and says nothing new
        return
    if isinstance(exc, KeyboardInterrupt):
        send_again(int(signal.SIGINT))
    elif (signum := _signal_exit(exc)) is not None:
        send_again(signum)
    else:
        sys.__unraisablehook__(unraisable)


_SIGNALS = (int(signal.SIGINT), int(signal.SIGTERM))


class StopFlag:
    """Set by SIGINT/SIGTERM while installed; long loops poll it.

    The first signal only sets the flag, so the run ends after the current
    step and its outputs are still written. Later signals never interrupt
    anything half-way (an exception raised at an arbitrary point could leave
    a file or a library's state half-made): they set :attr:`repeated`, which
    optional work (the plots) polls to skip what is left. The first signal
    decides the exit status.

    Attributes:
        requested: a stop was requested.
        repeated: another signal came after the first (skip optional work).
        signal_name: ``"SIGINT"`` or ``"SIGTERM"`` (empty before a signal).
        signum: the first signal's number (0 before a signal); exit status 128 + signum.
    """

    def __init__(self) -> None:
        self.requested = False
        self.repeated = False
        self.signal_name = ""
        self.signum = 0
        self._saved: dict[int, object] = {}
        self._wakeup: tuple[int, int] | None = None  # pipe the C-level handler writes arriving signals to
        self._saved_wakeup = -1

    def _first_arrived(self, signum: int) -> int:
        """The signal that arrived first: Python runs pending handlers in signal-number order, so two
        signals during one long C call would otherwise look like SIGINT came first. The wakeup pipe
        holds them in the order the operating system delivered them."""
        if self._wakeup is None:
            return signum
        try:
            arrived = os.read(self._wakeup[0], 64)
        except OSError:  # nothing pending (BlockingIOError) or the pipe is gone
            return signum
        return arrived[0] if arrived else signum

    def _handler(self, signum, frame) -> None:  # noqa: ARG002
        if self.requested:
            self.repeated = True
            return
        first = self._first_arrived(int(signum))
        self.requested = True
        self.signum = first
        self.signal_name = signal.Signals(first).name

    @property
    def exit_status(self) -> int:
        """128 + the signal number (130 for SIGINT, 143 for SIGTERM); 0 without a signal."""
        return 128 + self.signum if self.signum else 0

    def __enter__(self) -> StopFlag:
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                self._saved[sig] = signal.signal(sig, self._handler)
            except ValueError:  # not in the main thread
                pass
        if self._saved:
            r, w = os.pipe()
            os.set_blocking(r, False)
            os.set_blocking(w, False)
            try:
                self._saved_wakeup = signal.set_wakeup_fd(w, warn_on_full_buffer=False)
                self._wakeup = (r, w)
            except ValueError:  # pragma: no cover - main thread checked above
                os.close(r)
                os.close(w)
        return self

    def __exit__(self, *exc) -> None:
        for sig, handler in self._saved.items():
            signal.signal(sig, handler)  # type: ignore[arg-type]
        self._saved.clear()
        if self._wakeup is not None:
            signal.set_wakeup_fd(self._saved_wakeup)
            for fd in self._wakeup:
                os.close(fd)
            self._wakeup = None
