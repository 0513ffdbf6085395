"""Run figures as an engineer reads them: elevation up, phases marked, flight error apart,
both voltages visible, titles that say what flew and which file, a replay residual."""
from __future__ import annotations

import numpy as np
import pytest

from heli_lib.plots import plot_log, run_phases, run_source, tracking_summary
from heli_lib.rig.plan import PHASES
from heli_lib.runlog import BASE_COLUMNS, RunLog


def _rig_log(path, n=400, takeoff_err=0.05, flight_err=0.002):
    """A rig-style log: take-off, flight, landing, ramp-down, equal voltages; errors in rad."""
    t = np.arange(n) * 0.01
    phase = np.select([t < 1, t < 2, t < 3], [PHASES.index("takeoff"), PHASES.index("flight"),
                                              PHASES.index("landing")], PHASES.index("rampdown"))
    q2_ref = np.interp(t, [0, 1, 2, 3, 4], [0.48, 0.0, 0.0, 0.45, 0.48])
    err = np.where(phase == PHASES.index("flight"), flight_err, takeoff_err)
    err = np.where(phase == PHASES.index("rampdown"), 0.3, err)   # on the table: not tracking
    cols = {c: np.zeros(n) for c in BASE_COLUMNS}
    cols.update(t=t, q2_ref=q2_ref, q2=q2_ref + err, q1_ref=0.1 * t, q1=0.1 * t + err,
                V_b=np.full(n, 4.0), V_f=np.full(n, 4.0))
    with RunLog(path, extra_columns=("phase",), meta={"kind": "rig-quanser", "scenario": "elevation",
                                                      "rig": {"board": "q8_usb"}}) as log:
        for k in range(n):
            log.write([cols[c][k] for c in BASE_COLUMNS] + [phase[k]])
    return path


@pytest.fixture
def rig_log(tmp_path):
    return _rig_log(tmp_path / "flight-07.csv")


def test_flight_error_is_reported_apart_from_take_off_and_landing(rig_log):
    from heli_lib.runlog import read_run

    cols, meta = read_run(rig_log)
    s = tracking_summary(cols, meta)
    assert s["elevation_flight_max_deg"] == pytest.approx(np.degrees(0.002), abs=1e-3)
    assert s["elevation_transition_max_deg"] == pytest.approx(np.degrees(0.05), abs=1e-3)
    assert s["elevation_max_deg"] == pytest.approx(np.degrees(0.3), abs=1e-3)  # ramp-down
    fig = plot_log(rig_log)
    head = fig.axes[4].get_legend().get_title().get_text()     # error axis of the travel panel
    assert "flight 0.115°" in head and "take-off/landing 2.865°" in head, head


def test_phases_are_shaded_and_named(rig_log):
    fig = plot_log(rig_log)
    names = [t.get_text() for t in fig.axes[0].texts]
    assert names == ["take-off", "flight", "landing", "ramp-down"]
    for ax in fig.axes[0], fig.axes[2], fig.axes[3]:
        shaded = [p for p in ax.patches if p.get_alpha() and p.get_alpha() < 0.5]
        assert len(shaded) == 3, "take-off, landing and ramp-down shaded, flight not"


def test_phases_from_the_flight_plan_when_the_log_has_no_phase_column():
    t = np.linspace(0, 10, 11)
    ph = run_phases({"t": t}, {"trajectory": {"takeoff_time": 2, "preset_duration": 5,
                                              "landing_time": 2}})
    assert list(ph) == ["takeoff"] * 2 + ["flight"] * 5 + ["landing"] * 2 + ["rampdown"] * 2
    assert run_phases({"t": t}, {"kind": "simulation"}) is None


def test_elevation_is_drawn_up_and_says_q2_down(rig_log):
    fig = plot_log(rig_log)
    elev = fig.axes[1]
    lo, hi = elev.get_ylim()
    assert lo > hi, "elevation axis not reversed: up on the page would be down on the rig"
    assert "$q_2 > 0$ is down" in elev.get_ylabel()


def test_equal_voltages_stay_both_visible(rig_log):
    fig = plot_log(rig_log)
    ax = fig.axes[3]
    lines = {ln.get_label(): ln for ln in ax.lines}
    vb, vf = lines["V$_b$"], lines["V$_f$"]
    np.testing.assert_array_equal(vb.get_ydata(), vf.get_ydata())
    assert vb.get_linewidth() > 1.5 * vf.get_linewidth() and vf.get_linestyle() == "--"


def test_title_names_the_rig_and_the_file(rig_log, tmp_path):
    fig = plot_log(rig_log)
    assert fig._suptitle.get_text().splitlines() == ["elevation manoeuvre",
                                                     "Quanser rig (q8_usb) · flight-07.csv"]
    assert run_source({"kind": "simulation", "plant": "simplified"}) == "simulation, simplified plant"


def test_replay_has_a_residual_panel(tmp_path):
    import math

    from heli_lib.rig import connect
    from heli_lib.rig.experiment import replay, run_experiment

    _, path = run_experiment(connect("sim", speedup=math.inf), "elevation", duration=0.3,
                             out=tmp_path / "r.csv", takeoff_time=5.0, landing_time=5.0)
    rep = replay(path)
    fig = rep.plot(tmp_path / "r-replay.png")
    res_ax = fig.axes[3]
    assert "residual" in res_ax.get_ylabel()
    for i in range(3):
        np.testing.assert_allclose(res_ax.lines[i].get_ydata(), np.degrees(rep.model[i] - rep.measured[i]))
    assert fig._suptitle.get_text().splitlines()[1] == "simulated rig · r.csv"
    assert [t.get_text() for t in fig.axes[0].texts][:3] == ["take-off", "flight", "landing"]
    assert (tmp_path / "r-replay.png").stat().st_size > 20000


def test_heli_plot_reports_the_flight_error_apart(rig_log, tmp_path, capsys, monkeypatch):
    from heli_lib import cli, plots

    titles = []
    real = plots.plot_run
    monkeypatch.setattr(plots, "plot_run", lambda cols, png, **kw: titles.append(
        real(cols, png, **kw)._suptitle.get_text()))
    assert cli.main(["plot", str(rig_log), "--out", str(tmp_path / "f.png")]) == 0
    out = capsys.readouterr().out
    assert "max |error| in flight: travel 0.115 deg, elevation 0.115 deg" in out, out
    assert "take-off and landing: travel 2.865 deg, elevation 2.865 deg" in out, out
    assert titles and titles[0].endswith("· flight-07.csv"), titles
