"""``usv-mujoco convert`` on the command line: bad input, --check, --json, --package, --arg.

Bad input runs the real entry point as a subprocess (``python -m usv_mujoco``)
so that stray prints, log records and tracebacks on stderr are caught; the
processes are started together to keep the suite fast.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from usv_mujoco.__main__ import command_line as main

#: case → (file to derive from, text to replace, replacement); None: a description that does not exist.
BAD_INPUTS = {
    "missing_file": None,
    "malformed_xml": (
        "wamv.urdf.xacro",
        '<robot xmlns:xacro="http://ros.org/wiki/xacro" name="wamv">',
        '<robot xmlns:xacro="http://ros.org/wiki/xacro" name="wamv"',
    ),
    "unknown_package": (
        "wamv.urdf.xacro",
        'filename="wamv_macros.xacro"',
        'filename="$(find no_such_package)/wamv_macros.xacro"',
    ),
    "missing_mesh": ("wamv.urdf.xacro", "assets/deck.stl", "assets/no_such_deck.stl"),
    "not_a_number": ("wamv.urdf.xacro", "<xU>51.3</xU>", "<xU>abc</xU>"),
    "negative_mass": ("wamv_macros.xacro", '<mass value="23.5"/>', '<mass value="-23.5"/>'),
    "negative_inertia": ("wamv.urdf.xacro", 'ixx="120.0"', 'ixx="-120.0"'),
}

#: what each error line must say (besides the common prefix)
EXPECTED = {
    "missing_file": "description file not found: ",
    "malformed_xml": "malformed XML in ",
    "unknown_package": "unknown ROS package 'no_such_package'",
    "missing_mesh": "mesh file not found: ",
    "not_a_number": "<xU> must be a number, got 'abc'",
    "negative_mass": "mass must be >= 0, got -23.5",
    "negative_inertia": "inertia diagonal must be >= 0",
}


def cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "usv_mujoco", "convert", *args]


@pytest.fixture(scope="module")
def bad_runs(tmp_path_factory: pytest.TempPathFactory, wamv_dir: Path) -> dict:
    """Run every bad input at once; case → (returncode, stdout, stderr, output folder)."""
    root = tmp_path_factory.mktemp("bad_inputs")
    procs = {}
    for case, edit in BAD_INPUTS.items():
        src = root / case / "src"
        shutil.copytree(wamv_dir, src, ignore=shutil.ignore_patterns("*.xml", "*.json", "*.py"))
        entry = src / "wamv.urdf.xacro"
        if edit is None:
            entry = src / "no_such_description.urdf.xacro"
        else:
            name, old, new = edit
            text = (src / name).read_text()
            assert old in text, f"{case}: the model no longer contains {old!r}"
            (src / name).write_text(text.replace(old, new, 1))
        out = root / case / "out"
        procs[case] = (
            subprocess.Popen(
                cli(str(entry), "-o", str(out / "wamv.xml")),
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
            ),
            out,
        )
    runs = {}
    for case, (proc, out) in procs.items():
        stdout, stderr = proc.communicate(timeout=120)
        runs[case] = (proc.returncode, stdout, stderr, out)
    return runs


@pytest.mark.parametrize("case", list(BAD_INPUTS))
def test_bad_input_is_one_line_exit_2_and_no_output(bad_runs: dict, case: str) -> None:
    returncode, stdout, stderr, out = bad_runs[case]
    assert returncode == 2, stderr
    assert "Traceback" not in stderr
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("usv-mujoco: error: ")
    assert EXPECTED[case] in lines[0]
    assert stdout == ""
    assert not out.exists(), f"partial output left in {out}"


def test_convert_without_source(capsys: pytest.CaptureFixture) -> None:
    assert main(["convert"]) == 2
    assert capsys.readouterr().err == "usv-mujoco: error: convert needs a XACRO or URDF file (or --check)\n"


def test_check_passes_on_the_committed_models(capsys: pytest.CaptureFixture) -> None:
    assert main(["convert", "--check"]) == 0
    assert capsys.readouterr().out == "models/ is up to date with the pipeline\n"


def test_check_as_a_subprocess() -> None:
    done = subprocess.run(cli("--check"), capture_output=True, text=True, timeout=120, check=False)
    assert (done.returncode, done.stdout, done.stderr) == (
        0,
        "models/ is up to date with the pipeline\n",
        "",
    )


@pytest.mark.parametrize(
    ("name", "old", "new", "differs"),
    [
        ("wamv.xml", "<mujoco", "<!-- edited -->\n<mujoco", "wamv.xml"),
        ("wamv.params.json", '"x_u": 51.3', '"x_u": 51.4', "wamv.params.json"),
        ("wamv.urdf.xacro", 'default="180.0"', 'default="181.0"', "wamv.xml"),
    ],
)
def test_check_fails_when_a_committed_file_is_altered(
    monkeypatch: pytest.MonkeyPatch,
    tmp_path: Path,
    wamv_dir: Path,
    capsys: pytest.CaptureFixture,
    *,
    name: str,
    old: str,
    new: str,
    differs: str,
) -> None:
    models = tmp_path / "models"
    shutil.copytree(wamv_dir, models / "wamv")
    path = models / "wamv" / name
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    monkeypatch.setattr("usv_mujoco.models.MODELS_DIR", models)
    assert main(["convert", "--check"]) == 1
    out = capsys.readouterr().out
    assert f"models/wamv/{differs} differs from what the pipeline generates" in out
    assert "up to date" not in out


def test_json_summary(tmp_path: Path, wamv_dir: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "wamv.xml"
    assert main(["convert", str(wamv_dir / "wamv.urdf.xacro"), "-o", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["mjcf"] == str(out)
    assert summary["total_mass"] == pytest.approx(180 + 2 * 23.5 + 2 * 15 + 2 * 0.5)
    assert [t["name"] for t in summary["thrusters"]] == ["left", "right"]
    assert summary["thrusters"][0]["position"] == pytest.approx([-2.652, 1.027, -0.191], abs=5e-3)


def test_without_o_everything_goes_in_a_folder_of_its_own_and_is_listed(
    tmp_path: Path, wamv_dir: Path, capsys: pytest.CaptureFixture, monkeypatch: pytest.MonkeyPatch, lists_every_file
) -> None:
    """No -o: ./wamv/wamv.xml with its sidecar and assets/ beside it, nothing else in the current folder (the
    meshes used to land in ./assets), and the last line names every file written."""
    monkeypatch.chdir(tmp_path)
    assert main(["convert", str(wamv_dir / "wamv.urdf.xacro")]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["wamv"]
    assert (tmp_path / "wamv" / "wamv.xml").is_file() and (tmp_path / "wamv" / "wamv.params.json").is_file()
    lists_every_file(capsys.readouterr().out.splitlines()[-1], tmp_path / "wamv")


def test_package_and_arg_options(vrx1_xacro: Path, vrx_dir: Path, tmp_path: Path, capsys) -> None:
    line = vrx_dir / "vrx1_gazebo_classic"
    argv = [
        "convert",
        str(vrx1_xacro),
        "-o",
        str(tmp_path / "t.xml"),
        "--json",
        "--arg",
        "thruster_config:=T",
    ]
    for pkg in ("wamv_gazebo", "wamv_description"):
        argv += ["--package", f"{pkg}={line / pkg}"]
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    assert [t["name"] for t in summary["thrusters"]] == ["left", "right", "lateral"]


def test_bad_package_option_is_one_line(capsys: pytest.CaptureFixture, wamv_dir: Path, tmp_path: Path) -> None:
    assert (
        main(
            [
                "convert",
                str(wamv_dir / "wamv.urdf.xacro"),
                "-o",
                str(tmp_path / "x.xml"),
                "--package",
                "nodir",
            ]
        )
        == 2
    )
    assert capsys.readouterr().err == "usv-mujoco: error: --package expects NAME=DIR, got 'nodir'\n"
    assert not (tmp_path / "x.xml").exists()


def test_an_implausibly_light_model_converts_with_a_warning_and_run_refuses_it(
    tmp_path: Path, wamv_dir: Path, capfd: pytest.CaptureFixture
) -> None:
    import re

    copy = tmp_path / "light"
    shutil.copytree(wamv_dir, copy, ignore=shutil.ignore_patterns("*.xml", "*.json", "*.py"))
    for f in copy.glob("*.xacro"):
        f.write_text(re.sub(r'<mass value="[^"]*"/>', '<mass value="1e-9"/>', f.read_text()))
    out = tmp_path / "out" / "light.xml"
    assert main(["convert", str(copy / "wamv.urdf.xacro"), "-o", str(out)]) == 0
    err = capfd.readouterr().err
    assert "usv-mujoco: warning: the vessel's mass (" in err and "'run' will refuse it" in err
    status = main(["run", "--model", str(out), "--duration", "0.1", "--out", str(tmp_path / "r"), "--no-progress"])
    err = capfd.readouterr().err
    assert status == 2 and "is implausibly small for its hull" in err and "reserve buoyancy" in err


def test_convert_regenerates_its_own_outputs_and_refuses_foreign_files(
    tmp_path: Path, wamv_dir: Path, capfd: pytest.CaptureFixture
) -> None:
    source = str(wamv_dir / "wamv.urdf.xacro")
    out = tmp_path / "out" / "boat.xml"
    assert main(["convert", source, "-o", str(out)]) == 0
    assert main(["convert", source, "-o", str(out)]) == 0  # its own outputs: regenerated
    capfd.readouterr()
    foreign = tmp_path / "notes.xml"
    foreign.write_text("<my>notes</my>\n")
    assert main(["convert", source, "-o", str(foreign)]) == 2
    err = capfd.readouterr().err
    assert "notes.xml exists and was not written by usv-mujoco convert; --force replaces it" in err
    assert foreign.read_text() == "<my>notes</my>\n"
    assert main(["convert", source, "-o", str(foreign), "--force"]) == 0
    mesh = next((tmp_path / "out" / "assets").iterdir())
    fresh = tmp_path / "fresh" / "boat.xml"
    (fresh.parent / "assets").mkdir(parents=True)
    (fresh.parent / "assets" / mesh.name).write_bytes(b"someone else's mesh")
    assert main(["convert", source, "-o", str(fresh)]) == 2
    assert "is not a mesh of an earlier conversion" in capfd.readouterr().err
    assert (fresh.parent / "assets" / mesh.name).read_bytes() == b"someone else's mesh"
    assert not fresh.exists()


def test_convert_refuses_a_dangling_symlink_folder(tmp_path: Path, wamv_dir: Path, capfd) -> None:
    link = tmp_path / "link"
    link.symlink_to(tmp_path / "elsewhere" / "deep")
    status = main(["convert", str(wamv_dir / "wamv.urdf.xacro"), "-o", str(link / "boat.xml")])
    assert status == 2 and "is a symlink to" in capfd.readouterr().err
    assert not (tmp_path / "elsewhere").exists()


@pytest.mark.parametrize("force", [[], ["--force"]], ids=["plain", "force"])
def test_convert_never_writes_meshes_through_a_linked_assets_folder(
    tmp_path: Path, wamv_dir: Path, capfd, force: list[str]
) -> None:
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = tmp_path / "out" / "boat.xml"
    out.parent.mkdir()
    (out.parent / "assets").symlink_to(elsewhere)
    assert main(["convert", str(wamv_dir / "wamv.urdf.xacro"), "-o", str(out), *force]) == 2
    assert "assets is a symbolic link" in capfd.readouterr().err
    assert not list(elsewhere.iterdir()) and sorted(p.name for p in out.parent.iterdir()) == ["assets"]
