"""A full disk: every command says which file it could not write, leaves no partial or temporary file,
and `run` leaves no empty output folder behind.

Two ways to fill a disk: a small tmpfs (needs the right to mount; skipped otherwise) and a file-size
limit (RLIMIT_FSIZE, which any process may lower for itself; writes beyond it fail with EFBIG).
"""

from __future__ import annotations

import contextlib
import os
import resource
import signal
import subprocess
import sys
from pathlib import Path

import pytest


def usv(args: list[str], file_limit: int | None = None, cwd: Path | None = None) -> subprocess.CompletedProcess:
    def limit() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write beyond the limit fails (EFBIG) instead of killing
        resource.setrlimit(resource.RLIMIT_FSIZE, (file_limit, file_limit))

    return subprocess.run(
        [sys.executable, "-m", "usv_mujoco", *args, *([] if args[0] in ("convert", "identify") else ["--no-progress"])],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=cwd,
        preexec_fn=limit if file_limit is not None else None,
    )


@contextlib.contextmanager
def small_tmpfs(folder: Path, size: str = "192k"):
    folder.mkdir()
    try:
        done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)],
                              capture_output=True, timeout=30)  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        pytest.skip("cannot run mount")
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.decode().strip()}")
    try:
        yield folder
    finally:
        subprocess.run(["umount", str(folder)], capture_output=True, timeout=30)


def assert_one_error_naming(done: subprocess.CompletedProcess, path: Path, reason: str) -> None:
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr, done.stderr
    errors = [line for line in done.stderr.splitlines() if line.startswith("usv-mujoco: error:")]
    assert len(errors) == 1, done.stderr
    assert str(path) in errors[0] and reason in errors[0], errors[0]


def test_run_on_a_full_tmpfs_names_the_log_and_leaves_no_folder(tmp_path: Path):
    with small_tmpfs(tmp_path / "disk") as disk:
        out = disk / "run"
        done = usv(["run", "--duration", "120", "--out", str(out), "--no-plots"])
        assert_one_error_naming(done, out / "log.csv", "No space left on device")
        assert not out.exists()  # created by the run, empty again: removed
        assert not list(disk.iterdir())  # nothing left on the disk either
        assert os.statvfs(disk).f_bfree == os.statvfs(disk).f_blocks  # every byte given back


def test_run_beyond_the_file_size_limit_names_the_log_and_keeps_an_existing_folder(tmp_path: Path):
    out = tmp_path / "existing"
    out.mkdir()
    (out / "notes.txt").write_text("mine\n")
    done = usv(["run", "--duration", "120", "--out", str(out), "--no-plots"], file_limit=64 * 1024)
    assert_one_error_naming(done, out / "log.csv", "File too large")
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]  # the folder was there before: kept as it was


def test_compare_on_a_full_disk_names_the_file_and_leaves_no_partial_log(tmp_path: Path):
    out = tmp_path / "cmp"
    done = usv(["compare", "--maneuver", "speed-step", "--duration", "60", "--out", str(out)], file_limit=200 * 1024)
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    error = [line for line in done.stderr.splitlines() if line.startswith("usv-mujoco: error:")]
    assert len(error) == 1 and "File too large" in error[0] and str(out) in error[0], done.stderr
    assert not out.exists()  # 15001 rows do not fit: no half mujoco.csv, no temporary file, no empty folder


def test_convert_beyond_the_file_size_limit_names_the_file_and_leaves_no_partial_set(tmp_path: Path):
    """The meshes, the sidecar and the MJCF appear together or not at all (a failed mesh used to leave the
    meshes before it in assets/ and no MJCF)."""
    source = Path(__file__).resolve().parents[1] / "models" / "wamv" / "wamv.urdf.xacro"
    out = tmp_path / "boat" / "wamv.xml"
    done = usv(["convert", str(source), "-o", str(out)], file_limit=8 * 1024)  # deck.stl fits, pontoon.stl not
    assert_one_error_naming(done, out.parent / "assets" / "pontoon.stl", "File too large")
    assert not (tmp_path / "boat").exists()  # the folders it made are gone with the set


def test_convert_on_a_full_disk_leaves_no_partial_set(tmp_path: Path):
    """The staging copy fits (in the temporary folder); the disk of the output fills at pontoon.stl: deck.stl,
    written before it, used to stay in assets/ without any MJCF."""
    source = Path(__file__).resolve().parents[1] / "models" / "wamv" / "wamv.urdf.xacro"
    with small_tmpfs(tmp_path / "disk", size="24k") as disk:
        out = disk / "boat" / "wamv.xml"
        done = usv(["convert", str(source), "-o", str(out)])
        assert_one_error_naming(done, out.parent / "assets" / "pontoon.stl", "No space left on device")
        assert not list(disk.iterdir())  # no assets/, no sidecar, no MJCF, no folder


def test_identify_on_a_full_disk_names_the_file_and_leaves_no_partial_set(tmp_path: Path):
    """identified.json, identify.png and model/ appear together or not at all (a full disk used to leave
    identified.json and model/ with a line naming only the folder)."""
    log = tmp_path / "run"
    assert usv(["run", "--command", "left=0.6", "--command", "right=0.8", "--duration", "20", "--out", str(log),
                "--no-plots"]).returncode == 0  # fmt: skip
    with small_tmpfs(tmp_path / "disk", size="96k") as disk:
        out = disk / "id"
        done = usv(["identify", str(log / "log.csv"), "--fit", "x_u,n_r", "--equation-error-only", "--out", str(out)])
        assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
        error = [line for line in done.stderr.splitlines() if line.startswith("usv-mujoco: error:")]
        assert len(error) == 1 and f"cannot write {out}/" in error[0] and "No space left" in error[0], error
        assert not list(disk.iterdir())


def test_render_beyond_the_file_size_limit_fails_in_words_and_keeps_the_good_video(tmp_path: Path):
    """ffmpeg's failure at close was not checked: "wrote run.mp4", exit 0, a truncated video in place of a
    good earlier one. Now the file is read before it takes its name: one line naming it, the old one kept."""
    run = tmp_path / "run"
    assert usv(["run", "--speed", "1.5", "--duration", "2", "--out", str(run), "--no-plots"]).returncode == 0
    frames = ["--fps", "5", "--width", "160", "--height", "128"]
    good = usv(["render", str(run), *frames])
    if good.returncode != 0 and "OpenGL" in good.stderr:
        pytest.skip(f"no offscreen rendering here: {good.stderr.strip()}")
    assert good.returncode == 0, good.stderr
    before = (run / "run.mp4").read_bytes()
    done = usv(["render", str(run), *frames], file_limit=len(before) // 2)
    assert_one_error_naming(done, run / "run.mp4", "incomplete MP4")
    assert (run / "run.mp4").read_bytes() == before
    assert sorted(p.name for p in run.iterdir() if p.name.startswith(".")) == []  # no temporary left
