"""Atomic output: complete files only, with a normal file mode."""

import os

import numpy as np
import pytest
import xarray as xr

from fibrenet.io import OutputError, atomic_path, atomic_savez, atomic_write_dataset


def _mode(path):
    return os.stat(path).st_mode & 0o777


def test_outputs_get_the_umask_mode_not_mkstemps_0600(tmp_path):
    """Regression: run outputs were 0600 (mkstemp's mode), unreadable to a group."""
    old = os.umask(0o022)
    try:
        atomic_write_dataset(xr.Dataset({"a": ("x", np.arange(3.0))}), tmp_path / "d.nc")
        atomic_savez(tmp_path / "c.npz", a=np.arange(3))
        assert _mode(tmp_path / "d.nc") == 0o644
        assert _mode(tmp_path / "c.npz") == 0o644
    finally:
        os.umask(old)


def test_a_failed_write_leaves_nothing(tmp_path):
    target = tmp_path / "out.csv"
    # a RuntimeError is what netCDF4 raises when a write fails: it comes back
    # as an OutputError naming the file
    with pytest.raises(OutputError, match="out.csv"):
        with atomic_path(target) as tmp:
            with open(tmp, "w") as fh:
                fh.write("half a table")
            raise RuntimeError("interrupted")
    assert not target.exists()
    assert os.listdir(tmp_path) == []
