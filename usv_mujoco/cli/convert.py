"""``usv-mujoco convert``: a xacro/URDF description → MJCF, its parameter sidecar and mesh assets
(:mod:`usv_mujoco.description.convert`); ``--check``: is ``models/`` what the pipeline generates?"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from usv_mujoco.cli.options import warn, wrote_line
from usv_mujoco.errors import UsvError

__all__ = ["cmd_convert", "register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "convert",
        help="xacro/URDF description -> MJCF + parameters",
        description="Expand a xacro (or read a URDF), fuse the links into one hull body, write MJCF, "
        "its parameter sidecar (X.params.json) and mesh assets.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  usv-mujoco convert models/wamv/wamv.urdf.xacro -o models/wamv/wamv.xml\n"
        "  usv-mujoco convert ../shared/vrx_wamv/vrx2_jazzy/wamv_gazebo/urdf/wamv_gazebo.urdf.xacro \\\n"
        "      -o vrx2/wamv.xml --json\n"
        "  usv-mujoco convert --check   # is models/ what the pipeline generates?",
    )
    p.add_argument("source", nargs="?", help="the .xacro or .urdf description")
    p.add_argument(
        "-o",
        "--output",
        metavar="FILE.xml",
        help="output MJCF path; its parameter sidecar (FILE.params.json) and the meshes (assets/) are written "
        "beside it, in its folder (default: ./NAME/NAME.xml, a folder of its own, NAME the source's name "
        "before its first dot)",
    )
    p.add_argument(
        "--package", action="append", default=[], metavar="NAME=DIR", help="ROS package location (repeatable)"
    )
    p.add_argument("--arg", action="append", default=[], metavar="K=V", help="xacro argument (repeatable)")
    p.add_argument("--json", action="store_true", help="print the conversion summary as JSON")
    p.add_argument(
        "--check",
        action="store_true",
        help="regenerate the built-in models into a temp folder; exit 1 if the committed files differ",
    )
    p.add_argument(
        "--collada-up-axis",
        action="store_true",
        help="rotate Collada meshes by their <up_axis> (Y_UP/X_UP -> z up). Off by default: Gazebo ignores the "
        "tag and the VRX Y_UP meshes (sensor posts) are laid out for that; <unit meter> is always applied",
    )
    p.add_argument(
        "--force",
        action="store_true",
        help="replace existing files that an earlier conversion did not write (the MJCF, its sidecar, meshes in "
        "assets/); without it they are refused, and convert's own earlier outputs are regenerated",
    )
    p.set_defaults(func=cmd_convert)


def cmd_convert(args) -> int:
    from usv_mujoco.description.convert import convert_description
    from usv_mujoco.description.packages import parse_package_mappings
    from usv_mujoco.description.xacro_expand import parse_xacro_args

    if args.check:
        return check_builtin()
    if args.source is None:
        raise UsvError("convert needs a XACRO or URDF file (or --check)")
    source = Path(args.source)
    name = source.name.split(".")[0]
    output = Path(args.output) if args.output else Path.cwd() / name / f"{name}.xml"  # assets/ never in ./
    since = time.time_ns()  # what is written from now on is listed at the end
    result = convert_description(
        source,
        output,
        parse_package_mappings(args.package),
        parse_xacro_args(args.arg),
        collada_up_axis=args.collada_up_axis,
        force=args.force,
    )
    from usv_mujoco.description.model import vessel_from_mjcf

    vessel = vessel_from_mjcf(result.mjcf_path, result.params)
    from usv_mujoco.physics.hydrostatics import MIN_MASS_FRACTION, carrying_capacity

    capacity = carrying_capacity(vessel.params.buoyancy, vessel.gravity)
    if not MIN_MASS_FRACTION * capacity <= vessel.mass < capacity:
        warn(
            f"the vessel's mass ({vessel.mass:.3g} kg) is outside what its hull can float "
            f"({MIN_MASS_FRACTION * capacity:.3g} to {capacity:.1f} kg); 'run' will refuse it: check the <mass> "
            "values of the description"
        )
    summary = conversion_summary(result, vessel)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"converted {source}: {summary['total_mass']:.1f} kg, CoM {fmt3(result.com)} m")
        for t in summary["thrusters"]:
            print(
                f"  thruster {t['name']}: site {t['site']} at {fmt3(t['position'])} m, {t['mapping']}, "
                f"{t['max_reverse']:.1f} .. {t['max_forward']:.1f} N"
            )
        print(wrote_line(result.mjcf_path.parent, since))
    return 0


def fmt3(v) -> str:
    return "(" + ", ".join(f"{c:.3f}" for c in v) + ")"


def conversion_summary(result, vessel) -> dict:
    from dataclasses import asdict

    p = result.params
    return {
        "mjcf": str(result.mjcf_path),
        "params": str(result.params_path),
        "total_mass": vessel.mass,
        "com": list(result.com),
        "thrusters": [
            {
                "name": t.name,
                "site": f"thruster_{t.name}",
                "position": list(vessel.site_position(f"thruster_{t.name}")),
                "pivot": list(t.pivot),
                "direction": list(t.direction),
                "mapping": t.mapping.kind,
                "max_forward": t.mapping.max_forward,
                "max_reverse": t.mapping.max_reverse,
                "max_angle": t.max_angle,
            }
            for t in p.thrusters
        ],
        "hydrodynamics": asdict(p.hydrodynamics),
        "buoyancy": asdict(p.buoyancy),
        "wind": asdict(p.wind),
    }


def check_builtin() -> int:
    """Regenerate models/wamv into a temporary folder and compare byte by byte."""
    from usv_mujoco.description.convert import convert_description
    from usv_mujoco.models import MODELS_DIR

    status = 0
    for name in ("wamv",):
        folder = MODELS_DIR / name
        with tempfile.TemporaryDirectory() as tmp:
            tmp_dir = Path(tmp)
            # the description references its committed assets; copy them so the run is self-contained
            (tmp_dir / "assets").mkdir()
            for f in (folder / "assets").iterdir():
                (tmp_dir / "assets" / f.name).write_bytes(f.read_bytes())
            for f in folder.glob("*.xacro"):
                (tmp_dir / f.name).write_bytes(f.read_bytes())
            convert_description(tmp_dir / f"{name}.urdf.xacro", tmp_dir / f"{name}.xml")
            for rel in (
                f"{name}.xml",
                f"{name}.params.json",
                *[f"assets/{f.name}" for f in (tmp_dir / "assets").iterdir()],
            ):
                a, b = folder / rel, tmp_dir / rel
                if not a.is_file() or a.read_bytes() != b.read_bytes():
                    print(f"models/{name}/{rel} differs from what the pipeline generates")
                    status = 1
    if status == 0:
        print("models/ is up to date with the pipeline")
    return status
