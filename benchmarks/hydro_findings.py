"""The paper's findings with and without inter-fibre hydrodynamics, on the
same runs: the findings table of docs/results.md ("The paper's findings with
the interactions").

The runs are those of one seed in the given flows and amplitudes for which
both a run without the interactions (``--local``) and one with them exist;
the coupled run of a cell is the first found in the ``--coupled`` folders,
in the order given.  Each set is collected and analysed as the workflow
does (`fibrenet.analysis.collect`, the last ``--cycles`` cycles) and
evaluated by `fibrenet.analysis.findings`: one verdict per finding over the
set, and per finding the number of runs (or double/hypothesised pairs)
that meet it alone.  Findings that need several seeds are not evaluable
here.

    python benchmarks/hydro_findings.py --local results/nosterics \\
        --coupled results/hydro_extrapolated results/hydrodynamics results/hydro_blobs3a
"""

from __future__ import annotations

import argparse
import logging

import pandas as pd
from hydro_compare import add_pair_arguments, run_pairs

from fibrenet.analysis.collect import analyse_collection, collect_runs
from fibrenet.analysis.findings import evaluate, per_run


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_pair_arguments(ap)
    args = ap.parse_args()
    logging.basicConfig(level=logging.WARNING)
    local, coupled, missing, folders = [], [], [], {}
    for (amp, v, d), (a, b) in run_pairs(args).items():
        if a is None or b is None:
            missing.append(f"{v} {amp} {d}")
            continue
        local.append(a[0])
        coupled.append(b[0])
        folders[b[1]] = folders.get(b[1], 0) + 1
    print(f"{len(local)} pairs of runs; coupled runs from "
          + ", ".join(f"{k} ({n})" for k, n in folders.items()))
    if missing:
        print("left out (a run missing): " + "; ".join(missing))
    verdicts, counts = {}, {}
    for label, paths in (("local", local), ("HI", coupled)):
        analysis = analyse_collection(collect_runs(paths), n_cycles=args.cycles)
        verdicts[label] = evaluate(analysis).set_index("finding")
        pr = per_run(analysis)
        counts[label] = pr.groupby("finding")["meets"].agg(["sum", "size"])
    print()
    print("| finding | without HI | with HI | runs meeting it, without -> with |")
    print("|---|---|---|---|")
    for f, row in verdicts["local"].iterrows():
        hi = verdicts["HI"].loc[f]
        cells = []
        for r in (row, hi):
            v = ("-" if r.reproduced is None or pd.isna(r.reproduced)
                 else ("yes" if r.reproduced else "no"))
            cells.append(f"{v} ({r.value})")
        n = ""
        if f in counts["local"].index and f in counts["HI"].index:
            lo, hc = counts["local"].loc[f], counts["HI"].loc[f]
            n = f"{lo['sum']} of {lo['size']} -> {hc['sum']} of {hc['size']}"
        print(f"| {f} | {cells[0]} | {cells[1]} | {n} |")


if __name__ == "__main__":
    main()
