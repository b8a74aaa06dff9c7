"""Record what the program does on a fixed set of runs, and compare two such records.

A refactoring that promises "behaviour unchanged" is checked with this: record before the first edit,
record after, compare. Every case runs through the installed program (the command line, or the public
Python API for the fleet and the environments) into its own folder; the record is the SHA-256 of every file
written, with the fields that measure wall-clock time taken out first (``wall_time``, ``realtime_factor``,
... in JSON; such columns in CSV), and each command's exit status.

    python tools/behaviour_snapshot.py record before/          # ~5 min on 2 cores
    python tools/behaviour_snapshot.py record after/
    python tools/behaviour_snapshot.py compare before/ after/  # exit 1 and a list if anything differs
    python tools/behaviour_snapshot.py record again/ --only task-station-keeping   # one case (a prefix)

``compare`` also lists the cases whose printed output differs (after masking numbers next to "s" and "x
real time", which are timings): a changed message is reported, but only files and exit statuses fail.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import io
import json
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

#: keys (JSON) and columns (CSV) whose values are wall-clock measurements, not behaviour
WALL_CLOCK = {
    "wall_time",
    "realtime_factor",
    "compile_time",
    "elapsed",
    "elapsed_s",
    "fit_time",
    "fit_seconds",
    "seconds",
    "worker",
    "started",
    "finished",
    "timestamp",
}

SWEEP_SPEC = """
name = "snapshot"
seed = 11
metrics = ["speed.itae", "speed.rms_error", "final.u"]
best = "speed.itae"
goal = "min"
samples = 2

[scenario]
base = "speed-steps"
duration = 20.0

[scenario.environment]
wind = { speed = 4.0, direction_deg = 60.0, gust_gain = 0.8, gust_tau = 2.0 }

[[grid]]
field = "autopilot.speed_kp"
values = [200.0, 600.0]

[[random]]
field = "vessel.scale.x_u"
distribution = "uniform"
low = 0.8
high = 1.2
"""

FLEET_SCRIPT = """
import hashlib, json, sys
import numpy as np
import usv_mujoco as usv
try:
    from usv_mujoco.physics.fleet import Fleet
except ImportError:  # the flat layout
    from usv_mujoco.fleet import Fleet
try:  # the one value per concept (radians)
    Wind, Waves = usv.Wind, usv.Waves
except AttributeError:  # the flat layout's runtime types
    from usv_mujoco.forces.wind import WindParams as Wind
    from usv_mujoco.forces.waves import WaveParams as Waves
env = usv.Environment(wind=Wind(5.0, 0.7, 1.0, 2.0), waves=Waves(5.0, 0.3, 0.4), seed=3)
fleet = Fleet(10, "wamv", env)
rng = np.random.default_rng(5)
for i in range(fleet.n):
    fleet.set_commands(i, {"left": float(rng.uniform(-1, 1)), "right": float(rng.uniform(-1, 1))})
out = []
for block in range(5):
    fleet.advance(200)
    out.append(fleet.planar_states())
    out.append(fleet.positions())
fleet.reset_vessel(3, (1.0, -2.0, 0.5))
fleet.advance(100)
out.append(fleet.planar_states())
np.save(sys.argv[1] + "/fleet.npy", np.concatenate([a.ravel() for a in out]))
"""

ENV_SCRIPT = """
import sys
import numpy as np
import gymnasium as gym
import usv_mujoco.envs  # noqa: F401

out = sys.argv[1]
for name, kwargs in (
    ("usv_mujoco/StationKeeping-v0", {"run": 1}),
    ("usv_mujoco/Wayfinding-v0", {"run": 2}),
    ("usv_mujoco/SpeedTracking-v0", {}),
    ("usv_mujoco/StationKeeping-v0", {"run": 4, "observation": "sensors"}),
):
    tag = name.split("/")[1] + "-" + "-".join(f"{k}{v}" for k, v in kwargs.items())
    vec = gym.make_vec(name, num_envs=3, vectorization_mode="vector_entry_point", episode_length=8.0, **kwargs)
    obs, info = vec.reset(seed=7)
    rng = np.random.default_rng(1)
    rows = [obs.ravel()]
    for _ in range(200):
        action = rng.uniform(-1, 1, size=vec.action_space.shape)
        obs, reward, terminated, truncated, info = vec.step(action)
        rows += [obs.ravel(), np.asarray(reward, float), np.asarray(terminated, float), np.asarray(truncated, float)]
        for key in sorted(info):
            if not key.startswith("_"):
                try:
                    rows.append(np.asarray(info[key], float).ravel())
                except (TypeError, ValueError):
                    pass
    np.save(f"{out}/vec-{tag}.npy", np.concatenate(rows))
    vec.close()
    env = gym.make(name, episode_length=8.0, **kwargs)
    obs, info = env.reset(seed=9)
    rng = np.random.default_rng(2)
    rows = [obs.ravel()]
    for _ in range(200):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, size=env.action_space.shape))
        rows += [obs.ravel(), np.array([reward, terminated, truncated], float)]
        if terminated or truncated:
            obs, info = env.reset()
            rows.append(obs.ravel())
    np.save(f"{out}/single-{tag}.npy", np.concatenate(rows))
    env.close()
"""

SCHEDULE_SCENARIO = """
name = "schedule"
duration = 12.0
[environment]
seed = 4
current = { speed = 0.3, direction_deg = 120.0 }
[initial]
yaw_deg = 20.0
roll_deg = 3.0
[drive]
angles_deg = { left = 5.0 }
steps = [ { t = 0.0, commands = { left = 0.4, right = 0.6 } }, { t = 4.0, commands = { left = -0.5 } },
          { t = 8.0, commands = { left = 1.0, right = 1.0 } } ]
"""


def cases(shared: Path) -> list[tuple[str, list[str]]]:
    """(name, argv after the program) of every case; ``{out}`` is replaced by the case's folder."""
    vrx1 = shared / "vrx_wamv/vrx1_gazebo_classic/wamv_gazebo/urdf/wamv_gazebo.urdf.xacro"
    vrx2 = shared / "vrx_wamv/vrx2_jazzy/wamv_gazebo/urdf/wamv_gazebo.urdf.xacro"
    prog = ["usv-mujoco"]
    out = [
        ("run-speed-steps", [*prog, "run", "--scenario", "speed-steps", "--out", "{out}"]),
        ("run-heading-step", [*prog, "run", "--scenario", "heading-step", "--out", "{out}"]),
        ("run-sysid", [*prog, "run", "--scenario", "sysid", "--out", "{out}"]),
        (
            "run-open-loop-env",
            [
                *prog,
                "run",
                "--command",
                "left=0.5",
                "--command",
                "right=0.7",
                "--angle",
                "left=4",
                "--duration",
                "25",
                "--wind",
                "6,30,1,2",
                "--waves",
                "5,0.3,20",
                "--current",
                "0.3,45",
                "--seed",
                "2",
                "--log-every",
                "1",
                "--out",
                "{out}",
            ],
        ),
        (
            "run-waypoints-env",
            [
                *prog,
                "run",
                "--waypoints",
                "30,0;30,30;0,30;0,0",
                "--duration",
                "150",
                "--wind",
                "5,90,1,2",
                "--waves",
                "4,0.4",
                "--current",
                "0.2,200",
                "--out",
                "{out}",
            ],
        ),
        (
            "run-speed-wind",
            [*prog, "run", "--speed", "1.5", "--wind", "5,45,1,2", "--duration", "60", "--out", "{out}"],
        ),
        (
            "run-heading-sensors-rosbag",
            [
                *prog,
                "run",
                "--speed",
                "1.5",
                "--heading",
                "30",
                "--duration",
                "20",
                "--sensors",
                "--rosbag",
                "--waves",
                "5,0.2",
                "--out",
                "{out}",
            ],
        ),
        ("run-schedule-file", [*prog, "run", "--config", "{out}/../schedule.toml", "--out", "{out}"]),
        (
            "run-initial-dt",
            [
                *prog,
                "run",
                "--speed",
                "1.0",
                "--dt",
                "0.002",
                "--control-period",
                "0.1",
                "--initial-yaw",
                "45",
                "--initial-z",
                "0.5",
                "--full-submersion",
                "--duration",
                "15",
                "--out",
                "{out}",
            ],
        ),
        (
            "run-vrx2",
            [
                *prog,
                "run",
                "--model",
                str(vrx2),
                "--speed",
                "2",
                "--heading",
                "-40",
                "--duration",
                "30",
                "--out",
                "{out}",
            ],
        ),
        ("compare-all", [*prog, "compare", "--maneuver", "all", "--out", "{out}"]),
        ("compare-closed-loop", [*prog, "compare", "--closed-loop", "--out", "{out}"]),
        (
            "compare-sensitivity",
            [
                *prog,
                "compare",
                "--maneuver",
                "zigzag",
                "--sensitivity",
                "--form",
                "simplified",
                "--wind",
                "4,70",
                "--out",
                "{out}",
            ],
        ),
        ("compare-linear", [*prog, "compare", "--export-linear", "--speed", "1.2", "--json"]),
        ("task-station-keeping", [*prog, "task", "station-keeping", "--run", "1", "--out", "{out}"]),
        ("task-wayfinding", [*prog, "task", "wayfinding", "--run", "2", "--out", "{out}"]),
        (
            "task-station-keeping-x",
            [*prog, "task", "station-keeping", "--run", "4", "--model", str(vrx2), "--no-head-error", "--out", "{out}"],
        ),
        ("sweep", [*prog, "sweep", "{out}/../sweep.toml", "--out", "{out}", "--workers", "2", "--no-progress"]),
        ("identify-sysid", [*prog, "identify", "{out}/../run-sysid/log.csv", "--model", "wamv", "--out", "{out}"]),
        ("convert-vrx1", [*prog, "convert", str(vrx1), "-o", "{out}/wamv.xml"]),
        ("convert-vrx2-x", [*prog, "convert", str(vrx2), "-o", "{out}/wamv.xml", "--arg", "thruster_config:=X"]),
        ("fleet", [sys.executable, "-c", FLEET_SCRIPT, "{out}"]),
        ("envs", [sys.executable, "-c", ENV_SCRIPT, "{out}"]),
        ("convert-check", [*prog, "convert", "--check"]),
    ]
    return out


TEXT = (".json", ".csv", ".toml", ".txt", ".xml", ".yaml", ".md")


def normalised(path: Path, record_folder: Path) -> bytes:
    """The file's bytes: the record's own folder written as ``<record>`` in text files, wall-clock fields taken
    out of JSON, CSV, SQLite and Parquet."""
    data = path.read_bytes()
    if path.suffix in TEXT:
        data = data.replace(str(record_folder).encode(), b"<record>")
    if path.suffix == ".sqlite":
        return _sqlite_rows(path)
    if path.suffix == ".parquet":
        return _parquet_rows(path)
    if path.suffix == ".json":
        try:
            return json.dumps(_drop(json.loads(data)), sort_keys=True).encode()
        except ValueError:
            return data
    if path.suffix == ".csv":
        text = data.decode(errors="replace")
        rows = list(csv.reader(io.StringIO(text)))
        if rows and any(c in WALL_CLOCK for c in rows[0]):
            keep = [i for i, c in enumerate(rows[0]) if c not in WALL_CLOCK]
            buf = io.StringIO()
            csv.writer(buf, lineterminator="\n").writerows([[r[i] for i in keep if i < len(r)] for r in rows])
            return buf.getvalue().encode()
    return data


def _sqlite_rows(path: Path) -> bytes:
    """Every table's rows without the wall-clock columns, sorted, as text."""
    import sqlite3

    con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    try:
        out = []
        tables = [r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name")]
        for table in tables:
            cols = [r[1] for r in con.execute(f"PRAGMA table_info('{table}')") if r[1] not in WALL_CLOCK]
            rows = con.execute(f"SELECT {', '.join(repr(c) for c in cols)} FROM '{table}'").fetchall()
            out.append(repr((table, cols, sorted(map(repr, rows)))))
        return "\n".join(out).encode()
    finally:
        con.close()


def _parquet_rows(path: Path) -> bytes:
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    keep = [c for c in table.column_names if c not in WALL_CLOCK]
    return repr((keep, table.select(keep).to_pylist())).encode()


def _drop(value):
    if isinstance(value, dict):
        return {k: _drop(v) for k, v in value.items() if k not in WALL_CLOCK}
    if isinstance(value, list):
        return [_drop(v) for v in value]
    return value


#: printed timings: "1.23 s", "(12.3x real time)", "took 2.1 s"; progress lines
_TIMING = re.compile(r"\d+(\.\d+)?(e[-+]?\d+)?\s*(s\b|x real time|×|ms\b)")
_PROGRESS = re.compile(r"^usv-mujoco: progress:.*$\n?", re.MULTILINE)


def printed(text: str, record_folder: Path) -> str:
    """Printed output without timings, progress lines and the record's folder."""
    return _TIMING.sub("<t>", _PROGRESS.sub("", text.replace(str(record_folder), "<record>")))


def record(folder: Path, shared: Path, only: str | None) -> int:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "sweep.toml").write_text(SWEEP_SPEC)
    (folder / "schedule.toml").write_text(SCHEDULE_SCENARIO)
    manifest_path = folder / "manifest.json"
    manifest = json.loads(manifest_path.read_text()) if manifest_path.exists() and only else {}
    env = dict(os.environ, USV_MUJOCO_PLOT_HELPER=os.environ.get("USV_MUJOCO_PLOT_HELPER", "1"))
    for name, argv in cases(shared):
        if only and not name.startswith(only):
            continue
        out = folder / name
        if out.exists():
            subprocess.run(["rm", "-rf", str(out)], check=True)
        out.mkdir(parents=True)
        cmd = [a.replace("{out}", str(out)) for a in argv]
        print(f"snapshot: {name}", file=sys.stderr, flush=True)
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=out)
        (out / "_stdout.txt").write_text(proc.stdout)
        (out / "_stderr.txt").write_text(proc.stderr)
        (out / "_status.txt").write_text(str(proc.returncode))
        manifest[name] = entry(out, folder)
        if proc.returncode != 0:
            print(textwrap.indent(proc.stderr[-2000:], "    "), file=sys.stderr)
    manifest_path.write_text(json.dumps(manifest, indent=1, sort_keys=True))
    print(f"snapshot: {sum(len(c['files']) for c in manifest.values())} files of {len(manifest)} cases in "
          f"{manifest_path}")  # fmt: skip
    return 0


def entry(out: Path, folder: Path) -> dict:
    """The manifest entry of one case's folder (its files, its saved exit status and printed output)."""
    files = {}
    for path in sorted(out.rglob("*")):
        if path.is_file() and not path.name.startswith("_"):
            files[path.relative_to(out).as_posix()] = hashlib.sha256(normalised(path, folder)).hexdigest()
    return {
        "status": int((out / "_status.txt").read_text()),
        "files": files,
        "stdout": printed((out / "_stdout.txt").read_text(), folder),
        "stderr": printed((out / "_stderr.txt").read_text(), folder),
    }


def rehash(folder: Path) -> int:
    """The manifest again from the case folders (after a change of the normalisation)."""
    manifest = {case.name: entry(case, folder) for case in sorted(folder.iterdir()) if (case / "_status.txt").exists()}
    (folder / "manifest.json").write_text(json.dumps(manifest, indent=1, sort_keys=True))
    print(f"snapshot: {len(manifest)} cases rehashed in {folder / 'manifest.json'}")
    return 0


def compare(a: Path, b: Path) -> int:
    ma = json.loads((a / "manifest.json").read_text())
    mb = json.loads((b / "manifest.json").read_text())
    failures, notes = [], []
    for name in sorted(set(ma) | set(mb)):
        if name not in ma or name not in mb:
            failures.append(f"{name}: only in {'the first' if name in ma else 'the second'} record")
            continue
        ca, cb = ma[name], mb[name]
        if ca["status"] != cb["status"]:
            failures.append(f"{name}: exit status {ca['status']} -> {cb['status']}")
        for f in sorted(set(ca["files"]) | set(cb["files"])):
            if ca["files"].get(f) != cb["files"].get(f):
                what = "missing" if f not in cb["files"] else "new" if f not in ca["files"] else "differs"
                failures.append(f"{name}/{f}: {what}")
        for stream in ("stdout", "stderr"):
            if ca[stream] != cb[stream]:
                notes.append(f"{name}: printed {stream} differs")
    n_files = sum(len(c["files"]) for c in ma.values())
    for line in notes:
        print(f"note: {line}")
    for line in failures:
        print(f"DIFFERS: {line}")
    print(f"compared {len(ma)} cases, {n_files} files: {len(failures)} differences, {len(notes)} printed-output notes")
    return 1 if failures else 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="what", required=True)
    rec = sub.add_parser("record", help="run every case into FOLDER and write FOLDER/manifest.json")
    rec.add_argument("folder", type=Path)
    rec.add_argument(
        "--shared",
        type=Path,
        default=Path(__file__).resolve().parents[2] / "shared",
        help="the reference data folder holding vrx_wamv/ (default ../shared beside the checkout)",
    )
    rec.add_argument("--only", help="run only the cases whose name starts with this (kept with the others)")
    again = sub.add_parser("rehash", help="write FOLDER/manifest.json again from its case folders")
    again.add_argument("folder", type=Path)
    cmp_ = sub.add_parser("compare", help="compare two records: exit 1 if a file or an exit status differs")
    cmp_.add_argument("a", type=Path)
    cmp_.add_argument("b", type=Path)
    args = parser.parse_args(argv)
    if args.what == "record":
        return record(args.folder.resolve(), args.shared.resolve(), args.only)
    if args.what == "rehash":
        return rehash(args.folder.resolve())
    return compare(args.a, args.b)


if __name__ == "__main__":
    sys.exit(main())
