"""Effect of sterics and of the zero-strain relaxation on the moduli.

Shears one network file (single l_p 10, flow x) for ``--cycles`` cycles at
each amplitude, BDF2, dt = 2e-3, implicit links, in three configurations:
no sterics, no relaxation (the workflow as run); no sterics with a
zero-strain relaxation of ``--relax`` time units first; implicit sterics
(``--eps0``, relaxation at eps0 = 1 first is not possible through the CLI,
so the relaxation runs at the shear eps0).  Prints G'_1 and G''_1 over the
last cycle, a_0 (the mean stress), the closest steric approach and the wall
time (docs/decisions.md D19).

    NUMBA_NUM_THREADS=1 python benchmarks/steric_effect.py NETWORK.nc
"""

from __future__ import annotations

import argparse
import logging
import tempfile
from pathlib import Path

from fibrenet.analysis.rheology import fourier_coefficients
from fibrenet.networks.network import Network
from fibrenet.runs.shear import ShearConfig, run_shear


def main():
    p = argparse.ArgumentParser()
    p.add_argument("network")
    p.add_argument("--amplitudes", type=float, nargs="+", default=[0.05, 1.0])
    p.add_argument("--cycles", type=float, default=2.0)
    p.add_argument("--eps0", type=float, default=10.0)
    p.add_argument("--relax", type=float, default=0.1)
    args = p.parse_args()
    logging.basicConfig(level=logging.WARNING)
    a = Network.load(args.network).radius
    configs = [("no sterics, no relaxation", dict()),
               ("no sterics, relaxed", dict(relax_time=args.relax)),
               (f"sterics eps0 = {args.eps0:g}, relaxed",
                dict(sterics=True, steric_eps0=args.eps0, relax_time=args.relax))]
    print("| gamma_0 | configuration | G'_1 | G''_1 | a_0 | relax sigma_xy start -> end "
          "| min distance / a | wall s |")
    print("|---:|---|---:|---:|---:|---|---:|---:|")
    with tempfile.TemporaryDirectory() as work:
        for g0 in args.amplitudes:
            for name, extra in configs:
                cfg = ShearConfig(bending_stiffness=[6.557], amplitude=g0, cycles=args.cycles,
                                  dt=2e-3, link_scheme="implicit", time_scheme="bdf2", **extra)
                ds = run_shear(args.network, Path(work) / "run.nc", cfg,
                               checkpoint_interval=1e9, progress_interval=1e9)
                f = fourier_coefficients(ds.time.values, ds.shear_stress.values, g0, n_cycles=1)
                d = ds.attrs["min_steric_distance"]
                relax = (f"{ds.attrs['relax_shear_stress_start']:.3g} -> "
                         f"{ds.attrs['relax_shear_stress_end']:.3g}"
                         if ds.attrs["relax_steps"] else "-")
                print(f"| {g0:g} | {name} | {f.b[1]:.5g} | {f.a[1]:.4g} | {f.a[0] / 2:.4g} "
                      f"| {relax} | {d / a if d >= 0 else float('nan'):.3g} "
                      f"| {ds.attrs['wall_seconds']:.0f} |", flush=True)


if __name__ == "__main__":
    main()
