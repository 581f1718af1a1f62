"""Implicit vs explicit cross-linkers: accuracy and cost.

On a 300-fibre network (K_c = 800, ell-scale links, N_u = 3, N = 12, finite
part on, sterics off), at gamma_0 = 0.05 and 1 for ``--cycles`` cycles, run

* the explicit reference at ``--ref-dt`` (default 2.5e-5; long: checkpointed,
  resumable -- rerun the same command to continue), and
* each ``--runs`` entry (link scheme : time scheme : dt [: theta]),

then print, per amplitude, the relative L2 difference of sigma_xy over the
last cycle and the relative difference of the first-harmonic moduli G'_1,
G''_1, with wall time per simulated cycle and mean PCG iterations.

    NUMBA_NUM_THREADS=1 python benchmarks/implicit_study.py --workdir results/implicit_study

Without ``--network`` the network is ``random_network(300, link_cutoff=0.1,
rest_length="initial", seed=1)``.  The acceptance study of docs/decisions.md
D10 used the generated network, one process per amplitude::

    fibrenet generate --seed 1 --n-tangent 12 --out W/network.nc
    NUMBA_NUM_THREADS=1 python benchmarks/implicit_study.py --workdir W \
        --network W/network.nc --amplitudes 1.0 --runs implicit:bdf2:1e-3 \
        implicit:backward_euler:1e-3 implicit:bdf2:2e-3 implicit:backward_euler:5e-4 \
        implicit:bdf2:5e-4 explicit:backward_euler:2e-4

(the references, 2e5 steps each, took 49 minutes per amplitude on one core).
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import numpy as np
import xarray as xr

from fibrenet.analysis.rheology import fourier_coefficients
from fibrenet.networks.random import random_network
from fibrenet.runs.shear import ShearConfig, run_shear
from fibrenet.dynamics.simulation import FibreBlowUp


def run(net, out, amplitude, dt, cycles, scheme, time_scheme="backward_euler", theta=0.5):
    if Path(out).exists():
        with xr.open_dataset(out) as ds:
            return ds.load()
    cfg = ShearConfig(bending_stiffness=[6.557], amplitude=amplitude, cycles=cycles, dt=dt,
                      samples_per_cycle=100, link_scheme=scheme, time_scheme=time_scheme,
                      theta=theta, sterics=False)
    return run_shear(net, out, cfg, checkpoint_interval=120.0, progress_interval=120.0)


def compare(ds, ref, amplitude):
    """Relative L2 of sigma_xy over the last cycle and first-harmonic differences.

    The reference is interpolated to the compared run's sample times (runs
    with different dt sample at slightly different times), so a phase
    offset is not counted as an error.
    """
    t = ds.time.values
    last = t > t[-1] - 1.0
    a = ds.shear_stress.values[last]
    b = np.interp(t[last], ref.time.values, ref.shear_stress.values)
    l2 = np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b ** 2))
    fa = fourier_coefficients(t, ds.shear_stress.values, amplitude, n_cycles=1)
    fb = fourier_coefficients(ref.time.values, ref.shear_stress.values, amplitude, n_cycles=1)
    dg1 = abs(fa.b[1] - fb.b[1]) / abs(fb.b[1])
    dg2 = abs(fa.a[1] - fb.a[1]) / abs(fb.a[1])
    return l2, dg1, dg2, fb.b[1], fb.a[1]


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--workdir", default="results/implicit_study")
    p.add_argument("--network", default=None)
    p.add_argument("--amplitudes", type=float, nargs="+", default=[0.05, 1.0])
    p.add_argument("--cycles", type=float, default=5.0)
    p.add_argument("--ref-dt", type=float, default=2.5e-5)
    p.add_argument("--runs", nargs="+",
                   default=["implicit:backward_euler:1e-3", "implicit:backward_euler:5e-4",
                            "implicit:crank_nicolson:1e-3", "implicit:crank_nicolson:5e-4",
                            "explicit:backward_euler:2e-4", "explicit:backward_euler:1e-4"],
                   help="link_scheme:time_scheme:dt triples to compare with the reference")
    p.add_argument("--only-reference", action="store_true")
    args = p.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    work = Path(args.workdir)
    work.mkdir(parents=True, exist_ok=True)
    net = Path(args.network) if args.network else work / "network.nc"
    if not net.exists():
        random_network(300, box=1.5, n_tangent=12, n_uniform=3, seed=1, link_cutoff=0.1,
                       rest_length="initial").save(net)
    for amp in args.amplitudes:
        ref = run(net, work / f"explicit_g{amp}_dt{args.ref_dt:g}.nc", amp, args.ref_dt,
                  args.cycles, "explicit")
        if args.only_reference:
            continue
        print(f"\n## gamma_0 = {amp}: reference explicit dt = {args.ref_dt:g}")
        print("| links | time scheme | dt | L2(sigma_xy) last cycle | dG'_1 | dG''_1 "
              "| s per cycle | PCG its |")
        print("|---|---|---|---|---|---|---|---|")
        for spec in args.runs:
            # link_scheme:time_scheme:dt[:theta]
            links, scheme, dt, *rest = spec.split(":")
            dt = float(dt)
            theta = float(rest[0]) if rest else 0.5
            tag = "" if theta == 0.5 else f"_theta{theta:g}"
            out = work / f"{links}_{scheme}_g{amp}_dt{dt:g}{tag}.nc"
            try:
                ds = run(net, out, amp, dt, args.cycles, links, scheme, theta)
            except FibreBlowUp as exc:
                print(f"| {links} | {scheme}:{theta:g} | {dt:g} | UNSTABLE: {exc} | | | | |", flush=True)
                continue
            l2, d1, d2, g1, g2 = compare(ds, ref, amp)
            name = scheme if theta == 0.5 else f"{scheme} theta={theta:g}"
            print(f"| {links} | {name} | {dt:g} | {l2:.2e} | {d1:.2e} | {d2:.2e} | "
                  f"{ds.attrs.get('wall_seconds', float('nan')) / args.cycles:.1f} | "
                  f"{ds.attrs.get('mean_solver_iterations', 0):.1f} |", flush=True)
        print(f"(reference G'_1 = {g1:.4g}, G''_1 = {g2:.4g})")


if __name__ == "__main__":
    main()
