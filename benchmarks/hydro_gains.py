"""What inter-fibre hydrodynamics change, network by network and flow by
flow: the tables and figure of docs/results.md ("Inter-fibre hydrodynamics:
every network, flow and amplitude").

For each variant, amplitude and flow direction it reads the run without the
interactions (``--local``) and the first run with them found in the
``--coupled`` folders, in the order given (so a folder of reruns can stand
before the first runs), and prints G'_1, G''_1 and I3/I1 of both over the
last ``--cycles`` cycles, the changes, and the folder each coupled run came
from; a missing run is named.  The column "cycles" says whether the coupled
run's analysed cycles (G'_1 and G''_1 of each cycle alone) lie all above
or all below the local run's, or overlap: a change smaller than the runs'
drift from cycle to cycle overlaps.  ``--seeds S1 S2 ...`` (instead of
``--seed``) prints every seed's rows with a seed column and the range and
median of the changes over all of them.  ``--figure PATH`` draws the
changes of G'_1 and G''_1, one panel per amplitude, the three directions
(or, with ``--seeds`` and one direction, the seeds) side by side per
network; runs from a folder named in ``--mark`` are hatched.

    python benchmarks/hydro_gains.py --local results/nosterics \\
        --coupled results/hydro_extrapolated results/hydrodynamics results/hydro_blobs3a \\
        --mark results/hydro_blobs3a --figure docs/figures/hydro_gains.png
    python benchmarks/hydro_gains.py --local results/nosterics \\
        --coupled results/hydro_extrapolated --directions x --seeds 1 2 3
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from hydro_compare import VARIANTS, add_pair_arguments, read, read_run, run_pairs, save_figure

LABELS = {"single_lp10": r"$l_p$ 10", "single_lp5": r"$l_p$ 5", "single_lp2": r"$l_p$ 2",
          "double_10_2": "double 10/2", "double_10_5": "double 10/5"}


def apart(local, coupled, n_cycles):
    """Whether the coupled run's analysed cycles (the last ``n_cycles``) lie
    all above ("above") or all below ("below") the local run's, or overlap."""
    a, b = local[-n_cycles:], coupled[-n_cycles:]
    if b.min() > a.max():
        return "above"
    if b.max() < a.min():
        return "below"
    return "overlap"


def collect(args):
    """{(amplitude, variant, direction): (local, coupled, folder) or a reason}
    for seed ``args.seed``."""
    cells = {}
    for (amp, v, d), (loc, cpl) in run_pairs(args).items():
        if loc is None:
            cells[amp, v, d] = "local: " + read(args.local, v, amp, d, args.seed, args.cycles)
        elif cpl is None:
            cells[amp, v, d] = "; ".join(
                f"{root}: {read(root, v, amp, d, args.seed, args.cycles)}"
                for root in args.coupled)
        else:
            cells[amp, v, d] = (read_run(loc[0], amp, args.cycles),
                                read_run(cpl[0], amp, args.cycles), cpl[1])
    return cells


def collect_seeds(args, seeds):
    """{(amplitude, variant, direction, seed): `collect`'s cell}."""
    cells = {}
    for seed in seeds:
        args.seed = seed
        for (amp, v, d), c in collect(args).items():
            cells[amp, v, d, seed] = c
    return cells


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_pair_arguments(ap)
    ap.add_argument("--mark", nargs="*", default=[], help="coupled folders to hatch")
    ap.add_argument("--mark-label", default=None, help="what the hatching means")
    ap.add_argument("--figure", default=None)
    ap.add_argument("--seeds", type=int, nargs="+", default=None,
                    help="several seeds: rows per seed and the changes over all")
    args = ap.parse_args()
    seeds = args.seeds or [args.seed]
    multi = args.seeds is not None
    if multi and args.figure and len(args.directions) != 1:
        ap.error("a figure over --seeds needs one --directions")
    cells = collect_seeds(args, seeds)
    seed_col = "| seed " if multi else ""
    print(f"| gamma_0 | network | flow {seed_col}| G'_1 local | G'_1 HI | G''_1 local "
          "| G''_1 HI | G'_1 change | G''_1 change | cycles G'_1 / G''_1 | I3/I1 local -> HI "
          "| GMRES its / step | wall s | from |")
    print("|---:|---|---" + ("|---:" if multi else "") + "|---:|---:|---:|---:|---:|---:|---"
          "|---|---:|---:|---|")
    for (amp, v, d, seed), c in cells.items():
        lead = f"| {amp} | {v} | {d} " + (f"| {seed} " if multi else "")
        if isinstance(c, str):
            print(f"{lead}| {c} | | | | | | | | | | | |")
            continue
        a, b, root = c
        its = "-" if not b["gmres"] else f"{float(b['gmres']):.2f}"
        wall = "-" if not b["wall"] else f"{float(b['wall']):.0f}"
        print(f"{lead}| {a['G1']:.1f} | {b['G1']:.1f} | {a['G2']:.2f} | "
              f"{b['G2']:.2f} | {b['G1'] / a['G1'] - 1:+.1%} | {b['G2'] / a['G2'] - 1:+.1%} | "
              f"{apart(a['cycles'], b['cycles'], args.cycles)} / "
              f"{apart(a['loss_cycles'], b['loss_cycles'], args.cycles)} | "
              f"{a['I31']:.4f} -> {b['I31']:.4f} | {its} | {wall} | {root} |")
    for amp in args.amplitudes:
        pairs = [c for (a, *_), c in cells.items() if a == amp and not isinstance(c, str)]
        g2 = [b["G2"] / a["G2"] - 1 for a, b, _ in pairs]
        g1 = [b["G1"] / a["G1"] - 1 for a, b, _ in pairs]
        i31 = [b["I31"] - a["I31"] for a, b, _ in pairs]
        sides = {key: [apart(a[key], b[key], args.cycles) for a, b, _ in pairs]
                 for key in ("cycles", "loss_cycles")}
        if g2:
            print(f"\ngamma_0 = {amp}: {len(g2)} of "
                  f"{len(VARIANTS) * len(args.directions) * len(seeds)} pairs; G''_1 change "
                  f"{min(g2):+.1%} .. {max(g2):+.1%} (median {np.median(g2):+.1%}), G'_1 "
                  f"change {min(g1):+.1%} .. {max(g1):+.1%} (median {np.median(g1):+.1%}); "
                  f"I3/I1 rises in {sum(x > 0 for x in i31)}, falls in "
                  f"{sum(x < 0 for x in i31)}")
            for key, name in (("loss_cycles", "G''_1"), ("cycles", "G'_1")):
                print(f"  {name}: the analysed cycles of the coupled run lie all above the "
                      f"local run's in {sides[key].count('above')}, all below in "
                      f"{sides[key].count('below')}, and overlap in "
                      f"{sides[key].count('overlap')}")
    if args.figure:
        figure(cells, args, seeds, Path(args.figure))


def figure(cells, args, seeds, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n_amp = len(args.amplitudes)
    fig, axes = plt.subplots(1, n_amp, figsize=(5.2 * n_amp, 3.8), sharey=True)
    axes = np.atleast_1d(axes)
    x = np.arange(len(VARIANTS))
    by_seed = len(seeds) > 1
    groups = ([(args.directions[0], s) for s in seeds] if by_seed
              else [(d, seeds[0]) for d in args.directions])
    nd = len(groups)
    w = 0.8 / nd
    colours = ("C0", "C1", "C2", "C3", "C4")
    for ax, amp in zip(axes, args.amplitudes):
        for k, (d, seed) in enumerate(groups):
            off = (k - (nd - 1) / 2) * w
            name = f"seed {seed}" if by_seed else f"flow {d}"
            for i, v in enumerate(VARIANTS):
                c = cells[amp, v, d, seed]
                if isinstance(c, str):
                    ax.text(i + off, 1.0, "no run", rotation=90, ha="center", va="bottom",
                            fontsize="xx-small", color="0.3")
                    continue
                a, b, root = c
                hatch = "//" if root in args.mark else ""
                ax.bar(i + off, 100 * (b["G2"] / a["G2"] - 1), w,
                       color=colours[k % len(colours)], hatch=hatch, edgecolor="k",
                       linewidth=0.4, label=rf"$G''_1$, {name}" if i == 0 else None)
                ax.plot(i + off, 100 * (b["G1"] / a["G1"] - 1), "kD", ms=3.5,
                        label=r"$G'_1$" if (i == 0 and k == 0) else None)
        ax.axhline(0.0, color="k", linewidth=0.5)
        ax.set_xticks(x, [LABELS[v] for v in VARIANTS], fontsize="small")
        ax.set_title(rf"$\gamma_0$ = {float(amp):g}, flow {args.directions[0]}" if by_seed
                     else rf"$\gamma_0$ = {float(amp):g}, seed {seeds[0]}")
    axes[0].set_ylabel("change with inter-fibre hydrodynamics [%]")
    handles, labels = axes[0].get_legend_handles_labels()
    if args.mark:
        from matplotlib.patches import Patch
        handles.append(Patch(facecolor="w", edgecolor="k", hatch="//"))
        labels.append(args.mark_label or ", ".join(Path(m).name for m in args.mark))
    fig.legend(handles, labels, loc="upper center", ncol=len(labels), fontsize="small",
               frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 0.92))
    save_figure(fig, out, dpi=120)


if __name__ == "__main__":
    main()
