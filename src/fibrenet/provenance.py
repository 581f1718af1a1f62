"""Provenance attributes stamped on every output file."""

from __future__ import annotations

import datetime as _dt
import functools
import hashlib
import json
import platform
import subprocess
from pathlib import Path

from . import __version__

#: the packages whose versions can change a number fibrenet writes
DEPENDENCIES = ("numpy", "scipy", "numba", "llvmlite", "xarray", "netCDF4", "pandas")


def dependency_versions() -> str:
    """'numpy 2.1.3, scipy 1.14.1, ...' for the installed DEPENDENCIES."""
    from importlib.metadata import PackageNotFoundError, version

    out = []
    for name in DEPENDENCIES:
        try:
            out.append(f"{name} {version(name)}")
        except PackageNotFoundError:
            out.append(f"{name} absent")
    return ", ".join(out)


@functools.lru_cache(maxsize=1)
def git_revision() -> str:
    """Git revision of the fibrenet source tree ('unknown' outside a checkout).

    A '+dirty' suffix marks uncommitted changes, so a number produced from
    modified code is never mistaken for one from the recorded revision.
    Taken once per process, like `source_hash`: `fibrenet.cli.main` takes
    both at its start, so an output written hours later records the code the
    run started with, not the checkout as it is when the file is written.
    """
    here = Path(__file__).resolve().parent
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True,
                             text=True, timeout=5, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=here, capture_output=True, text=True, timeout=5).stdout.strip()
        return rev + ("+dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


@functools.lru_cache(maxsize=1)
def source_hash() -> str:
    """SHA-256 (first 16 hex digits) of the installed fibrenet sources.

    Every ``.py`` file of the package, in sorted relative-path order, name and
    content: two installations give the same hash exactly when their code is
    the same, whether or not they come from a git checkout.  Checkpoints
    carry it so that a run is never resumed under other code.
    """
    root = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:16]


def code_version() -> dict:
    """Version, git revision and source hash of the running fibrenet."""
    return {"fibrenet_version": __version__, "git_revision": git_revision(),
            "source_hash": source_hash()}


def provenance(config: dict | None = None, seed: int | None = None) -> dict:
    """Attributes for a netCDF file: CF conventions, version, git revision, config,
    seed, host, time."""
    attrs = {
        "Conventions": "CF-1.8",
        **code_version(),
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "dependencies": dependency_versions(),
        "host": platform.node(),
    }
    if config is not None:
        attrs["config"] = json.dumps(config, sort_keys=True, default=str)
    if seed is not None:
        attrs["seed"] = int(seed)
    return attrs
