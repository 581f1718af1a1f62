"""Compiled kernels are cached per source tree (fibrenet._numba_cache)."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import fibrenet

PACKAGE = Path(fibrenet.__file__).resolve().parent

#: compiles one small kernel and prints its cache folder
CODE = """
import numpy as np
import fibrenet
from fibrenet._numba_cache import cache_folder
from fibrenet.dynamics.hydrodynamics import _dot
assert _dot(np.ones(3), np.ones(3)) == 3.0
print(cache_folder())
"""


def _run(src_root, cache):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), PYTHONPATH=str(src_root))
    res = subprocess.run([sys.executable, "-c", CODE], env=env, capture_output=True, text=True,
                         cwd=src_root)
    assert res.returncode == 0, res.stderr[-3000:]
    return Path(res.stdout.strip().splitlines()[-1])


def _cached(folder):
    return sorted(p.name for p in folder.rglob("hydrodynamics._dot-*.nbi"))


def test_kernels_are_cached_in_a_folder_of_their_source_tree(tmp_path):
    """A kernel compiled from this source tree lands in
    NUMBA_CACHE_DIR/fibrenet-<source hash>, nowhere else.  A copy of the
    tree with one other file changed (a comment in a module the kernel
    does not live in: numba itself would keep the kernel) gets another
    folder, and compiles the kernel there."""
    cache = tmp_path / "cache"
    first = _run(PACKAGE.parent, cache)
    assert first.parent == cache.resolve()
    assert first.name == f"fibrenet-{fibrenet.provenance.source_hash()}"
    assert _cached(first)
    assert all(p.relative_to(cache).parts[0] == first.name for p in cache.rglob("*.nbi"))

    copy = tmp_path / "src"
    shutil.copytree(PACKAGE, copy / "fibrenet", ignore=shutil.ignore_patterns("__pycache__"))
    geometry = copy / "fibrenet" / "dynamics" / "geometry.py"
    geometry.write_text(geometry.read_text() + "\n# changed\n")
    second = _run(copy, cache)
    assert second.parent == cache.resolve() and second != first
    assert _cached(second) == _cached(first)


def test_an_unusable_cache_folder_is_reported_once_and_kernels_still_run(tmp_path):
    """NUMBA_CACHE_DIR below a regular file: the folder cannot be made, the
    kernels compile and run with numba's own locators (here the copied
    tree's __pycache__), and the log says so once, not once per kernel."""
    copy = tmp_path / "src"
    shutil.copytree(PACKAGE, copy / "fibrenet", ignore=shutil.ignore_patterns("__pycache__"))
    blocker = tmp_path / "file"
    blocker.write_text("")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(blocker / "cache"), PYTHONPATH=str(copy))
    res = subprocess.run([sys.executable, "-c", CODE], env=env, capture_output=True, text=True,
                         cwd=copy)
    assert res.returncode == 0, res.stderr[-3000:]
    assert res.stderr.count("is not writable") == 1, res.stderr[-3000:]
    assert _cached(copy / "fibrenet")
