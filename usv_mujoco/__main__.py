"""The ``usv-mujoco`` program (and ``python -m usv_mujoco``): the commands of :mod:`usv_mujoco.cli`, parsed and run.

Start-up is light: building the parser imports each command's module, and those import nothing heavy
(``--version``, ``--help`` and a usage error load no NumPy, numba or MuJoCo); a command imports what it uses
when it runs (NumPy, numba, MuJoCo and the compiled-code cache: about half a second). Ctrl-C is one line from
the first instant: the start-up handler of :mod:`usv_mujoco.cli.signals` is installed first; until a
command's own handling takes over, SIGINT and SIGTERM print one line and exit with 128 + the signal number.

The commands render nothing through MuJoCo, so ``MUJOCO_GL`` defaults to ``disable`` here: importing MuJoCo
then skips its OpenGL probe (which starts a helper Python process, ~60 ms, that a signal at start-up would
leave printing a broken-pipe traceback). The ones that do (``render``, ``run --video``) default it to
``egl`` (Mesa's headless OpenGL) on a machine without a display. Set ``MUJOCO_GL`` to choose otherwise.

``run``, ``compare`` and ``task`` (:data:`QUICK_EXIT`) have written, fsynced and closed every file when they
return; the program then leaves without the interpreter's teardown of numba, MuJoCo and matplotlib (0.3–0.5
s: :func:`usv_mujoco.cli.signals.leave`). Every failure on bad input is one line on stderr (``usv-mujoco:
error: ...``) and exit status 2; no traceback.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING

from usv_mujoco.cli import signals

if TYPE_CHECKING:  # argparse is imported by build_parser, after the start-up handler is in place
    import argparse

__all__ = ["QUICK_EXIT", "build_parser", "command_line", "main"]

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


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command: each command's module registers its own (``register(sub)``)."""
    import argparse

    from usv_mujoco import __version__
    from usv_mujoco.cli import bench, compare, convert, identify, render, run, sweep, task
    from usv_mujoco.cli.options import ArgumentParser
    from usv_mujoco.viewer import app as view

    parser = ArgumentParser(
        prog="usv-mujoco",
        description="WAM-V USV simulator on MuJoCo: VRX hydrodynamics, controllers, 3-DOF comparison, web viewer.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Run 'usv-mujoco COMMAND --help' for each command's options.",
    )
    parser.add_argument("--version", action="version", version=f"usv-mujoco {__version__}")
    sub = parser.add_subparsers(dest="command_name", metavar="COMMAND")
    for command in (convert, run, compare, view, bench, sweep, task, identify, render):
        command.register(sub)
    return parser


def command_line(argv: Sequence[str] | None = None, parser: argparse.ArgumentParser | None = None) -> int:
    """Parse ``argv`` and run its command in this process; returns the exit status (0 done, 1 internal error,
    2 bad input, 130/143 interrupted: :func:`usv_mujoco.cli.signals.run_command`)."""
    return signals.run_command(parser or build_parser(), sys.argv[1:] if argv is None else list(argv))


def main(argv: Sequence[str] | None = None) -> int:
    """The ``usv-mujoco`` program (module docstring); returns the exit status, or leaves with it."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not renders(args):
        os.environ.setdefault("MUJOCO_GL", "disable")
    elif not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        os.environ.setdefault("MUJOCO_GL", "egl")
    signals.start_up()
    signals.importing(True)  # a signal while the modules load ends the process at once (nothing is open yet)
    parser = build_parser()  # imports every command's module (light: each imports what it uses when it runs)
    signals.importing(False)
    # An exit swallowed on the way (some import machinery catches everything) still ends the program, and
    # one swallowed before the command's own handling took over still sets its status: asked again after it
    early = signals.status_after_start_up()
    status = early if early is not None else command_line(args, parser)
    late = signals.status_after_start_up()
    if late is not None and status == 0:
        status = late
    if status in (130, 143) or command_of(args) in QUICK_EXIT:
        # A KeyboardInterrupt that passed through code run by exec() of a string (numba generates and
        # exec()s code while it loads) marks the interpreter "interrupted", and CPython then ends the
        # process by SIGINT at exit (exit status -2) although the interrupt was handled. And the
        # interpreter's teardown with numba, MuJoCo and matplotlib loaded takes 0.3-0.5 s, a tenth of a
        # whole run. The outputs are written and closed by now: leave with the status decided.
        signals.leave(status)
    signals.ignore_signals()
    return status


if __name__ == "__main__":
    sys.exit(main())
