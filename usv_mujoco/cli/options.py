"""Command-line options and their parsing, shared by ``run``, ``compare``, ``view`` and ``bench``.

Each option shared by several sub-commands is defined here once, with one
default; each parser turns a flag's text into a validated value or raises
:class:`usv_mujoco.errors.UsvError` with one line naming the flag and the
valid range. Angles on the command line are degrees.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

from usv_mujoco.cli.signals import info, one_line, warn
from usv_mujoco.errors import UsvError
from usv_mujoco.io.numbers import parse_decimal, parse_decimal_int
from usv_mujoco.physics.values import DEFAULT_SEED
from usv_mujoco.runs.scenario_parts import DEFAULT_MODEL

__all__ = [
    "ArgumentParser",
    "add_environment_args",
    "add_model_args",
    "build_environment",
    "check_out_dir",
    "flag_names",
    "info",
    "int_at_least",
    "load_from_args",
    "make_out_dir",
    "one_line",
    "parse_current",
    "parse_floats",
    "parse_named_values",
    "parse_waves",
    "parse_wind",
    "positive_int",
    "seed_int",
    "warn",
]


def parse_floats(text: str, what: str, n_min: int, n_max: int) -> list[float]:
    parts = [p.strip() for p in text.split(",")]
    if not n_min <= len(parts) <= n_max:
        raise UsvError(
            f"{what} expects {n_min}{'-' + str(n_max) if n_max != n_min else ''} comma-separated numbers, got {text!r}"
        )
    values = []
    for p in parts:
        try:
            v = parse_decimal(p)
        except ValueError:
            raise UsvError(f"{what}: {p!r} is not a number (in {text!r})") from None
        if not math.isfinite(v):
            raise UsvError(f"{what}: values must be finite, got {p!r}")
        values.append(v)
    return values


def parse_named_values(items: Sequence[str] | None, what: str) -> dict[str, float]:
    """``NAME=VALUE`` items (a repeatable flag ``what``) → {name: value}; a name given twice is refused (the
    last one silently winning would drop the first)."""
    out: dict[str, float] = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise UsvError(f"{what} expects NAME=VALUE, got {item!r}")
        try:
            v = parse_decimal(value)
        except ValueError:
            raise UsvError(f"{what} {name}: {value!r} is not a number") from None
        if not math.isfinite(v):
            raise UsvError(f"{what} {name}: value must be finite, got {value!r}")
        if name.strip() in out:
            raise UsvError(f"{what} {name.strip()} is given twice ({out[name.strip()]:g} and {v:g}): give it once")
        out[name.strip()] = v
    return out


def parse_wind(text: str | None):
    """``--wind SPEED,DIR_DEG[,GAIN,TAU]`` → :class:`~usv_mujoco.physics.values.Wind` (validated; the
    direction converted to radians), or None."""
    from usv_mujoco.angles import radians_from_file
    from usv_mujoco.physics.values import Wind

    if text is None:
        return None
    v = parse_floats(text, "--wind SPEED,DIR_DEG[,GAIN,TAU]", 2, 4)
    if len(v) == 3:
        raise UsvError("--wind expects SPEED,DIR_DEG or SPEED,DIR_DEG,GAIN,TAU")
    return Wind(v[0], radians_from_file("--wind DIR_DEG", v[1]), *v[2:])


def parse_waves(text: str | None):
    """``--waves PERIOD,GAIN[,DIR_DEG]`` → :class:`~usv_mujoco.physics.values.Waves` (validated), or None."""
    from usv_mujoco.angles import radians_from_file
    from usv_mujoco.physics.values import Waves

    if text is None:
        return None
    v = parse_floats(text, "--waves PERIOD,GAIN[,DIR_DEG]", 2, 3)
    return Waves(period=v[0], gain=v[1], direction=radians_from_file("--waves DIR_DEG", v[2] if len(v) > 2 else 0.0))


def parse_current(text: str | None):
    """``--current SPEED,DIR_DEG`` → :class:`~usv_mujoco.physics.values.Current` (validated), or None."""
    from usv_mujoco.angles import radians_from_file
    from usv_mujoco.physics.values import Current

    if text is None:
        return None
    v = parse_floats(text, "--current SPEED,DIR_DEG", 2, 2)
    return Current(v[0], radians_from_file("--current DIR_DEG", v[1]))


def check_out_dir(path: str | Path) -> Path:
    """Make sure ``path`` is, or can be created as, a writable folder (before any work).

    Leaves the file system as it was: folders created for the check are
    removed again, so bad input rejected later leaves no output behind. The
    command creates the folder when it writes (:func:`make_out_dir`).
    """
    if not str(path).strip():
        raise UsvError("--out must name a folder, got an empty string")
    path = Path(path)
    if path.is_symlink() and not path.exists():
        raise UsvError(f"--out {path} is a symlink to {os.readlink(path)}, which does not exist")
    missing = []
    probe = path
    while not probe.exists() and not probe.is_symlink() and probe != probe.parent:
        missing.append(probe)
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        if probe == path:
            raise UsvError(f"--out {path} is a file, not a folder")
        raise UsvError(f"cannot create output folder {path}: {probe} is a file, not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsvError(f"cannot create output folder {path}: {exc.strerror}") from None
    try:
        fd, tmp = tempfile.mkstemp(dir=path, prefix=".write-test-")
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise UsvError(f"output folder {path} is not writable: {exc.strerror}") from None
    finally:
        for folder in missing:  # deepest first
            try:
                folder.rmdir()
            except OSError:
                break
    return path


def make_out_dir(path: Path) -> Path:
    """Create the output folder (checked before by :func:`check_out_dir`)."""
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsvError(f"cannot create output folder {path}: {exc.strerror}") from None
    return path


@contextlib.contextmanager
def output_folder(path: Path):
    """Create the output folder for a command's writes; if they fail, a folder this created is removed
    again when it is empty (a full disk leaves no empty folder behind)."""
    created = not path.exists()
    make_out_dir(path)
    try:
        yield path
    except BaseException:
        if created:
            with contextlib.suppress(OSError):
                path.rmdir()  # only when empty
        raise


class ArgumentParser(argparse.ArgumentParser):
    """argparse with usage errors as one ``usv-mujoco: error:`` line (exit status 2)."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"usv-mujoco: error: {message} (see '{self.prog} --help')\n")


def int_at_least(minimum: int):
    """argparse type: an integer >= ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = parse_decimal_int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {text!r}")
        return value

    return parse


positive_int = int_at_least(1)
seed_int = int_at_least(0)


def add_model_args(p: argparse.ArgumentParser, default: str | None = DEFAULT_MODEL) -> None:
    """--model, --package, --arg; ``default=None`` lets a scenario file choose the model."""
    p.add_argument(
        "--model",
        default=default,
        help="built-in model name (wamv) or a path to an MJCF .xml written by 'convert' or a .xacro/.urdf "
        "description (converted on the fly); default: " + DEFAULT_MODEL,
    )
    p.add_argument(
        "--package",
        action="append",
        default=[],
        metavar="NAME=DIR",
        help="ROS package location for $(find NAME) and package://NAME (repeatable)",
    )
    p.add_argument("--arg", action="append", default=[], metavar="K=V", help="xacro argument (repeatable)")


def add_environment_args(p: argparse.ArgumentParser, seed_default: int | None = DEFAULT_SEED) -> None:
    """--wind, --waves, --current, --seed; ``seed_default=None`` lets a scenario file choose the seed."""
    p.add_argument(
        "--wind",
        metavar="SPEED,DIR_DEG[,GAIN,TAU]",
        help="mean wind SPEED [m/s, 0-60] blowing towards DIR_DEG [deg, ENU from +x], optional gusts: "
        "Ornstein-Uhlenbeck standard deviation GAIN [m/s, 0-30] and correlation time TAU [s, > 0]; "
        "e.g. 5,90 or 5,90,1,2",
    )
    p.add_argument(
        "--waves",
        metavar="PERIOD,GAIN[,DIR_DEG]",
        help="Pierson-Moskowitz waves: peak PERIOD [s, 0.1-60], amplitude GAIN [-, 0-20; 1 = the spectrum's "
        "amplitudes], travel direction DIR_DEG [deg, default 0]; e.g. 5,0.3",
    )
    p.add_argument(
        "--current", metavar="SPEED,DIR_DEG", help="uniform current SPEED [m/s, 0-10] flowing towards DIR_DEG [deg]"
    )
    p.add_argument(
        "--seed",
        type=seed_int,
        default=seed_default,
        help="seed (integer >= 0) of the gusts and wave phases: the same seed gives the same run "
        f"(default {DEFAULT_SEED})",
    )


def build_environment(args):
    """The :class:`~usv_mujoco.physics.values.Environment` of the environment flags."""
    from usv_mujoco.physics.values import Environment

    return Environment(
        wind=parse_wind(args.wind), waves=parse_waves(args.waves), current=parse_current(args.current), seed=args.seed
    )


def load_from_args(args):
    from usv_mujoco.description.load import load_vessel
    from usv_mujoco.description.packages import parse_package_mappings
    from usv_mujoco.description.xacro_expand import parse_xacro_args

    return load_vessel(args.model, parse_package_mappings(args.package), parse_xacro_args(args.arg))


#: scenario field → the flag that sets it, for error messages about command-line values
FLAG_OF_FIELD = {"command:": "--command:", "angle:": "--angle:", "control_period ": "--control-period "}


def flag_names(message: str) -> str:
    """An error about a scenario field, reworded with the flag a command-line user typed."""
    for field_name, flag in FLAG_OF_FIELD.items():
        if message.startswith(field_name):
            return flag + message[len(field_name) :]
    return message


def write_outputs_and_plots(result, out: Path, stop, helper, outputs, plots: bool, extra=None) -> None:
    """``outputs()`` (the command's other files) and, when ``plots``, the run's plots and ``extra`` ones
    (:func:`usv_mujoco.runs.outputs.write_plots`; the files written while the helper draws), saying so in one
    line when a second signal skipped the plots."""
    if not plots:
        outputs()
        return
    from usv_mujoco.runs.outputs import write_plots

    if not write_plots(result, out, stop, helper, extra, outputs):
        info(f"plots skipped (interrupted again); log.csv and summary.json are complete in {out}")


#: slack on the start time of a command's writes [ns]: the file system stamps files with a coarse clock (a tick
#: of up to ~10 ms behind the precise one), so a file written just after the start may carry an earlier stamp
WRITE_STAMP_SLACK_NS = 50_000_000


def written_since(folder: Path, since_ns: int) -> list[Path]:
    """The files under ``folder`` (recursively) modified at or after ``since_ns`` (``time.time_ns()``): the data
    files in the order they were written, then the figures (PNG) by name, since the plot helper draws them in
    parallel and the order they finish in varies from run to run; the writer's hidden temporary files left
    out. Files of another process (the plot helper) count too: the list is read from the file system, not kept
    by the writer."""
    found = []
    for path in folder.rglob("*"):
        if path.name.startswith(".") or not path.is_file() or path.is_symlink():
            continue
        stamp = path.stat().st_mtime_ns
        if stamp >= since_ns - WRITE_STAMP_SLACK_NS:
            figure = path.suffix.lower() == ".png"
            found.append((figure, 0 if figure else stamp, str(path.relative_to(folder)), path))
    return [path for *_, path in sorted(found)]


def wrote_line(folder: Path, since_ns: int) -> str:
    """``wrote N files in FOLDER: a, b, sub/ (k files), ...``: everything a command wrote in ``folder`` since
    ``since_ns``, each subfolder as one entry with its count (a command's last line names all it wrote)."""
    entries: dict[str, int] = {}
    files = written_since(folder, since_ns)
    for path in files:
        top = path.relative_to(folder).parts
        key = top[0] + ("/" if len(top) > 1 else "")
        entries[key] = entries.get(key, 0) + 1
    if not files:
        return f"wrote nothing in {folder}"
    names = [k if not k.endswith("/") else f"{k} ({n} file{'s' if n > 1 else ''})" for k, n in entries.items()]
    return f"wrote {len(files)} file{'s' if len(files) > 1 else ''} in {folder}: {', '.join(names)}"
