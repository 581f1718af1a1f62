"""Explicit cross-linker time-step study.

For a random 300-fibre network with the paper's K_c = 800, ell = 0.02,
N_u = 3 (N = 12, finite part on), at gamma_0 = 0.05 and 1:

1. stability scan: the largest dt (of a halving ladder) for which
   ``--scan-cycles`` of shear run without blow-up and with bounded stress;
2. accuracy: the relative L2 difference of sigma_xy over the last cycle
   between dt and dt/2.

Prints a Markdown table; run from the repo root:

    NUMBA_NUM_THREADS=1 python benchmarks/dt_study.py --amplitude 0.05
"""

from __future__ import annotations

import argparse
import logging
import tempfile
import time
from pathlib import Path

import numpy as np

from fibrenet.networks.random import random_network
from fibrenet.runs.shear import ShearConfig, run_shear
from fibrenet.dynamics.simulation import FibreBlowUp


def run(net_path, out, amplitude, dt, cycles, sterics):
    cfg = ShearConfig(bending_stiffness=[6.557], amplitude=amplitude, cycles=cycles, dt=dt,
                      samples_per_cycle=100, crosslink_stiffness=800.0, sterics=sterics)
    t0 = time.perf_counter()
    try:
        ds = run_shear(net_path, out, cfg, checkpoint_interval=120.0, progress_interval=60.0)
    except FibreBlowUp as exc:
        return None, time.perf_counter() - t0, str(exc)
    sxy = ds.shear_stress.values
    if not np.all(np.isfinite(sxy)) or np.abs(sxy).max() > 1e6:
        return None, time.perf_counter() - t0, "stress unbounded"
    return ds, time.perf_counter() - t0, ""


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--amplitude", type=float, required=True)
    p.add_argument("--n-fibres", type=int, default=300)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--dts", type=float, nargs="+", default=[4e-4, 2e-4, 1e-4])
    p.add_argument("--scan-cycles", type=float, default=0.2)
    p.add_argument("--cycles", type=float, default=2.0)
    p.add_argument("--sterics", action="store_true")
    p.add_argument("--workdir", default=None)
    args = p.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    work = Path(args.workdir or tempfile.mkdtemp(prefix="dtstudy"))
    work.mkdir(parents=True, exist_ok=True)
    net = random_network(args.n_fibres, box=1.5, n_tangent=12, n_uniform=3, seed=args.seed,
                         rest_length=0.02)
    net_path = work / "net.nc"
    net.save(net_path)
    print(f"# network: {net.n_fibres} fibres, {net.n_links} links, gamma_0 = {args.amplitude}")
    stable = None
    for dt in sorted(args.dts, reverse=True):
        ds, wall, why = run(net_path, work / f"scan_{dt:g}.nc", args.amplitude, dt,
                            args.scan_cycles, args.sterics)
        print(f"| scan | dt = {dt:g} | {'stable' if ds is not None else 'UNSTABLE: ' + why} "
              f"| {wall:.0f} s |", flush=True)
        if ds is not None:
            stable = dt
            break
    if stable is None:
        print("no stable dt in the ladder")
        return
    res = {}
    for dt in (stable, stable / 2):
        ds, wall, why = run(net_path, work / f"acc_{dt:g}.nc", args.amplitude, dt, args.cycles,
                            args.sterics)
        if ds is None:
            print(f"| accuracy | dt = {dt:g} | UNSTABLE: {why} |")
            return
        last = ds.time.values > ds.time.values[-1] - 1.0
        res[dt] = (ds.shear_stress.values[last], wall)
        print(f"| accuracy | dt = {dt:g} | {wall:.0f} s wall, "
              f"{wall / args.cycles:.0f} s per cycle |", flush=True)
    a, b = res[stable][0], res[stable / 2][0]
    rel = np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b ** 2))
    print(f"| result | gamma_0 = {args.amplitude} | largest stable dt {stable:g} | "
          f"L2(sigma_xy, dt vs dt/2, last cycle) = {rel:.3e} |")


if __name__ == "__main__":
    main()
