"""The PNG plots of a run: track.png, speeds.png, attitude.png, thrust.png and environment.png.

What they promise a reader:

- **a title line that says what run it is**: the model, the scenario and the
  environment (:func:`describe_run`);
- **no noise magnified to full scale**: every axis spans at least
  :data:`MIN_SPANS` of its quantity (a straight run's sway of 1e-17 m/s is
  drawn as the flat line it is), without offset tick labels;
- **legends only for what is drawn** (a setpoint that is NaN the whole run
  has no line and no legend entry);
- **angles unwrapped**: the heading in degrees, continuous through ±180°, its
  setpoint drawn on the same branch;
- **the thrusters' own command units**: [-] for normalised commands, [N] for
  VRX 2's newtons;
- **the track with what it was asked to follow**: the waypoints (numbered),
  the planned legs, the track coloured by its cross-track error, and the
  wind and current as arrows (direction of travel, speed in the label);
- **the environment over time** (environment.png, when there is one): wind
  speed with its gusts, the wave elevation at the hull, the current.

Units: SI except angles (degrees) and yaw rate (deg/s), as labelled.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from usv_mujoco.io import output
from usv_mujoco.plots.layout import LEFT, RIGHT, X_AXIS, fix_margins, place_rows, title_height

__all__ = ["DIRECTIONS", "FIGURES", "MIN_SPANS", "RunContext", "command_unit", "describe_run", "draw_series",
           "envelope", "figure_rows", "finish_rows", "hold_span", "legend", "model_label", "overlay_style",
           "plot_run", "run_figures", "spanned_range", "surge_panel", "thruster_panels", "towards",
           "wrap_title"]  # fmt: skip

#: the smallest span of each plotted quantity, in its axis unit
MIN_SPANS = {
    "u": 0.2,  # [m/s]
    "v": 0.1,  # [m/s]
    "r": 2.0,  # [deg/s]
    "roll": 1.0,  # [deg]
    "pitch": 1.0,  # [deg]
    "yaw": 10.0,  # [deg]
    "z": 0.05,  # [m]
    "command -": 0.2,  # [-]
    "command N": 50.0,  # [N]
    "thrust": 50.0,  # [N]
    "wind_speed": 1.0,  # [m/s]
    "wave_elevation": 0.05,  # [m]
    "cross_track": 0.5,  # [m]
}


@dataclass(frozen=True)
class RunContext:
    """What a run's plots say about it besides its log.

    Attributes:
        title: the line naming model, scenario and environment (:func:`describe_run`).
        command_units: thruster → ``"-"`` (normalised command) or ``"N"`` (the command is the thrust).
        waypoints: the (x, y) waypoints [m] of a waypoint run.
        wind: (mean speed [m/s], direction it blows towards [rad, ENU]) or None.
        current: (speed [m/s], direction towards [rad, ENU]) or None.
        cross_track: the summary's ``cross_track`` figures, or None.
    """

    title: str = ""
    command_units: Mapping[str, str] = field(default_factory=dict)
    waypoints: Sequence[tuple[float, float]] = ()
    wind: tuple[float, float] | None = None
    current: tuple[float, float] | None = None
    cross_track: Mapping | None = None

    @classmethod
    def of(cls, result) -> RunContext:
        """The context of a :class:`usv_mujoco.runs.prepare.Result`."""
        sc, sim = result.scenario, result.simulation
        env = sim.environment
        units = {t.name: ("N" if t.mapping.kind == "newtons" else "-") for t in sim.params.thrusters}
        wind = (env.wind.speed, env.wind.direction) if env.wind is not None and env.wind.speed > 0 else None
        current = (env.current.speed, env.current.direction) if env.current is not None and env.current.speed > 0 \
            else None  # fmt: skip
        return cls(describe_run(sc, sim.params), units, tuple(tuple(w) for w in sc.drive.waypoints), wind, current,
                   result.summary.get("cross_track"))  # fmt: skip


def describe_run(scenario, params=None) -> str:
    """One line: ``model · scenario NAME · wind ... · waves ... · current ... · seed N`` (``calm water`` when
    none of them); the model as :func:`model_label` names it (``params``: its VesselParams, when known), the
    first direction with its convention (:func:`towards`)."""
    from usv_mujoco.angles import degrees_for_file as deg

    env = scenario.environment
    parts = [model_label(scenario.vessel.model, params)] + ([f"scenario {scenario.name}"] if scenario.name else [])
    weather = []
    if env.wind is not None and env.wind.speed > 0:
        w = env.wind
        gusts = f", gusts {w.gust_gain:g} m/s over {w.gust_tau:g} s" if w.gust_gain > 0 else ""
        weather.append(f"wind {w.speed:g} m/s towards {deg(w.direction):g}°{gusts}")
    if env.waves is not None:
        w = env.waves
        weather.append(f"waves {w.period:g} s, gain {w.gain:g}, towards {deg(w.direction):g}°")
    if env.current is not None and env.current.speed > 0:
        weather.append(f"current {env.current.speed:g} m/s towards {deg(env.current.direction):g}°")
    if weather:  # the convention once, after the first direction
        head, _, tail = weather[0].partition("°")
        weather[0] = f"{head}° {DIRECTIONS}{tail}"
    parts += weather or ["calm water"]
    if weather:
        parts.append(f"seed {env.seed}")
    return " · ".join(parts)


#: how plot text states a direction's convention (wind, waves, current: the way they go; the heading: where
#: the bow points)
DIRECTIONS = "(ENU, counter-clockwise from east)"


def towards(direction: float) -> str:
    """``towards 90° (ENU, counter-clockwise from east)`` for a direction [rad, world ENU]."""
    return f"towards {math.degrees(direction) % 360:.0f}° {DIRECTIONS}"


#: the buoyancy layout of a description's plugins → the VRX generation whose description it follows
GENERATIONS = {"vrx1": "VRX 1", "vrx2": "VRX 2"}


def model_label(model, params=None) -> str:
    """How titles name a run's model (``--model``): a built-in by its name (``wamv``); a model file by its
    vessel's name, ``identified`` when ``usv-mujoco identify`` wrote it (its folder beside an
    ``identified.json``), the VRX generation of the description it was converted from (the buoyancy layout
    of its plugins: VRX 1's or VRX 2's) and its path: the files of VRX 1, VRX 2 and an identified boat are all
    ``wamv.xml``, their titles tell them apart.

    Args:
        model: the scenario's ``vessel.model``, a built-in name or a path.
        params: the model's :class:`~usv_mujoco.description.params.VesselParams`; read from the MJCF's
            sidecar (``X.params.json``) when not given.
    """
    text = str(model)
    if "/" not in text and "." not in text:  # a built-in name (usv_mujoco.description.load.load_vessel)
        return text
    path = Path(text).expanduser()
    if params is None:
        params = _sidecar_params(path)
    if params is None:
        return str(path)
    identified = (path.parent.parent / "identified.json").is_file()
    layout = params.buoyancy.layout
    return (f"{params.name}{' identified' if identified else ''} "
            f"({GENERATIONS.get(layout, layout)} description, {path})")  # fmt: skip


def _sidecar_params(path: Path):
    """The VesselParams beside an MJCF file, or None (not an MJCF, no sidecar, or one that does not read)."""
    from usv_mujoco.description.params import VesselParams, params_path_for
    from usv_mujoco.errors import UsvError

    sidecar = params_path_for(path)
    if path.suffix != ".xml" or not sidecar.is_file():
        return None
    try:
        return VesselParams.from_json(sidecar.read_text(encoding="utf-8"))
    except (OSError, UsvError):
        return None


def spanned_range(*series: np.ndarray, span: float) -> tuple[float, float, bool] | None:
    """(low, high, widened): the finite data's range, widened about its middle to at least ``span`` (widened
    True when it was); None when nothing is finite. The one rule of every plot's minimum span."""
    values = np.concatenate([np.asarray(s, float).ravel() for s in series]) if series else np.zeros(0)
    values = values[np.isfinite(values)]
    if not values.size:
        return None
    lo, hi = float(values.min()), float(values.max())
    if hi - lo >= span:
        return lo, hi, False
    mid = 0.5 * (lo + hi)
    return mid - 0.5 * span, mid + 0.5 * span, True


def hold_span(ax, *series: np.ndarray, span: float) -> None:
    """Give the y axis at least ``span`` around the finite data (and plain tick labels, no offset)."""
    ax.ticklabel_format(axis="y", useOffset=False, style="plain")
    bounds = spanned_range(*series, span=span)
    if bounds is not None and bounds[2]:
        ax.set_ylim(bounds[0], bounds[1])


#: at most about this many points of a time series are drawn (figures are 810 pixels wide: 5 a pixel)
SERIES_POINTS = 4000


def envelope(t: np.ndarray, y: np.ndarray, points: int = SERIES_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """``(t, y)`` thinned to what a figure can show: of each of ``points / 4`` runs of consecutive samples,
    the first, the lowest, the highest and the last, in time order, so that every peak and trough is still
    drawn where it is. A series this short, or with non-finite values (gaps), is returned whole."""
    t, y = np.asarray(t), np.asarray(y)
    n = len(y)
    if n <= points or not np.all(np.isfinite(y)):
        return t, y
    size = -(-n // (points // 4))
    m = n // size * size
    runs = y[:m].reshape(-1, size)
    first = np.arange(len(runs)) * size
    keep = np.concatenate([first, first + runs.argmin(axis=1), first + runs.argmax(axis=1), first + size - 1,
                           np.arange(m, n)])  # fmt: skip
    keep = np.unique(keep)
    return t[keep], y[keep]


#: line styles after the first of lines that may lie on one another (dashed, dotted, dash-dotted)
_OVERLAY_DASHES = ("--", ":", "-.")


def overlay_style(k: int) -> dict:
    """Line properties of the ``k``-th (0, 1, ...) of lines that may coincide (two thrusters given the same
    command, the 3-DOF model on MuJoCo): the first solid and widest, underneath; each later one narrower,
    dashed, dotted or dash-dotted and drawn above the ones before, so that a line lying on another leaves it
    visible."""
    if k == 0:
        return {"lw": 2.6, "ls": "-", "zorder": 2.0}
    dashes = _OVERLAY_DASHES[(k - 1) % len(_OVERLAY_DASHES)]
    return {"lw": 1.5 * 0.85 ** (k - 1), "ls": dashes, "zorder": 2.0 + 0.01 * k}


def draw_series(ax, t, y, *args, **kwargs):
    """``ax.plot`` of a time series through :func:`envelope` (the same picture, a fraction of the points)."""
    return ax.plot(*envelope(t, y), *args, **kwargs)


def _series(ax, t, values, label: str, span: float) -> None:
    """One unlabelled line on its own axis: drawn, labelled, at least ``span`` tall."""
    draw_series(ax, t, values)
    ax.set_ylabel(label)
    hold_span(ax, values, span=span)


def command_unit(context: RunContext, names) -> str:
    """The command axis' unit for these thrusters: ``-``, ``N``, or ``-, N`` when they differ."""
    units = {context.command_units.get(n, "-") for n in names}
    return units.pop() if len(units) == 1 else "-, N"


def legend(ax) -> None:
    """A legend only when something labelled is drawn."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, loc="best", fontsize=8)


def _has(rec, name: str) -> bool:
    return name in rec.index and bool(np.any(np.isfinite(rec.column(name))))


def figure_rows(nrows: int, what: str, context: RunContext):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(nrows, 1, figsize=(9, 2.3 * nrows + 0.8), sharex=nrows > 1, squeeze=False)
    fig.suptitle(_title(what, context), fontsize=11)
    return fig, axes[:, 0]


def _title(what: str, context: RunContext) -> str:
    return wrap_title(what, context.title)


def wrap_title(what: str, description: str, width: int = 100) -> str:
    """A figure's title ``what`` over a run's ``description`` (:func:`describe_run`), the description wrapped
    at ``width`` characters, between its `` · `` parts only."""
    lines: list[str] = []
    for part in description.split(" · ") if description else []:  # break between the parts only
        if lines and len(lines[-1]) + 3 + len(part) <= width:
            lines[-1] += " · " + part
        else:
            lines.append(part)
    return "\n".join([what, *lines])


def finish_rows(axes, xlabel: str = "t [s]") -> None:
    """Grid lines, the x label under the last row, and the rows' margins
    (:func:`~usv_mujoco.plots.layout.place_rows`)."""
    for a in axes:
        a.grid(True, alpha=0.3)
    axes[-1].set_xlabel(xlabel)
    place_rows(axes[0].figure, axes)


FIGURES = ("track.png", "speeds.png", "attitude.png", "thrust.png", "environment.png")


def _figures(rec, thruster_names, context, should_stop, figures=FIGURES):
    """(file name, Figure) of ``figures`` one at a time; ``should_stop`` is asked before each (True: the rest
    are skipped)."""
    makers = dict(zip(FIGURES, (_track, _speeds, _attitude, _thrust, _environment)))
    for name, make in makers.items():
        if name not in figures:
            continue
        if should_stop():
            return
        fig = make(rec, list(thruster_names), context or RunContext())
        if fig is not None:
            yield name, fig


def run_figures(rec, thruster_names: Sequence[str], context: RunContext | None = None) -> dict[str, object]:
    """The run's figures by file name (matplotlib Figures, not saved: for a notebook or a test)."""
    return dict(_figures(rec, thruster_names, context, lambda: False))


def plot_run(rec, thruster_names: Sequence[str], out_dir: Path, context: RunContext | None = None,
             should_stop: Callable[[], bool] = lambda: False,
             figures: Sequence[str] = FIGURES) -> list[Path]:  # fmt: skip
    """Write the run's PNGs (those of ``figures`` that it has) in ``out_dir``, through the one output writer,
    one figure at a time; the paths."""
    unknown = set(figures) - set(FIGURES)
    if unknown:
        raise ValueError(f"no run figure {', '.join(sorted(unknown))}; there are {', '.join(FIGURES)}")
    return [output.save_figure(fig, out_dir / name, dpi=90)
            for name, fig in _figures(rec, thruster_names, context, should_stop, figures)]  # fmt: skip


def _track(rec, names, context: RunContext):
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    x, y = rec.column("x"), rec.column("y")
    side = compass = None
    if context.waypoints or context.wind or context.current:  # a column beside the track: colour bar, compass
        fig = plt.figure(figsize=(9.5, 7.2))
        grid = fig.add_gridspec(2, 2, width_ratios=(1.0, 0.22), height_ratios=(1.0, 0.45))
        ax = fig.add_subplot(grid[:, 0])
        side = fig.add_subplot(grid[0, 1])
        compass = fig.add_subplot(grid[1, 1]) if (context.wind or context.current) else None
        if not context.waypoints:
            side.set_axis_off()
            side = None
    else:
        fig, ax = plt.subplots(figsize=(8, 7))
    what = "Track"
    xt = context.cross_track
    if xt and xt.get("max_beyond_turn_m") is not None:
        what += (f": cross-track error ≤ {xt['max_beyond_turn_m']:.2f} m beyond {xt['turn_in_m']:g} m after each "
                 f"corner (max {xt['max_m']:.2f} m, RMS {xt['rms_m']:.2f} m)")  # fmt: skip
    fig.suptitle(_title(what, context), fontsize=11)
    if context.waypoints and _has(rec, "cross_track_error"):
        e = np.abs(rec.column("cross_track_error"))
        points = np.column_stack([x, y]).reshape(-1, 1, 2)
        segments = np.concatenate([points[:-1], points[1:]], axis=1)
        lines = LineCollection(segments, cmap="viridis", lw=2.2)  # type: ignore[arg-type]  # an (n, 2, 2) array
        lines.set_array(np.nan_to_num(0.5 * (e[:-1] + e[1:]), nan=0.0))
        lines.set_clim(0.0, max(MIN_SPANS["cross_track"], float(np.nanmax(e))))
        ax.add_collection(lines)
        assert side is not None  # the column beside the track exists when there are waypoints
        bar = side.inset_axes((0.0, 0.0, 0.22, 1.0))
        side.set_axis_off()
        fig.colorbar(lines, cax=bar, label="|cross-track error| [m]")
        side = None  # used
        ax.plot([], [], color=plt.get_cmap("viridis")(0.2), lw=2.2, label="track (colour: cross-track error)")
    else:
        ax.plot(x, y, lw=1.5, color="tab:blue", label="track")
    if context.waypoints:
        wx = [x[0]] + [w[0] for w in context.waypoints]
        wy = [y[0]] + [w[1] for w in context.waypoints]
        ax.plot(wx, wy, "--", color="0.45", lw=1, label="planned legs")
        ax.plot(wx[1:], wy[1:], "D", color="black", ms=6, label="waypoints")
        for i, (px, py) in enumerate(context.waypoints):
            ax.annotate(f" {i + 1}", (px, py), fontsize=11, fontweight="bold")
    ax.plot(x[:1], y[:1], "o", color="tab:green", label="start")
    ax.plot(x[-1:], y[-1:], "s", color="tab:red", label="end")
    if compass is not None:
        _flow_compass(compass, context)
    if side is not None:  # waypoints but no cross-track column to colour by
        side.set_axis_off()
    ax.set_xlabel("x (east) [m]")
    ax.set_ylabel("y (north) [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.grid(True, alpha=0.3)
    legend(ax)
    # margins in inches (usv_mujoco.plots.layout); the side column: colour bar with its label, compass and its text
    fix_margins(fig, LEFT, RIGHT, title_height(fig), X_AXIS + 0.05, hgap=0.55, wgap=0.3,
                nrows=2 if len(fig.axes) > 1 else 1, ncols=2 if len(fig.axes) > 1 else 1)  # fmt: skip
    return fig


def _flow_compass(ax, context: RunContext) -> None:
    """Wind and current as arrows from the centre of a small compass (the way they go; speed in the label)."""
    ax.set_xlim(-1.25, 1.25)
    ax.set_ylim(-1.25, 1.25)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    from matplotlib.patches import Circle

    ax.add_patch(Circle((0, 0), 1.0, fill=False, color="0.7"))
    for text, (px, py) in (("N", (0, 1.1)), ("E", (1.12, 0)), ("S", (0, -1.12)), ("W", (-1.12, 0))):
        ax.text(px, py, text, ha="center", va="center", fontsize=8, color="0.4")
    lines = []
    for label, flow, colour in (("wind", context.wind, "tab:purple"), ("current", context.current, "tab:cyan")):
        if flow is None:
            continue
        speed, direction = flow
        ax.annotate("", (0.9 * math.cos(direction), 0.9 * math.sin(direction)), (0, 0),
                    arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 2.5})  # fmt: skip
        lines.append((f"{label} {speed:g} m/s → {math.degrees(direction) % 360:.0f}°", colour))
    for k, (text, colour) in enumerate(lines):
        ax.text(0.5, -0.08 - 0.12 * k, text, transform=ax.transAxes, ha="center", va="top", fontsize=8, color=colour)
    ax.set_title("towards: ENU,\ncounter-clockwise from east", fontsize=8)


def surge_panel(ax, rec, label: str = "u") -> None:
    """The surge speed against the setpoint the loop used (when there is one), at least MIN_SPANS["u"] tall."""
    t, u = rec.column("t"), rec.column("u")
    draw_series(ax, t, u, label=label)
    series = [u]
    if _has(rec, "speed_setpoint"):
        series.append(rec.column("speed_setpoint"))
        draw_series(ax, t, series[-1], "k--", lw=1, label="setpoint used")
    ax.set_ylabel("surge u [m/s]")
    hold_span(ax, *series, span=MIN_SPANS["u"])
    legend(ax)


def thruster_panels(ax_command, ax_thrust, rec, names, context: RunContext) -> None:
    """Each thruster's command (in its own unit) and thrust [N] over time."""
    t = rec.column("t")
    unit = command_unit(context, names)
    commands = [rec.column(f"cmd_{n}") for n in names]
    thrusts = [rec.column(f"thrust_{n}") for n in names]
    for k, (n, command, thrust) in enumerate(zip(names, commands, thrusts)):  # equal commands stay apart
        draw_series(ax_command, t, command, label=n, **overlay_style(k))
        draw_series(ax_thrust, t, thrust, label=n, **overlay_style(k))
    ax_command.set_ylabel(f"command [{unit}]")
    hold_span(ax_command, *commands, span=MIN_SPANS["command N" if unit == "N" else "command -"])
    ax_thrust.set_ylabel("thrust [N]")
    hold_span(ax_thrust, *thrusts, span=MIN_SPANS["thrust"])
    legend(ax_command)
    legend(ax_thrust)


def _speeds(rec, names, context: RunContext):
    t = rec.column("t")
    fig, axes = figure_rows(3, "Body velocities (base_link, body FLU)", context)
    surge_panel(axes[0], rec)
    _series(axes[1], t, rec.column("v"), "sway v [m/s]", MIN_SPANS["v"])
    _series(axes[2], t, np.degrees(rec.column("r")), "yaw rate r [deg/s]", MIN_SPANS["r"])
    finish_rows(axes)
    return fig


def _attitude(rec, names, context: RunContext):
    t = rec.column("t")
    fig, axes = figure_rows(4, "Attitude and heave (base_link, ZYX Euler angles)", context)
    for ax, key in ((axes[0], "roll"), (axes[1], "pitch")):
        _series(ax, t, np.degrees(rec.column(key)), f"{key} [deg]", MIN_SPANS[key])
    yaw = np.unwrap(rec.column("yaw"))
    draw_series(axes[2], t, np.degrees(yaw), label="yaw")
    series = [np.degrees(yaw)]
    if _has(rec, "heading_setpoint"):
        sp = rec.column("heading_setpoint")
        on_branch = yaw + (np.mod(sp - yaw + math.pi, 2 * math.pi) - math.pi)  # the setpoint near the yaw drawn
        draw_series(axes[2], t, np.degrees(on_branch), "k--", lw=1, label="setpoint used")
        series.append(np.degrees(on_branch))
    axes[2].set_ylabel("yaw [deg, unwrapped]")
    axes[2].set_title(f"heading: where the bow points {DIRECTIONS}", fontsize=9)
    hold_span(axes[2], *series, span=MIN_SPANS["yaw"])
    legend(axes[2])
    _series(axes[3], t, rec.column("z"), "heave z [m]", MIN_SPANS["z"])
    finish_rows(axes)
    return fig


def _thrust(rec, names, context: RunContext):
    fig, axes = figure_rows(2, "Thruster commands and thrust", context)
    thruster_panels(axes[0], axes[1], rec, names, context)
    finish_rows(axes)
    return fig


def _environment(rec, names, context: RunContext):
    wind, waves = _has(rec, "wind_speed"), _has(rec, "wave_elevation")
    if not (wind or waves or context.current):
        return None
    t = rec.column("t")
    rows = [k for k, on in (("wind", wind), ("waves", waves), ("current", context.current is not None)) if on]
    fig, axes = figure_rows(len(rows), "Environment felt by the hull", context)
    for ax, row in zip(axes, rows):
        if row == "wind":
            speed = rec.column("wind_speed")
            draw_series(ax, t, speed, color="tab:purple", lw=1, label="wind speed with gusts")
            if context.wind is not None:
                ax.axhline(context.wind[0], color="k", ls="--", lw=1, label=f"mean {context.wind[0]:g} m/s")
                ax.set_title(towards(context.wind[1]), fontsize=9)
            ax.set_ylabel("wind [m/s]")
            hold_span(ax, speed, span=MIN_SPANS["wind_speed"])
        elif row == "waves":
            eta = rec.column("wave_elevation")
            draw_series(ax, t, eta, color="tab:blue", lw=1, label="at base_link")
            ax.set_ylabel("wave elevation [m]")
            hold_span(ax, eta, span=MIN_SPANS["wave_elevation"])
        else:
            assert context.current is not None  # the current's row exists only with a current
            speed, direction = context.current
            ax.plot(t[[0, -1]], [speed, speed], color="tab:cyan", label="uniform, constant")
            ax.set_title(towards(direction), fontsize=9)
            ax.set_ylabel("current [m/s]")
            hold_span(ax, np.array([speed]), span=0.2)
        legend(ax)
    finish_rows(axes)
    return fig


def plot_scope(rec, out_dir: Path, context: RunContext | None = None) -> Path:
    """``scope.png`` of a closed-loop run: the speed against the setpoint the loop used, the commands and the
    thrust."""
    context = context or RunContext()
    fig, axes = figure_rows(3, "Closed-loop scope: speed, commands, thrust", context)
    surge_panel(axes[0], rec, label="surge speed u")
    thruster_panels(axes[1], axes[2], rec, [c[4:] for c in rec.columns if c.startswith("cmd_")], context)
    finish_rows(axes)
    return output.save_figure(fig, out_dir / "scope.png", dpi=90)
