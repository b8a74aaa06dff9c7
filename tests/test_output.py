"""The one output writer: atomic, never through a planted symlink, honours the umask; every command uses it."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from usv_mujoco.io.output import atomic_write, write_text


def victim_files(tmp_path: Path, names: list[str]) -> dict[str, Path]:
    """A 'victim' file per output name, outside the output folder, with known content."""
    victims = tmp_path / "victims"
    victims.mkdir()
    out = {}
    for name in names:
        v = victims / name
        v.write_text("precious\n")
        out[name] = v
    return out


def plant(out: Path, victims: dict[str, Path]) -> None:
    out.mkdir(parents=True, exist_ok=True)
    for name, target in victims.items():
        (out / name).symlink_to(target)


def assert_safe(out: Path, victims: dict[str, Path]) -> None:
    for name, target in victims.items():
        assert target.read_text() == "precious\n", f"{name} was written through the planted link"
        assert (out / name).is_file() and not (out / name).is_symlink(), name
    assert not [p.name for p in out.iterdir() if p.name.endswith(".tmp")]


def test_a_planted_symlink_is_replaced_not_followed(tmp_path: Path):
    victims = victim_files(tmp_path, ["a.txt"])
    plant(tmp_path / "out", victims)
    write_text(tmp_path / "out" / "a.txt", "new\n")
    assert_safe(tmp_path / "out", victims)
    assert (tmp_path / "out" / "a.txt").read_text() == "new\n"


def test_files_honour_the_umask(tmp_path: Path):
    old = os.umask(0o022)
    try:
        write_text(tmp_path / "f.txt", "x")
        os.umask(0o077)
        write_text(tmp_path / "g.txt", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "f.txt").stat().st_mode) == 0o644
    assert stat.S_IMODE((tmp_path / "g.txt").stat().st_mode) == 0o600


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path: Path):
    path = tmp_path / "keep.txt"
    path.write_text("old\n")

    def broken(fh):
        fh.write(b"half")
        raise RuntimeError("disk on fire")

    with pytest.raises(RuntimeError):
        atomic_write(path, broken)
    assert path.read_text() == "old\n" and sorted(p.name for p in tmp_path.iterdir()) == ["keep.txt"]


def test_an_unwritable_destination_names_the_path(tmp_path: Path):
    with pytest.raises(OSError) as err:
        write_text(tmp_path / "no" / "such" / "folder" / "x.txt", "x")
    assert "x.txt" in str(err.value.filename)


RUN_OUTPUTS = ["log.csv", "summary.json", "scenario.toml", "track.png", "speeds.png", "attitude.png", "thrust.png",
               "scope.png"]  # fmt: skip


def test_run_never_writes_through_planted_symlinks(tmp_path: Path, run_cli):
    out = tmp_path / "out"
    victims = victim_files(tmp_path, RUN_OUTPUTS)
    plant(out, victims)
    r = run_cli("run", "--speed", "1", "--duration", "1", "--out", str(out), "--no-progress")
    assert r.returncode == 0, r.stderr
    assert_safe(out, victims)


def test_compare_never_writes_through_planted_symlinks(tmp_path: Path, run_cli):
    out = tmp_path / "cmp"
    names = ["mujoco.csv", "fossen3dof.csv", "comparison.png", "metrics.json"]
    victims = victim_files(tmp_path, names)
    plant(out, victims)
    r = run_cli("compare", "--maneuver", "speed-step", "--duration", "3", "--out", str(out), "--no-progress")
    assert r.returncode == 0, r.stderr
    assert_safe(out, victims)


def test_a_set_of_files_appears_whole_or_not_at_all(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """write_files: a failure at the second file's fsync (its files are synced on several threads) leaves none
    of the set and no folder it made; a link below the output folder is refused, the output folder itself may
    be the user's link."""
    from usv_mujoco.io import output

    root = tmp_path / "out"
    files = {root / "assets" / "a.stl": b"a", root / "assets" / "b.stl": b"b", root / "boat.xml": b"<mujoco/>"}
    real_fsync, calls = os.fsync, []

    def failing_fsync(fd: int) -> None:
        calls.append(fd)
        if "b.stl" in os.readlink(f"/proc/self/fd/{fd}"):  # its temporary file's name holds the target's
            raise OSError(28, "No space left on device")
        real_fsync(fd)

    monkeypatch.setattr(output.os, "fsync", failing_fsync)
    with pytest.raises(OSError, match="No space left") as info:
        output.write_files(root, files)
    assert info.value.filename == str(root / "assets" / "b.stl")
    assert not root.exists()
    monkeypatch.setattr(output.os, "fsync", real_fsync)
    linked = tmp_path / "linked"
    linked.symlink_to(tmp_path / "real", target_is_directory=True)
    (tmp_path / "real").mkdir()
    written = output.write_files(linked, {linked / k.relative_to(root): v for k, v in files.items()})
    assert [p.read_bytes() for p in written] == list(files.values())
    (tmp_path / "real" / "assets").rename(tmp_path / "moved")
    (tmp_path / "real" / "assets").symlink_to(tmp_path / "moved")
    with pytest.raises(OSError, match="symbolic link"):
        output.write_files(linked, {linked / "assets" / "c.stl": b"c"})
    assert sorted(p.name for p in (tmp_path / "moved").iterdir()) == ["a.stl", "b.stl"]


def test_glyphs_the_font_lacks_are_one_warning_naming_them(tmp_path: Path):
    """matplotlib warned once per missing glyph with its source line; now one UsvWarning per process names
    the characters, and a second figure with them says nothing more."""
    import warnings

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from usv_mujoco.errors import UsvWarning
    from usv_mujoco.io import output

    monkey = "\u6d4b\u8bd5 \u2f00"  # two CJK ideographs and a Kangxi radical: not in DejaVu Sans
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for name in ("a.png", "b.png"):
            fig = plt.figure()
            fig.suptitle(f"run {monkey}")
            output.save_figure(fig, tmp_path / name)
    assert [type(w.message) for w in caught] == [UsvWarning], [str(w.message) for w in caught]
    assert "no glyph for \u6d4b, \u8bd5, \u2f00" in str(caught[0].message)


@pytest.mark.parametrize("command", ["compare", "run --rosbag"])
def test_a_folder_planted_as_a_link_inside_out_is_refused_not_written_through(tmp_path: Path, capfd, command: str):
    """compare wrote a maneuver's logs and plot through a link planted at its folder's name; run --rosbag
    failed with 'Cannot call rmtree on a symbolic link'. Both refuse the link in one line, nothing elsewhere."""
    from usv_mujoco.__main__ import command_line as main

    out, elsewhere = tmp_path / "out", tmp_path / "elsewhere"
    out.mkdir(), elsewhere.mkdir()
    name = "speed-step" if command == "compare" else "rosbag"
    (out / name).symlink_to(elsewhere, target_is_directory=True)
    args = ["compare", "--maneuver", "all"] if command == "compare" else ["run", "--rosbag", "--no-plots"]
    assert main([*args, "--duration", "1", "--out", str(out), "--no-progress"]) == 2
    err = capfd.readouterr().err
    assert err.count("usv-mujoco: error:") == 1 and "symbolic link" in err and "refused" in err, err
    assert not list(elsewhere.iterdir())
