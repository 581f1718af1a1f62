"""The paper's figures, one module per figure (``fig2`` ... ``fig11``,
``figsweep``, ``figlissajous_mechanism``, ``fignormal``), and the frequency
sweep's figure (``figfrequency``, drawn from frequency.nc by its own
:func:`fibrenet.figures.figfrequency.make_frequency_figure`).

Each module exposes ``plot(runs, analysis, out)`` taking the datasets written
by ``fibrenet collect`` (runs.nc) and ``fibrenet analyse`` (analysis.nc) and
writing one figure file whose format follows the suffix of ``out`` (.png at
150 dpi, or .pdf).  :func:`make_figure` opens the two files and writes the
figure atomically.  See docs/model.md section 11 for what each figure shows.
"""

from __future__ import annotations

import importlib
import logging
import os
import time

import matplotlib

matplotlib.use("Agg")

import xarray as xr  # noqa: E402

from ..analysis.collect import check_collection  # noqa: E402
from ..io import atomic_path, read_dataset, require  # noqa: E402

FIGURES = ("2", "3", "4", "5", "6", "7", "8", "9", "10", "11", "sweep", "lissajous_mechanism",
           "normal")
SUFFIXES = (".png", ".pdf")

__all__ = ["FIGURES", "make_figure"]

log = logging.getLogger(__name__)


def check_figure_path(out_path) -> tuple[str, str]:
    """``(path, suffix)`` of a figure file to write; ValueError for a suffix
    other than .png / .pdf or a missing output folder."""
    out_path = os.fspath(out_path)
    suffix = os.path.splitext(out_path)[1].lower()
    if suffix not in SUFFIXES:
        raise ValueError(f"figure file {out_path!r} must end in one of {SUFFIXES}")
    folder = os.path.dirname(os.path.abspath(out_path))
    if not os.path.isdir(folder):
        raise ValueError(f"output folder {folder!r} for figure file {out_path!r} does not exist")
    return out_path, suffix


def make_figure(name: str, runs_path: str, analysis_path: str, out_path: str) -> None:
    """Plot figure ``name`` from runs.nc and analysis.nc into ``out_path``.

    The figure is saved to a temporary file in the output folder (same
    suffix, so matplotlib picks the same format) and moved into place with
    :func:`os.replace`, so ``out_path`` is either absent or complete.

    Raises
    ------
    ValueError
        Unknown figure name, unsupported suffix, or missing output folder.
    """
    name = str(name)
    if name not in FIGURES:
        raise ValueError(f"unknown figure {name!r}; expected one of {', '.join(FIGURES)}")
    out_path, suffix = check_figure_path(out_path)

    wall0 = time.perf_counter()
    module = importlib.import_module(f"fibrenet.figures.fig{name}")
    runs = read_dataset(runs_path, "runs")
    check_collection(runs)
    analysis = read_dataset(analysis_path, "analysis")
    require(analysis, ("I3_I1",), "analysis", "fibrenet analyse")
    log.info("figure %s from %s (%s) and %s (%s)", name, runs_path,
             _sizes(runs), analysis_path, _sizes(analysis))
    with atomic_path(out_path, suffix=suffix) as tmp:
        module.plot(runs, analysis, tmp)
    log.info("wrote %s (%d bytes) in %.1f s", out_path, os.path.getsize(out_path),
             time.perf_counter() - wall0)


def _sizes(ds: xr.Dataset) -> str:
    dims = ("variant", "amplitude", "direction", "seed", "time")
    return ", ".join(f"{ds.sizes[d]} {d}" for d in dims if d in ds.sizes)
