"""How far shear runs are from periodic: G'_1 of each cycle, and its change
between two cycles, run by run (prints a table and a summary).

G'_1 of cycle c is b_1 of sigma/gamma_0 over that cycle alone
(`fibrenet.analysis.rheology.fourier_coefficients` with one cycle, on the
series cut at the end of cycle c). A run that is periodic by cycle
``--from`` changes by round-off between ``--from`` and its last cycle; a
slow softening or stiffening shows as a change of a few per cent.

    python benchmarks/cycle_drift.py RUN.nc [RUN.nc ...] [--from 4] [--loss] [--moduli 5]

``--loss`` adds G''_1 = a_1 of each cycle. ``--moduli N`` adds the run's
time step (and the zero-strain relaxation's), its GMRES iterations per
step (inter-fibre runs) and G'_1, G''_1 and I3/I1 over its last N cycles,
as the workflow's analysis takes them: for runs outside the workflow's
folders (time-step or tolerance checks).
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import xarray as xr

from fibrenet.analysis.rheology import fourier_coefficients
from steric_dt_study import moduli


def per_cycle_moduli(path):
    """(label, G'_1 = b_1 and G''_1 = a_1 of each whole cycle) of one run file."""
    with xr.open_dataset(path) as ds:
        t = ds.time.values
        s = ds.shear_stress.values
        amp = float(ds.attrs["amplitude"])
        f = float(ds.attrs.get("frequency", 1.0))
        label = (f"{ds.attrs.get('variant', '?')} {amp:g} {ds.attrs.get('direction', '?')}"
                 f" seed {ds.attrs.get('seed', '?')}"
                 + (", inter-fibre HI" if int(ds.attrs.get("hydrodynamics", 0)) else ""))
    per_cycle = int(round(1.0 / (f * (t[1] - t[0]))))
    n = len(t) // per_cycle
    coef = [fourier_coefficients(t[:(c + 1) * per_cycle], s[:(c + 1) * per_cycle], amp,
                                 frequency=f, n_cycles=1, n_modes=3) for c in range(n)]
    return label, np.array([c.b[1] for c in coef]), np.array([c.a[1] for c in coef])


def run_moduli(path, n_cycles):
    """'dt (relaxation dt) | GMRES | G'_1, G''_1, I3/I1' of one run file, the
    moduli over its last ``n_cycles`` cycles."""
    with xr.open_dataset(path) as ds:
        ds = ds.load()
    g1, g2, i31 = moduli(ds, float(ds.attrs["amplitude"]), n_cycles)
    gmres = ds.attrs.get("mean_gmres_iterations")
    gmres = "-" if gmres is None or not int(ds.attrs.get("hydrodynamics", 0)) else f"{gmres:.2f}"
    cfg = json.loads(ds.attrs["config"])
    relax = cfg.get("relax_dt") or cfg["dt"]
    return f"{cfg['dt']:g} ({relax:g}) | {gmres} | {g1:.2f}, {g2:.2f}, {i31:.4f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--from", dest="first", type=int, default=4,
                    help="the cycle (1-based) the change is measured from (default 4)")
    ap.add_argument("--loss", action="store_true",
                    help="also print G''_1 (a_1) of each cycle")
    ap.add_argument("--moduli", type=int, default=0, metavar="N",
                    help="also print dt, GMRES iterations per step and G'_1, G''_1, "
                         "I3/I1 over the last N cycles")
    args = ap.parse_args()
    loss_head = " G''_1 per cycle |" if args.loss else ""
    mod_head = (f" dt (relaxation) | GMRES its / step | G'_1, G''_1, I3/I1 (last {args.moduli}) |"
                if args.moduli else "")
    print(f"| run |{mod_head} G'_1 per cycle |{loss_head} change from cycle {args.first} "
          "to the last |")
    print("|---|" + ("---:|---:|---|" if args.moduli else "") + "---|"
          + ("---|" if args.loss else "") + "---:|")
    changes = []
    for path in args.runs:
        label, g1, g2 = per_cycle_moduli(path)
        change = g1[-1] / g1[args.first - 1] - 1.0
        changes.append(change)
        loss = f" {' '.join(f'{g:.2f}' for g in g2)} |" if args.loss else ""
        mod = f" {run_moduli(path, args.moduli)} |" if args.moduli else ""
        print(f"| {label} |{mod} {' '.join(f'{g:.1f}' for g in g1)} |{loss} "
              f"{100 * change:+.2f}% |")
    c = 100 * np.array(changes)
    print(f"\n{len(c)} runs: median {np.median(c):+.2f}%, min {c.min():+.2f}%, "
          f"max {c.max():+.2f}%")


if __name__ == "__main__":
    main()
