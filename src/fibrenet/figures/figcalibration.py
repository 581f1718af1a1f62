"""The calibration study: each paper finding, reproduced or not, per calibration point.

A grid with one row per point (label, links per fibre) and one column per
finding of :data:`fibrenet.analysis.findings.FINDINGS`: green reproduced, red not
reproduced, grey not evaluable, each cell annotated with the number the
verdict rests on.  Drawn from the table of ``fibrenet findings``.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from ..analysis.findings import FINDINGS  # noqa: E402
from ..io import atomic_path  # noqa: E402
from . import _style as st  # noqa: E402
from . import check_figure_path  # noqa: E402

_COLOURS = {True: "#7fc97f", False: "#f0027f", None: "#cccccc"}


def _verdict(v):
    if isinstance(v, str):
        return {"True": True, "False": False}.get(v)
    if v is None or (isinstance(v, float) and np.isnan(v)):
        return None
    return bool(v)


def plot_findings(table: pd.DataFrame, out) -> None:
    """Draw the findings table (``fibrenet.analysis.findings.findings_table``) into ``out``
    (.png or .pdf), atomically."""
    out, suffix = check_figure_path(out)
    keys = [f.key for f in FINDINGS]
    n_rows, n_cols = len(table), len(keys)
    fig, ax = plt.subplots(figsize=(1.25 * n_cols + 2.5, 0.45 * n_rows + 1.8))
    for i, (label, row) in enumerate(table.iterrows()):
        for j, key in enumerate(keys):
            v = _verdict(row.get(key))
            ax.add_patch(plt.Rectangle((j, i), 1, 1, facecolor=_COLOURS[v], edgecolor="white"))
            text = str(row.get(f"{key}_value", ""))
            ax.text(j + 0.5, i + 0.5, text.replace(", ", "\n"), ha="center", va="center",
                    fontsize=5)
    ax.set_xlim(0, n_cols)
    ax.set_ylim(n_rows, 0)
    ax.set_xticks(np.arange(n_cols) + 0.5)
    ax.set_xticklabels([k.replace("_", " ") for k in keys], rotation=40, ha="right",
                       fontsize=7)
    ax.set_yticks(np.arange(n_rows) + 0.5)
    labels = []
    for label, row in table.iterrows():
        extra = (f" ({row['links_per_fibre']:.2f} links/fibre)"
                 if "links_per_fibre" in row and np.isfinite(row["links_per_fibre"]) else "")
        labels.append(f"{label}{extra}: {int(row['reproduced'])}/{int(row['evaluated'])}")
    ax.set_yticklabels(labels, fontsize=7)
    ax.set_title("paper findings reproduced (green), not (red), not evaluable (grey)",
                 fontsize=8)
    ax.tick_params(length=0)
    for spine in ax.spines.values():
        spine.set_visible(False)
    with atomic_path(out, suffix=suffix) as tmp:
        st.save(fig, tmp)
