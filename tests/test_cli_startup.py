"""Start-up: ``--version``, ``--help`` (the program's and every command's) and a usage error import nothing
heavy (no NumPy, numba, MuJoCo, matplotlib, SciPy, Gymnasium); a command imports what it uses when it runs.

Each case is the real entry point (``python -X importtime -m usv_mujoco ...``) as a subprocess, started
together to keep the suite fast; the modules it imported are read from the ``-X importtime`` lines on stderr.
Nothing is timed.
"""

from __future__ import annotations

import subprocess
import sys

HEAVY = ("numpy", "numba", "llvmlite", "mujoco", "matplotlib", "scipy", "gymnasium", "dask", "PIL")
COMMANDS = ("convert", "run", "compare", "view", "bench", "sweep", "task", "identify", "render")
#: case → the arguments after ``usv-mujoco`` and the exit status they give
CASES = {
    "version": (["--version"], 0),
    "help": (["--help"], 0),
    "no command": ([], 2),
    "unknown command": (["no-such-command"], 2),
    "unknown flag": (["run", "--no-such-flag"], 2),
    "not a number": (["run", "--duration", "long"], 2),
    **{f"{c} --help": ([c, "--help"], 0) for c in COMMANDS},
}


def imported(stderr: str) -> set[str]:
    """The top-level names of the modules a ``-X importtime`` run imported."""
    names = set()
    for line in stderr.splitlines():
        if line.startswith("import time:") and "|" in line:
            names.add(line.rsplit("|", 1)[1].strip().split(".")[0])
    return names


def test_help_version_and_usage_errors_import_nothing_heavy():
    procs = {
        case: subprocess.Popen(
            [sys.executable, "-X", "importtime", "-m", "usv_mujoco", *argv],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for case, (argv, _) in CASES.items()
    }
    for case, p in procs.items():
        out, err = p.communicate(timeout=120)
        assert p.returncode == CASES[case][1], (case, out, err[-2000:])
        names = imported(err)
        assert "usv_mujoco" in names and "argparse" in names, case  # the lines were read
        assert not names & set(HEAVY), (case, sorted(names & set(HEAVY)))
