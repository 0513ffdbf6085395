"""``heli sim``: writes the log, sidecar and figure; refuses bad arguments clearly."""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from figure_check import assert_png_is_figure  # noqa: E402

from heli_lib.cli import main  # noqa: E402
from heli_lib.plots import plot_log  # noqa: E402
from heli_lib.runlog import read_run  # noqa: E402


def test_heli_sim_writes_log_and_png(tmp_path, capsys, monkeypatch):
    import heli_lib.runlog

    out = tmp_path / "runs" / "travel.csv"
    with monkeypatch.context() as m:     # the figure is drawn without reading the log back
        m.setattr(heli_lib.runlog, "read_run", lambda *a: pytest.fail("read the log back"))
        rc = main(["sim", "--scenario", "travel", "--duration", "1.5", "--out", str(out),
                   "--quiet"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "max tracking error travel" in text and str(out) in text
    cols, meta = read_run(out)
    assert len(cols["t"]) == 1500 and {"q1_meas", "q2_meas", "q3_meas"} <= set(cols)
    assert meta["plant"] == "full" and meta["scenario"] == "travel"
    assert_png_is_figure(out.with_suffix(".png"), plot_log(out))


def test_heli_sim_simplified_without_plot(tmp_path):
    out = tmp_path / "e.csv"
    rc = main(["sim", "--scenario", "elevation", "--plant", "simplified", "--duration", "0.5",
               "--out", str(out), "--no-plot", "--quiet"])
    assert rc == 0 and out.exists() and not out.with_suffix(".png").exists()
    assert read_run(out)[1]["plant"] == "simplified"


def test_heli_sim_compensate_friction_is_recorded(tmp_path):
    out = tmp_path / "c.csv"
    rc = main(["sim", "--scenario", "travel", "--duration", "0.5", "--compensate-friction",
               "--out", str(out), "--no-plot", "--quiet"])
    assert rc == 0
    fc = read_run(out)[1]["controller"]["friction_compensation"]
    assert fc["joints"] == ["travel", "elevation", "pitch"] and fc["coulomb"] == [0.02, 0.02, 0.002]
    plain = tmp_path / "p.csv"
    assert main(["sim", "--scenario", "travel", "--duration", "0.5", "--out", str(plain),
                 "--no-plot", "--quiet"]) == 0
    assert read_run(plain)[1]["controller"]["friction_compensation"] is None


@pytest.mark.parametrize("args,msg", [
    (["--duration", "-2", "--out", "x.csv"], "--duration"),
    (["--out", "x.txt"], "expected a file name ending in .csv"),
    (["--noise", "-1", "--out", "x.csv"], "--noise"),
    (["--params", "missing.toml", "--out", "x.csv"], "file not found"),
])
def test_heli_sim_bad_arguments(tmp_path, capsys, monkeypatch, args, msg):
    monkeypatch.chdir(tmp_path)
    assert main(["sim", "--scenario", "travel"] + args) == 2
    assert msg in capsys.readouterr().err
    assert not (tmp_path / "x.csv").exists()


def test_heli_sim_unknown_scenario_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["sim", "--scenario", "hover", "--out", "x.csv"])
    assert exc.value.code == 2
    assert "invalid choice: 'hover'" in capsys.readouterr().err


def test_heli_sim_with_a_too_heavy_body_rests_on_the_table(tmp_path, capsys):
    # as a new user might: a 5 kg body. The simulator's plant stands on the rig's stops, so
    # the body falls from hover onto the table (27.5 deg) and stays there, instead of
    # swinging through to 140 deg as a free model would
    import math
    import sys
    from pathlib import Path

    import numpy as np
    import tomli_w

    sys.path.insert(0, str(Path(__file__).parent))
    from test_rig_sim import heavy_data

    params = tmp_path / "heavy.toml"
    params.write_text(tomli_w.dumps(heavy_data(5.0)))
    out = tmp_path / "heavy.csv"
    rc = main(["sim", "--scenario", "elevation", "--duration", "4", "--params", str(params),
               "--out", str(out), "--no-plot", "--quiet"])
    assert rc == 0, capsys.readouterr().err
    cols, _ = read_run(out)
    q2 = np.degrees(cols["q2"])
    assert q2.max() == pytest.approx(27.5, abs=1e-9) and q2[-1] == pytest.approx(27.5)
    assert np.abs(np.degrees(cols["q3"])).max() <= 32.0 + 1e-9
    assert np.all(np.abs(cols["V_b"]) <= 24.0) and math.isclose(abs(cols["V_b"][-1]), 24.0)


def test_heli_sim_starts_without_scipy_linalg(tmp_path):
    """``heli sim`` (compiled) loads neither all of scipy.linalg (Numba's BLAS check finds
    the one module it looks for) nor SymPy, and its outputs are those of a process that
    did load scipy.linalg."""
    import subprocess
    import textwrap

    code = textwrap.dedent("""
        import sys
        from heli_lib.cli import main
        if sys.argv[1] == "with":
            import scipy.linalg
        assert main(["sim", "--scenario", "elevation", "--duration", "0.3", "--quiet",
                     "--out", sys.argv[2]]) == 0
        print(sorted(m for m in sys.modules if m in ("scipy.linalg", "sympy")))
    """)
    outs = {}
    for how in ("without", "with"):
        out = tmp_path / how / "run.csv"
        res = subprocess.run([sys.executable, "-c", code, how, str(out)], capture_output=True,
                             text=True, check=True)
        outs[how] = (res.stdout.strip().splitlines()[-1], out)
    assert outs["without"][0] == "[]" and outs["with"][0] == "['scipy.linalg']"
    for suffix in (".csv", ".png"):
        a, b = (outs[h][1].with_suffix(suffix).read_bytes() for h in ("without", "with"))
        assert a == b, suffix


def test_heli_sim_leaves_an_in_process_callers_collector_alone(tmp_path):
    """Called with arguments (a test, a notebook), the collector is as it was afterwards;
    as the program (no arguments: the process ends next) it freezes what is left, so that
    the exit does not walk every object once more."""
    import gc
    import subprocess
    import textwrap

    frozen, enabled = gc.get_freeze_count(), gc.isenabled()
    assert main(["sim", "--scenario", "elevation", "--duration", "0.05", "--no-plot",
                 "--quiet", "--out", str(tmp_path / "a.csv")]) == 0
    assert (gc.get_freeze_count(), gc.isenabled()) == (frozen, enabled)
    code = textwrap.dedent("""
        import gc, sys
        from heli_lib.cli import main
        sys.argv = ["heli", "sim", "--scenario", "elevation", "--duration", "0.05",
                    "--no-plot", "--quiet", "--out", sys.argv[1]]
        status = main()
        print(status, gc.get_freeze_count() > 0, gc.isenabled())
    """)
    out = subprocess.run([sys.executable, "-c", code, str(tmp_path / "b.csv")],
                         capture_output=True, text=True, check=True).stdout.split()
    assert out[-3:] == ["0", "True", "True"]
