"""The run log's numbers formatted in blocks: the same characters as ``%.10g`` row by row."""
import subprocess
import sys

import numba  # noqa: F401  (loaded, as by the compiled engine: the compiled loops run)
import numpy as np
import pytest

from heli_lib.logformat import _python_rows, as_logged, compiled, format_rows
from heli_lib.runlog import BASE_COLUMNS, RunLog, read_run
from heli_lib.sim.closed_loop import COLUMNS

# numbers where the format changes or rounding is hard: zeros, powers of ten and their
# neighbours, the fixed/exponent borders, carries into an eleventh digit, near-halves
HARD = [0.0, -0.0, np.nan, np.inf, -np.inf, 5e-324, 2.2250738585072014e-308,
        1.7976931348623157e308, 2.0 ** 53, 2.0 ** 53 + 2, 0.5, 1.5, 2.5, 1.00000000005,
        9.9999999995, 9.99999999949999, 9.9999999996, 123456789.05, 0.00012345678905, 1e-5,
        0.0001, 0.00009999999999, 0.000099999999995, 9999999999.5, 9999999999.4,
        999999999.95, 99999.99999, 0.1, 0.2, 0.3, 1 / 3, 2 / 3, 1e-13, 1e-14, 1e31, 1e32,
        9.9999999999e31, 1e100, 1e-100, 4.072486226, 0.4838113636, 0.001 * 3]
POWERS = [10.0 ** k for k in range(-30, 40)]
POWERS += [np.nextafter(p, 0) for p in POWERS] + [np.nextafter(p, np.inf) for p in POWERS]


def _cases():
    rng = np.random.default_rng(1)
    hard = np.array(HARD + POWERS)
    # decimals of eleven digits ending in 5: a half away from the ten-digit ones, in binary
    # just above or below it
    d = rng.integers(10 ** 10, 10 ** 11, 20000) // 10 * 10 + 5
    e = rng.integers(-30, 30, 20000)
    return {
        "hard": np.concatenate([hard, -hard]),
        "magnitudes": 10 ** rng.uniform(-320, 308, 50000) * rng.choice([-1, 1], 50000),
        "near halves": np.array([float(f"{a}e{b}") for a, b in zip(d.tolist(), e.tolist())]),
        "small": rng.normal(size=20000) * 1e-3,
        "rounded": np.round(rng.normal(size=20000), 3),
        "times": np.arange(20000) * 1e-3,
    }


@pytest.mark.parametrize("name", list(_cases()))
def test_block_text_equals_the_row_wise_writer(name):
    assert compiled()
    x = _cases()[name]
    for cols in (1, 4, 24):
        a = x[: x.size // cols * cols].reshape(-1, cols)
        assert format_rows(a) == _python_rows(a)
    # and the reference is what a RunLog always wrote: % on each row
    a = x[:8].reshape(2, 4)
    assert _python_rows(a) == "".join("%.10g,%.10g,%.10g,%.10g\n" % tuple(r) for r in a.tolist())


@pytest.mark.parametrize("name", list(_cases()))
def test_as_logged_is_what_the_text_reads_back_as(name):
    x = _cases()[name]
    want = np.array([float("%.10g" % v) for v in x.tolist()])
    got = as_logged(x)
    assert np.array_equal(got, want, equal_nan=True)
    assert np.array_equal(np.signbit(got), np.signbit(want))        # -0 stays -0


def test_shapes():
    assert format_rows(np.zeros((0, 3))) == ""
    assert format_rows([[1, 2], [3, 4]]) == "1,2\n3,4\n"
    with pytest.raises(ValueError, match="rows x columns"):
        format_rows(np.zeros(3))
    assert as_logged(np.full((2, 3), 1 / 3)).shape == (2, 3)


@pytest.fixture(scope="module")
def sim_rows():
    from heli_lib.sim.scenarios import make_scenario

    res = make_scenario("travel", noise_counts=0.5).run(duration=1.5)
    return res, [list(r) for r in zip(*res.columns().values())]


def _write(path, rows, **kw):
    with RunLog(path, extra_columns=COLUMNS[len(BASE_COLUMNS):], meta={"kind": "simulation"},
                **kw) as log:
        for row in rows:
            log.write(row)
    return path.read_bytes()


def test_buffered_log_is_byte_identical_to_the_row_wise_one(sim_rows, tmp_path):
    _, rows = sim_rows
    plain = _write(tmp_path / "plain.csv", rows)
    for every in (1, 7, 1000, 5000):
        assert _write(tmp_path / f"b{every}.csv", rows, buffered=True,
                      flush_every=every) == plain
    # a simulated run writes its log this way: the logged numbers, read back, are
    # as_logged of the run's (what heli sim draws its figure from)
    res, _ = sim_rows
    cols, _ = read_run(tmp_path / "plain.csv")
    for name, values in res.columns().items():
        assert np.array_equal(as_logged(values), cols[name]), name


def test_blocks_of_rows_write_the_file_that_rows_one_by_one_write(sim_rows, tmp_path):
    _, rows = sim_rows
    plain = _write(tmp_path / "plain.csv", rows)
    block = np.array(rows)
    for kw in ({}, {"buffered": True, "flush_every": 1000}, {"buffered": True, "flush_every": 7}):
        path = tmp_path / "blocks.csv"
        with RunLog(path, extra_columns=COLUMNS[len(BASE_COLUMNS):],
                    meta={"kind": "simulation"}, **kw) as log:
            # blocks of uneven sizes, one given as the transpose of the engine's columns
            log.write_rows(block[:333])
            log.write_rows(np.ascontiguousarray(block[333:1000].T).T)
            log.write(rows[1000])
            log.write_rows(block[1001:])
            assert log.rows == len(rows)
        assert path.read_bytes() == plain, kw
    log = RunLog(tmp_path / "bad.csv", buffered=True)
    with pytest.raises(Exception, match="shape"):
        log.write_rows(block[:, :-1])
    log.close()
    with pytest.raises(Exception, match="closed"):
        log.write_rows(block)


def test_buffered_log_flushes_every_so_many_rows_and_refuses_non_numbers(tmp_path):
    path = tmp_path / "run.csv"
    log = RunLog(path, buffered=True, flush_every=10)
    row = [0.5] * len(BASE_COLUMNS)
    for _ in range(15):
        log.write(row)
    assert len(path.read_text().splitlines()) == 1 + 10      # header and the flushed rows
    with pytest.raises(TypeError):
        log.write(row[:-1] + ["1.5"])                          # as % refuses a string
    log.write(row)                                             # the bad row left nothing
    log.close()
    cols, meta = read_run(path)
    assert meta["rows"] == 16 and len(cols["t"]) == 16 and np.all(cols["t"] == 0.5)


def test_without_numba_loaded_the_text_is_the_same_and_numba_stays_unloaded():
    # a run of the readable loop does not load Numba just to format its log
    code = ("import sys, numpy as np; from heli_lib import logformat as f; "
            "a = np.array([[0.1, -2.5e-07, 1e10], [np.nan, -0.0, 123456.789012]]); "
            "print(f.format_rows(a) == f._python_rows(a), f.compiled(), "
            "f.as_logged(a[1, 2:]).tolist(), 'numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["True", "False", "[123456.789]", "False"]
