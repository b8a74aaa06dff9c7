"""Tests of the viewer's server side (no browser): lifecycle and port, the simulation thread,
the pilot's modes, clients coming and going, the CLI's errors and signals."""

from __future__ import annotations

import contextlib
import json
import math
import os
import select
import signal
import socket
import struct
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import msgspec
import numpy as np
import pytest
import viser
import zstandard
from websockets.sync.client import connect

from usv_mujoco.__main__ import command_line as main
from usv_mujoco.controllers.fallback import FallbackAutopilot
from usv_mujoco.controllers.fallback import viewer_autopilot as make_autopilot
from usv_mujoco.controllers.gains import ControllerError
from usv_mujoco.errors import DivergenceError, UsvError
from usv_mujoco.physics.simulation import Simulation
from usv_mujoco.physics.values import Environment
from usv_mujoco.viewer.pilot import AUTOPILOT, OPEN_LOOP, Pilot
from usv_mujoco.viewer.realtime import RealTimeLoop
from usv_mujoco.viewer.server import ViewerServer, check_port_free, is_loopback, port_in_use_message

ROOT = Path(__file__).resolve().parents[1]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def bind_plain(port: int) -> None:
    """Bind (and listen on) ``port`` without SO_REUSEADDR: fails if anything still holds it."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", port))
        s.listen()


def decode_frame(frame: bytes) -> list[dict]:
    """The messages of one viser websocket frame (sizes, zstd-compressed msgpack, raw buffers)."""
    n_inner, n_compressed = struct.unpack_from("<QQ", frame, 0)
    inner = zstandard.ZstdDecompressor().decompress(frame[16 : 16 + n_compressed], max_output_size=n_inner)
    return list(msgspec.msgpack.decode(inner)["messages"])


def wait_until(predicate, timeout: float, what: str) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


@pytest.fixture(scope="module")
def vessel():
    from usv_mujoco.description.load import load_vessel

    return load_vessel("wamv")


@pytest.fixture
def sim(vessel):
    return Simulation(vessel)


# ------------------------------------------------------------------ lifecycle, port
def test_start_stop_frees_the_port(sim):
    port = free_port()
    viewer = ViewerServer(sim, port=port)
    viewer.start()
    try:
        assert viewer.port == port and viewer.url == f"http://127.0.0.1:{port}"
        assert viewer.running
        with pytest.raises(OSError):
            bind_plain(port)
    finally:
        viewer.stop()
    assert not viewer.running
    bind_plain(port)  # free again: the listening socket is closed
    viewer.stop()  # idempotent


def test_port_is_freed_after_clients_came_and_went(sim):
    port = free_port()
    with ViewerServer(sim, port=port) as viewer:
        html = urllib.request.urlopen(viewer.url, timeout=5).read()
        assert b"<html" in html.lower()
        with connect(f"ws://127.0.0.1:{port}", subprotocols=[f"viser-v{viser.__version__}"], max_size=None) as ws:
            ws.recv(timeout=5)
    with socket.socket() as s:  # as a restarted server would: reuse-address bind + listen
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("127.0.0.1", port))
        s.listen()


def test_busy_port_is_one_clear_error(sim):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        with pytest.raises(UsvError) as err:
            check_port_free("127.0.0.1", port)
        assert str(err.value) == port_in_use_message(port)
        assert str(err.value).startswith(f"port {port} is already in use")
        with pytest.raises(UsvError, match=f"port {port} is already in use"):
            ViewerServer(sim, port=port).start()


def test_cli_busy_port_exits_2_with_one_line(capsys):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        assert main(["view", "--port", str(port)]) == 2
    err = capsys.readouterr().err
    assert err == f"usv-mujoco: error: {port_in_use_message(port)}\n"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--realtime-factor", "0"], "--realtime-factor must be in [0.01, 100], got 0"),
        (["--port", "70000"], "--port must be in [0, 65535], got 70000"),
        (["--speed", "50"], "--speed must be within ±10 m/s, got 50"),
        (["--fps", "0"], "--fps must be in [1, 60], got 0"),
        (["--wind", "5"], "--wind SPEED,DIR_DEG[,GAIN,TAU] expects 2-4 comma-separated numbers, got '5'"),
        (["--status-file", "/nonexistent/dir/s.json"], "--status-file: folder /nonexistent/dir does not exist"),
    ],
)
def test_cli_rejects_bad_options(capsys, argv, message):
    assert main(["view", *argv]) == 2
    assert capsys.readouterr().err == f"usv-mujoco: error: {message}\n"


def test_non_loopback_host_warns_with_the_port_it_bound(monkeypatch, capsys):
    """--port 0 binds any free port: the warning names that port, not 0."""

    def pretend_start(self):
        self.requested_port = 43210  # as if the system had given this port
        return self

    def no_url(self):
        raise UsvError("not serving in this test")

    monkeypatch.setattr(ViewerServer, "start", pretend_start)
    monkeypatch.setattr(ViewerServer, "url", property(no_url))
    assert main(["view", "--host", "0.0.0.0", "--port", "0"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[0] == (
        "usv-mujoco: warning: --host 0.0.0.0 serves the viewer beyond this machine: anyone who can reach port "
        "43210 can watch and control the simulation"
    )
    assert err[1] == "usv-mujoco: error: not serving in this test"
    assert is_loopback("127.0.0.1") and is_loopback("localhost") and is_loopback("::1")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.168.1.2")


# ------------------------------------------------------------ simulation thread
def test_simulation_runs_in_real_time_without_clients(sim):
    with ViewerServer(sim, port=0, realtime_factor=2.0) as viewer:
        assert viewer.port > 0
        t0, w0 = viewer.loop.snapshot().t, time.perf_counter()
        time.sleep(1.5)
        t1, w1 = viewer.loop.snapshot().t, time.perf_counter()
    rate = (t1 - t0) / (w1 - w0)
    assert 1.2 < rate < 2.4, rate  # 2x real time, with slack for a loaded machine


def test_clients_connecting_leaving_and_in_pairs_do_not_disturb_the_simulation(sim):
    with ViewerServer(sim, port=0, speed=1.0) as viewer:
        url = f"ws://127.0.0.1:{viewer.port}"
        proto = [f"viser-v{viser.__version__}"]

        def scene_names(ws) -> set[str]:
            names: set[str] = set()
            end = time.monotonic() + 5
            while "/vessel/hull" not in names and time.monotonic() < end:
                names |= {m.get("name") for m in decode_frame(ws.recv(timeout=5))}
            return names

        times = [viewer.loop.snapshot().t]
        a = connect(url, subprotocols=proto, max_size=None)
        b = connect(url, subprotocols=proto, max_size=None)
        assert {"/vessel/hull", "/water", "/trail"} <= scene_names(a)
        assert "/vessel/hull" in scene_names(b)
        time.sleep(0.3)
        times.append(viewer.loop.snapshot().t)
        a.close()  # one leaves, the other stays
        time.sleep(0.3)
        times.append(viewer.loop.snapshot().t)
        a = connect(url, subprotocols=proto, max_size=None)  # and comes back: gets the scene again
        assert "/vessel/hull" in scene_names(a)
        a.close()
        b.close()
        time.sleep(0.3)
        times.append(viewer.loop.snapshot().t)
        snap = viewer.loop.snapshot()
        assert viewer.running and snap.error is None and not snap.paused
    assert all(later > earlier for earlier, later in zip(times, times[1:])), times
    assert snap.nu[0] > 0.05  # the autopilot kept driving throughout


def test_speed_setpoint_and_open_loop_commands_drive_the_boat(sim):
    with ViewerServer(sim, port=0, realtime_factor=5.0) as viewer:
        with viewer.loop.lock:
            viewer.pilot.set_speed(1.5)
        wait_until(lambda: viewer.loop.snapshot().nu[0] > 1.0, 10, "u > 1 m/s under the autopilot")
        snap = viewer.loop.snapshot()
        assert snap.mode == AUTOPILOT and snap.speed_setpoint == 1.5
        with viewer.loop.lock:
            for name in sim.thrusters.names:
                viewer.pilot.set_command(name, -0.5)
        wait_until(lambda: viewer.loop.snapshot().nu[0] < 0.0, 10, "reversing in open loop")
        snap = viewer.loop.snapshot()
        assert snap.mode == OPEN_LOOP
        np.testing.assert_allclose(snap.commands, -0.5)
        assert np.all(snap.thrust < 0)


def test_pause_resume_reset(sim):
    with ViewerServer(sim, port=0, realtime_factor=4.0, speed=1.0) as viewer:
        loop = viewer.loop
        wait_until(lambda: loop.snapshot().t > 0.5, 5, "some simulated time")
        loop.pause()
        t_paused = loop.snapshot().t
        time.sleep(0.3)
        assert loop.snapshot().t == t_paused and loop.snapshot().paused
        loop.resume()
        wait_until(lambda: loop.snapshot().t > t_paused, 5, "time to move again")
        epoch = loop.snapshot().epoch
        loop.reset()
        snap = loop.snapshot()
        assert snap.epoch == epoch + 1 and snap.t < t_paused
        wait_until(lambda: loop.snapshot().t > 0.2, 5, "the reset run to go on (controller restarted)")
        assert loop.snapshot().error is None


def test_status_file_is_json_and_marks_the_stop(sim, tmp_path):
    path = tmp_path / "status.json"
    with ViewerServer(sim, port=0, status_file=path, speed=0.8, heading=math.radians(20)) as viewer:
        wait_until(path.exists, 5, "the status file")
        status = json.loads(path.read_text())
        assert status["running"] is True and status["url"] == viewer.url
        assert status["mode"] == AUTOPILOT and status["speed_setpoint"] == 0.8
        assert status["heading_setpoint_deg"] == pytest.approx(20)
        assert set(status["commands"]) == set(sim.thrusters.names)
    final = json.loads(path.read_text())
    assert final["running"] is False and final["t"] >= status["t"]


def test_environment_changes_reach_the_simulation(sim):
    with ViewerServer(sim, port=0) as viewer:
        from usv_mujoco.physics.values import Waves, Wind

        with viewer.loop.lock:
            sim.set_environment(Environment(wind=Wind(speed=6.0, direction=math.pi / 2), waves=Waves(gain=0.1)))
        wait_until(lambda: viewer.loop.snapshot().wind_world[1] > 5.9, 5, "the wind in the snapshot")
        snap = viewer.loop.snapshot()
        assert snap.waves
        xs = np.array([0.0, 5.0])
        np.testing.assert_allclose(snap.elevation(xs, xs, 3.0), sim.elevation(xs, xs, 3.0))


# --------------------------------------------------------------- loop, pilot units
def test_divergence_pauses_the_loop_and_reset_clears_it(sim):
    errors = []
    pilot = Pilot(sim.thrusters.names, make_autopilot(sim.params, sim.com)[0])
    loop = RealTimeLoop(sim, pilot, on_error=errors.append)
    real_step = sim.step

    def diverge(*args, **kwargs):
        raise DivergenceError("simulation diverged (test)")

    sim.step = diverge
    loop.start()
    try:
        wait_until(lambda: loop.snapshot().error is not None, 5, "the error")
        snap = loop.snapshot()
        assert snap.paused and snap.error == "simulation diverged (test)" and errors == [snap.error]
        sim.step = real_step
        loop.reset()
        loop.resume()
        wait_until(lambda: loop.snapshot().t > 0.1, 5, "running again")
        assert loop.snapshot().error is None
    finally:
        loop.stop()
    assert not loop.running


def test_realtime_factor_is_validated(sim):
    pilot = Pilot(sim.thrusters.names, make_autopilot(sim.params, sim.com)[0])
    with pytest.raises(UsvError, match=r"real-time factor must be in \[0.01, 100\], got 0"):
        RealTimeLoop(sim, pilot, realtime_factor=0)
    loop = RealTimeLoop(sim, pilot)
    loop.realtime_factor = 3.0
    assert loop.realtime_factor == 3.0
    with pytest.raises(UsvError):
        loop.realtime_factor = math.nan


def test_pilot_switches_modes_and_sources(sim):
    fallback = FallbackAutopilot({"left": 1.0, "right": -1.0}, {"left": (-1.0, 1.0), "right": (-1.0, 1.0)})
    pilot = Pilot(("left", "right"), fallback)
    assert pilot.mode == OPEN_LOOP
    pilot.set_command("left", 0.3)
    commands, angles = pilot.step_inputs(sim)
    assert commands == {"left": 0.3, "right": 0.0} and angles == {"left": 0.0, "right": 0.0}
    pilot.set_speed(1.0)
    assert pilot.mode == AUTOPILOT
    commands, _ = pilot.step_inputs(sim)  # at rest, heading free: equal forward commands
    assert commands["left"] == pytest.approx(commands["right"]) and commands["left"] > 0
    pilot.set_angle("right", 0.2)
    assert pilot.mode == OPEN_LOOP and pilot.open_loop_angles["right"] == 0.2
    with pytest.raises(UsvError, match="unknown thruster 'middle'"):
        pilot.set_command("middle", 1.0)


def test_fallback_autopilot_turns_the_right_way_within_range():
    ranges = {"port": (-1.0, 1.0), "starboard": (-250.0, 500.0)}
    ap = FallbackAutopilot({"port": 1.0, "starboard": -1.0}, ranges)
    ap.set_speed(1.0)
    ap.set_heading(math.radians(60))  # to port (counter-clockwise): starboard pushes harder
    cmd = ap.commands(0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0)
    assert cmd["starboard"] / ranges["starboard"][1] > cmd["port"]
    ap.set_speed(-5.0)
    cmd = ap.commands(0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0)
    for name, (lo, hi) in ranges.items():
        assert lo <= cmd[name] <= hi
    assert cmd["port"] == -1.0 and cmd["starboard"] == -250.0


def test_make_autopilot_prefers_the_controller_library(sim, monkeypatch):
    ap, name = make_autopilot(sim.params, sim.com)
    from usv_mujoco.controllers.autopilot import Autopilot

    assert isinstance(ap, Autopilot) and name.startswith("Built-in autopilot")  # said in words

    def refuse(*args, **kwargs):
        raise ControllerError("autopilot supports exactly two fixed aft thrusters")

    monkeypatch.setattr(Autopilot, "from_params", refuse)  # a vessel the library's autopilot does not accept
    ap, name = make_autopilot(sim.params, sim.com)
    assert isinstance(ap, FallbackAutopilot) and name == (
        "viewer fallback P/PD autopilot: autopilot supports exactly two fixed aft thrusters"
    )


# ------------------------------------------------------------- the command, signals
def read_json_line(proc: subprocess.Popen, timeout: float) -> dict:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        ready, _, _ = select.select([proc.stdout], [], [], 0.2)
        if ready:
            line = proc.stdout.readline()
            if line:
                return json.loads(line)
        if proc.poll() is not None:
            break
    raise AssertionError(
        f"no JSON line from the viewer (exit {proc.poll()}): {proc.stderr.read() if proc.poll() is not None else ''}"
    )


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_view_command_stops_cleanly_on_signal(sig):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(
        [sys.executable, "-m", "usv_mujoco", "view", "--port", "0", "--json"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        serving = read_json_line(proc, 30)
        assert serving["event"] == "serving"
        port = serving["port"]
        assert urllib.request.urlopen(serving["url"], timeout=5).status == 200
        time.sleep(0.3)
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=15)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 128 + sig, err  # 130 / 143 as every command (SIGTERM used to exit 0)
    stopped = json.loads(out.strip().splitlines()[-1])
    assert stopped["event"] == "stopped" and stopped["signal"] == sig.name and stopped["t"] > 0
    assert "Traceback" not in err
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("127.0.0.1", port))
        s.listen()


def test_view_is_a_registered_sub_command():
    from usv_mujoco.__main__ import build_parser

    args = build_parser().parse_args(
        ["view", "--speed", "1.5", "--heading", "30", "--wind", "5,90", "--waves", "5,0.3"]
    )
    assert args.func.__module__ == "usv_mujoco.viewer.app"
    assert (args.host, args.port, args.speed, args.heading, args.realtime_factor) == ("127.0.0.1", 8080, 1.5, 30.0, 1.0)


# ------------------------------------------------------------------ scene and panel
def test_scene_follows_the_simulation(sim):
    """Engines steer about their pivots, thrust arrows end at the propellers, plots and status fill."""
    import mujoco

    from usv_mujoco.physics.frames import quat_to_mat
    from usv_mujoco.viewer.scene import THRUST_SCALE

    with ViewerServer(sim, port=0, realtime_factor=4.0) as viewer:
        scene = viewer.scene
        built = [(p.scales, p.axes) for p in (viewer.panel.speed_plot, viewer.panel.command_plot)]
        with viewer.loop.lock:
            viewer.pilot.set_command("left", 0.8)
            viewer.pilot.set_angle("left", 0.4)
        wait_until(lambda: scene.thrust_arrows[0].visible, 5, "the left thrust arrow")
        time.sleep(0.6)  # let the plots refresh (2 Hz)
        viewer.loop.pause()  # a still picture: the renderer catches up with the last step
        time.sleep(0.3)
        snap = viewer.loop.snapshot()
        i = sim.thrusters.names.index("left")
        site = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_SITE, "engine_left")
        np.testing.assert_allclose(scene.engine_frames["left"].position, sim.model.site_pos[site])
        np.testing.assert_allclose(scene.engine_frames["left"].wxyz, [math.cos(0.2), 0, 0, math.sin(0.2)], atol=1e-9)
        np.testing.assert_allclose(scene.engine_frames["right"].wxyz, [1, 0, 0, 0])
        engine_geoms = set(sim.params.engine_geoms["left"])
        assert engine_geoms and engine_geoms <= set(scene.mesh_handles)
        point, direction = sim.thrusters.point_and_direction(i)
        tail, head = scene.thrust_arrows[i].points[0]
        np.testing.assert_allclose(np.cross(head - tail, direction), 0.0, atol=1e-5)  # along the thrust
        z = snap.position[2] + (quat_to_mat(np.asarray(snap.quat)) @ np.array([point, head, tail]).T)[2]
        assert z[0] < snap.water_level < min(z[1], z[2])  # the propeller is under water, its arrow above it
        length = np.linalg.norm(head - tail)
        assert length == pytest.approx(THRUST_SCALE * snap.thrust[i], rel=1e-5)
        assert not scene.thrust_arrows[1].visible  # right engine idle
        hull = scene.body_frames[sim.body]  # following: the world shifts so that the hull sits at the origin
        np.testing.assert_allclose(hull.position, snap.position)
        np.testing.assert_allclose(scene.root_frame.position[:2], -snap.position[:2])
        t, u, setpoint = viewer.panel.speed_plot.data
        assert len(t) > 5 and np.all(np.diff(t) > 0) and len(u) == len(t) == len(setpoint)
        for plot in (viewer.panel.speed_plot, viewer.panel.command_plot):  # y ticks of their own, 2 or more
            lo, hi = plot.scales["y"]["range"]
            ticks = plot.axes[1]["splits"]
            assert len(ticks) >= 2 and lo <= min(ticks) < max(ticks) <= hi, (lo, hi, ticks)
        # the axes stay as built while the data move (a changed axis rebuilds the chart in the browser, whose
        # x axis viser's client then sets to a wrong second of the data), and they hold the data
        assert [(p.scales, p.axes) for p in (viewer.panel.speed_plot, viewer.panel.command_plot)] == built
        lo, hi = viewer.panel.command_plot.scales["y"]["range"]
        assert lo <= -0.5 and 0.8 <= hi
        content = viewer.panel.status.content
        assert "**open loop**" in content and "left +0.80" in content and "**paused**" in content


def test_thrust_arrows_float_over_the_propellers_and_the_trail_lies_on_the_water_as_drawn(vessel):
    """The propellers are under water: each thrust arrow's head is THRUST_ARROW_LIFT over the drawn surface right
    above its propeller, the trail TRAIL_HEIGHT over it (on the water, under the hull), waves exaggerated too."""
    from usv_mujoco.physics.frames import quat_to_mat
    from usv_mujoco.physics.values import Waves
    from usv_mujoco.viewer.scene import THRUST_ARROW_LIFT, TRAIL_HEIGHT

    relief = 3.0
    sim = Simulation(vessel, Environment(waves=Waves(period=4.0, gain=1.0)))
    with ViewerServer(sim, port=0, realtime_factor=4.0) as viewer:
        scene = viewer.scene
        scene.relief = relief
        with viewer.loop.lock:
            viewer.pilot.set_speed(1.5)
        wait_until(lambda: all(a.visible for a in scene.thrust_arrows) and viewer.loop.snapshot().t > 3.0, 10,
                   "both thrust arrows under way")  # fmt: skip
        viewer.loop.pause()
        time.sleep(0.6)  # the renderer draws the paused state (trail: 4 Hz)
        snap = viewer.loop.snapshot()
        rot = quat_to_mat(np.asarray(snap.quat))

        def surface(x, y):
            return snap.water_level + relief * np.asarray(snap.elevation(np.atleast_1d(x), np.atleast_1d(y), snap.t))

        for i, arrow in enumerate(scene.thrust_arrows):
            tail, head = (snap.position + rot @ np.asarray(p, float) for p in arrow.points[0])  # world ENU
            propeller = snap.position + rot @ snap.thrust_points[i]
            np.testing.assert_allclose(head[:2], propeller[:2], atol=1e-5)
            assert head[2] - surface(*head[:2])[0] == pytest.approx(THRUST_ARROW_LIFT, abs=1e-5)
            assert tail[2] > surface(*tail[:2])[0]
        points = np.asarray(scene.trail.points).reshape(-1, 3)  # world ENU (the node shifted by the follow offset)
        assert len(points) > 4
        np.testing.assert_allclose(points[:, 2] - surface(points[:, 0], points[:, 1]), TRAIL_HEIGHT, atol=1e-5)
    # at the waterline: nearer the calm water than a third of the way up to the lowest part of the hull
    # that is clear of it at rest (the stern cross beam), so that it passes under the hull, never over it
    lows = [float(np.min(m.mesh.vertices[:, 2])) + sim.equilibrium.z - snap.water_level for m in scene.meshes]
    assert 0.0 < TRAIL_HEIGHT < min(z for z in lows if z > 0.0) / 3.0


def test_a_task_s_goals_are_drawn_and_reported(sim):
    """view --task: the goal poses become scene nodes (a mark and a heading arrow each), the status file and
    line name the task and the nearest goal."""
    goals = ((10.0, 5.0, 0.5), (30.0, -4.0, -1.0))
    with ViewerServer(sim, port=0, goals=goals, task_label="wayfinding run 1") as viewer:
        scene = viewer.scene
        assert scene.goals == goals
        assert np.allclose(np.asarray(scene.goal_marks.points)[:, :2], [g[:2] for g in goals])
        tips = np.asarray(scene.goal_arrows.points)[:, 1, :2] - np.asarray(scene.goal_arrows.points)[:, 0, :2]
        assert np.allclose(np.arctan2(tips[:, 1], tips[:, 0]), [g[2] for g in goals])  # along each goal heading
        status = viewer.status()
        assert status["task"] == {"label": "wayfinding run 1", "goals": [list(g) for g in goals], "controller": None}
        viewer.panel.update_status(viewer.loop.snapshot(), 0)
        assert "wayfinding run 1: 2 goal pose(s) drawn, nearest 11.2 m" in viewer.panel.status.content
        # viser counts a browser from its first camera report on, seconds after the page shows this line:
        # the line (read only by a connected page) says at least 1, the status file viser's own count
        assert "clients 1" in viewer.panel.status.content and status["clients"] == 0


def test_view_with_an_unknown_task_is_one_error_line(capsys):
    from usv_mujoco.__main__ import command_line as main

    assert main(["view", "--task", "no-such-task", "--port", "0"]) == 2
    assert "usv-mujoco: error:" in capsys.readouterr().err


def test_a_malformed_websocket_message_is_one_line_and_the_viewer_serves_on():
    """viser's decode error used to print a traceback per message on the viewer's stderr."""
    import asyncio

    import websockets

    proc = subprocess.Popen([sys.executable, "-m", "usv_mujoco", "view", "--port", "0", "--json"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONUNBUFFERED="1"))  # fmt: skip
    try:
        serving = read_json_line(proc, 30)

        async def send_garbage() -> None:
            for payload in (b"\x00\x01garbage", b"\xff" * 10):
                async with websockets.connect(f"ws://127.0.0.1:{serving['port']}",
                                              subprotocols=[f"viser-v{viser.__version__}"]) as ws:  # fmt: skip
                    await ws.send(payload)
                    with contextlib.suppress(websockets.ConnectionClosed):
                        await asyncio.wait_for(ws.recv(), 2.0)

        asyncio.run(send_garbage())
        assert urllib.request.urlopen(serving["url"], timeout=5).status == 200  # still serving
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=15)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert "Traceback" not in err, err
    closed = [line for line in err.splitlines() if "a browser connection was closed (msgspec.DecodeError" in line]
    assert len(closed) == 2 and all(line.startswith("usv-mujoco: warning: ") for line in closed), err


def test_the_objects_in_the_water_are_drawn_and_follow_their_bodies():
    """The scenario's objects (a static buoy and a floating animal) are meshes in the scene, each under its body's
    frame, placed where the simulation has the body."""
    from usv_mujoco.runs.prepare import prepare
    from usv_mujoco.runs.scenario import Scenario
    from usv_mujoco.world.objects import Follower, WorldObject

    objects = (
        WorldObject("mb_marker_buoy_red", "red", (8.0, 2.0, 0.0)),
        WorldObject("turtle", "turtle", (-6.0, 3.0, 0.0), follower=Follower(((-6.0, 20.0),), force=6.0)),
    )
    sim = prepare(Scenario(objects=objects, duration=5.0)).simulation  # fmt: skip
    with ViewerServer(sim, port=0, realtime_factor=4.0) as viewer:
        scene = viewer.scene
        for name in ("red", "turtle"):
            body = sim.model.body(f"object_{name}").id
            assert any(m.startswith(f"object_{name}_") for m in scene.mesh_handles)
            time.sleep(0.5)
            viewer.loop.pause()
            time.sleep(0.3)
            snap = viewer.loop.snapshot()
            scene.update(snap, None)
            np.testing.assert_allclose(scene.body_frames[body].position, snap.body_xpos[body])
        turtle = sim.model.body("object_turtle").id
        assert snap.body_xpos[turtle][1] != 3.0  # it swims (the frame moves with it)


def test_view_task_draws_the_lidar_scan_in_the_scene():
    """``view --task follow-path``: the scene's lidar cloud is the task's last scan, shifted with the followed
    world."""
    import argparse

    from usv_mujoco.physics.values import Environment
    from usv_mujoco.tasks.task import load_task
    from usv_mujoco.viewer.app import task_simulation

    args = argparse.Namespace(model="wamv", package=[], arg=[], run=0, dt=None, wind=None, waves=None, current=None)
    sim, control = task_simulation(load_task("follow-path"), args, Environment())
    with ViewerServer(sim, port=0, realtime_factor=4.0, task_control=control) as viewer:
        scene = viewer.scene
        wait_until(lambda: scene.lidar_cloud.visible, 10, "the lidar cloud")
        viewer.loop.pause()
        time.sleep(0.3)
        snap = viewer.loop.snapshot()
        scene.update(snap, None)
        drawn = np.asarray(scene.lidar_cloud.points, float) + np.asarray(scene.lidar_cloud.position)
        np.testing.assert_allclose(drawn - np.asarray(scene.root_frame.position), snap.lidar_points, atol=0.02)
        assert np.max(np.abs(scene.lidar_cloud.points)) < 130.0  # sent near the vessel: 16-bit floats
