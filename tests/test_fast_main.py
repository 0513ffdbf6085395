"""``python -m heli_lib.fast`` (run by ``make venv``) compiles the kernels the default runs use."""
import subprocess
import sys


def test_ahead_of_time_compile_runs_the_compiled_engine():
    out = subprocess.run([sys.executable, "-m", "heli_lib.fast"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "(compiled)" in out.stdout
