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

Exit statuses (the program's, :func:`run_command`): 0 done, 1 internal error (one line), 2 bad input or a
diverged run (one ``usv-mujoco: error:`` line), 128 + the signal's number when a signal stopped it (130
SIGINT, 143 SIGTERM). From the first instant (:func:`start_up`) a signal is one line too: while the modules
are imported the process ends at once (nothing is open then), afterwards a command's :class:`StopFlag` (or
the KeyboardInterrupt of :func:`run_command`) lets it keep what it computed.
"""

from __future__ import annotations

import math
import os
import re
import signal
import sys
import threading
import time
import warnings
from collections.abc import Sequence
from typing import TYPE_CHECKING

from usv_mujoco.errors import UsvError, UsvWarning

if TYPE_CHECKING:  # the program imports this before its start-up handler is in place: nothing heavy
    import argparse

__all__ = [
    "StopFlag",
    "attach_negative_lists",
    "info",
    "one_line",
    "warn",
    "ignore_signals",
    "importing",
    "interrupted",
    "leave",
    "run_command",
    "start_up",
    "status_after_start_up",
    "in_destructor",
    "interrupt_behind",
    "first_raised",
    "keyboard_interrupt",
    "note_stop",
    "redeliver_unraisable",
    "send_again",
]

#: delay before a deferred signal is sent again [s]
RETRY_DELAY = 0.02

_STOPS: list[int] = []  # the signals the program has announced it stops on
_RAISED: list[int] = []  # the signals a handler raised an exception for (KeyboardInterrupt, SystemExit), in order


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


def first_raised(signum: int) -> int:
    """The signal the program stops on: the first one a handler raised for (a second one can arrive while the
    first one's exception unwinds, and replace it), recording ``signum`` as raised."""
    _RAISED.append(int(signum))
    return _RAISED[0]


def keyboard_interrupt(signum, frame) -> None:
    """SIGINT handler: KeyboardInterrupt, deferred out of destructors (module docstring)."""
    if in_destructor(frame):
        send_again(int(signum))
        return
    first_raised(int(signum))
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
    link: BaseException | None = exc
    while link is not None and id(link) not in seen:
        seen.add(id(link))
        if isinstance(link, KeyboardInterrupt) or _signal_exit(link) is not None:
            return link
        link = link.__cause__
    return None


def redeliver_unraisable(unraisable) -> None:
    """``sys.unraisablehook``: an interrupt that still ended up in a destructor is sent again, not printed;
    after :func:`note_stop`, nothing is printed (module docstring)."""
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
        self.requested_at = math.inf  # time.monotonic() of the first signal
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
        self.requested_at = time.monotonic()

    def overdue(self, seconds: float) -> bool:
        """Whether a signal came more than ``seconds`` [s] of wall time ago: optional work (a plot) still
        pending by then is skipped, so a command ends within seconds of a stop whatever the load."""
        return self.requested and time.monotonic() - self.requested_at > seconds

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


# ------------------------------------------------------------------ start-up
_EARLY_SIGNALS: list[int] = []  # the signals the start-up handler answered
_IMPORTING: list[bool] = []  # [True] while the command line's modules are imported and its parser built


def _interrupted_early(signum, frame) -> None:
    if not _IMPORTING and in_destructor(frame):  # Python would print and lose an exception raised there: later
        send_again(int(signum))
        return
    first = first_raised(int(signum))  # a SIGINT's KeyboardInterrupt may be unwinding: it stays the status
    if not _STOPS:  # one line: the first signal's
        sys.stderr.write("usv-mujoco: interrupted\n" if first == signal.SIGINT else "usv-mujoco: terminated\n")
        sys.stderr.flush()
    if _IMPORTING:  # see main: nothing is open yet, and unwinding an import is not safe
        os._exit(128 + first)
    _EARLY_SIGNALS.append(first)  # remembered: an import that catches BaseException swallows the exit
    note_stop(first)  # a half-built object's failing destructor is not printed after the one line
    raise SystemExit(128 + first)


def start_up() -> None:
    """From now on SIGINT and SIGTERM print one line and exit with 128 + the signal number (module docstring);
    the unraisable hook re-delivers an interrupt that lands in a destructor."""
    sys.unraisablehook = redeliver_unraisable
    try:
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, _interrupted_early)
    except ValueError:  # not the main thread: leave signals alone
        pass


def importing(on: bool) -> None:
    """While ``on`` the program imports its modules and builds its parser: a signal then ends it at once (an
    exception raised into an import can come out as something else, or leave half-built objects)."""
    if on:
        _IMPORTING.append(True)
    else:
        _IMPORTING.clear()


def status_after_start_up() -> int | None:
    """128 + the first signal the start-up handler answered (an exit swallowed on the way still ends the
    program), or None."""
    return 128 + _EARLY_SIGNALS[0] if _EARLY_SIGNALS else None


def ignore_signals() -> None:
    """The status is decided: a signal arriving as the program exits no longer changes it."""
    try:
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
    except ValueError:  # not the main thread
        pass


def leave(status: int) -> None:
    """The end of a command that has written, fsynced and closed every output: no signal changes the status
    any more, and the process leaves without the interpreter's teardown (flushing stdout and stderr first)."""
    ignore_signals()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(status)


# ------------------------------------------------------------------ a command's run
def interrupted() -> int:
    """Report a Ctrl-C in one line; from here on SIGINT is ignored (the status is decided, and a copy of the
    signal deferred out of a destructor must not cut the exit short). Returns 130, or 143 when a SIGTERM came
    first (its exception was unwinding when the Ctrl-C's replaced it: its line is printed already)."""
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread
        pass
    first = _RAISED[0] if _RAISED else int(signal.SIGINT)
    if not _STOPS:
        note_stop(first)
        sys.stderr.write("usv-mujoco: interrupted\n" if first == signal.SIGINT else "usv-mujoco: terminated\n")
    return 128 + first


def run_command(parser: argparse.ArgumentParser, argv: Sequence[str]) -> int:
    """Parse ``argv`` and run the chosen sub-command; returns the exit status.

    Bad input and usage errors print one ``usv-mujoco: error:`` line on
    stderr, never a traceback; an unexpected exception prints one
    ``usv-mujoco: internal error:`` line (``USV_MUJOCO_DEBUG=1`` re-raises it).
    """
    _RAISED.clear()  # this command's signals (a process that runs several, e.g. a test session)
    try:  # from here on Ctrl-C is a KeyboardInterrupt (never raised inside a destructor), reported in one line
        signal.signal(signal.SIGINT, keyboard_interrupt)
    except ValueError:  # not the main thread
        pass
    try:
        args = parser.parse_args(attach_negative_lists(list(argv)))
    except SystemExit as exc:  # --help (0) or a usage error (2, already printed as one line)
        return 0 if exc.code is None else exc.code if isinstance(exc.code, int) else 2
    except KeyboardInterrupt:
        return interrupted()
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        route_mujoco_warnings()
        with warnings.catch_warnings():
            warnings.simplefilter("default", UsvWarning)
            warnings.showwarning = show_usv_warning
            return int(args.func(args) or 0)
    except UsvError as exc:
        sys.stderr.write(f"usv-mujoco: error: {one_line(str(exc))}\n")
        return 2
    except KeyboardInterrupt:
        return interrupted()
    except BrokenPipeError:
        return 0
    except OSError as exc:  # the environment (disk full, permissions), not a bug
        where = f": {exc.filename}" if exc.filename else ""
        sys.stderr.write(f"usv-mujoco: error: {one_line(exc.strerror or str(exc))}{where}\n")
        return 2
    except Exception as exc:  # a bug: say so in one line, keep the traceback on request
        behind = interrupt_behind(exc)  # unless an interrupt turned into it (an import stopped half-way)
        if isinstance(behind, KeyboardInterrupt):
            return interrupted()
        if isinstance(behind, SystemExit):  # the start-up handler's: its line is printed
            return behind.code if isinstance(behind.code, int) else 1
        if os.environ.get("USV_MUJOCO_DEBUG"):
            raise
        sys.stderr.write(
            f"usv-mujoco: internal error: {type(exc).__name__}: {exc} "
            "(please report it; set USV_MUJOCO_DEBUG=1 to see the traceback)\n"
        )
        return 1


# ------------------------------------------------------------------ one line each
def warn(msg: str) -> None:
    sys.stderr.write(f"usv-mujoco: warning: {msg}\n")


def info(msg: str) -> None:
    """A progress note on stderr (not a warning: nothing is wrong)."""
    sys.stderr.write(f"usv-mujoco: {msg}\n")


def one_line(text: str) -> str:
    """Collapse a message to one line (the CLI's error contract)."""
    return " ".join(text.split()) or "(no message)"


def show_usv_warning(message, category, filename, lineno, file=None, line=None) -> None:  # noqa: ARG001
    """``warnings.showwarning`` of the CLI: a UsvWarning is one ``usv-mujoco: warning:`` line."""
    if issubclass(category, UsvWarning):
        warn(one_line(str(message)))
    else:
        sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))


def route_mujoco_warnings() -> None:
    """MuJoCo's own warnings (printed raw by default) become ``usv-mujoco: warning: MuJoCo: ...`` lines."""
    import mujoco

    mujoco.set_mju_user_warning(lambda message: warn(f"MuJoCo: {one_line(message)}"))


#: a value that argparse would take for an option: "-1,0", "-10,5;20,5", "-.5,3"
_NEGATIVE_LIST = re.compile(r"^-\.?\d[^=]*[,;]")


def attach_negative_lists(argv: list[str]) -> list[str]:
    """``--wind -1,0`` → ``--wind=-1,0``: argparse reads a value starting with ``-`` as an option.

    Plain negative numbers (``--initial-roll -10``) already work; comma or
    semicolon lists (``--waypoints -10,5;0,0``) need this.
    """
    out: list[str] = []
    for item in argv:
        if out and out[-1].startswith("--") and "=" not in out[-1] and _NEGATIVE_LIST.match(item):
            out[-1] = f"{out[-1]}={item}"
        else:
            out.append(item)
    return out
