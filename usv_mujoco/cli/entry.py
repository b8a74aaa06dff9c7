"""The ``usv-mujoco`` program's entry point: Ctrl-C is one line from the first instant.

Importing the command line pulls in NumPy, numba and MuJoCo (about half a
second); a Ctrl-C in that time would print a long ``KeyboardInterrupt``
traceback. Until the command's own handling is in place
(:func:`usv_mujoco.cli.options.run_command` for Ctrl-C, a command's StopFlag for
SIGTERM), SIGINT and SIGTERM print one line and exit with 128 + the signal
number (130, 143): at once while the modules are imported (nothing is open
then), unwinding normally after that so that no temporary file is left.
An interrupt that lands in an object's destructor (Python cannot raise it
there; it would print a traceback and be lost) is sent again a moment later;
one that leaves an object half-built (numba's llvmlite, stopped while loading
its cache) does not get that object's failing destructor printed after the
one line (:mod:`usv_mujoco.cli.signals`).

The commands render nothing through MuJoCo, so ``MUJOCO_GL`` defaults to
``disable`` here: importing MuJoCo then skips its OpenGL probe (which starts
a helper Python process, ~60 ms, that a signal at start-up would leave
printing a broken-pipe traceback). The ones that do (``render``, ``run
--video``) default it to ``egl`` (Mesa's headless OpenGL) on a machine
without a display. Set ``MUJOCO_GL`` to choose otherwise.

``run``, ``compare`` and ``task`` (:data:`QUICK_EXIT`) have written, fsynced
and closed every file when they return; the program then flushes stdout and
stderr and leaves with ``os._exit``, without the interpreter's teardown of
numba, MuJoCo and matplotlib (0.3–0.5 s).
"""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Sequence

from usv_mujoco.cli.signals import in_destructor, note_stop, redeliver_unraisable, send_again

_EARLY_SIGNALS: list[int] = []  # the signals the start-up handler answered
_IMPORTING: list[bool] = []  # [True] while the command line's modules are imported and its parser built


def _interrupted_early(signum, frame) -> None:
    if not _IMPORTING and in_destructor(frame):  # Python would print and lose an exception raised there: later
        send_again(int(signum))
        return
    sys.stderr.write("usv-mujoco: interrupted\n" if signum == signal.SIGINT else "usv-mujoco: terminated\n")
    sys.stderr.flush()
    if _IMPORTING:  # see main: nothing is open yet, and unwinding an import is not safe
        os._exit(128 + signum)
    _EARLY_SIGNALS.append(int(signum))  # remembered: an import that catches BaseException swallows the exit
    note_stop(int(signum))  # a half-built object's failing destructor is not printed after the one line
    raise SystemExit(128 + signum)


#: commands that have written, fsynced and closed every output and ended their helper processes when they
#: return: the program leaves without the interpreter's teardown (see :func:`main`)
QUICK_EXIT = ("run", "compare", "task")


def command_of(args: Sequence[str]) -> str | None:
    """The command word of a command line (its first argument that is not an option)."""
    return next((a for a in args if not a.startswith("-")), None)


def renders(args: Sequence[str]) -> bool:
    """Whether the command line draws frames through MuJoCo (``render``, ``run --video``)."""
    command = command_of(args)
    return command == "render" or (command == "run" and any(a == "--video" or a.startswith("--video=") for a in args))


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``usv-mujoco`` command line (see :func:`usv_mujoco.cli.commands.main`); returns the exit status."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not renders(args):
        os.environ.setdefault("MUJOCO_GL", "disable")
    elif not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        os.environ.setdefault("MUJOCO_GL", "egl")
    sys.unraisablehook = redeliver_unraisable
    try:
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, _interrupted_early)
    except ValueError:  # not the main thread: leave signals alone
        pass
    # While the modules are imported the program has opened and written nothing, and an exception raised
    # into an import can come out as something else (a C extension's initialisation turns it into
    # "ImportError: initialization failed") or leave half-built objects whose destructors then fail
    # (llvmlite's, as numba loads its cache), and a second signal can replace the first's status while the
    # first one unwinds. A signal then prints its line and ends the process at once.
    _IMPORTING.append(True)
    from usv_mujoco.cli import commands as cli

    parser = cli.build_parser()  # imports every command's module
    _IMPORTING.clear()

    # An exit swallowed on the way (some import machinery catches everything) still ends the program,
    # and one swallowed before the command's own handling took over still sets its status
    status = 128 + _EARLY_SIGNALS[0] if _EARLY_SIGNALS else cli.main(argv, parser)
    if _EARLY_SIGNALS and status == 0:
        status = 128 + _EARLY_SIGNALS[0]
    try:  # done, the status decided: a signal arriving as the interpreter exits no longer changes it
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
    except ValueError:
        pass
    if status in (130, 143) or command_of(args) in QUICK_EXIT:
        # A KeyboardInterrupt that passed through code run by exec() of a string (numba generates and
        # exec()s code while it loads) marks the interpreter "interrupted", and CPython then ends the
        # process by SIGINT at exit (exit status -2) although the interrupt was handled. And the
        # interpreter's teardown with numba, MuJoCo and matplotlib loaded takes 0.3-0.5 s, a tenth of a
        # whole run. The outputs are written and closed by now: leave with the status decided.
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(status)
    return status
