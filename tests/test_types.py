"""The package type-checks: mypy, with pyproject's configuration, finds no error in the installed code
(usv_mujoco/, controllers/, viewer/), and the same configuration does report a planted one."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ("usv_mujoco", "controllers", "viewer")


def mypy(*targets: str | Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mypy", "--no-error-summary", *map(str, targets)], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)  # fmt: skip


def test_mypy_reports_a_planted_type_error(tmp_path):
    planted = tmp_path / "planted.py"
    planted.write_text('def speed() -> float:\n    return "fast"\n', encoding="utf-8")
    result = mypy(planted)
    assert result.returncode == 1, result.stdout + result.stderr
    assert "planted.py:2: error: Incompatible return value type" in result.stdout


def test_the_package_has_no_type_error():
    result = mypy(*SOURCES)
    assert result.returncode == 0, result.stdout + result.stderr
