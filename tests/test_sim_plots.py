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
