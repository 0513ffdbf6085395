"""Paper-style figures from a log file, a (columns, meta) pair, a dict or a SimResult."""
import numpy as np
import pytest

from heli_lib.plots import plot_run, run_data, tracking_summary
from heli_lib.runlog import BASE_COLUMNS, RunLog
from heli_lib.sim.closed_loop import COLUMNS
from heli_lib.sim.scenarios import make_scenario


@pytest.fixture(scope="module")
def sim():
    return make_scenario("elevation").run(duration=1.0)


def test_every_input_form_gives_the_same_figure_content(sim, tmp_path):
    path = tmp_path / "run.csv"
    with RunLog(path, extra_columns=COLUMNS[len(BASE_COLUMNS):],
                meta={"kind": "simulation"}) as log:
        for row in zip(*sim.columns().values()):
            log.write(row)
    forms = [path, str(path), run_data(path), sim.columns(), sim]
    summaries = [tracking_summary(run_data(f)[0]) for f in forms]
    assert all(s == summaries[0] for s in summaries)
    for i, f in enumerate(forms):
        fig = plot_run(f, tmp_path / f"fig{i}.png")
        ax = fig.axes[0]
        assert ax.get_legend() is None and fig.axes[4].get_legend() is not None  # on the error axis
        # desired and simulated travel drawn in degrees
        ydata = ax.lines[0].get_ydata()
        np.testing.assert_allclose(ydata, np.degrees(sim.q_ref[0]))
        assert (tmp_path / f"fig{i}.png").stat().st_size > 20000


def test_rig_log_is_labelled_measured(tmp_path):
    path = tmp_path / "rig.csv"
    with RunLog(path, meta={"kind": "rig"}) as log:
        for k in range(50):
            log.write([k * 1e-3] + [0.0] * (len(BASE_COLUMNS) - 1))
    fig = plot_run(path, tmp_path / "rig.png", title="lab run")
    labels = [t.get_text() for t in fig.axes[4].get_legend().get_texts()]  # travel error axis
    assert labels == ["desired", "measured"]
    assert fig._suptitle.get_text().splitlines() == ["lab run", "rig · rig.csv"]


def test_missing_columns_and_bad_input():
    with pytest.raises(ValueError, match="lacks columns"):
        plot_run({"t": np.zeros(3), "q1": np.zeros(3)})
    with pytest.raises(TypeError, match="expected a CSV path"):
        plot_run(42)
