"""The compiled-code cache: per user, keyed on the laws' source, never in the package folder."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from usv_mujoco.physics import jit


@pytest.mark.skipif(not jit.ENABLED, reason="numba not used")
def test_cache_lives_outside_the_package_in_a_folder_named_after_the_source():
    assert jit.CACHE_DIR is not None
    assert jit.PACKAGE_DIR not in jit.CACHE_DIR.parents
    assert jit.CACHE_DIR.name == f"numba-{jit._source_hash()}"


def test_editing_a_law_changes_the_cache_folder(tmp_path: Path):
    """A copy of the package with one law edited hashes differently (so it never loads stale code)."""
    script = textwrap.dedent(
        """
        import shutil, sys
        from pathlib import Path
        src, dst = Path(sys.argv[1]), Path(sys.argv[2])
        shutil.copytree(src, dst / "usv_mujoco", ignore=shutil.ignore_patterns("__pycache__"))
        sys.path.insert(0, str(dst))
        import usv_mujoco.physics.jit as j
        before = j._source_hash()
        law = dst / "usv_mujoco" / "physics" / "forces" / "damping.py"
        law.write_text(law.read_text().replace("return linear + quadratic", "return linear - quadratic"))
        print(before, j._source_hash())
        """
    )
    env = dict(os.environ, USV_MUJOCO_CACHE_DIR=str(tmp_path / "cache"))
    out = subprocess.run([sys.executable, "-c", script, str(jit.PACKAGE_DIR), str(tmp_path / "copy")], env=env,
                         capture_output=True, text=True, check=True, timeout=120)  # fmt: skip
    before, after = out.stdout.split()
    assert before == jit._source_hash() and after != before


def test_stale_cache_folders_of_other_sources_are_pruned(tmp_path: Path):
    old, recent = tmp_path / "numba-0000", tmp_path / "numba-1111"
    for folder in (old, recent):
        folder.mkdir()
    os.utime(old, (1.0, 1.0))  # 1970
    keep = tmp_path / "numba-current"
    keep.mkdir()
    jit._prune_stale(tmp_path, keep)
    assert not old.exists() and recent.exists() and keep.exists()
