"""Shared fixtures.

Reference descriptions live outside the repository, in ``../shared`` beside
the clone (CI checks it out there); tests that need them skip when it is
missing. Conversions are slow-ish (about 0.1-1 s each), so they are cached
per session: ask ``convert_cached`` for one instead of converting again.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import pytest

# MuJoCo picks its OpenGL platform when first imported: offscreen frames (the environments' rgb_array)
# need EGL on a machine without a display, and some test imports MuJoCo before usv_mujoco.envs would set it
if not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")

SHARED = Path(__file__).resolve().parents[2] / "shared"
VRX_ENTRY = Path("wamv_gazebo") / "urdf" / "wamv_gazebo.urdf.xacro"
VRX_LINES = {"vrx1": "vrx1_gazebo_classic", "vrx2": "vrx2_jazzy"}


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    """``../shared`` beside the repository (skips when absent)."""
    if not SHARED.is_dir():
        pytest.skip(f"reference data folder {SHARED} is missing (CI checks it out beside the clone)")
    return SHARED


@pytest.fixture(scope="session")
def vrx_dir(shared_dir: Path) -> Path:
    """The VRX WAM-V reference descriptions (``../shared/vrx_wamv``)."""
    path = shared_dir / "vrx_wamv"
    if not path.is_dir():
        pytest.skip(f"VRX reference descriptions {path} are missing")
    return path


@pytest.fixture(scope="session")
def vrx1_xacro(vrx_dir: Path) -> Path:
    """Entry point of the VRX 1 (Gazebo classic) WAM-V description."""
    return vrx_dir / VRX_LINES["vrx1"] / VRX_ENTRY


@pytest.fixture(scope="session")
def vrx2_xacro(vrx_dir: Path) -> Path:
    """Entry point of the VRX 2 (Gazebo Sim, jazzy) WAM-V description."""
    return vrx_dir / VRX_LINES["vrx2"] / VRX_ENTRY


@pytest.fixture(scope="session")
def wamv_dir() -> Path:
    """The committed built-in model folder ``models/wamv``."""
    from usv_mujoco.models import MODELS_DIR

    return MODELS_DIR / "wamv"


@pytest.fixture(scope="session")
def convert_cached(tmp_path_factory: pytest.TempPathFactory) -> Callable:
    """``convert_cached(which, thruster_config="H")`` → ConversionResult, once per session.

    ``which``: ``"vrx1"``, ``"vrx2"`` or ``"ours"`` (``models/wamv/wamv.urdf.xacro``).
    """
    from usv_mujoco.description.convert import convert_description
    from usv_mujoco.models import MODELS_DIR

    cache: dict[tuple[str, str], object] = {}

    def convert(which: str, thruster_config: str = "H"):
        key = (which, thruster_config)
        if key not in cache:
            if which == "ours":
                source = MODELS_DIR / "wamv" / "wamv.urdf.xacro"
                args = {}
            else:
                source = SHARED / "vrx_wamv" / VRX_LINES[which] / VRX_ENTRY
                if not source.is_file():
                    pytest.skip(f"VRX reference description {source} is missing")
                args = {"thruster_config": thruster_config}
            out = tmp_path_factory.mktemp(f"{which}_{thruster_config}") / "wamv.xml"
            cache[key] = convert_description(source, out, args=args)
        return cache[key]

    return convert


@pytest.fixture(scope="session")
def step_warnings() -> Callable:
    """``step_warnings(model, seconds)`` → {warning name: count} after stepping a fresh MjData."""
    import mujoco

    def run(model, seconds: float = 1.0) -> dict[str, int]:
        data = mujoco.MjData(model)
        for _ in range(round(seconds / model.opt.timestep)):
            mujoco.mj_step(model, data)
        return {mujoco.mjtWarning(i).name: int(data.warning[i].number) for i in range(len(data.warning))}

    return run


@pytest.fixture(scope="session")
def run_cli() -> Callable:
    """``run_cli(*args, timeout=300)`` → the finished ``python -m usv_mujoco ARGS`` (text stdout/stderr)."""
    import subprocess
    import sys

    def run(*args: str, timeout: float = 300):
        return subprocess.run(
            [sys.executable, "-m", "usv_mujoco", *args], capture_output=True, text=True, timeout=timeout, check=False
        )

    return run


@pytest.fixture(scope="session")
def with_and_without_numba() -> Callable:
    """``runs(script, folder, *args)`` → {True: ..., False: ...}: the JSON object that ``script`` (Python source,
    printing ``{"compiled": jit.ENABLED, ...}`` as its last line) prints when run compiled and when run as plain
    Python (``USV_MUJOCO_NO_NUMBA=1``), keyed by its own ``compiled``: both ways must really have run."""
    import json
    import subprocess
    import sys

    def runs(script: str, folder: Path, *args: str) -> dict:
        path = folder / "with_and_without_numba.py"
        path.write_text(script)
        results = {}
        for flag in ("", "1"):
            env = dict(os.environ, USV_MUJOCO_NO_NUMBA=flag)
            out = subprocess.run([sys.executable, str(path), *args], env=env, capture_output=True, text=True,
                                 timeout=300, check=True)  # fmt: skip
            r = json.loads(out.stdout.strip().splitlines()[-1])
            results[r["compiled"]] = r
        assert set(results) == {True, False}
        return results

    return runs


@pytest.fixture(scope="session")
def lists_every_file() -> Callable:
    """``check(line, folder)``: the command's ``wrote N files in FOLDER: ...`` line names every file in
    ``folder`` (a subfolder as ``name/ (k files)``), nothing more, and the right count."""

    def check(line: str, folder: Path) -> None:
        files = sorted(p.relative_to(folder) for p in folder.rglob("*") if p.is_file())
        assert line.startswith(f"wrote {len(files)} file"), (line, files)
        named = line.split(": ", 1)[1].split(", ")
        expected = {str(p) for p in files if len(p.parts) == 1}
        for sub in {p.parts[0] for p in files if len(p.parts) > 1}:
            n = sum(1 for p in files if p.parts[0] == sub)
            expected.add(f"{sub}/ ({n} file{'s' if n > 1 else ''})")
        assert sorted(named) == sorted(expected), line

    return check
