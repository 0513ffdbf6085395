"""``heli replay`` replays a log on the parameters its sidecar records."""
import json

import numpy as np
import pytest

from heli_lib import Parameters
from heli_lib.cli import main
from heli_lib.rig.experiment import replay
from heli_lib.runlog import RunLogWarning, read_run


@pytest.fixture(scope="module")
def non_default_sim(tmp_path_factory):
    """A simulation on a parameter file whose name contains "default" but whose values don't."""
    d = tmp_path_factory.mktemp("nd")
    from importlib import resources

    shipped = resources.files("heli_lib.params").joinpath("default.toml").read_text()
    mine = (shipped.replace("K_f = 0.1188", "K_f = 0.13")
            .replace("viscous = [0.03, 0.03, 0.002]", "viscous = [0.05, 0.04, 0.003]"))
    assert mine != shipped
    params = d / "my_default_rig.toml"
    params.write_text(mine)
    out = d / "run.csv"
    assert main(["sim", "--scenario", "elevation", "--duration", "3", "--no-plot", "--quiet",
                 "--params", str(params), "--out", str(out)]) == 0
    return out, params


def test_replay_of_a_non_default_simulation_is_exact(non_default_sim):
    out, params = non_default_sim
    meta = read_run(out)[1]
    assert meta["parameters"]["actuator"]["K_f"] == 0.13
    rep = replay(out)
    # same plant, same parameters, the logged voltages: only the log's 10 digits differ
    assert max(rep.max_difference_deg()) < 1e-6
    assert rep.max_difference_deg()[1] < 1e-3 * max(
        replay(out, params=Parameters.default()).max_difference_deg()[1], 1e-9)


def test_replay_uses_the_recorded_values_not_the_file_named_in_source(non_default_sim, tmp_path):
    out, params = non_default_sim
    params.write_text("this file changed after the run\n")   # source no longer readable
    assert max(replay(out).max_difference_deg()) < 1e-6


def test_replay_without_recorded_parameters_warns_and_uses_defaults(non_default_sim, tmp_path):
    out, _ = non_default_sim
    copy = tmp_path / "bare.csv"
    copy.write_text(out.read_text())
    meta = json.loads(out.with_suffix(".json").read_text())
    del meta["parameters"]
    copy.with_suffix(".json").write_text(json.dumps(meta))
    with pytest.warns(RunLogWarning, match="no parameters recorded; replaying on heli_lib's "
                                          "default parameters"):
        rep = replay(copy)
    assert rep.max_difference_deg()[1] > 1.0      # K_f 0.1188 instead of 0.13: elevation off
