"""Runs with and without inter-fibre hydrodynamics, side by side: the table
of docs/results.md ("Whole runs with the interactions") and its figure.

For each variant and amplitude it reads the run of ``--local`` (the layer
without the interactions, e.g. results/nosterics) and of ``--coupled``
(results/hydrodynamics), seed ``--seed``, flow ``--direction``, and reports
G'_1 = b_1 and G''_1 = a_1 of sigma_fg / gamma_0 and I3/I1 over the last
``--cycles`` cycles, the loss ratio, the GMRES iterations per step, G'_1 of
each cycle and the wall time; then the change the interactions make.  A run
that is missing (not run, or running, or stopped by the divergence guard:
a checkpoint is there instead) is named.  ``--figure PATH`` also draws G'_1
and G''_1 with and without the interactions, one panel per amplitude.

    python benchmarks/hydro_compare.py --local results/nosterics \\
        --coupled results/hydrodynamics [--figure results/hydrodynamics/figures/hydro.png]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import xarray as xr

from cycle_drift import per_cycle_moduli
from steric_dt_study import moduli

VARIANTS = ("single_lp10", "single_lp5", "single_lp2", "double_10_2", "double_10_5")


def run_path(root, variant, amplitude, direction, seed) -> Path:
    """The workflow's file of one run under the results folder ``root``."""
    return (Path(root) / "runs" / variant / f"gamma{float(amplitude)}" / direction
            / f"seed{seed}.nc")


def first_run(roots, variant, amplitude, direction, seed):
    """(path, root) of the run in the first of ``roots`` that has it, or None."""
    for root in roots:
        path = run_path(root, variant, amplitude, direction, seed)
        if path.exists():
            return path, root
    return None


def add_pair_arguments(ap):
    """The options of the scripts that pair runs without and with the
    interactions over networks, flows and amplitudes."""
    ap.add_argument("--local", required=True)
    ap.add_argument("--coupled", nargs="+", required=True,
                    help="folders searched in this order for each coupled run")
    ap.add_argument("--amplitudes", nargs="+", default=["0.05", "1.0"])
    ap.add_argument("--directions", nargs="+", default=["x", "y", "z"])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--cycles", type=int, default=5, help="last cycles analysed")


def run_pairs(args) -> dict:
    """(amplitude, variant, direction) -> (local run, coupled run), each
    `first_run`'s (path, root) or None, for the options of
    `add_pair_arguments`."""
    return {(amp, v, d): (first_run([args.local], v, amp, d, args.seed),
                          first_run(args.coupled, v, amp, d, args.seed))
            for amp in args.amplitudes for v in VARIANTS for d in args.directions}


def read(root, variant, amplitude, direction, seed, n_cycles):
    """The moduli of one run (`read_run`) under the results folder ``root``."""
    return read_run(run_path(root, variant, amplitude, direction, seed), amplitude, n_cycles)


def read_run(path, amplitude, n_cycles):
    """G'_1, G''_1, I3/I1 over the last ``n_cycles`` cycles, GMRES iterations
    per step, wall time and G'_1 and G''_1 per cycle of the run file ``path``;
    or why there is none."""
    path = Path(path)
    if not path.exists():
        ckpt = path.with_name(path.name + ".ckpt.npz")
        return "no output (a checkpoint: running or stopped)" if ckpt.exists() else "not run"
    with xr.open_dataset(path) as ds:
        ds = ds.load()
    g1, g2, i31 = moduli(ds, float(amplitude), n_cycles)
    _, g1_cycles, g2_cycles = per_cycle_moduli(path)
    return {"G1": g1, "G2": g2, "I31": i31, "gmres": ds.attrs.get("mean_gmres_iterations"),
            "wall": ds.attrs.get("wall_seconds"), "cycles": g1_cycles,
            "loss_cycles": g2_cycles}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--local", required=True)
    ap.add_argument("--coupled", required=True)
    ap.add_argument("--amplitudes", nargs="+", default=["0.05", "1.0"])
    ap.add_argument("--direction", default="x")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--cycles", type=int, default=5, help="last cycles analysed")
    ap.add_argument("--figure", default=None)
    args = ap.parse_args()
    rows = {}
    print("| gamma_0 | variant | run | G'_1 | G''_1 | G''_1/G'_1 | I3/I1 | GMRES its / step "
          "| G'_1 per cycle | wall s |")
    print("|---:|---|---|---:|---:|---:|---:|---:|---|---:|")
    for amp in args.amplitudes:
        for v in VARIANTS:
            for kind, root in (("local", args.local), ("inter-fibre HI", args.coupled)):
                r = read(root, v, float(amp), args.direction, args.seed, args.cycles)
                rows[amp, v, kind] = r
                if isinstance(r, str):
                    print(f"| {amp} | {v} | {kind} | {r} | | | | | | |")
                    continue
                its = "-" if not r["gmres"] else f"{float(r['gmres']):.2f}"
                wall = "-" if r["wall"] is None else f"{float(r['wall']):.0f}"
                print(f"| {amp} | {v} | {kind} | {r['G1']:.1f} | {r['G2']:.2f} | "
                      f"{r['G2'] / r['G1']:.3f} | {r['I31']:.4f} | {its} | "
                      f"{' '.join(f'{x:.1f}' for x in r['cycles'])} | {wall} |")
    print()
    print("| gamma_0 | variant | G'_1 change | G''_1 change | G''_1/G'_1 local -> HI |")
    print("|---:|---|---:|---:|---|")
    for amp in args.amplitudes:
        for v in VARIANTS:
            a, b = rows[amp, v, "local"], rows[amp, v, "inter-fibre HI"]
            if isinstance(a, str) or isinstance(b, str):
                print(f"| {amp} | {v} | - | - | {a if isinstance(a, str) else b} |")
                continue
            print(f"| {amp} | {v} | {b['G1'] / a['G1'] - 1:+.1%} | {b['G2'] / a['G2'] - 1:+.1%} | "
                  f"{a['G2'] / a['G1']:.3f} -> {b['G2'] / b['G1']:.3f} |")
    if args.figure:
        figure(rows, args, Path(args.figure))


def figure(rows, args, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(args.amplitudes), figsize=(5.0 * len(args.amplitudes), 3.6))
    axes = np.atleast_1d(axes)
    x = np.arange(len(VARIANTS))
    w = 0.2
    for ax, amp in zip(axes, args.amplitudes):
        for k, (kind, hatch) in enumerate((("local", ""), ("inter-fibre HI", "//"))):
            for j, (key, colour, label) in enumerate((("G1", "C0", r"$G'_1$"),
                                                      ("G2", "C3", r"$G''_1$"))):
                vals = [np.nan if isinstance(rows[amp, v, kind], str) else rows[amp, v, kind][key]
                        for v in VARIANTS]
                ax.bar(x + (2 * j + k - 1.5) * w, vals, w, color=colour, hatch=hatch,
                       edgecolor="k", linewidth=0.4, label=f"{label}, {kind}")
        ax.set_yscale("log")
        for i, v in enumerate(VARIANTS):
            missing = [kind for kind in ("local", "inter-fibre HI")
                       if isinstance(rows[amp, v, kind], str)]
            if missing:
                ax.text(i, 0.02, "no output:\n" + "\n".join(missing), ha="center",
                        va="bottom", fontsize="xx-small", color="0.3",
                        transform=ax.get_xaxis_transform())
        labels = {"single_lp10": r"$l_p$ 10", "single_lp5": r"$l_p$ 5", "single_lp2": r"$l_p$ 2",
                  "double_10_2": "double 10/2", "double_10_5": "double 10/5"}
        ax.set_xticks(x, [labels[v] for v in VARIANTS], fontsize="small")
        ax.set_title(rf"$\gamma_0$ = {float(amp):g}, seed {args.seed}, flow {args.direction}")
        ax.set_ylabel(r"first-harmonic moduli [$\mu f$]")
    axes[0].legend(fontsize="x-small", ncol=2)
    fig.tight_layout()
    save_figure(fig, out, dpi=150)


def save_figure(fig, out: Path, dpi: int) -> None:
    """Write ``fig`` to ``out`` atomically (its format from the suffix) and close it."""
    import matplotlib.pyplot as plt

    from fibrenet.io import atomic_path

    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=dpi, format=out.suffix.lstrip("."))
    plt.close(fig)
    print(f"\nwrote {out}")


if __name__ == "__main__":
    main()
