"""What a run's plots show: no rounding noise at full scale, legends only for drawn lines, headings without
±180° jumps, the thrusters' own units, the waypoints and legs on the track, the environment over time, and
a title that says which run it is."""

from __future__ import annotations

import math

import numpy as np
import pytest

import usv_mujoco as usv
from usv_mujoco.plots.compare import plot_comparison
from usv_mujoco.plots.run import MIN_SPANS, RunContext, describe_run, plot_scope, run_figures


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


def all_axes(fig):
    return [*fig.axes, *(child for a in fig.axes for child in a.child_axes)]


def figures_of(result):
    return run_figures(result.recorder, result.simulation.thrusters.names, RunContext.of(result))


def panel(fig, ylabel: str):
    (ax,) = [a for a in fig.axes if a.get_ylabel().startswith(ylabel)]
    return ax


def span(ax) -> float:
    lo, hi = ax.get_ylim()
    return hi - lo


def legend_texts(ax) -> list[str]:
    legend = ax.get_legend()
    return [t.get_text() for t in legend.get_texts()] if legend is not None else []


@pytest.fixture(scope="module")
def straight():
    """A straight speed step: v, r, roll and yaw are rounding noise (1e-17)."""
    return usv.run(usv.Scenario(duration=6.0, drive=usv.Drive(speed=1.5)))


def test_a_straight_run_draws_its_noise_flat_not_at_full_scale(straight):
    assert np.ptp(straight["v"]) < 1e-9 and np.ptp(straight["r"]) < 1e-9  # the data really is flat
    figs = figures_of(straight)
    for fig_name, label, key in (("speeds.png", "sway v", "v"), ("speeds.png", "yaw rate", "r"),
                                 ("attitude.png", "roll", "roll"), ("attitude.png", "yaw", "yaw")):  # fmt: skip
        ax = panel(figs[fig_name], label)
        assert span(ax) >= MIN_SPANS[key] * 0.999, (fig_name, label, ax.get_ylim())
        assert ax.yaxis.get_offset_text().get_text() == ""  # no "1e-17 + 0.595" offset labels
    surge = panel(figs["speeds.png"], "surge")
    assert span(surge) > 1.5  # a real signal keeps its own scale
    assert "r [deg/s]" in panel(figs["speeds.png"], "yaw rate").get_ylabel()


def test_legends_name_only_what_is_drawn(straight):
    figs = figures_of(straight)
    assert np.all(straight["heading_setpoint"][1:] == 0.0)  # a speed-only run holds its start heading...
    yaw = panel(figs["attitude.png"], "yaw")
    assert "setpoint used" in legend_texts(yaw) and len(yaw.get_lines()) == 2  # ...and draws it
    open_loop = usv.run(usv.Scenario(duration=2.0, drive=usv.Drive(commands=(("left", 0.5), ("right", 0.5)))))
    yaw = panel(figures_of(open_loop)["attitude.png"], "yaw")  # no setpoint at all: no line, no legend entry
    assert not any("setpoint" in t for t in legend_texts(yaw)) and len(yaw.get_lines()) == 1
    assert "setpoint used" in legend_texts(panel(figs["speeds.png"], "surge"))  # the speed setpoint is drawn
    for fig in figs.values():
        for ax in fig.axes:
            labelled = [line.get_label() for line in ax.get_lines() if not line.get_label().startswith("_")]
            for text in legend_texts(ax):
                assert text in labelled or text.startswith("track"), (text, labelled)


def test_the_heading_is_drawn_without_jumps_through_180_degrees():
    steps = (
        usv.SetpointStep(t=0.0, speed=1.0, heading=math.radians(170.0)),
        usv.SetpointStep(t=25.0, heading=math.radians(-160.0)),
    )
    result = usv.run(usv.Scenario(duration=45.0, drive=usv.Drive(steps=steps)))
    assert np.max(np.abs(np.diff(result["yaw"]))) > math.pi  # the log wraps at ±180°
    yaw = panel(figures_of(result)["attitude.png"], "yaw")
    assert "unwrapped" in yaw.get_ylabel()
    lines = yaw.get_lines()
    assert [line.get_label() for line in lines] == ["yaw", "setpoint used"]
    heading, setpoint = (np.asarray(line.get_ydata(), float) for line in lines)
    assert np.max(np.abs(np.diff(heading))) < 5.0  # degrees between rows: continuous
    jumps = np.abs(np.diff(setpoint))
    assert np.nanmax(jumps) == pytest.approx(30.0) and np.count_nonzero(jumps > 1.0) == 1  # the step, not 330°
    assert heading[-1] == pytest.approx(200.0, abs=3.0)  # 170° then 30° further round, through 180°
    assert setpoint[-1] == pytest.approx(200.0, abs=1e-6)  # the setpoint on the yaw's branch


def test_command_units_follow_the_thruster_kind(straight, convert_cached):
    assert panel(figures_of(straight)["thrust.png"], "command").get_ylabel() == "command [-]"
    vrx2 = usv.run(usv.Scenario(duration=2.0, vessel=usv.VesselSpec(model=str(convert_cached("vrx2").mjcf_path)),
                                drive=usv.Drive(speed=1.0)))  # fmt: skip
    assert RunContext.of(vrx2).command_units == {"left": "N", "right": "N"}
    assert panel(figures_of(vrx2)["thrust.png"], "command").get_ylabel() == "command [N]"


def test_the_track_shows_waypoints_legs_cross_track_and_the_flows():
    waypoints = ((20.0, 0.0), (20.0, 20.0))
    result = usv.run(usv.Scenario(
        duration=40.0, drive=usv.Drive(speed=1.5, waypoints=waypoints),
        environment=usv.Environment(wind=usv.Wind(speed=4.0, direction=math.radians(30.0)),
                                        current=usv.Current(speed=0.2, direction=math.radians(200.0)))))  # fmt: skip
    fig = figures_of(result)["track.png"]
    track = fig.axes[0]
    texts = legend_texts(track)
    assert {"planned legs", "waypoints", "start", "end"} <= set(texts)
    legs = next(line for line in track.get_lines() if line.get_label() == "planned legs")
    assert np.allclose(np.asarray(legs.get_xydata())[1:], waypoints)  # from the start through each waypoint
    assert any(a.get_ylabel() == "|cross-track error| [m]" for a in all_axes(fig))
    labels = [t.get_text() for a in fig.axes for t in a.texts]
    assert "wind 4 m/s → 30°" in labels and "current 0.2 m/s → 200°" in labels
    assert "cross-track error ≤" in fig.get_suptitle()


def test_the_environment_plot_shows_what_the_hull_felt():
    env = usv.Environment(wind=usv.Wind(speed=6.0, direction=math.radians(90.0), gust_gain=1.0, gust_tau=2.0),
                              waves=usv.Waves(period=5.0, gain=0.5), seed=3)  # fmt: skip
    result = usv.run(usv.Scenario(duration=60.0, environment=env, drive=usv.Drive(speed=1.0)))
    wind = result["wind_speed"]
    assert wind[0] == 6.0 and wind.mean() == pytest.approx(6.0, abs=0.5)  # the mean and its OU gusts
    assert np.std(wind) == pytest.approx(1.0, rel=0.35)
    # the wave elevation logged is the surface at base_link's position at the row's time
    sim = result.simulation
    k = len(result["t"]) // 2
    assert result["wave_elevation"][k] == pytest.approx(sim.elevation(result["x"][k], result["y"][k], result["t"][k]))
    assert np.ptp(result["wave_elevation"]) > 0.2
    fig = figures_of(result)["environment.png"]
    assert [a.get_ylabel() for a in fig.axes] == ["wind [m/s]", "wave elevation [m]"]
    calm = usv.run(usv.Scenario(duration=1.0))
    assert "environment.png" not in figures_of(calm) and "wind_speed" not in calm.columns
    waves_only = usv.run(usv.Scenario(duration=1.0, environment=usv.Environment(waves=usv.Waves(gain=0.3))))
    assert "wave_elevation" in waves_only.columns and "wind_speed" not in waves_only.columns


def test_the_title_says_which_run_it_is():
    sc = usv.Scenario(name="gusty", environment=usv.Environment(
        wind=usv.Wind(speed=5.0, direction=math.radians(90.0), gust_gain=1.0), seed=7))  # fmt: skip
    assert describe_run(sc) == ("wamv · scenario gusty · wind 5 m/s towards 90° (ENU, counter-clockwise from east), "
                                "gusts 1 m/s over 2 s · seed 7")  # fmt: skip
    assert describe_run(usv.Scenario()) == "wamv · calm water"
    sc = usv.Scenario(environment=usv.Environment(waves=usv.Waves(gain=0.3, direction=0.5 * math.pi),
                                                  current=usv.Current(speed=0.2, direction=math.pi)))  # fmt: skip
    assert describe_run(sc) == ("wamv · waves 5 s, gain 0.3, towards 90° (ENU, counter-clockwise from east) · current "
                                "0.2 m/s towards 180° · seed 0")  # the convention once  # fmt: skip


def test_the_titles_tell_vrx1_vrx2_and_an_identified_boat_apart(convert_cached, tmp_path, monkeypatch):
    """Three models all named wamv.xml: the titles name the description each was converted from (VRX 1's or
    VRX 2's plugins) and whether identify wrote it, with the path; the run's plots and comparison.png say so."""
    import shutil

    from usv_mujoco.io import output
    from usv_mujoco.plots.run import model_label

    vrx1, vrx2 = (convert_cached(which).mjcf_path for which in ("vrx1", "vrx2"))
    identified = tmp_path / "identify-log" / "model"
    shutil.copytree(vrx2.parent, identified)
    (identified.parent / "identified.json").write_text("{}")  # what usv-mujoco identify writes beside model/
    labels = [model_label(m) for m in (vrx1, vrx2, identified / "wamv.xml")]
    assert labels == [f"wamv (VRX 1 description, {vrx1})", f"wamv (VRX 2 description, {vrx2})",
                      f"wamv identified (VRX 2 description, {identified / 'wamv.xml'})"]  # fmt: skip
    assert model_label("wamv") == "wamv" and model_label("no/such/boat.xml") == "no/such/boat.xml"
    result = usv.run(usv.Scenario(duration=1.0, vessel=usv.VesselSpec(model=str(vrx2)), drive=usv.Drive(speed=1.0)))
    for fig in figures_of(result).values():
        assert "VRX 2 description" in fig.get_suptitle()
    captured = []
    monkeypatch.setattr(output, "save_figure", lambda fig, path, dpi=90: captured.append(fig) or path)
    plot_comparison(result.recorder, result.recorder, "same", tmp_path, model=labels[1])
    assert captured[0].get_suptitle().splitlines()[-1] == labels[1]


def coinciding(ax):
    """Pairs (below, above) of the lines of ``ax`` that draw the same points, in drawing order."""
    lines = sorted(ax.get_lines(), key=lambda line: line.get_zorder())  # stable: equal zorder in drawing order
    return [(a, b) for i, a in enumerate(lines) for b in lines[i + 1 :]
            if np.array_equal(a.get_xydata(), b.get_xydata()) and len(a.get_xydata()) > 1]  # fmt: skip


def assert_both_visible(below, above) -> None:
    """A line on another leaves it visible: the upper one is dashed or dotted, or narrower."""
    assert above.get_linestyle() != "-" or above.get_linewidth() < below.get_linewidth(), (below, above)


def test_lines_that_coincide_stay_visible(tmp_path, monkeypatch):
    """Two thrusters given the same command, a comparison of a run with itself: every line on another leaves it
    visible, and the pairs that must coincide are there."""
    from usv_mujoco.io import output

    result = usv.run(usv.Scenario(duration=2.0, drive=usv.Drive(commands=(("left", 0.5), ("right", 0.5)))))
    pairs = 0
    for fig in figures_of(result).values():
        for ax in fig.axes:
            for below, above in coinciding(ax):
                assert_both_visible(below, above)
                pairs += 1
    assert pairs >= 2  # the commands and the thrusts of left and right
    captured = []
    monkeypatch.setattr(output, "save_figure", lambda fig, path, dpi=90: captured.append(fig) or path)
    plot_comparison(result.recorder, result.recorder, "same", tmp_path)
    pairs = [pair for ax in captured[0].axes for pair in coinciding(ax)]
    assert len(pairs) == 5  # track, u, v, r, heading: MuJoCo under the 3-DOF line
    for below, above in pairs:
        assert (below.get_label(), above.get_label()) == ("MuJoCo", "3-DOF")
        assert_both_visible(below, above)


def test_directions_are_labelled_with_their_convention(convert_cached):
    env = usv.Environment(wind=usv.Wind(speed=5.0, direction=math.radians(90.0)),
                          current=usv.Current(speed=0.2, direction=math.radians(180.0)))  # fmt: skip
    result = usv.run(usv.Scenario(duration=1.0, environment=env, drive=usv.Drive(speed=1.0)))
    figs = figures_of(result)
    titles = [a.get_title() for a in figs["environment.png"].axes]
    convention = "(ENU, counter-clockwise from east)"
    assert titles == [f"towards 90° {convention}", f"towards 180° {convention}"]
    assert panel(figs["attitude.png"], "yaw").get_title() == f"heading: where the bow points {convention}"
    compass = figs["track.png"].axes[-1]
    assert " ".join(compass.get_title().split()) == "towards: ENU, counter-clockwise from east"


def test_the_comparison_error_panel_has_two_labelled_axes(monkeypatch, tmp_path):
    from usv_mujoco.io import output

    captured = []
    monkeypatch.setattr(output, "save_figure", lambda fig, path, dpi=90: captured.append(fig) or path)
    a = usv.run(usv.Scenario(duration=3.0, drive=usv.Drive(speed=1.0))).recorder
    plot_comparison(a, a, "same", tmp_path)
    labels = {ax.get_ylabel() for ax in captured[0].axes}
    assert {"position error [cm]", "heading error [deg]"} <= labels


def drawn_texts(fig):
    """Every non-empty text drawn in ``fig`` with its window extent [px] (after a draw at the saving dpi)."""
    fig.set_dpi(90)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    texts = [fig._suptitle] if fig._suptitle is not None else []
    for ax in all_axes(fig):
        texts += [ax.title, ax._left_title, ax._right_title, *ax.texts]
        texts += [axis.label for axis in (ax.xaxis, ax.yaxis) if axis.get_visible()]
        for axis, (lo, hi) in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
            if not axis.get_visible():  # a twin's shared axis
                continue
            ticks, labels = axis.get_majorticklocs(), axis.get_majorticklabels()
            lo, hi = min(lo, hi), max(lo, hi)
            pad = 1e-9 * (hi - lo)
            texts += [label for tick, label in zip(ticks, labels) if lo - pad <= tick <= hi + pad]  # drawn ones
        if ax.get_legend() is not None:
            texts += ax.get_legend().get_texts()
    drawn = [t for t in texts if t.get_visible() and t.get_text().strip()]
    return [(t.get_text(), t.get_window_extent(renderer)) for t in drawn]


def assert_laid_out(fig, name: str) -> None:
    """No text leaves the figure, and no two texts overlap (a y label on its tick labels, a panel title on
    the row above, a figure title on a panel title)."""
    width, height = fig.canvas.get_width_height()
    texts = drawn_texts(fig)
    for text, box in texts:
        assert box.x0 >= -1 and box.y0 >= -1 and box.x1 <= width + 1 and box.y1 <= height + 1, (name, text, box)
    for i, (a, box_a) in enumerate(texts):
        for b, box_b in texts[i + 1 :]:
            overlap_x = min(box_a.x1, box_b.x1) - max(box_a.x0, box_b.x0)
            overlap_y = min(box_a.y1, box_b.y1) - max(box_a.y0, box_b.y0)
            assert overlap_x <= 1 or overlap_y <= 1, (name, a, b)


def test_the_fixed_margins_keep_every_label_in_the_figure_and_apart(tmp_path, monkeypatch):
    """The margins are set in inches, not measured (usv_mujoco/plots/layout.py): every figure of a run with
    waypoints, wind, gusts, waves and current, of a straight run, and of a comparison fits them."""
    from usv_mujoco.io import output

    env = usv.Environment(wind=usv.Wind(speed=5.0, direction=math.radians(45.0), gust_gain=1.0),
                              waves=usv.Waves(period=5.0, gain=0.3),
                              current=usv.Current(speed=0.3, direction=math.radians(90.0)), seed=2)  # fmt: skip
    busy = usv.run(
        usv.Scenario(
            name="busy",
            duration=60.0,
            environment=env,
            drive=usv.Drive(speed=1.5, waypoints=((30.0, 0.0), (30.0, 30.0), (-1000.0, 30.0))),
        )
    )
    long_run = usv.run(
        usv.Scenario(duration=30.0, environment=env, drive=usv.Drive(speed=2.0, heading=math.radians(170.0)))
    )
    for result in (busy, long_run):
        for name, fig in figures_of(result).items():
            assert_laid_out(fig, name)
    captured = []
    monkeypatch.setattr(output, "save_figure", lambda fig, path, dpi=90: captured.append(fig) or path)
    plot_scope(busy.recorder, tmp_path, RunContext.of(busy))
    plot_comparison(busy.recorder, long_run.recorder, "two runs", tmp_path)
    for fig, name in zip(captured, ("scope.png", "comparison.png")):
        assert_laid_out(fig, name)


def test_a_long_series_is_drawn_through_its_envelope_every_peak_in_place():
    """envelope: far fewer points, the same extremes at the same times, in time order; short series and
    series with gaps drawn whole."""
    from usv_mujoco.plots.run import SERIES_POINTS, envelope

    t = np.arange(150_001) * 0.004
    rng = np.random.default_rng(1)
    y = np.sin(2 * np.pi * t / 5.0) + 0.1 * rng.standard_normal(t.size)
    y[77_777] = 9.0  # a one-sample spike
    te, ye = envelope(t, y)
    assert len(te) <= SERIES_POINTS + 4 and np.all(np.diff(te) > 0)
    assert te[0] == t[0] and te[-1] == t[-1]
    assert ye.max() == 9.0 and te[np.argmax(ye)] == t[77_777] and ye.min() == y.min()
    k = np.searchsorted(t, te)
    assert np.array_equal(y[k], ye)  # only samples of the series, none made up
    for a in range(0, t.size - 3000, 3000):  # each stretch keeps its own low and high
        inside = (te >= t[a]) & (te <= t[a + 2999])
        assert ye[inside].max() >= y[a + 200 : a + 2800].max() - 1e-12  # runs are 151 samples long
    short = envelope(t[:SERIES_POINTS], y[:SERIES_POINTS])
    assert len(short[0]) == SERIES_POINTS
    gappy = y.copy()
    gappy[10] = np.nan
    assert len(envelope(t, gappy)[1]) == t.size


def test_asking_for_a_figure_a_run_does_not_draw_is_refused_before_anything_is_written(tmp_path):
    from usv_mujoco.plots.run import FIGURES, plot_run

    result = usv.run(usv.Scenario(duration=1.0, drive=usv.Drive(speed=1.0)))
    with pytest.raises(ValueError, match=r"no run figure spectrum.png, tracks.png; there are " + ", ".join(FIGURES)):
        plot_run(result.recorder, result.simulation.thrusters.names, tmp_path,
                 figures=["track.png", "tracks.png", "spectrum.png"])  # fmt: skip
    assert list(tmp_path.iterdir()) == []


def test_the_sensors_plot_names_the_run_under_its_title(tmp_path, monkeypatch):
    import usv_mujoco.sensors.log as sensor_log

    captured = []
    monkeypatch.setattr(sensor_log, "save_figure", lambda fig, path: captured.append(fig) or path)
    env = usv.Environment(wind=usv.Wind(speed=5.0, direction=math.radians(90.0), gust_gain=1.0),
                          waves=usv.Waves(gain=0.3), seed=2)  # fmt: skip
    result = usv.run(usv.Scenario(duration=1.0, environment=env, sensors=True, drive=usv.Drive(speed=1.0)))
    title = RunContext.of(result).title
    sensor_log.plot_sensors(sensor_log.sensor_table(result.readings), tmp_path, title=title)
    lines = captured[0].get_suptitle().splitlines()
    assert lines[0] == "Sensors: measured against true" and " · ".join(lines[1:]) == title
    assert len(lines) > 2 and max(map(len, lines)) <= 100  # wrapped between its parts, as the run's plots
