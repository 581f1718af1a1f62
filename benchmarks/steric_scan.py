"""Sterics on a generated network: strength scan at the workflow's time step.

Runs one cycle of oscillatory shear (gamma_0 = 1, BDF2, dt = 2e-3, implicit
links, sterics explicit) on a network file for several ``eps0`` (delta = a)
and prints the minimum centreline distance reached, the largest steric and
total |sigma_xy|, and the first-harmonic moduli against the run without
sterics (docs/decisions.md D7).

    NUMBA_NUM_THREADS=1 python benchmarks/steric_scan.py NETWORK.nc [--eps0 0 1e-3 1e-2 0.1 1]
"""

from __future__ import annotations

import argparse
import logging
import tempfile
from pathlib import Path

import numpy as np

from fibrenet.analysis.rheology import fourier_coefficients
from fibrenet.networks.network import Network
from fibrenet.runs.shear import ShearConfig, run_shear
from fibrenet.dynamics.simulation import FibreBlowUp


def main():
    p = argparse.ArgumentParser()
    p.add_argument("network")
    p.add_argument("--eps0", type=float, nargs="+", default=[0.0, 1e-3, 1e-2, 1e-1, 1.0])
    p.add_argument("--amplitude", type=float, default=1.0)
    p.add_argument("--cycles", type=float, default=1.0)
    p.add_argument("--dt", type=float, default=2e-3)
    args = p.parse_args()
    logging.basicConfig(level=logging.WARNING)
    radius = Network.load(args.network).radius
    print("| eps0 | min distance / a | max abs steric sigma_xy | max abs sigma_xy "
          "| G'_1 | G''_1 | wall s |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as work:
        for eps0 in args.eps0:
            cfg = ShearConfig(bending_stiffness=[6.557], amplitude=args.amplitude,
                              cycles=args.cycles, dt=args.dt, link_scheme="implicit",
                              time_scheme="bdf2", sterics=eps0 > 0,
                              steric_eps0=eps0 if eps0 > 0 else 1.0)
            try:
                ds = run_shear(args.network, Path(work) / f"e{eps0:g}.nc", cfg,
                               checkpoint_interval=1e9, progress_interval=1e9)
            except FibreBlowUp as exc:
                print(f"| {eps0:g} | blew up: {exc} | | | | | |", flush=True)
                continue
            s = ds.shear_stress.values
            st = ds.stress.sel(mechanism="steric").sum("group").values[:, 0, 1] \
                if eps0 > 0 else np.zeros_like(s)
            f = fourier_coefficients(ds.time.values, s, args.amplitude, n_cycles=1)
            dmin = ds.attrs["min_steric_distance"]
            dmin = dmin / radius if dmin >= 0 else float("nan")
            print(f"| {eps0:g} | {dmin:.3g} | {np.abs(st).max():.3g} | {np.abs(s).max():.4g} "
                  f"| {f.b[1]:.5g} | {f.a[1]:.4g} | {ds.attrs.get('wall_seconds', 0):.0f} |",
                  flush=True)


if __name__ == "__main__":
    main()
