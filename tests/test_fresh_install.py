"""The README's two commands in order, in a fresh virtual environment, then ``import usv_mujoco`` elsewhere.

The first command installs the package (not editable) and runs the demo, which compiles or loads the
force laws; the second reinstalls it editable. Nothing may be left in site-packages beside what pip
installed (numba's cache once was, and the leftover folder then shadowed the editable install as an
empty namespace package). The fresh environment reaches the dependencies already installed for this
test run through a plain path line (no ``.pth`` hooks of the outer environment run), so only the
package itself is built and installed: its build backend comes from the package index or pip's cache,
and the test is skipped when neither can be reached.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sysconfig
import venv
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
#: what a source tree copy leaves out (build outputs, environments, caches)
IGNORED = shutil.ignore_patterns(".git", ".ci-venv", ".venv", "build", "dist", "*.egg-info", "__pycache__",
                                 ".pytest_cache", ".ruff_cache", "demo", "usv-run")  # fmt: skip


def sh(argv: list[str], cwd: Path, timeout: float = 600) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    return subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)


def pip_install(python: Path, args: list[str], cwd: Path) -> None:
    done = sh([str(python), "-m", "pip", "install", "-q", "--no-deps", *args], cwd)
    if done.returncode != 0:
        text = done.stdout + done.stderr
        if any(s in text for s in ("Could not find a version", "No matching distribution", "NewConnectionError",
                                   "Temporary failure in name resolution", "Network is unreachable")):  # fmt: skip
            pytest.skip(f"the build backend cannot be fetched here: {text.strip().splitlines()[-1]}")
        raise AssertionError(f"pip install {' '.join(args)} failed:\n{text}")


def installed_files(site: Path) -> set[Path]:
    """Every file pip recorded for usv-mujoco in ``site``."""
    (record,) = site.glob("usv_mujoco-*.dist-info/RECORD")
    return {(site / line.split(",")[0]).resolve() for line in record.read_text().splitlines() if line}


def test_the_readme_commands_in_sequence_in_a_fresh_venv(tmp_path: Path):
    src = tmp_path / "src"
    shutil.copytree(REPO, src, ignore=IGNORED)
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=True)
    python = env_dir / "bin" / "python"
    site = Path(sh([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], tmp_path)
                .stdout.strip())  # fmt: skip
    (site / "outer_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")

    # 1. pip install . && usv-mujoco run --scenario speed-steps --out demo
    pip_install(python, ["."], src)
    work = tmp_path / "work"
    work.mkdir()
    demo = sh([str(env_dir / "bin" / "usv-mujoco"), "run", "--scenario", "speed-steps", "--out", "demo",
               "--no-progress"], work)  # fmt: skip
    assert demo.returncode == 0, demo.stderr
    assert {"log.csv", "summary.json", "scope.png"} <= {p.name for p in (work / "demo").iterdir()}
    package = site / "usv_mujoco"
    extra = {p.resolve() for p in package.rglob("*") if p.is_file()} - installed_files(site)
    assert not [p for p in extra if p.suffix != ".pyc"], f"files left in site-packages: {sorted(extra)}"

    # 2. pip install -e ".[test]" (the dependencies are there already)
    pip_install(python, ["-e", ".[test]"], src)
    assert not package.exists(), f"{package} is left over after the editable install"
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    probe = "import json, usv_mujoco; print(json.dumps([usv_mujoco.__version__, usv_mujoco.__file__]))"
    done = sh([str(python), "-c", probe], elsewhere)
    assert done.returncode == 0, done.stderr
    version, where = json.loads(done.stdout)
    assert version and Path(where) == src / "usv_mujoco" / "__init__.py"
