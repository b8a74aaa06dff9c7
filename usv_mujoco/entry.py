"""The ``usv-mujoco`` program's entry point: Ctrl-C is one line from the first instant.

Importing the command line pulls in NumPy, numba and MuJoCo (about half a
second); a Ctrl-C in that time would print a long ``KeyboardInterrupt``
traceback. Until the command's own handling is in place
(:func:`usv_mujoco.options.run_command` for Ctrl-C, a command's StopFlag for
SIGTERM), SIGINT and SIGTERM print one line and exit with 128 + the signal
number (130, 143), unwinding normally so that no temporary file is left.
An interrupt that lands in an object's destructor (Python cannot raise it
there; it would print a traceback and be lost) is delivered again at once.

The commands render nothing through MuJoCo, so ``MUJOCO_GL`` defaults to
``disable`` here: importing MuJoCo then skips its OpenGL probe (which starts
a helper Python process, ~60 ms, that a signal at start-up would leave
printing a broken-pipe traceback). Set ``MUJOCO_GL`` to choose otherwise.
"""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Sequence


def _interrupted_early(signum, _frame) -> None:
    sys.stderr.write("usv-mujoco: interrupted\n" if signum == signal.SIGINT else "usv-mujoco: terminated\n")
    sys.stderr.flush()
    raise SystemExit(128 + signum)


def _redeliver_interrupts(unraisable) -> None:
    """``sys.unraisablehook``: an interrupt raised inside a destructor is sent again, not printed and lost."""
    exc = unraisable.exc_value
    if isinstance(exc, KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGINT)
    elif isinstance(exc, SystemExit) and isinstance(exc.code, int) and exc.code - 128 in _SIGNALS:
        os.kill(os.getpid(), exc.code - 128)
    else:
        sys.__unraisablehook__(unraisable)


_SIGNALS = (int(signal.SIGINT), int(signal.SIGTERM))


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``usv-mujoco`` command line (see :func:`usv_mujoco.cli.main`); returns the exit status."""
    os.environ.setdefault("MUJOCO_GL", "disable")
    sys.unraisablehook = _redeliver_interrupts
    try:
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, _interrupted_early)
    except ValueError:  # not the main thread: leave signals alone
        pass
    from usv_mujoco.cli import main as cli_main

    return cli_main(argv)
