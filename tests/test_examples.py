"""Every script in examples/ runs to the end, as a user would run it."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.py"))


def test_there_is_an_example():
    assert EXAMPLES


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_runs(script, tmp_path):
    out = tmp_path / "out.nc"
    res = subprocess.run([sys.executable, str(script), str(out)], cwd=tmp_path,
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    assert out.exists(), res.stdout
    if script.name == "small_network_rheology.py":
        # every mechanism: links on every fibre, two subnetworks, steric contacts
        assert "(2-3 per fibre), subnetworks [6, 6]" in res.stdout
        closest = float(res.stdout.split("closest steric approach ")[1].split()[0])
        assert closest < 4 * 0.02  # within the steric cut-off (4 delta, delta = radius)
