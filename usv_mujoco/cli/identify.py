"""``usv-mujoco identify``: fit a boat's coefficients to a recorded run (usv_mujoco/analysis/identify.py)."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from usv_mujoco.io.numbers import decimal_float

EPILOG = """\
examples:
  usv-mujoco run --scenario sysid --out rec                   # the manoeuvres to record (180 s)
  usv-mujoco identify rec/log.csv --model wamv                # fit the damping (default --fit)
  usv-mujoco identify boat.csv --model wamv --columns t=time,x=east,y=north,yaw=heading,cmd_left=port,cmd_right=stbd
  usv-mujoco identify rec/log.csv --model wamv --fit damping,thrust --validate other/log.csv
  usv-mujoco run --scenario sysid --rosbag --out rec && usv-mujoco identify rec/rosbag
  usv-mujoco identify rec/sensors.csv                         # what the GPS and IMU measured
  usv-mujoco run --model identify-log/model/wamv.xml ...      # the identified boat

input (usv_mujoco/analysis/recording.py):
  - a CSV: time t [s]; position x, y [m, world ENU] or lat, lon [deg,
    WGS-84]; heading yaw [rad, ENU], yaw_deg [deg, ENU] or heading_deg [deg,
    compass: from north, clockwise]; a command cmd_<thruster> per thruster
    (the thrusters' own units) and angle_<thruster> [rad] if steered. A row's
    command is the one that acted over the interval ending at that row
    (usv-mujoco's log.csv). Other names: --columns ours=theirs,...
  - usv-mujoco's sensors.csv (run --sensors): position from the GPS fixes
    (the antenna's offset on the hull taken off), heading from the IMU; the
    commands from the log.csv beside it, or --commands FILE.
  - a ROS 2 bag (its folder, or its .mcap/.db3 file, bare too) or a ROS 1
    .bag with VRX's topics: NavSatFix on
    /wamv/sensors/gps/gps/fix, Imu on /wamv/sensors/imu/imu/data, Float64 on
    /wamv/thrusters/<thruster>/thrust and /pos (VRX 1's <thruster>_thrust_cmd
    found too); other topics: --columns gps=TOPIC,imu=TOPIC,cmd_left=TOPIC.
    usv-mujoco run --rosbag writes one.
Velocities are not needed. Samples are sorted, duplicates dropped, gaps over
1 s split the run, the rest is resampled to --dt; GPS-grade noise
(decimetres, a degree) is expected and filtered by the fit.

--fit names and groups (comma-separated, or 'all'): x_u x_uu y_v y_vv n_r n_rr
(the group 'damping', the default), x_dot_u y_dot_v n_dot_r ('added_mass'),
thrust_forward thrust_reverse ('thrust': thrust-curve factors), e.g. --fit
damping,thrust. Scaling the thrust, the damping and the total inertia by one
common factor leaves the track unchanged, so a fit of all three (--fit all) is
refused, naming the direction: fix one scale (--fit damping,added_mass with the
thrust curve from a bollard test, or --fit damping,thrust with the inertia known).

outputs (in --out): identified.json (values, sigma, 95 % intervals within the
bounds and the method that gave each, the description's values, correlations,
names the run does not pin down, warnings such as damping collapsed to 0 by a
wrong added mass, the prediction error), identify.png (recorded vs predicted
track and error), and model/: a copy of the model with the fitted coefficients (usv-mujoco run
--model OUT/model/<name>.xml).
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "identify",
        help="fit damping, added mass and thrust scales to a recorded run -> identified.json, model/",
        description="Fit the surge, sway and yaw coefficients of the 3-DOF model to a recorded run (equation "
        "error, then output error by multiple shooting), with uncertainties, and write the identified model.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=EPILOG,
    )
    p.add_argument("log", help="the recorded run: a CSV, a sensors.csv, a ROS 2 bag (its folder or its "
                   ".mcap/.db3 file) or a ROS 1 .bag")  # fmt: skip
    p.add_argument("--model", default="wamv", help="the description it starts from (mass, inertia, geometry)")
    p.add_argument(
        "--fit",
        default=None,
        help="coefficients or groups (damping, added_mass, thrust) to fit, comma-separated, or 'all' "
        "(default: damping)",
    )
    p.add_argument("--columns", default=None, metavar="NAME=COLUMN,...",
                   help="map our names to the CSV's columns (or a bag's topics)")  # fmt: skip
    p.add_argument("--commands", default=None, metavar="CSV",
                   help="for a sensors.csv: the log holding the commands (default: log.csv beside it)")  # fmt: skip
    p.add_argument("--dt", type=decimal_float, default=0.1, help="resampling step of the fitted log [s] (default 0.1)")
    p.add_argument("--position-noise", type=decimal_float, default=0.2, help="position noise sigma [m] (default 0.2)")
    p.add_argument(
        "--heading-noise-deg", type=decimal_float, default=0.5, help="heading noise sigma [deg] (default 0.5)"
    )
    p.add_argument("--equation-error-only", action="store_true", help="skip the output-error refinement (fast)")
    p.add_argument("--validate", default=None, metavar="LOG2",
                   help="predict this second log with the result (at its own sampling step, not --dt)")  # fmt: skip
    p.add_argument("--out", default=None, help="output folder (default ./identify-<log name>)")
    p.add_argument("--json", action="store_true", help="print identified.json on stdout")
    p.set_defaults(func=cmd_identify)


#: smallest resampling step of --dt [s]
MIN_DT = 1e-3
#: the least extent of a recorded track to be identified [m] (GPS noise is 0.2 m)
MIN_TRAVEL = 5.0


def cmd_identify(args) -> int:
    import math

    import numpy as np

    from usv_mujoco.analysis.identify import (
        fit_names,
        fit_track,
        parse_columns,
        read_at_own_sampling,
        read_track,
        validate,
    )
    from usv_mujoco.cli.options import check_out_dir, info, output_folder, wrote_line
    from usv_mujoco.description.load import load_vessel
    from usv_mujoco.errors import UsvError
    from usv_mujoco.io.output import write_files
    from usv_mujoco.runs.summary import clean_json
    from usv_mujoco.sensors.models import specs_from_mounts

    if not (MIN_DT <= args.dt <= 2.0):  # below 1 ms a long log resamples to more rows than memory holds
        raise UsvError(f"--dt must be in [{MIN_DT:g}, 2] s, got {args.dt}")
    for flag, value in (("--position-noise", args.position_noise), ("--heading-noise-deg", args.heading_noise_deg)):
        if not (value > 0 and math.isfinite(value)):
            raise UsvError(f"{flag} must be > 0, got {value}")
    names = fit_names(args.fit)
    log = Path(args.log)
    out = check_out_dir(args.out if args.out is not None else f"identify-{log.stem}")
    vessel = load_vessel(args.model)
    thrusters = [t.name for t in vessel.params.thrusters]
    columns = parse_columns(args.columns)
    sensors = specs_from_mounts(vessel.params.sensors)
    track = read_track(log, thrusters, columns, dt=args.dt, sensors=sensors, commands_from=args.commands)
    extent = max(float(np.hypot(np.ptp(p["x"]), np.ptp(p["y"]))) for p in track.pieces)  # noise does not add up
    if extent < MIN_TRAVEL:  # a boat at rest excites no coefficient: the fit has nothing to work on
        raise UsvError(f"the boat in {log} stays within {extent:.2f} m over {track.duration:.0f} s: nothing to "
                       "fit; record a run with speed steps and turns (usv-mujoco run --scenario sysid)")  # fmt: skip
    other = read_at_own_sampling(args.validate, thrusters, columns, sensors) if args.validate else None
    info(f"fitting {', '.join(names)} to {track.samples} samples ({track.duration:.0f} s) of {log}")
    fit = fit_track(track, vessel, names, refine=not args.equation_error_only, position_noise=args.position_noise,
                    heading_noise=math.radians(args.heading_noise_deg), progress=info)  # fmt: skip
    report = fit.to_dict()
    report["log"], report["model"] = str(log), args.model
    if other is not None:
        check = validate(other, vessel, fit.params)
        report["validation"] = {"log": str(other.source), "dt_s": other.dt,
                                **{k: v for k, v in check.items() if k != "runs"}}  # fmt: skip
    since = time.time_ns()  # what is written from now on is listed at the end
    files = {out / "identified.json": (json.dumps(clean_json(report), indent=2, allow_nan=False) + "\n").encode()}
    model_path, model = model_set(vessel, fit.params, out / "model")
    files.update(model)
    files[out / "identify.png"] = fit_figure_png(fit, report.get("validation"))
    with output_folder(out):  # one set: all of it or, on a full disk, none of it (and no folder made for it)
        try:
            write_files(out, files)
        except OSError as exc:
            raise UsvError(f"cannot write {exc.filename or out}: {exc.strerror or exc}") from None
    if args.json:
        print(json.dumps(clean_json(report), indent=2))
        return 0
    for n in fit.names:
        flag = "  (not pinned down by this run)" if n in fit.not_excited else ""
        low, high = report["fitted"][n]["ci95"]
        print(f"{n:15s} {fit.values[n]:12.4g} ± {fit.sigma[n]:<10.3g} [{report['fitted'][n]['unit']}]   "
              f"95 % [{low:.4g}, {high:.4g}] ({report['fitted'][n]['ci95_method']})   "
              f"description {fit.nominal[n]:.4g}{flag}")  # fmt: skip
    for warning in fit.warnings:
        print(f"warning: {warning}")
    for a, b, c in fit.correlated:
        print(f"{a} and {b} are correlated {c:+.3f}: this run cannot tell them apart")
    print(f"prediction of the log: {fit.percent_of_path:.3f} % of its path (rms {fit.rms_position:.2f} m)")
    if other is not None:
        print(f"validation on {other.source} (at its own sampling, {other.dt:g} s): "
              f"{report['validation']['max_position_error_percent_of_path']:.3f} % of its path")  # fmt: skip
    print(f"identified model: {model_path} (usv-mujoco run --model {model_path})")
    print(wrote_line(out, since))
    return 0


def model_set(vessel, params, folder: Path) -> tuple[Path, dict[Path, bytes]]:
    """(the MJCF's path, the files of the identified model in ``folder``): the vessel's MJCF, ``params`` as
    its sidecar, and the files the MJCF uses (its meshes, an including scene.xml beside it), nothing else of
    the model's folder (its logs, bags, or this output itself when it lies inside it)."""
    from usv_mujoco.description.convert import params_path_for
    from usv_mujoco.physics.fleet import vessel_mjcf

    source = vessel_mjcf(vessel)
    mjcf = folder / source.name
    files = {folder / rel: (source.parent / rel).read_bytes() for rel in used_files(source)}
    files[params_path_for(mjcf)] = params.to_json().encode("utf-8")
    scene = source.with_name("scene.xml")
    if scene != source and scene.is_file() and source.name in used_files(scene):
        files.update({folder / rel: (scene.parent / rel).read_bytes() for rel in used_files(scene)})
        files[folder / "scene.xml"] = scene.read_bytes()
    return mjcf, files


def used_files(mjcf: Path) -> list[str]:
    """The MJCF itself and every file it names (``file=`` of meshes, textures, height fields, includes,
    recursively), relative to its folder; a name that leaves the folder (absolute, or through ``..``) is
    refused: the copy could not keep it."""
    import xml.etree.ElementTree as ET

    from usv_mujoco.errors import UsvError

    found = [mjcf.name]
    try:
        root = ET.parse(mjcf).getroot()
    except (OSError, ET.ParseError) as exc:
        raise UsvError(f"cannot read the model {mjcf}: {exc}") from None
    compiler = root.find("compiler")
    folders = {"mesh": "meshdir", "hfield": "meshdir", "skin": "meshdir", "texture": "texturedir"}
    for element in root.iter():
        name = element.get("file")
        if name is None:
            continue
        base = compiler.get(folders.get(element.tag, ""), compiler.get("assetdir", "")) if compiler is not None else ""
        rel = Path(base) / name if element.tag != "include" else Path(name)
        if rel.is_absolute() or ".." in rel.parts:
            raise UsvError(f"the model {mjcf} names {name!r} outside its folder: cannot copy it into model/")
        if element.tag == "include":
            found += [str(rel.parent / f) for f in used_files(mjcf.parent / rel)]
        else:
            found.append(str(rel))
    return list(dict.fromkeys(found))


def fit_figure_png(fit, validation=None) -> bytes:
    """identify.png: the recorded track against the fitted model's open-loop prediction, and the error."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from usv_mujoco.io import output

    fig, (track, error) = plt.subplots(1, 2, figsize=(12, 5))
    for i, run in enumerate(fit.runs):
        track.plot(run["x_meas"], run["y_meas"], ".", ms=2, color="0.5", label="recorded" if i == 0 else None)
        track.plot(run["x"], run["y"], "-", color="tab:blue", lw=1.2, label="identified model" if i == 0 else None)
        error.plot(run["t"], np.hypot(run["x"] - run["x_filtered"], run["y"] - run["y_filtered"]), color="tab:blue")
    track.set_aspect("equal", adjustable="datalim")
    track.set_xlabel("x (east) [m]")
    track.set_ylabel("y (north) [m]")
    track.set_title("track: recorded vs open-loop prediction")
    track.legend()
    track.grid(alpha=0.3)
    error.set_xlabel("t [s]")
    error.set_ylabel("position error against the filtered track [m]")
    error.set_ylim(bottom=0.0, top=max(0.1, error.get_ylim()[1]))
    title = f"prediction error (max {fit.percent_of_path:.3f} % of the path)"
    if validation:
        title += f"; validation {validation['max_position_error_percent_of_path']:.3f} %"
    error.set_title(title)
    error.grid(alpha=0.3)
    fig.suptitle(f"identify ({fit.method}): {', '.join(fit.names)}")
    fig.tight_layout()
    return output.figure_png(fig, dpi=90)
