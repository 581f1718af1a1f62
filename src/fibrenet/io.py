"""Safe file output: atomic writes, refusal to overwrite inputs, stale temporaries.

Every file fibrenet writes goes to a hidden temporary file in the target
folder, is flushed to disk, and is renamed over the target
(``os.replace``): a reader sees the old file or the complete new one, never
a partial one.  Temporary names carry the host and process id
(``.<name>.<host>.<pid>.<random>.tmp``), so the next run of the same output
can tell a temporary left by a killed process (``kill -9``, node failure)
from one still being written, and removes it (`remove_stale_temporaries`).

`prepare_output` is the one check before a command writes anything: the
folder exists, the target is not one of the command's inputs, and stale
temporaries of the target are gone.  `read_dataset` is the one way a
command reads a netCDF input: a missing, foreign or damaged file is bad
input (ValueError naming the file), never an I/O or internal error.
"""

from __future__ import annotations

import contextlib
import errno
import logging
import os
import secrets
import shutil
import socket
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import xarray as xr

__all__ = ["atomic_path", "atomic_write_dataset", "atomic_savez", "check_out_folder",
           "prepare_output", "read_dataset", "remove_stale_temporaries", "require",
           "OutputError"]

log = logging.getLogger(__name__)

#: temporaries of another host older than this (seconds) are taken as stale
_FOREIGN_STALE_SECONDS = 24 * 3600.0
#: below this many free bytes a failed write is reported as a full disk
_FULL_DISK_BYTES = 1 << 20


class OutputError(OSError):
    """An output could not be written (the message names the file and the cause)."""


def read_dataset(path, field: str) -> xr.Dataset:
    """The netCDF file ``path``, loaded into memory and closed.

    Raises
    ------
    ValueError
        If there is no file at ``path``, or it is not a readable netCDF file
        (text, empty, truncated, damaged); the message names ``field`` and
        the file.
    """
    path = Path(path)
    if not path.is_file():
        what = "is a folder" if path.is_dir() else "does not exist"
        raise ValueError(f"{field}: {str(path)!r} {what}")
    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            return ds.load()
    except Exception as exc:                   # not netCDF, truncated, HDF errors
        raise ValueError(f"{field}: {str(path)!r} is not a readable netCDF file "
                         f"({type(exc).__name__}: {' '.join(str(exc).split())})") from None


def require(ds: xr.Dataset, names, field: str, producer: str) -> None:
    """ValueError naming ``field`` and ``producer`` unless ``ds`` holds every
    variable or coordinate of ``names``."""
    missing = [n for n in names if n not in ds.variables]
    if missing:
        raise ValueError(f"{field}: lacks {', '.join(missing)} (is it the output of "
                         f"{producer}?)")


def check_out_folder(path, field: str = "out") -> Path:
    """Return ``Path(path)``; ValueError naming ``field`` if its folder is missing."""
    path = Path(path)
    if not path.parent.is_dir():
        raise ValueError(f"{field}: folder {str(path.parent)!r} does not exist")
    return path


def _same_file(a: Path, b: Path) -> bool:
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
    except OSError:
        pass
    return os.path.realpath(a) == os.path.realpath(b)


def prepare_output(path, field: str = "out", inputs=()) -> Path:
    """Check an output path before any work is done, and clean up after crashes.

    Parameters
    ----------
    path : path
        The file to be written.
    field : str
        Its name in error messages (the CLI option).
    inputs : iterable of (name, path)
        Files the command reads; the output must not be any of them.

    Raises
    ------
    ValueError
        The folder does not exist, ``path`` is a folder, or it resolves to an
        input file (writing it would destroy the input).
    """
    path = check_out_folder(path, field)
    if path.is_dir():
        raise ValueError(f"{field}: {str(path)!r} is a folder, not a file")
    for name, other in inputs:
        if other is not None and _same_file(path, Path(other)):
            raise ValueError(f"{field}: {str(path)!r} is the same file as the input "
                             f"{name} {str(other)!r}; refusing to overwrite an input")
    remove_stale_temporaries(path)
    return path


def _temporary_name(path: Path, suffix: str) -> Path:
    host = socket.gethostname().replace(".", "_") or "host"
    return path.with_name(f".{path.name}.{host}.{os.getpid()}.{secrets.token_hex(4)}{suffix}")


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_temporaries(path) -> list[Path]:
    """Remove temporaries of ``path`` left behind by processes that are gone.

    A temporary of this host is stale when its process no longer exists; one
    of another host (shared file systems) when it has not changed for a day.
    Returns the files removed.
    """
    path = Path(path)
    if not path.parent.is_dir():
        return []
    here = socket.gethostname().replace(".", "_") or "host"
    removed = []
    for tmp in path.parent.glob(f".{path.name}.*.tmp"):
        parts = tmp.name[len(path.name) + 2:].split(".")
        stale = True
        if len(parts) >= 4 and parts[-3].isdigit():
            host, pid = ".".join(parts[:-3]), int(parts[-3])
            if host == here:
                stale = pid != os.getpid() and not _pid_alive(pid)
            else:
                with contextlib.suppress(OSError):
                    stale = time.time() - tmp.stat().st_mtime > _FOREIGN_STALE_SECONDS
        if stale:
            with contextlib.suppress(OSError):
                tmp.unlink()
                removed.append(tmp)
                log.info("removed stale temporary %s", tmp)
    return removed


def _fsync(path) -> None:
    with contextlib.suppress(OSError):
        with open(path, "rb+") as fh:
            os.fsync(fh.fileno())


def _write_failure(path: Path, exc: BaseException) -> OutputError:
    """An OutputError naming ``path`` and, when it is that, a full disk."""
    full = isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT)
    if not full:
        with contextlib.suppress(OSError):
            full = shutil.disk_usage(path.parent).free < _FULL_DISK_BYTES
    cause = "no space left on device" if full else f"{type(exc).__name__}: {exc}"
    kept = "the previous file is kept" if path.exists() else "nothing was written"
    return OutputError(errno.ENOSPC if full else errno.EIO,
                       f"could not write {str(path)!r}: {cause} ({kept})")


@contextmanager
def atomic_path(path, suffix: str = ".tmp"):
    """Context manager: yield a temporary path beside ``path``; on success
    flush it and rename it to ``path``, on any error remove it.

    The temporary file gets a normal file's mode (``0666 & ~umask``).  A
    failure while writing (a full disk, a netCDF error) is raised as
    `OutputError` naming ``path``; the previous ``path``, if any, is intact.
    """
    path = Path(path)
    tmp = _temporary_name(path, suffix)
    fd = os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666)
    os.close(fd)
    try:
        try:
            yield str(tmp)
            _fsync(tmp)
            os.replace(tmp, path)
        except (OSError, RuntimeError) as exc:
            if isinstance(exc, OutputError):
                raise
            raise _write_failure(path, exc) from exc
    except BaseException:
        with contextlib.suppress(OSError):
            os.remove(tmp)
        raise
    # persist the rename itself (best effort: not every platform allows it)
    with contextlib.suppress(OSError):
        dfd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)


def _encoding(ds: xr.Dataset) -> dict:
    # compress the big floating-point arrays; netCDF4/HDF5 zlib is lossless
    return {name: {"zlib": True, "complevel": 4} for name, v in ds.data_vars.items()
            if v.dtype.kind == "f" and v.size > 1000}


def atomic_write_dataset(ds: xr.Dataset, path, field: str = "out", encoding=None,
                         groups: dict | None = None) -> None:
    """Write ``ds`` to netCDF4 at ``path`` atomically, with optional further
    datasets as netCDF ``groups`` ({name: Dataset}) of the same file."""
    path = check_out_folder(path, field)
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4",
                     encoding=_encoding(ds) if encoding is None else encoding)
        for name, group in (groups or {}).items():
            group.to_netcdf(tmp, mode="a", group=name, engine="netcdf4", format="NETCDF4",
                            encoding=_encoding(group))


def atomic_savez(path, **arrays) -> None:
    """``numpy.savez`` to ``path`` atomically."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
