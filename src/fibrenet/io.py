"""Atomic file output: write to a temporary file in the target folder, then rename.

An interrupted run therefore never leaves a file at the target path that
looks complete.
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import xarray as xr

__all__ = ["atomic_path", "atomic_write_dataset", "atomic_savez", "check_out_folder"]


def check_out_folder(path, field: str = "out") -> Path:
    """Return ``Path(path)``; ValueError naming ``field`` if its folder is missing."""
    path = Path(path)
    if not path.parent.is_dir():
        raise ValueError(f"{field}: folder {str(path.parent)!r} does not exist")
    return path


def _encoding(ds: xr.Dataset) -> dict:
    # compress the big floating-point arrays; netCDF4/HDF5 zlib is lossless
    return {name: {"zlib": True, "complevel": 4} for name, v in ds.data_vars.items()
            if v.dtype.kind == "f" and v.size > 1000}


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def atomic_path(path, suffix: str = ".tmp"):
    """Context manager: yield a temporary path beside ``path``; on success
    rename it to ``path``, on any error remove it.

    The temporary file gets a normal file's mode (``0666 & ~umask``; mkstemp
    would leave it ``0600``, unreadable to the rest of a research group).
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_umask())
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def atomic_write_dataset(ds: xr.Dataset, path, field: str = "out") -> None:
    """Write ``ds`` to netCDF4 at ``path`` atomically."""
    path = check_out_folder(path, field)
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4", encoding=_encoding(ds))


def atomic_savez(path, **arrays) -> None:
    """``numpy.savez`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
