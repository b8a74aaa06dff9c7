"""The sweep's plots say what they show: the metric's unit, a log colour scale for a metric spanning decades, and
a note when the best cell of the heatmap lies on the grid's edge (the optimum may lie outside it)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from usv_mujoco.sweep.spec import SweepSpec

KP = (100.0, 200.0, 400.0)
SPEED = (0.5, 1.0, 1.5)


def spec(best: str = "speed.itae", goal: str = "min") -> SweepSpec:
    return SweepSpec.from_dict({
        "name": "plots", "metrics": [best], "best": best, "goal": goal,
        "scenario": {"duration": 2.0, "drive": {"speed": 1.0}},
        "grid": [{"field": "autopilot.speed_kp", "values": list(KP)}, {"field": "drive.speed", "values": list(SPEED)}],
    })  # fmt: skip


def rows(metric: str, value) -> list[dict]:
    """One finished run per grid point, the metric ``value(kp index, speed index)``."""
    return [{"id": f"r{k:05d}", "status": "ok", "autopilot.speed_kp": KP[i], "drive.speed": SPEED[j],
             metric: value(i, j)} for k, (i, j) in enumerate(itertools.product(range(3), range(3)))]  # fmt: skip


@pytest.fixture
def figures(monkeypatch, tmp_path):
    """plot_sweep's figures by file name, not written."""
    import usv_mujoco.plots.sweep as sweep_plots

    drawn: dict[str, object] = {}

    def keep(fig, path, dpi=90):
        drawn[path.name] = fig
        return path

    monkeypatch.setattr(sweep_plots, "save_figure", keep)

    def draw(spec_, rows_):
        drawn.clear()
        sweep_plots.plot_sweep(rows_, spec_, tmp_path)
        return drawn

    yield draw
    import matplotlib.pyplot as plt

    plt.close("all")


def heatmap_parts(fig):
    ax = fig.axes[0]
    image = ax.get_images()[0]
    bar = fig.axes[1]
    notes = [" ".join(t.get_text().split()) for t in fig.texts]  # unwrapped
    return ax, image, bar.get_ylabel(), notes


def test_the_overshoot_is_labelled_in_percent(figures):
    drawn = figures(spec("speed.max_overshoot"), rows("speed.max_overshoot", lambda i, j: 5.0 + i + j))
    ax = drawn["metric_vs_autopilot.speed_kp.png"].axes[0]
    assert ax.get_ylabel() == "speed.max_overshoot [% of the step]"
    assert "[% of the step]" in drawn["best.png"].axes[0].get_xlabel()


def test_a_metric_spanning_decades_is_coloured_on_a_log_scale(figures):
    from matplotlib.colors import LogNorm

    # 0.65 ... 44.6 as in a gain sweep: the good cells differ by factors that a linear scale would flatten
    span = figures(spec(), rows("speed.itae", lambda i, j: 0.65 * (44.6 / 0.65) ** ((i + 3 * j) / 8)))
    _, image, label, _ = heatmap_parts(span["heatmap.png"])
    assert isinstance(image.norm, LogNorm) and "log colour scale" in label
    assert image.norm.vmin == pytest.approx(0.65) and image.norm.vmax == pytest.approx(44.6)
    # less than a decade, or a metric that is not positive: linear
    for value in (lambda i, j: 2.0 + i + j, lambda i, j: -1.0 + 10.0 * i + j):
        _, image, label, _ = heatmap_parts(figures(spec(), rows("speed.itae", value))["heatmap.png"])
        assert not isinstance(image.norm, LogNorm) and "linear colour scale" in label


def test_a_best_cell_on_the_edge_of_the_grid_gets_a_note(figures):
    from matplotlib.patches import Rectangle

    # the best (lowest) at the highest gain: the optimum may be at a higher one
    ax, _, _, notes = heatmap_parts(figures(spec(), rows("speed.itae", lambda i, j: 10.0 - i + 0.1 * (j - 1) ** 2))
                                    ["heatmap.png"])  # fmt: skip
    assert len(notes) == 1 and "autopilot.speed_kp = 400 (highest value)" in notes[0]
    assert "drive.speed" not in notes[0] and "optimum may lie outside" in notes[0]
    frame = next(p for p in ax.patches if isinstance(p, Rectangle))
    assert frame.get_xy() == (2 - 0.5, 1 - 0.5)  # column: kp index 2, row: speed index 1
    # the best inside the grid: framed, no note
    ax, _, _, notes = heatmap_parts(figures(spec(), rows("speed.itae", lambda i, j: (i - 1) ** 2 + (j - 1) ** 2 + 1.0))
                                    ["heatmap.png"])  # fmt: skip
    assert notes == [] and next(p for p in ax.patches if isinstance(p, Rectangle)).get_xy() == (0.5, 0.5)
    # a goal of "max" frames the largest
    ax, _, _, notes = heatmap_parts(figures(spec(goal="max"), rows("speed.itae", lambda i, j: 1.0 + i + j))
                                    ["heatmap.png"])  # fmt: skip
    assert "(highest value) and drive.speed = 1.5 (highest value)" in notes[0]
    assert np.allclose(next(p for p in ax.patches if isinstance(p, Rectangle)).get_xy(), (1.5, 1.5))


def test_a_summary_metric_is_labelled_with_the_summary_schema_unit(figures):
    metric = "speed_tracking.1.settling_time"
    drawn = figures(spec(metric), rows(metric, lambda i, j: 5.0 + i + j))
    assert drawn["metric_vs_drive.speed.png"].axes[0].get_ylabel() == f"{metric} [s]"
    assert drawn["heatmap.png"].axes[0].get_xlabel() == "autopilot.speed_kp [N per m/s]"


def test_the_colour_scale_and_the_notes_at_their_limits(figures):
    """Exactly a decade, or a minimum of 0, stays linear (a log scale has no 0); the cell values are written dark
    on the bright (high) end of viridis and light on the dark end; an axis of one value has no edge to note."""
    from matplotlib.colors import LogNorm

    from usv_mujoco.plots.sweep import colour_norm, edge_note
    from usv_mujoco.sweep.spec import Axis

    assert colour_norm(np.array([1.0, 10.0]))[1] == "linear" and colour_norm(np.array([1.0, 10.01]))[1] == "log"
    assert colour_norm(np.array([0.0, 44.6]))[1] == "linear" and not isinstance(
        colour_norm(np.array([0.0, 44.6]))[0], LogNorm
    )
    assert colour_norm(np.array([np.nan, 0.65, 44.6]))[1] == "log"
    ax = figures(spec(), rows("speed.itae", lambda i, j: 1.0 + i + 3 * j))["heatmap.png"].axes[0]
    colours = {t.get_text(): t.get_color() for t in ax.texts}
    assert colours["9"] == "k" and colours["1"] == "w"
    assert edge_note((0,), (Axis("drive.speed", values=(1.0,)),)) == ""
    assert "lowest" in edge_note((0,), (Axis("drive.speed", values=(1.0, 2.0)),))
