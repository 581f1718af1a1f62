"""Provenance attributes stamped on every output file."""

from __future__ import annotations

import datetime as _dt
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


def git_revision() -> str:
    """Git revision of the fibrenet source tree ('unknown' outside a checkout).

    A '+dirty' suffix marks uncommitted changes, so a number produced from
    modified code is never mistaken for one from the recorded revision.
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


def provenance(config: dict | None = None, seed: int | None = None) -> dict:
    """Attributes for a netCDF file: CF conventions, version, git revision, config,
    seed, host, time."""
    attrs = {
        "Conventions": "CF-1.8",
        "fibrenet_version": __version__,
        "git_revision": git_revision(),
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
