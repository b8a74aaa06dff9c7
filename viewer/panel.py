"""The viewer's GUI panel: simulation controls, setpoints, open-loop thrusters, environment, plots.

Every callback that reads or changes the simulation, the pilot or the loop
takes the simulation lock (``loop.lock``). Callbacks ignore events without a
client: those come from the server's own programmatic value changes.

Controls:

* Task (``view --task``): who drives, and one button that hands control to the user ("Take control": open
  loop at the sliders' commands) or back to the task's controller;
* Simulation: pause/resume, reset, real-time factor, follow the boat, show the vessel;
* Autopilot: surge speed setpoint [m/s], heading hold and setpoint [deg]
  (moving either engages the autopilot); its button says whether it drives;
* Waypoints: a click on the water adds one after those ahead (the autopilot
  follows them, LOS), "Clear waypoints" stops; they are drawn in the scene;
* Open loop: one command slider per thruster (its mapping's command range)
  and an engine-angle slider [deg] where the engine steers (moving any
  switches to open loop);
* Environment: wind speed [m/s], direction [deg], gust gain [m/s]; wave
  period [s] and gain [-] (gain 0: calm); the waves' drawn relief (×1: true
  scale; the status line says when it is exaggerated);
* status text (t, u, heading, mode, real-time factor) and live plots of the
  surge speed versus its setpoint and of the thruster commands (uPlot), their
  y axes fixed to the ranges of the speed slider and of the thrusters'
  commands (noise is never magnified; and a chart whose axis changes is
  rebuilt in the browser, where viser's client then shows a wrong second or
  so of the data: ``update_plots`` only ever sends data), with 2 to 5 round y
  ticks of their own (:func:`y_ticks`: uPlot's automatic ones want 30 px
  apart, and the charts' ~50 px high plot areas got one).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from usv_mujoco.physics.values import Waves, Wind
from usv_mujoco.viewer.pilot import AUTOPILOT, TASK
from usv_mujoco.viewer.realtime import RealTimeLoop, Snapshot

__all__ = ["ControlPanel", "format_status"]

SPEED_RANGE = (-1.0, 3.0)  # [m/s]
PLOT_SAMPLES = 300  # 30 s at the history's 0.1 s
#: the y ticks' steps, times a power of ten
TICK_STEPS = (1.0, 2.0, 2.5, 5.0)
#: CSS for viser's page: the panel's top-level sections switch at once, from their first frame on. When the GUI
#: arrives, viser collapses its connection panel (server address, "Save Canvas", "Reset View": ~400 px) and
#: fades and grows the GUI in, 200 ms transitions whose first frame holds the old panel's height, invisible,
#: and the GUI at no height or opacity; while software WebGL keeps the page busy with the scene's first frames
#: (seconds), the panel showed that blank. Only the top level: the folders keep their animation.
_TOP = ".mantine-ScrollArea-content > div > div"
PANEL_CSS = (
    f"{_TOP}[aria-hidden='true'][inert] {{ height: 0 !important; }} "
    f"{_TOP}[style*='grid-template-rows'], {_TOP}[style*='grid-template-rows'] > div {{ transition: none !important; }}"
)
ENGAGE, ENGAGED = "Engage autopilot", "Autopilot engaged"
#: the task folder's button while the task's controller drives / while the user does
TAKE_CONTROL, BACK_TO_TASK = "Take control", "Back to the task controller"
SERIES_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")


def y_ticks(lo: float, hi: float, most: int = 5) -> list[float]:
    """Round y ticks for the axis [lo, hi] (lo < hi): the multiples of the smallest step of TICK_STEPS × 10^k
    that is at least (hi - lo) / ``most``, in the axis less a tenth of it at either end (where a label would be
    cut off). 2 to ``most`` of them: the step is under 0.4 (hi - lo), the ticks' room 0.8 (hi - lo)."""
    rough = (hi - lo) / most
    power = 10.0 ** math.floor(math.log10(rough))
    step = next((m * power for m in (*TICK_STEPS, 10.0) if m * power >= rough * (1 - 1e-9)))
    margin = 0.1 * (hi - lo)
    first, last = math.ceil((lo + margin) / step - 1e-9), math.floor((hi - margin) / step + 1e-9)
    return [round(k * step, 10) for k in range(first, last + 1)]


def plot_axes(bounds) -> tuple[dict, dict]:
    """uPlot's axes of a live plot whose y axis is ``bounds``: x automatic, y with :func:`y_ticks`."""
    return {}, {"splits": tuple(y_ticks(*bounds))}


def format_status(snap: Snapshot, clients: int, relief: float = 1.0, waypoints: int = 0, controller: str = "") -> str:
    """The status text (markdown): time, speed, heading, mode (``controller``: the task controller's label),
    real-time factor, environment."""
    roll, pitch, yaw = snap.euler
    lines = [
        f"**t** = {snap.t:.1f} s · **RTF** {snap.measured_rtf:.2f} (target {snap.realtime_factor:g})"
        + (" · **paused**" if snap.paused else ""),
        f"**u** = {snap.nu[0]:.2f} m/s · **heading** {math.degrees(yaw):.1f}°",
    ]
    if snap.mode == AUTOPILOT:
        sp = "off" if snap.speed_setpoint is None else f"{snap.speed_setpoint:.2f} m/s"
        hd = "free" if snap.heading_setpoint is None else f"{math.degrees(snap.heading_setpoint):.0f}°"
        hd = f"LOS to {waypoints} waypoint{'s' if waypoints > 1 else ''}" if waypoints else hd
        lines.append(f"**autopilot**: speed {sp}, heading {hd}")
    elif snap.mode == TASK:
        lines.append(f"**task controller** drives: {controller}")
    else:
        cmds = ", ".join(f"{n} {c:+.2f}" for n, c in zip(snap.names, snap.commands))
        lines.append(f"**open loop**: {cmds}")
    wind = float(np.linalg.norm(snap.wind_world[0:2]))
    waves = "off"
    if snap.waves:
        waves = "on, drawn at true scale" if relief == 1.0 else f"on, drawn ×{relief:g} (exaggerated)"
    lines.append(f"wind {wind:.1f} m/s · waves {waves} · clients {clients}")
    if snap.error:
        lines.append(f"**stopped**: {snap.error} — press Reset")
    return "  \n".join(lines)


class ControlPanel:
    """Builds the GUI on ``server`` and keeps its read-outs current.

    Args:
        server: the viser server.
        loop: the simulation thread (its lock, sim and pilot).
        scene: the VesselScene (for "show vessel").
        autopilot_name: which autopilot drives the closed loop (shown in the panel).
    """

    def __init__(self, server, loop: RealTimeLoop, scene, autopilot_name: str = "", task_label: str = "") -> None:
        self.server = server
        self.loop = loop
        self.sim = loop.sim
        self.pilot = loop.pilot
        self.scene = scene
        self.task_label = task_label
        self._build(autopilot_name)
        server.gui.add_html(f"<style>{PANEL_CSS}</style>", order=1000.0)  # last: no gap among the controls

    # ---------------------------------------------------------------- build
    def _build(self, autopilot_name: str) -> None:
        """The panel's widgets, top to bottom as the user sees them."""
        # Over 80 lines on purpose: the GUI declared in screen order is its own map; split, a reader would jump
        # between functions to see one panel (one of the three long functions the layout allows).
        gui = self.server.gui
        sim, pilot = self.sim, self.pilot
        self.status = gui.add_markdown("**t** = 0.0 s", order=0)
        self.task_button = None
        if pilot.task is not None:
            with gui.add_folder("Task", order=0.5):
                gui.add_markdown(f"<small>{self.task_label}: {pilot.task.label}</small>")
                first = TAKE_CONTROL if pilot.mode == TASK else BACK_TO_TASK
                self.task_button = gui.add_button(first, hint="You drive (open loop), or the task's controller again")
        with gui.add_folder("Simulation", order=3):
            self.pause_button = gui.add_button("Pause")
            self.reset_button = gui.add_button("Reset")
            rtf = self.loop.realtime_factor
            self.rtf_slider = gui.add_slider(
                "Real-time factor", min=min(0.1, rtf), max=max(10.0, rtf), step=0.1, initial_value=rtf
            )
            self.follow_box = gui.add_checkbox("Follow boat", True)
            self.vessel_box = gui.add_checkbox("Show vessel", True)
        with gui.add_folder("Autopilot", order=1):
            sp = pilot.speed_setpoint
            speed_axis = [min(SPEED_RANGE[0], math.floor(sp or 0.0)), max(SPEED_RANGE[1], math.ceil(sp or 0.0))]
            self.speed_slider = gui.add_slider(
                "Speed setpoint [m/s]",
                min=speed_axis[0],
                max=speed_axis[1],
                step=0.1,
                initial_value=0.0 if sp is None else round(sp, 1),
                hint="Surge speed setpoint; changing it engages the autopilot",
            )
            hd = pilot.heading_setpoint
            self.hold_box = gui.add_checkbox("Hold heading", hd is not None)
            self.heading_slider = gui.add_slider(
                "Heading setpoint [deg]",
                min=-180.0,
                max=180.0,
                step=1.0,
                initial_value=0.0 if hd is None else round(math.degrees(math.remainder(hd, 2 * math.pi))),
                hint="Yaw setpoint, world ENU, counter-clockwise from +x (east); engages the autopilot",
            )
            self.engage_button = gui.add_button(ENGAGE, hint="Back to closed loop with these setpoints")
            if autopilot_name:
                gui.add_markdown(f"<small>{autopilot_name}</small>")
        with gui.add_folder("Waypoints", order=4, expand_by_default=False):
            self.click_box = gui.add_checkbox("Click water to add", pilot.follows_waypoints,
                                              hint="A click on the water adds a waypoint after those ahead",
                                              disabled=not pilot.follows_waypoints)  # fmt: skip
            self.clear_button = gui.add_button("Clear waypoints", disabled=not pilot.follows_waypoints)
        self.command_sliders = {}
        self.angle_sliders = {}
        with gui.add_folder("Open loop", order=5, expand_by_default=False):
            for name in sim.thrusters.names:
                lo, hi = sim.params.thruster(name).mapping.command_range
                self.command_sliders[name] = gui.add_slider(
                    f"{name} command",
                    min=lo,
                    max=hi,
                    step=(hi - lo) / 200,
                    initial_value=0.0,
                    hint="Open-loop thruster command (mapping units); switches to open loop",
                )
            for name in sim.thrusters.names:
                lim = math.degrees(sim.params.thruster(name).max_angle)
                if lim > 0:
                    self.angle_sliders[name] = gui.add_slider(
                        f"{name} angle [deg]", min=-lim, max=lim, step=1.0, initial_value=0.0
                    )
        env = sim.environment
        wind = env.wind or Wind()
        waves = env.waves
        with gui.add_folder("Environment", order=6, expand_by_default=False):
            self.wind_speed = gui.add_slider(
                "Wind speed [m/s]", min=0.0, max=max(30.0, wind.speed), step=0.5, initial_value=wind.speed
            )
            self.wind_dir = gui.add_slider(
                "Wind towards [deg]",
                min=-180.0,
                max=180.0,
                step=5.0,
                initial_value=float(round(math.degrees(math.remainder(wind.direction, 2 * math.pi)))),
            )
            self.gust_gain = gui.add_slider(
                "Gust gain [m/s]", min=0.0, max=max(10.0, wind.gust_gain), step=0.1, initial_value=wind.gust_gain
            )
            period = waves.period if waves is not None else Waves().period
            gain = waves.gain if waves is not None else 0.0
            self.wave_period = gui.add_slider(
                "Wave period [s]", min=1.0, max=max(20.0, period), step=0.5, initial_value=period
            )
            self.wave_gain = gui.add_slider("Wave gain [-]", min=0.0, max=max(3.0, gain), step=0.05, initial_value=gain)
            self.relief_slider = gui.add_slider("Wave relief [x]", min=1.0, max=10.0, step=0.5, initial_value=1.0,
                                                hint="Drawn wave heights / true ones (1: true scale)")  # fmt: skip
        kinds = {sim.params.thruster(n).mapping.kind for n in sim.thrusters.names}
        self._command_unit = "N" if kinds == {"newtons"} else "-"
        with gui.add_folder("Plots", order=2):  # on the first screen, after the autopilot
            z = np.zeros(2)
            bounds = [sim.params.thruster(n).mapping.command_range for n in sim.thrusters.names]
            command_axis = [min(lo for lo, _ in bounds), max(hi for _, hi in bounds)]
            self.speed_plot = gui.add_uplot(
                data=(np.array([0.0, 0.1]), z, z),
                series=(
                    {"label": "t [s]"},
                    {"label": "u [m/s]", "stroke": SERIES_COLOURS[0], "width": 2},
                    {"label": "setpoint [m/s]", "stroke": SERIES_COLOURS[1], "width": 1, "dash": [6, 4]},
                ),
                title="Surge speed [m/s]",
                scales={"x": {"time": False}, "y": {"range": speed_axis}},
                axes=plot_axes(speed_axis),
                aspect=2.4,
            )
            names = sim.thrusters.names
            self.command_plot = gui.add_uplot(
                data=(np.array([0.0, 0.1]), *([z] * len(names))),
                series=(
                    {"label": "t [s]"},
                    *(
                        {"label": n, "stroke": SERIES_COLOURS[i % len(SERIES_COLOURS)], "width": 2}
                        for i, n in enumerate(names)
                    ),
                ),
                title=f"Thruster commands [{self._command_unit}]",
                scales={"x": {"time": False}, "y": {"range": command_axis}},
                axes=plot_axes(command_axis),
                aspect=2.4,
            )
        self._connect()

    # ------------------------------------------------------------ callbacks
    def _connect(self) -> None:
        loop, pilot = self.loop, self.pilot

        @self.pause_button.on_click
        def _(event) -> None:
            if loop.paused:
                loop.resume()
            else:
                loop.pause()
            self.pause_button.label = "Resume" if loop.paused else "Pause"

        self.reset_button.on_click(lambda event: loop.reset())
        if self.task_button is not None:
            self.task_button.on_click(lambda event: self.hand_over())

        @self.rtf_slider.on_update
        def _(event) -> None:
            if event.client is not None:
                loop.realtime_factor = float(self.rtf_slider.value)

        @self.follow_box.on_update
        def _(event) -> None:
            self.scene.follow = bool(self.follow_box.value)

        self.vessel_box.on_update(lambda event: self.scene.set_vessel_visible(bool(self.vessel_box.value)))

        @self.speed_slider.on_update
        def _(event) -> None:
            if event.client is None:
                return
            with loop.lock:
                pilot.set_speed(float(self.speed_slider.value))
                self.apply_heading_hold(explicit=False)

        @self.hold_box.on_update
        def _(event) -> None:
            if event.client is None:
                return
            with loop.lock:
                self.apply_heading_hold()

        @self.heading_slider.on_update
        def _(event) -> None:
            if event.client is None:
                return
            self.hold_box.value = True
            with loop.lock:
                self.apply_heading_hold()

        @self.engage_button.on_click
        def _(event) -> None:
            with loop.lock:
                if pilot.speed_setpoint is None:
                    pilot.set_speed(float(self.speed_slider.value))
                self.apply_heading_hold(explicit=False)
                pilot.engage_autopilot()

        @self.clear_button.on_click
        def _(event) -> None:
            with loop.lock:
                pilot.clear_waypoints()
            self.scene.waypoints = []

        if pilot.follows_waypoints:
            self.server.scene.on_click()(self._water_click)

        @self.relief_slider.on_update
        def _(event) -> None:
            self.scene.relief = float(self.relief_slider.value)

        for name, slider in self.command_sliders.items():
            slider.on_update(self._command_callback(name, slider))
        for name, slider in self.angle_sliders.items():
            slider.on_update(self._angle_callback(name, slider))
        for handle in (self.wind_speed, self.wind_dir, self.gust_gain, self.wave_period, self.wave_gain):
            handle.on_update(self._environment_callback)

    def hand_over(self) -> None:
        """The Task button: the user takes control from the task's controller (open loop at the sliders'
        commands), or gives it back."""
        with self.loop.lock:
            if self.pilot.mode == TASK:
                self.pilot.take_control()
            else:
                self.pilot.engage_task()
            mode = self.pilot.mode
        self._show_mode(mode)

    def _water_click(self, event) -> None:
        """A click in the scene: a waypoint where its ray meets the water (when "Click water to add" is on)."""
        if not self.click_box.value:
            return
        hit = self.scene.water_hit(event.ray_origin, event.ray_direction)
        if hit is None:
            return
        with self.loop.lock:
            self.pilot.add_waypoint(*hit)
            self.scene.waypoints = self.pilot.waypoints
        self.hold_box.value = False  # the waypoints give the heading now

    def apply_heading_hold(self, explicit: bool = True) -> None:
        """Heading setpoint from the checkbox and slider (lock held). Not ``explicit`` (a speed change, the
        engage button): waypoints being followed keep giving the heading; the heading controls themselves
        (explicit) replace them."""
        if not explicit and self.pilot.waypoints:
            return
        if self.hold_box.value:
            self.pilot.set_heading(math.radians(float(self.heading_slider.value)))
        else:
            self.pilot.set_heading(None)

    def _command_callback(self, name: str, slider):
        def callback(event) -> None:
            if event.client is None:
                return
            with self.loop.lock:
                self.pilot.set_command(name, float(slider.value))

        return callback

    def _angle_callback(self, name: str, slider):
        def callback(event) -> None:
            if event.client is None:
                return
            with self.loop.lock:
                self.pilot.set_angle(name, math.radians(float(slider.value)))

        return callback

    def _environment_callback(self, event) -> None:
        if event.client is None:
            return
        with self.loop.lock:
            env = self.sim.environment
            old_wind = env.wind or Wind()
            wind = replace(
                old_wind,
                speed=float(self.wind_speed.value),
                direction=math.radians(float(self.wind_dir.value)),
                gust_gain=float(self.gust_gain.value),
            )
            old_waves = env.waves or Waves()
            waves = replace(old_waves, period=float(self.wave_period.value), gain=float(self.wave_gain.value))
            self.sim.set_environment(replace(env, wind=wind, waves=waves if waves.gain > 0 else None))

    # --------------------------------------------------------------- update
    def update_status(self, snap: Snapshot, clients: int) -> None:
        """The status line from ``snap``; ``clients``: the browsers viser counts. It counts one from its first
        camera report on, which trails the GUI it got by seconds under software WebGL, but a page that shows
        this line is connected: the line says at least 1 (the status file keeps viser's own count)."""
        with self.loop.lock:
            waypoints = self.pilot.waypoints
        self.scene.waypoints = waypoints
        controller = self.pilot.task.label if self.pilot.task is not None else ""
        status = format_status(snap, max(clients, 1), self.scene.relief, len(waypoints), controller)
        if self.scene.goals:
            x, y = float(snap.position[0]), float(snap.position[1])
            nearest = min(math.hypot(gx - x, gy - y) for gx, gy, _ in self.scene.goals)
            status += (
                f"  \n**task** {self.task_label}: {len(self.scene.goals)} goal pose(s) drawn, nearest {nearest:.1f} m"
            )
        self.status.content = status
        label = "Resume" if snap.paused else "Pause"
        if self.pause_button.label != label:
            self.pause_button.label = label
        self._show_mode(snap.mode)

    def _show_mode(self, mode: str) -> None:
        """The buttons that say who drives: the autopilot's, the task's."""
        engaged = mode == AUTOPILOT
        label = ENGAGED if engaged else ENGAGE
        if self.engage_button.label != label:
            self.engage_button.label = label
            self.engage_button.disabled = engaged
        label = TAKE_CONTROL if mode == TASK else BACK_TO_TASK
        if self.task_button is not None and self.task_button.label != label:
            self.task_button.label = label

    def update_plots(self, history: dict[str, np.ndarray]) -> None:
        """Show the last PLOT_SAMPLES samples of the loop's history: data only (the axes stay as built)."""
        history = {k: v[-PLOT_SAMPLES:] for k, v in history.items()}
        t = history["t"]
        if len(t) < 2:
            return
        cmds = history["commands"]
        self.speed_plot.data = (t, history["u"], history["setpoint"])
        self.command_plot.data = (t, *(cmds[:, i] for i in range(cmds.shape[1])))
