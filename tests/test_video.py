"""A run replayed into a video: the decoded MP4/GIF has one frame per 1/fps of the run (at the speed asked
for), the hull is in view from every camera, and bad requests are one clear line."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from usv_mujoco.errors import UsvError

WATER_MAX = 150  # a pixel of water or its shade has a channel below this; the white/grey hull has none


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """A 4 s turn (the trail curves), written by usv-mujoco run."""
    from usv_mujoco import __main__ as cli

    out = tmp_path_factory.mktemp("video") / "run"
    argv = ["run", "--speed", "1.5", "--heading", "40", "--duration", "4", "--no-plots", "--no-progress"]
    assert cli.command_line([*argv, "--out", str(out)]) == 0
    return out


def render(run_dir: Path, out: Path, **options) -> Path:
    from usv_mujoco.plots.video import render_video

    try:
        return render_video(run_dir, out, **options)
    except UsvError as exc:
        if "cannot render offscreen" in str(exc):
            pytest.skip(f"no offscreen OpenGL here: {exc}")
        raise


def decode(path: Path) -> list[np.ndarray]:
    if path.suffix == ".gif":
        from PIL import Image, ImageSequence

        return [np.array(f.convert("RGB")) for f in ImageSequence.Iterator(Image.open(path))]
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    w, h = meta["size"]
    return [np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in reader]


def hull_pixels(frame: np.ndarray) -> float:
    """The fraction of the frame's central third that is hull-bright (every channel above WATER_MAX)."""
    h, w, _ = frame.shape
    centre = frame[h // 3 : 2 * h // 3, w // 3 : 2 * w // 3]
    return float(np.mean(np.all(centre > WATER_MAX, axis=2)))


@pytest.mark.parametrize("camera", ["chase", "top", "side"])
def test_the_mp4_has_a_frame_per_step_and_the_hull_in_view(run_dir, tmp_path, camera):
    path = render(run_dir, tmp_path / f"{camera}.mp4", fps=5.0, camera=camera, width=160, height=120, speed=2.0)
    frames = decode(path)
    assert len(frames) == math.floor(4.0 * 5.0 / 2.0) + 1  # 4 s at 2x, 5 fps: t = 0, 0.4, ..., 4.0
    assert frames[0].shape == (128, 160, 3)  # 120 rounded up to a multiple of 16 for H.264
    assert all(hull_pixels(f) > 0.01 for f in frames), [hull_pixels(f) for f in frames]
    h, w, _ = frames[-1].shape
    bottom_corners = np.r_[
        frames[-1][-h // 6 :, : w // 6].reshape(-1, 3), frames[-1][-h // 6 :, -w // 6 :].reshape(-1, 3)
    ]
    assert np.mean(np.all(bottom_corners > WATER_MAX, axis=1)) < 0.01  # water there, not hull


def test_a_gif_too_and_the_trail_is_drawn(run_dir, tmp_path):
    path = render(run_dir, tmp_path / "run.gif", fps=2.0, camera="top", width=160, height=120)
    frames = decode(path)
    assert len(frames) == 9 and frames[0].shape == (120, 160, 3)
    yellow = [np.mean((f[..., 0] > 180) & (f[..., 1] > 150) & (f[..., 2] < 110)) for f in frames]
    assert yellow[0] == 0.0 and yellow[-1] > 2e-4  # no track at t = 0; the 6 m so far at the end


def test_run_video_writes_run_mp4(tmp_path):
    from usv_mujoco import __main__ as cli

    out = tmp_path / "v"
    status = cli.command_line(["run", "--speed", "1", "--duration", "1", "--video", "--no-plots", "--no-progress",
                       "--out", str(out)])  # fmt: skip
    if status != 0 and not (out / "run.mp4").exists():
        pytest.skip("no offscreen OpenGL here")
    assert status == 0 and len(decode(out / "run.mp4")) == 31  # 1 s at 30 fps


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"out": "x.avi"}, "must end in .mp4 or .gif"),
    ({"fps": 0.0}, "fps must be in"),
    ({"speed": float("nan")}, "speed must be in"),
    ({"width": 10}, "width must be an integer"),
    ({"camera": "drone"}, "camera must be one of chase, top, side"),
])  # fmt: skip
def test_bad_requests_are_one_clear_error(run_dir, tmp_path, kwargs, message):
    from usv_mujoco.plots.video import render_video

    if "out" in kwargs:
        kwargs = {**kwargs, "out": tmp_path / kwargs["out"]}
    with pytest.raises(UsvError, match=message):
        render_video(run_dir, **kwargs)
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize(("log", "kwargs", "message"), [
    ("header", {}, "needs t, x, y, z, roll, pitch, yaw and two rows at least"),
    ("nan", {}, "x is not a finite number in row 3"),
    ("backwards", {}, "its times t must increase"),
    ("whole", {"speed": 1e-300}, "frames of MP4 are too many"),
    ("whole", {"fps": 1e-300}, "fps must be in \\[1, 120\\]"),
    ("whole", {"fps": 120.0, "speed": 1e-3, "out": "x.gif"}, "use .mp4, a lower --fps"),
])  # fmt: skip
def test_logs_and_requests_that_cannot_be_drawn_are_input_errors(run_dir, tmp_path, log, kwargs, message):
    """These ended in an internal error (an IndexError, a 1e300-frame allocation) or a broken encoder pipe."""
    import shutil

    from usv_mujoco.plots.video import render_video

    folder = tmp_path / "run"
    shutil.copytree(run_dir, folder)
    lines = (folder / "log.csv").read_text().splitlines()
    header = lines[0].split(",")
    if log == "header":
        lines = lines[:1]
    elif log == "nan":
        row = lines[3].split(",")
        row[header.index("x")] = "nan"
        lines[3] = ",".join(row)
    elif log == "backwards":
        lines[3], lines[4] = lines[4], lines[3]
    (folder / "log.csv").write_text("\n".join(lines) + "\n")
    if "out" in kwargs:
        kwargs = {**kwargs, "out": tmp_path / kwargs["out"]}
    with pytest.raises(UsvError, match=message):
        render_video(folder, **kwargs)
    assert sorted(p.name for p in folder.iterdir()) == sorted(p.name for p in run_dir.iterdir())


def test_a_folder_without_a_run_is_named(tmp_path):
    from usv_mujoco.plots.video import render_video

    with pytest.raises(UsvError, match="is not a run's folder: it needs the log.csv and scenario.toml"):
        render_video(tmp_path)


def test_without_opengl_the_error_says_how_to_get_it(run_dir, tmp_path, monkeypatch):
    import mujoco

    from usv_mujoco.plots.video import render_video

    def no_gl(*args, **kwargs):
        raise RuntimeError("gladLoadGL error")

    monkeypatch.setattr(mujoco, "Renderer", no_gl)
    with pytest.raises(UsvError, match="set MUJOCO_GL=egl"):
        render_video(run_dir, tmp_path / "x.mp4")
    assert not list(tmp_path.iterdir())  # nothing half-written


def test_the_commands_that_draw_get_an_opengl_backend():
    from usv_mujoco.__main__ import renders

    assert renders(["render", "out"]) and renders(["run", "--speed", "1", "--video"])
    assert not renders(["run", "--speed", "1"]) and not renders(["--help"]) and not renders(["view"])


@pytest.fixture(scope="module")
def wave_dir(tmp_path_factory) -> Path:
    """A 2 s run in 4 s waves (seed 3: its wave phases), written by usv-mujoco run."""
    from usv_mujoco import __main__ as cli

    out = tmp_path_factory.mktemp("video") / "waves"
    argv = ["run", "--speed", "1.5", "--heading", "30", "--duration", "2", "--waves", "4,0.8,30", "--seed", "3",
            "--no-plots", "--no-progress", "--out", str(out)]  # fmt: skip
    assert cli.command_line(argv) == 0
    return out


def added(scene, kind: str) -> list:
    """The geoms of type ``kind`` (``box``, ``capsule``) that the renderer added to ``scene`` (of no model object)."""
    import mujoco

    kind_id = getattr(mujoco.mjtGeom, f"mjGEOM_{kind.upper()}")
    geoms = [scene.geoms[k] for k in range(scene.ngeom)]
    return [g for g in geoms if g.type == kind_id and g.objtype == mujoco.mjtObj.mjOBJ_UNKNOWN]


def renderer_of(run_dir: Path, **options):
    """A FrameRenderer of the run's vessel and water, the vessel at the log's last pose; the log."""
    from usv_mujoco.description.load import load_vessel
    from usv_mujoco.physics.fleet import Fleet
    from usv_mujoco.plots.offscreen import FrameRenderer
    from usv_mujoco.plots.video import water_of
    from usv_mujoco.runs.log import read_csv
    from usv_mujoco.runs.scenario import Scenario

    scenario = Scenario.load(run_dir / "scenario.toml")
    fleet = Fleet(1, load_vessel(scenario.vessel.model))
    log = read_csv(run_dir / "log.csv")
    fleet.qpos(0)[:3] = log["x"][-1], log["y"][-1], log["z"][-1]
    return FrameRenderer(fleet, 160, 120, waves=water_of(scenario), **options), log


def test_the_water_surface_is_the_waves_the_hull_felt(wave_dir):
    """The video's surface is the run's own wave field (its seed's phases, the one η of the buoyancy): at the
    hull it is the elevation the log holds; the tiles pass through it, the calm plane lies under the troughs
    and the trail rides on the surface."""
    import mujoco

    from usv_mujoco.plots.offscreen import TRAIL_HEIGHT, WATER_TILES, tiles

    renderer, log = renderer_of(wave_dir)
    waves = renderer.waves
    assert waves is not None
    assert np.allclose(waves.elevation(log["x"], log["y"], log["t"]), log["wave_elevation"], atol=1e-9)
    assert np.ptp(log["wave_elevation"]) > 0.1
    t = float(log["t"][-1])
    trail = np.column_stack([log["x"], log["y"]])
    try:
        scene = renderer.compose(0, trail, t=t).scene
    except UsvError as exc:
        pytest.skip(f"no offscreen OpenGL here: {exc}")
    geoms = [scene.geoms[k] for k in range(scene.ngeom)]
    boxes = added(scene, "box")
    gx, gy, gz = renderer.surface(float(log["x"][-1]), float(log["y"][-1]), t)
    assert np.allclose(gz, waves.elevation(gx, gy, t))  # the corners on the surface of the frame's time
    centre, rotation, size, _ = tiles(gx, gy, gz)
    assert len(boxes) == WATER_TILES**2
    assert np.allclose([b.pos for b in boxes], centre, atol=1e-5)
    normals = rotation[:, :, 2]
    assert np.allclose(np.einsum("kij,kil->kjl", rotation, rotation), np.eye(3), atol=1e-9)  # rotations
    assert np.allclose(np.linalg.det(rotation), 1.0)
    # each tile's normal is the surface's, (-dη/dx, -dη/dy, 1) normalised at its centre (central differences)
    h = 1e-3
    cx, cy = centre[:, 0], centre[:, 1]
    slope = np.column_stack([waves.elevation(cx + h, cy, t) - waves.elevation(cx - h, cy, t),
                             waves.elevation(cx, cy + h, t) - waves.elevation(cx, cy - h, t)]) / (2 * h)  # fmt: skip
    expected = np.column_stack([-slope, np.ones(len(cx))])
    expected /= np.linalg.norm(expected, axis=1, keepdims=True)
    assert np.ptp(slope) > 0.05 and np.max(np.abs(normals - expected)) < 0.05  # tilted with the slopes
    assert np.allclose(centre[:, 2], waves.elevation(cx, cy, t), atol=0.05)
    cell = gx[1, 0] - gx[0, 0]
    # a tile spans its cell, seen from above (a little more: neighbours meet, no gap between them)
    assert np.allclose(size[:, 0] * rotation[:, 0, 0], 0.51 * cell, rtol=1e-9)  # along its slope in x
    across = size[:, 1] * rotation[:, 1, 1]
    assert np.all(across >= 0.5 * cell) and np.all(across <= 0.52 * cell)
    (plane,) = [g for g in geoms if g.type == mujoco.mjtGeom.mjGEOM_PLANE]
    assert plane.pos[2] < gz.min()
    capsules = added(scene, "capsule")
    assert capsules
    heights = np.array([g.pos[2] for g in capsules]) - TRAIL_HEIGHT
    mid = np.array([g.pos[:2] for g in capsules])
    assert np.allclose(heights, waves.elevation(mid[:, 0], mid[:, 1], t), atol=0.02)  # on the surface, not z = 0
    later = renderer.compose(0, None, t=t + 2.0).scene  # half a period on: the water has moved
    moved = [g.pos[2] for g in added(later, "box")]
    assert np.max(np.abs(np.array(moved) - centre[:, 2])) > 0.05
    renderer.close()


def test_calm_water_is_the_plane(run_dir):
    import mujoco

    renderer, log = renderer_of(run_dir)
    assert renderer.waves is None
    try:
        scene = renderer.compose(0, None).scene
    except UsvError as exc:
        pytest.skip(f"no offscreen OpenGL here: {exc}")
    geoms = [scene.geoms[k] for k in range(scene.ngeom)]
    assert not added(scene, "box")
    assert [g.pos[2] for g in geoms if g.type == mujoco.mjtGeom.mjGEOM_PLANE] == [0.0]
    renderer.close()


def test_each_frame_says_its_time_speed_heading_and_the_run(wave_dir, tmp_path):
    """The text on a frame: the run's title (model, environment) and the time, surge speed and heading read off
    the log at the frame's time; drawn in a band across the top, the rest of the frame untouched."""
    from usv_mujoco.plots.run import describe_run
    from usv_mujoco.plots.video import Stamp
    from usv_mujoco.runs.log import read_csv
    from usv_mujoco.runs.scenario import Scenario

    log = read_csv(wave_dir / "log.csv")
    scenario = Scenario.load(wave_dir / "scenario.toml")
    stamp = Stamp(describe_run(scenario), log, (640, 480))
    assert " · ".join(stamp.title) == describe_run(scenario)
    assert "wamv" in stamp.title[0] and "waves 4 s" in " ".join(stamp.title)
    k = len(log["t"]) // 2
    t = float(log["t"][k])
    caption = stamp.caption(t)
    assert caption == (f"t = {t:.2f} s · surge {log['u'][k]:.2f} m/s · heading "
                       f"{math.degrees(log['yaw'][k]) % 360:.0f}° (ENU, counter-clockwise from east)")  # fmt: skip
    assert stamp.lines(t) == [*stamp.title, caption]
    frame = np.full((480, 640, 3), 90, np.uint8)
    stamped = stamp(frame, t)
    band = 4 + round(1.25 * stamp.px) * len(stamp.lines(t))
    assert np.array_equal(stamped[band + 1 :], frame[band + 1 :])
    assert np.any(stamped[:band] > 200) and np.any(stamped[:band] < 90)  # white text on a darker band
    path = render(wave_dir, tmp_path / "waves.gif", fps=1.0, camera="top", width=160, height=120)
    first = decode(path)[0]
    assert np.mean(first[:8] < 60) > 0.3  # the band on the frames of the video


def test_the_objects_are_drawn_where_placed_or_where_the_log_moves_them(run_dir):
    """Each shape of each object in the water is a scene geom at the object's pose (its shape's offset turned by
    the object's yaw); an object the frame moves is drawn there; in a frame ahead of the chase camera a red buoy
    shows red pixels (the buoy's two cylinders: its body and its skirt)."""
    from usv_mujoco.world.objects import CATALOGUE, WorldObject

    _, log = renderer_of(run_dir)
    x, y, yaw = float(log["x"][-1]), float(log["y"][-1]), float(log["yaw"][-1])
    ahead = (x + 6.0 * math.cos(yaw), y + 6.0 * math.sin(yaw), 0.0)
    buoy = WorldObject("mb_marker_buoy_red", "red", ahead, 0.0)
    dock = WorldObject("dock_2022", "dock", (x + 40.0, y, 0.0), 0.5)
    renderer, _ = renderer_of(run_dir, objects=(buoy, dock))
    try:
        scene = renderer.compose(0, None).scene
    except UsvError as exc:
        pytest.skip(f"no offscreen OpenGL here: {exc}")
    boxes = added(scene, "box")
    blocks = CATALOGUE["dock_2022"].shapes
    assert len(boxes) == len(blocks)
    c, s = math.cos(0.5), math.sin(0.5)
    expected = [(x + 40.0 + c * b.position[0] - s * b.position[1], y + s * b.position[0] + c * b.position[1])
                for b in blocks]  # fmt: skip
    assert np.allclose([g.pos[:2] for g in boxes], expected, atol=1e-4)
    cylinders = added(scene, "cylinder")
    assert np.allclose([g.pos[:2] for g in cylinders], [ahead[:2]] * 2, atol=1e-5)

    def red(frame):
        return int(np.sum((frame[..., 0] > 120) & (frame[..., 1] < 60) & (frame[..., 2] < 60)))

    bare, _ = renderer_of(run_dir)
    assert red(renderer.frame(0)) > 5 and red(bare.frame(0)) == 0
    bare.close()
    moved = renderer.compose(0, None, moved={"red": (x + 3.0, y - 2.0, 0.1)}).scene
    assert np.allclose([g.pos[:2] for g in added(moved, "cylinder")], [(x + 3.0, y - 2.0)] * 2, atol=1e-5)
    renderer.close()
