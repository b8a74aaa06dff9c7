"""ViewerServer: a running simulation served with viser.

Three kinds of threads:

* the simulation thread (:class:`~usv_mujoco.viewer.realtime.RealTimeLoop`)
  steps physics at real time × the factor, whether or not anyone watches;
* the render thread takes a snapshot under the simulation lock at ``fps``
  and updates the scene, the status text, the plots and the optional status
  file — without holding the lock while it talks to
  viser;
* viser's own threads run the web server and the GUI callbacks (which take
  the simulation lock, see :mod:`~usv_mujoco.viewer.panel`).

Clients come and go freely: the scene and GUI live on the server, and a new
client receives them on connection. :meth:`ViewerServer.stop` stops both
threads and the web server and frees the port.
"""

from __future__ import annotations

import contextlib
import errno
import io
import ipaddress
import json
import logging
import math
import socket
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from usv_mujoco.controllers.fallback import viewer_autopilot
from usv_mujoco.errors import UsvError
from usv_mujoco.io.output import write_text
from usv_mujoco.viewer.pilot import Pilot, TaskControl
from usv_mujoco.viewer.realtime import RealTimeLoop, Snapshot

if TYPE_CHECKING:
    import viser

    from usv_mujoco.viewer.panel import ControlPanel
    from usv_mujoco.viewer.scene import VesselScene

__all__ = ["ViewerServer", "check_port_free", "is_loopback", "port_in_use_message"]


def port_in_use_message(port: int) -> str:
    return f"port {port} is already in use (another viewer or server?); choose another with --port"


def check_port_free(host: str, port: int) -> None:
    """Raise UsvError with one clear line if ``host:port`` cannot be listened on.

    Binds and closes a probe socket with SO_REUSEADDR, as the web server does,
    so a port only held by closed connections (TIME_WAIT) counts as free.
    """
    if not isinstance(port, int) or not 0 <= port <= 65535:
        raise UsvError(f"--port must be in [0, 65535], got {port!r}")
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except socket.gaierror as exc:
        raise UsvError(f"cannot listen on host {host!r}: {exc.strerror}") from None
    if port == 0:
        return
    for family, kind, proto, _, addr in infos:
        with socket.socket(family, kind, proto) as probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            try:
                probe.bind(addr)
            except OSError as exc:
                if exc.errno == errno.EADDRINUSE:
                    raise UsvError(port_in_use_message(port)) from None
                if exc.errno == errno.EACCES:
                    raise UsvError(
                        f"no permission to listen on port {port} (ports below 1024 need privileges)"
                    ) from None
                raise UsvError(f"cannot listen on {host}:{port}: {exc.strerror}") from None


def is_loopback(host: str) -> bool:
    """True for localhost / 127.0.0.0/8 / ::1."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class _HandshakeNoiseFilter(logging.Filter):
    """Drops websockets' "opening handshake failed" tracebacks: browsers open speculative
    connections that they close without a request; nothing is wrong."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "opening handshake failed" not in record.getMessage()


class _OneLineHandler(logging.Handler):
    """websockets' other server errors as one warning line each on stderr, never a traceback: a connection
    whose messages viser cannot decode (a malformed or foreign client) is closed by viser; the viewer goes on
    serving everyone else, and the line says what ended that one connection."""

    def emit(self, record: logging.LogRecord) -> None:
        exc = record.exc_info[1] if record.exc_info else None
        what = f"{type(exc).__module__}.{type(exc).__name__}: {exc}" if exc is not None else record.getMessage()
        sys.stderr.write(f"usv-mujoco: warning: a browser connection was closed ({' '.join(what.split())[:300]})\n")


def _install_log_filter() -> None:
    logger = logging.getLogger("websockets.server")
    if not any(isinstance(f, _HandshakeNoiseFilter) for f in logger.filters):
        logger.addFilter(_HandshakeNoiseFilter())
    if not any(isinstance(h, _OneLineHandler) for h in logger.handlers):
        logger.addHandler(_OneLineHandler(logging.WARNING))
        logger.propagate = False  # Python's last-resort handler printed the traceback


def _quiet_stop(server) -> None:
    with contextlib.redirect_stdout(io.StringIO()):  # viser prints "Server stopped"
        server.stop()


def _default_log(message: str) -> None:
    sys.stderr.write(f"usv-mujoco: warning: {message}\n")


class ViewerServer:
    """Serve a simulation in the browser; the simulation runs in its own thread.

    Args:
        sim: the Simulation to run (do not step it elsewhere while served).
        host: interface to bind (default loopback only).
        port: TCP port (0: any free port; see :attr:`port` after start).
        realtime_factor: simulated seconds per wall second.
        speed: initial surge speed setpoint [m/s] (engages the autopilot).
        heading: initial heading setpoint [rad] (engages the autopilot).
        fps: scene update rate [1/s].
        status_file: if set, a JSON status (time, speed, mode ...) is written there ~5 times a second.
        label: title of the GUI panel.
        log: where warnings go (default stderr).
        goals: task goal poses (x, y [m], heading [rad]) drawn in the scene, e.g. a VRX task's (view --task).
        task_label: what the task is (shown in the status line), e.g. "station-keeping run 1".
        task_control: the task's own controller; it drives from the start (unless ``speed`` or ``heading``
            engage the autopilot) until the user takes control (the panel's button, or any setpoint/slider).
    """

    def __init__(
        self,
        sim,
        *,
        host: str = "127.0.0.1",
        port: int = 8080,
        realtime_factor: float = 1.0,
        speed: float | None = None,
        heading: float | None = None,
        fps: float = 20.0,
        status_file: str | Path | None = None,
        label: str = "usv-mujoco",
        log: Callable[[str], None] = _default_log,
        goals: Sequence[tuple[float, float, float]] = (),
        task_label: str = "",
        task_control: TaskControl | None = None,
    ) -> None:
        if not isinstance(fps, (int, float)) or not 1 <= fps <= 60:
            raise UsvError(f"fps must be in [1, 60], got {fps!r}")
        for name, value in (("speed", speed), ("heading", heading)):
            if value is not None and not math.isfinite(value):
                raise UsvError(f"{name} setpoint must be finite, got {value!r}")
        self.sim = sim
        self.host = host
        self.requested_port = port
        self.fps = float(fps)
        self.status_file = Path(status_file) if status_file is not None else None
        if self.status_file is not None and not self.status_file.parent.is_dir():
            raise UsvError(f"status file folder {self.status_file.parent} does not exist")
        self.label = label
        self.log = log
        self.goals = tuple(tuple(float(v) for v in g) for g in goals)
        self.task_label = task_label
        autopilot, self.autopilot_name = viewer_autopilot(sim.params, sim.com)
        self.pilot = Pilot(sim.thrusters.names, autopilot, task_control)
        if speed is not None:
            self.pilot.set_speed(speed)
        if heading is not None:
            self.pilot.set_heading(heading)
        self.loop = RealTimeLoop(sim, self.pilot, realtime_factor, on_error=self._on_sim_error)
        self.server: viser.ViserServer | None = None
        self.scene: VesselScene | None = None
        self.panel: ControlPanel | None = None
        self._stop = threading.Event()
        self._render_thread: threading.Thread | None = None
        self._render_errors: set[str] = set()

    # ------------------------------------------------------------ lifecycle
    def start(self) -> ViewerServer:
        """Bind the port, build scene and GUI, start the simulation and render threads."""
        if self.server is not None:
            return self
        check_port_free(self.host, self.requested_port)
        import viser

        from usv_mujoco.viewer.panel import ControlPanel
        from usv_mujoco.viewer.scene import VesselScene

        _install_log_filter()
        with contextlib.redirect_stdout(io.StringIO()):  # viser prints a banner regardless of verbose
            server = viser.ViserServer(host=self.host, port=self.requested_port, label=self.label, verbose=False)
        # the floating panel (the fixed sidebar collapses uPlot charts to zero width in viser 1.1); no share button
        server.gui.configure_theme(control_layout="floating", control_width="medium", show_share_button=False)
        if self.requested_port and server.get_port() != self.requested_port:  # lost a race for the port
            _quiet_stop(server)
            raise UsvError(port_in_use_message(self.requested_port))
        self.server = server
        try:
            self.scene = VesselScene(server, self.sim.model, self.sim.params, self.sim.body)
            self.scene.set_goals(self.goals)
            self.panel = ControlPanel(server, self.loop, self.scene, self.autopilot_name, self.task_label)
            self.scene.update(self.loop.snapshot(), None)

            def recount(client) -> None:  # the status line counts a client from its first frame on
                if self.panel is not None:
                    self.panel.update_status(self.loop.snapshot(), self.clients())

            server.on_client_connect(recount)
            server.on_client_disconnect(recount)
        except BaseException:
            self.server = None
            _quiet_stop(server)
            raise
        self._stop.clear()
        self.loop.start()
        self._render_thread = threading.Thread(target=self._render_loop, name="usv-mujoco-render", daemon=True)
        self._render_thread.start()
        return self

    def stop(self) -> None:
        """Stop the render and simulation threads and the web server (frees the port). Idempotent."""
        self._stop.set()
        if self._render_thread is not None:
            self._render_thread.join(5.0)
            self._render_thread = None
        self.loop.stop()
        if self.server is not None:
            if self.status_file is not None:
                self._write_status(self.loop.snapshot(), running=False)
            server, self.server = self.server, None
            _quiet_stop(server)

    def __enter__(self) -> ViewerServer:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    # ------------------------------------------------------------ read-outs
    @property
    def port(self) -> int:
        """The bound port (the requested one before start)."""
        return self.server.get_port() if self.server is not None else self.requested_port

    @property
    def url(self) -> str:
        host = self.host
        if host in ("0.0.0.0", "", "::"):
            host = "127.0.0.1"
        elif ":" in host:
            host = f"[{host}]"
        return f"http://{host}:{self.port}"

    @property
    def running(self) -> bool:
        return self.server is not None and self.loop.running

    def clients(self) -> int:
        return len(self.server.get_clients()) if self.server is not None else 0

    def status(self, snap: Snapshot | None = None, running: bool = True) -> dict:
        """Machine-readable status (what ``--status-file`` holds)."""
        s = self.loop.snapshot() if snap is None else snap
        roll, pitch, yaw = s.euler
        names = s.names
        with self.loop.lock:
            waypoints = [list(w) for w in self.pilot.waypoints]
        return {
            "running": running,
            "url": self.url,
            "t": s.t,
            "steps": s.steps,
            "x": float(s.position[0]),
            "y": float(s.position[1]),
            "z": float(s.position[2]),
            "roll_deg": math.degrees(roll),
            "pitch_deg": math.degrees(pitch),
            "heading_deg": math.degrees(yaw),
            "u": float(s.nu[0]),
            "v": float(s.nu[1]),
            "r": float(s.nu[5]),
            "mode": s.mode,
            "autopilot": self.autopilot_name,
            "speed_setpoint": s.speed_setpoint,
            "heading_setpoint_deg": None if s.heading_setpoint is None else math.degrees(s.heading_setpoint),
            "waypoints": waypoints,
            "task": self._task_status(),
            "commands": {n: float(c) for n, c in zip(names, s.commands)},
            "thrust": {n: float(c) for n, c in zip(names, s.thrust)},
            "angles_deg": {n: math.degrees(float(c)) for n, c in zip(names, s.angles)},
            "wind": [float(c) for c in s.wind_world],
            "waves": s.waves,
            "paused": s.paused,
            "realtime_factor": s.realtime_factor,
            "measured_rtf": s.measured_rtf,
            "clients": self.clients(),
            "error": s.error,
        }

    def _task_status(self) -> dict | None:
        """The status's "task": its label, goal poses and the controller that drives while in task mode."""
        control = self.pilot.task
        if not self.goals and control is None:
            return None
        return {"label": self.task_label, "goals": [list(g) for g in self.goals],
                "controller": None if control is None else control.label}  # fmt: skip

    # --------------------------------------------------------------- render
    def _on_sim_error(self, message: str) -> None:
        self.log(f"simulation paused: {message}")

    def _render_loop(self) -> None:
        period = 1.0 / self.fps
        last = {"trail": -math.inf, "status": -math.inf, "plots": -math.inf, "file": -math.inf}
        while not self._stop.is_set():
            started = time.perf_counter()
            try:
                self._render_once(started, last)
            except Exception as exc:  # keep serving; report each distinct failure once
                text = f"{type(exc).__name__}: {exc}"
                if text not in self._render_errors:
                    self._render_errors.add(text)
                    self.log(f"viewer update failed: {text}")
            self._stop.wait(max(0.0, period - (time.perf_counter() - started)))

    def _render_once(self, now: float, last: dict[str, float]) -> None:
        assert self.scene is not None and self.panel is not None
        snap = self.loop.snapshot()
        trail = None
        history = None
        if now - last["trail"] >= 0.25 or now - last["plots"] >= 0.5:
            history = self.loop.history_arrays()
        if history is not None and now - last["trail"] >= 0.25:
            trail = np.vstack([history["xy"], snap.position[None, 0:2]])
            last["trail"] = now
        self.scene.update(snap, trail)
        if now - last["status"] >= 0.25:
            self.panel.update_status(snap, self.clients())
            last["status"] = now
        if history is not None and now - last["plots"] >= 0.5:
            self.panel.update_plots(history)
            last["plots"] = now
        if self.status_file is not None and now - last["file"] >= 0.2:
            self._write_status(snap)
            last["file"] = now

    def _write_status(self, snap: Snapshot, running: bool = True) -> None:
        path = self.status_file
        assert path is not None
        write_text(path, json.dumps(self.status(snap, running)) + "\n")  # a random temporary name: no planted link
