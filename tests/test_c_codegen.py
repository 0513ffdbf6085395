"""The generated C (heli_lib/generated/heli3dof.{h,c}) compiled with the system C compiler
agrees with the Python controller and plant model to 1e-12 on random states.

Staleness against the SymPy derivation is checked with the other generated files
(``test_committed_generated_code_is_not_stale``).
"""
import ctypes
import shutil
import subprocess

import numpy as np
import pytest

from heli_lib import Parameters
from heli_lib.control.controller import FlatnessController, Gains
from heli_lib.control.reference import travel_preset
from heli_lib.generated import controller_math as cm
from heli_lib.generated import plant_math as pm

CC = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
pytestmark = pytest.mark.skipif(CC is None, reason="no C compiler on this machine")


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    from pathlib import Path

    import heli_lib.generated as gen

    src = Path(gen.__file__).parent / "heli3dof.c"
    out = tmp_path_factory.mktemp("c") / "libheli3dof.so"
    # strict flags: the generated code must be clean C99 with nothing but libm
    subprocess.run([CC, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic",
                    "-shared", "-fPIC", str(src), "-o", str(out), "-lm"], check=True)
    so = ctypes.CDLL(str(out))
    for name in ("heli_coefficients", "heli_control_constants", "heli_control_law",
                 "heli_plant_constants", "heli_plant_terms"):
        getattr(so, name).restype = None
    return so


def _call(fn, *inputs, n_out):
    arrays = [np.ascontiguousarray(a, dtype=np.float64) for a in inputs]
    out = np.zeros(n_out)
    ptr = ctypes.POINTER(ctypes.c_double)
    fn(*[a.ctypes.data_as(ptr) for a in arrays], out.ctypes.data_as(ptr))
    return out


def test_controller_law_equals_the_python_controller(lib):
    P = Parameters.default()
    rng = np.random.default_rng(11)
    gains = Gains.from_poles([-1.2, -1.4, -1.5, -1.7, -2.0], [-2.0, -2.5, -3.0])
    ctl = FlatnessController(P, travel_preset(), gains)
    p = P.vector()
    c = _call(lib.heli_coefficients, p, n_out=8)
    np.testing.assert_allclose(c, ctl.coefficients.as_tuple(), rtol=1e-13, atol=0)
    kc = _call(lib.heli_control_constants, c, gains.as_tuple(), n_out=len(ctl._kc))
    np.testing.assert_allclose(kc, ctl._kc, rtol=1e-13, atol=0)
    worst = 0.0
    for _ in range(300):
        q = rng.uniform([-7, -0.8, -1.2], [7, 0.8, 1.2])
        dq = rng.normal(scale=[1.0, 0.3, 1.0])
        xi = rng.normal(scale=0.2, size=2)
        yd = np.vstack([rng.normal(scale=[3, 0.5, 0.2, 0.1, 0.05]),
                        rng.normal(scale=[0.3, 0.1, 0.05, 0.02, 0.01])])
        got = _call(lib.heli_control_law, q, dq, xi, yd[0], yd[1], kc, n_out=7)
        law = ctl.law(0.0, q.tolist(), dq.tolist(), xi.tolist(), yd)
        want = [law.u1, law.u2, law.w, law.e1dd, law.e1ddd, np.cos(q[1]), np.cos(q[2])]
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
        worst = max(worst, float(np.max(np.abs(got - want) / np.maximum(1.0, np.abs(want)))))
    assert worst < 1e-12


def test_plant_model_equals_the_python_plant(lib):
    rng = np.random.default_rng(5)
    p = Parameters.default().vector() * rng.uniform(0.9, 1.1, size=38)   # not only the default
    k = _call(lib.heli_plant_constants, p, n_out=len(pm.plant_constants(tuple(p))))
    np.testing.assert_allclose(k, pm.plant_constants(tuple(p)), rtol=1e-13, atol=1e-15)
    for _ in range(300):
        q = rng.uniform(-3, 3, size=3)
        dq = rng.normal(scale=2.0, size=3)
        got = _call(lib.heli_plant_terms, q, dq, k, n_out=15)
        want = pm.plant_terms(tuple(q), tuple(dq), tuple(k))
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_header_sizes_match_the_python_code():
    from pathlib import Path

    import heli_lib.generated as gen

    h = (Path(gen.__file__).parent / "heli3dof.h").read_text()
    from heli_lib.params import PARAM_NAMES

    p = tuple(Parameters.default().vector())
    kc = cm.control_constants((1.0,) * 8, (1.0,) * 8)
    for name, n in (("HELI_N_KC", len(kc)), ("HELI_N_PLANT_K", len(pm.plant_constants(p))),
                    ("HELI_N_PARAMS", len(PARAM_NAMES)), ("HELI_N_C", len(cm.coefficients(p)))):
        assert f"#define {name} {n} " in h
