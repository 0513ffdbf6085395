"""Identification end to end on a hidden simulated rig, and the refusals of bad input."""
from __future__ import annotations

import json
import math
import shutil

import numpy as np
import pytest

from heli_lib import Parameters
from heli_lib.cli import main
from heli_lib.identify.data import IdentificationError, load_logs, prepare
from heli_lib.identify.experiments import (MAX_RIG_TIME, ExperimentError, check_envelope,
                                           experiment_set, total_rig_time)
from heli_lib.identify.fit import linear_fit
from heli_lib.identify.hidden import hidden_rest_offset, hidden_rig, recovery_errors
from heli_lib.identify.run import run_experiments
from heli_lib.params.writer import write_toml
from heli_lib.rig.config import RigConfig

#: Unequal motors (4.3 V and 5.0 V at hover), friction x0.5-x2, its table 2.8° lower than
#: the rig file says
SEED = 4


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    d = tmp_path_factory.mktemp("ident")
    true = hidden_rig(SEED)
    write_toml(true, d / "true.toml")
    rc = main(["identify", "run", "--rig", "sim", "--plant-params", str(d / "true.toml"),
               "--plant-rest-offset", str(math.degrees(hidden_rest_offset(SEED))),
               "--out-dir", str(d / "logs")])
    assert rc == 0
    return d, true


def test_the_experiment_set_fits_in_three_minutes_and_its_envelope():
    refs = experiment_set()
    assert total_rig_time(refs) <= MAX_RIG_TIME
    check_envelope(refs, Parameters.default(), RigConfig.example())


@pytest.mark.slow
def test_an_experiment_that_would_leave_the_envelope_is_refused_before_anything_flies(tmp_path):
    import dataclasses
    cfg = RigConfig.example()
    tight = dataclasses.replace(cfg, safety=dataclasses.replace(cfg.safety,
                                                                elevation_min=math.radians(-21)))
    with pytest.raises(ExperimentError, match="bootstrap: the set point -20° .* leaves the rig "
                                              "file's elevation envelope -21.0"):
        run_experiments(tmp_path / "logs", config=tight, progress=False)
    assert not (tmp_path / "logs").exists()
    with pytest.raises(ExperimentError, match="'balance' leaves the envelope: elevation -18"):
        run_experiments(tmp_path / "logs", config=tight, progress=False, names=["balance"],
                        bootstrap=False)
    assert not (tmp_path / "logs").exists()
    tight = dataclasses.replace(cfg, safety=dataclasses.replace(cfg.safety,
                                                                pitch_limit=math.radians(12)))
    # flown on the start file as they are, the experiments are checked at full amplitude
    with pytest.raises(ExperimentError, match=r"'excite' leaves the envelope: .*pitch q3 .*\(pitch limit 12° less"):
        run_experiments(tmp_path / "logs", config=tight, progress=False, bootstrap=False)
    # after the bootstrap each flies at the largest amplitude the fit allows: refused when
    # not even the gentlest version fits
    tight = dataclasses.replace(cfg, safety=dataclasses.replace(cfg.safety,
                                                                pitch_limit=math.radians(4)))
    with pytest.raises(ExperimentError, match=r"'excite' leaves the envelope: .*pitch q3 .*\(pitch limit 4° less"):
        run_experiments(tmp_path / "logs", config=tight, progress=False)
    assert not (tmp_path / "logs").exists()


@pytest.mark.slow
def test_fit_recovers_the_hidden_rig(flown, capsys):
    d, true = flown
    out = d / "identified.toml"
    rc = main(["identify", "fit", str(d / "logs"), "--out", str(out), "--report",
               str(d / "report"), "--no-refine"])
    printed = capsys.readouterr()
    assert rc == 0, printed.err
    ident = Parameters.from_toml(out)
    err = recovery_errors(ident, true)
    lumped = {k: v for k, v in err.items() if "/" in k}
    friction = {k: v for k, v in err.items() if "/" not in k}
    assert max(abs(v) for v in lumped.values()) < 0.03, lumped
    assert max(abs(v) for v in friction.values()) < 0.25, friction
    # the defaults are far off on this rig: identification is not a no-op
    dflt = recovery_errors(dataclasses_with_lumped(Parameters.default()), true)
    assert max(abs(dflt[k]) for k in lumped) > 0.10
    report = (d / "report" / "report.md").read_text()
    assert "| d22 |" in report and "held-out" in report
    assert (d / "report" / "validation-linear.png").stat().st_size > 20000
    # the rest angle: fitted to the bootstrap, the logs shifted by it, the file says so
    line = next(x for x in printed.out.splitlines() if x.startswith("rest angle:"))
    got = float(line.split("reads ")[1].split(" ")[0])
    assert got == pytest.approx(math.degrees(hidden_rest_offset(SEED)), abs=0.1)
    assert "rest_offset = " in out.read_text()
    fit = [float(x) for x in printed.out.split("validation (linear): fit travel ")[1]
           .split("\n")[0].replace("elevation", "").replace("pitch", "").replace("%", "")
           .split(",")]
    assert min(fit) > 80.0


@pytest.mark.slow
def test_later_experiments_fly_on_the_refit_and_a_light_rig_is_excited_more_gently(flown):
    """After the bootstrap the experiments fly on its gravity fit; a rig found lighter in
    hover needs more pitch for the same travel, so the excitation is scaled down to stay
    inside the envelope."""
    import dataclasses
    from heli_lib.identify.experiments import excite
    from heli_lib.identify.run import _safe_version
    from heli_lib.runlog import read_run
    d, _ = flown
    _, meta = read_run(d / "logs" / "excite.csv")
    assert "lumped" in meta["parameters"]           # flown on the bootstrap's fit, not the defaults
    assert "bootstrap hover fit" in meta["parameters"]["source"]
    light = dataclasses_with_lumped(Parameters.default())
    light = dataclasses.replace(light, lumped=dataclasses.replace(light.lumped,
                                                                  a1=0.6 * light.lumped.a1))
    cfg = RigConfig.example()
    with pytest.raises(ExperimentError, match="pitch"):
        check_envelope({"excite": excite()}, light, cfg)
    gentle, takeoff = _safe_version("excite", excite(), light, cfg)
    ratio = gentle.y1.excitation.amplitudes[0] / excite().y1.excitation.amplitudes[0]
    assert 0.5 < ratio < 1.0
    check_envelope({"excite": gentle}, light, cfg)


def test_the_travel_experiment_leaves_room_for_the_travel_friction():
    """The flat pitch knows no friction; the rig's travel needs its breakaway torque on top,
    by (b1 q1' + static_1) / (a_x u1): with six times the default Coulomb friction the travel
    experiment's 11° become more than the envelope's 27°, and the gentlest version that
    fits is chosen."""
    import dataclasses
    from heli_lib.identify.experiments import friction_pitch, travel
    from heli_lib.identify.run import _safe_version
    from heli_lib.params import Friction
    from heli_lib.control.feasibility import check_reference
    p = Parameters.default()
    sticky = dataclasses.replace(p, friction=Friction(p.friction.viscous, 6 * p.friction.coulomb,
                                                      p.friction.static_ratio))
    cfg = RigConfig.example()
    check_envelope({"travel": travel()}, p, cfg)
    flat = check_reference(sticky, travel(), dt=0.02).flat
    assert np.degrees(np.abs(flat.q[2]).max()) < 12.0          # the same frictionless pitch
    assert np.degrees(np.abs(friction_pitch(sticky, flat)).max()) > 27.0
    with pytest.raises(ExperimentError, match=r"'travel' leaves the envelope: the pitch that "
                       r"also turns the travel against its friction reaches -?\d+\.\d° .*"
                       r"allowed ±27°"):
        check_envelope({"travel": travel()}, sticky, cfg)
    gentle, _ = _safe_version("travel", travel(), sticky, cfg, pitch_max_deg=math.inf)
    assert gentle.y1.transitions[0].end < 0.9 * travel().y1.transitions[0].end   # less far
    check_envelope({"travel": gentle}, sticky, cfg)


def dataclasses_with_lumped(p):
    import dataclasses
    from heli_lib.control.coefficients import Coefficients
    from heli_lib.params import Lumped
    c = Coefficients.from_parameters(p)
    return dataclasses.replace(p, lumped=Lumped(c.d11, c.d22, c.d33, c.a1, c.a2, c.a3, 0.0,
                                                c.a_x, c.a_y))


def _copy(flown, tmp_path):
    d, _ = flown
    dst = tmp_path / "logs"
    shutil.copytree(d / "logs", dst)
    return dst


def _fit_refuses(tmp_path, logs, match, capsys):
    out = tmp_path / "id.toml"
    rc = main(["identify", "fit", *map(str, logs), "--out", str(out), "--report",
               str(tmp_path / "rep"), "--no-refine"])
    err = capsys.readouterr().err
    assert rc == 1, err
    assert match in err, err
    assert not out.exists() and not (tmp_path / "rep").exists()
    return err


@pytest.mark.slow
def test_rank_deficient_logs_name_the_parameters_they_cannot_give(tmp_path, capsys):
    run_experiments(tmp_path / "logs", names=["balance"], bootstrap=False, progress=False)
    err = _fit_refuses(tmp_path, [tmp_path / "logs" / "balance.csv"], "cannot identify", capsys)
    # hovering at four elevations says nothing of the travel joint
    assert "rank-deficient regressor" in err and "d11" in err and "b1" in err


@pytest.mark.slow
def test_nan_truncated_fault_and_mixed_rigs_are_refused(flown, tmp_path, capsys):
    logs = _copy(flown, tmp_path)
    csv = logs / "excite.csv"
    lines = csv.read_text().split("\n")
    header = lines[0].split(",")
    row = lines[500].split(",")
    row[header.index("q2")] = "nan"
    lines[500] = ",".join(row)
    csv.write_text("\n".join(lines))
    _fit_refuses(tmp_path, [logs], "excite.csv: line 501 (t = 0.499 s) has non-finite q2", capsys)

    shutil.copy(flown[0] / "logs" / "excite.csv", csv)
    text = csv.read_text()
    csv.write_text(text[: len(text) - 25])
    _fit_refuses(tmp_path, [logs], "cut off mid-row", capsys)

    shutil.copy(flown[0] / "logs" / "excite.csv", csv)
    side = logs / "travel.json"
    meta = json.loads(side.read_text())
    meta["status"] = "fault"
    meta["reason"] = "pitch q3 = 30.06 deg left the envelope"
    side.write_text(json.dumps(meta))
    _fit_refuses(tmp_path, [logs], "recorded fault", capsys)

    shutil.copy(flown[0] / "logs" / "travel.json", side)
    meta = json.loads(side.read_text())
    meta["rig"]["plant_parameters"]["values"]["m2"] += 0.1
    side.write_text(json.dumps(meta))
    err = _fit_refuses(tmp_path, [logs], "logs of different rigs", capsys)
    assert "values.m2" in err


