"""Paper-style figures from a log file or a SimResult's columns."""
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from figure_check import assert_png_is_figure  # noqa: E402

from heli_lib.plots import plot_log, plot_run, tracking_summary  # noqa: E402
from heli_lib.runlog import BASE_COLUMNS, RunLog, read_run  # noqa: E402
from heli_lib.sim.closed_loop import COLUMNS  # noqa: E402
from heli_lib.sim.scenarios import make_scenario  # noqa: E402


@pytest.fixture(scope="module")
def sim():
    return make_scenario("elevation").run(duration=1.0)


def test_log_file_and_columns_give_the_same_figure(sim, tmp_path):
    path = tmp_path / "run.csv"
    with RunLog(path, extra_columns=COLUMNS[len(BASE_COLUMNS):],
                meta={"kind": "simulation"}) as log:
        for row in zip(*sim.columns().values()):
            log.write(row)
    assert tracking_summary(read_run(path)[0]) == tracking_summary(sim.columns())
    figs = [plot_log(path, tmp_path / "log.png"),
            plot_run(sim.columns(), tmp_path / "cols.png", meta={"kind": "simulation"})]
    for fig, png in zip(figs, ("log.png", "cols.png")):
        ax = fig.axes[0]
        assert ax.get_legend() is None and fig.axes[4].get_legend() is not None  # on the error axis
        # desired, then simulated travel, in degrees
        np.testing.assert_allclose(ax.lines[0].get_ydata(), np.degrees(sim.q_ref[0]), atol=1e-8)
        np.testing.assert_allclose(ax.lines[1].get_ydata(), np.degrees(sim.q[0]), atol=1e-8)
        assert_png_is_figure(tmp_path / png, fig)


def test_rig_log_is_labelled_measured(tmp_path):
    path = tmp_path / "rig.csv"
    with RunLog(path, meta={"kind": "rig"}) as log:
        for k in range(50):
            log.write([k * 1e-3] + [0.0] * (len(BASE_COLUMNS) - 1))
    fig = plot_log(path, tmp_path / "rig.png", title="lab run")
    labels = [t.get_text() for t in fig.axes[4].get_legend().get_texts()]  # travel error axis
    assert labels == ["desired", "measured"]
    assert fig._suptitle.get_text().splitlines() == ["lab run", "rig · rig.csv"]


def test_missing_columns_no_samples_and_bad_input():
    with pytest.raises(ValueError, match="lacks columns"):
        plot_run({"t": np.zeros(3), "q1": np.zeros(3)})
    empty = {c: np.zeros(0) for c in ("t", "q1", "q2", "q1_ref", "q2_ref")}
    with pytest.raises(ValueError, match="no samples"):
        plot_run(empty)
    with pytest.raises(TypeError, match="expected a mapping of columns .* use plot_log"):
        plot_run("run.csv")


def _extents(fig):
    """Pixel boxes of every axes (with its labels and texts) and of the title, at 110 dpi."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig.set_dpi(110)
    r = FigureCanvasAgg(fig).get_renderer()
    return [ax.get_tightbbox(r) for ax in fig.axes], fig._suptitle.get_window_extent(r)


def _rig_figure(tmp_path):
    from test_plots_reading import _rig_log

    return plot_log(_rig_log(tmp_path / "flight-07.csv"))


def _wide_labels_figure():
    # long tick labels on both sides: travel of many turns, errors that need an offset
    t = np.linspace(0.0, 100.0, 1001)
    return plot_run({"t": t, "q1": 20 * t, "q1_ref": 20 * t + 1e-7 * np.sin(t),
                     "q2": -0.5 + 0 * t, "q2_ref": 0.3 + 1e-6 * t, "q3": 1.4 + 0 * t,
                     "V_b": -24 + 0 * t, "V_f": 24 + 0 * t}, meta={"kind": "rig"})


@pytest.mark.parametrize("make", ["sim", "rig", "wide"])
def test_fixed_layout_keeps_labels_inside_and_panels_apart(make, sim, tmp_path):
    # plot_run lays its figure out once (RUN_LAYOUT) instead of measuring it every time
    fig = {"sim": lambda: plot_run(sim.columns(), meta={"kind": "simulation", "scenario":
                                                        "elevation", "file": "e.csv"}),
           "rig": lambda: _rig_figure(tmp_path), "wide": _wide_labels_figure}[make]()
    boxes, title = _extents(fig)
    W, H = fig.bbox.width, fig.bbox.height
    for b in boxes:                              # nothing cut off at the figure's edges
        assert b.x0 >= 0 and b.y0 >= 0 and b.x1 <= W and b.y1 <= H, (b, W, H)
    panels = boxes[:4]                           # travel, elevation, pitch, voltages
    for upper, lower in zip(panels, panels[1:]):  # a panel's labels clear the next one
        assert upper.y0 > lower.y1, (upper, lower)
    assert title.y0 > max(b.y1 for b in boxes)   # the title above the phase names
