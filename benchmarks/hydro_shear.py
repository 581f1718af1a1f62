"""What inter-fibre hydrodynamics does to the moduli of a small network at
the paper's fibre density (prints a table).

A random network (`random_network(n, box, n_tangent=9, seed, link_cutoff,
clearance)`: fibres placed at least ``clearance`` apart, linked greedily at
binding sites closer than ``link_cutoff``, rest lengths their initial
lengths) is sheared at the workflow's settings (BDF2, dt = 2e-3, implicit
links, K_c = 800, finite part, l_p/l = 10, flow x) for ``--cycles`` cycles
at each amplitude, with the local model and with the coupled inter-fibre
hydrodynamics (`Simulation(hydrodynamics=Hydrodynamics(tol, rtol))`).  The
last cycle gives G'_1 = b_1, G''_1 = a_1 of sigma_xy / gamma_0 and I3/I1.

    NUMBA_NUM_THREADS=1 python benchmarks/hydro_shear.py [--fibres 100] [--box 1.04] \\
        [--cutoff 0.1] [--clearance 0.016] [--cycles 2] [--amplitudes 0.05 1] [--radius R]
"""

from __future__ import annotations

import argparse
import logging
import time


from fibrenet.analysis.rheology import fourier_coefficients
from fibrenet.dynamics.hydrodynamics import Hydrodynamics
from fibrenet.networks.random import random_network
from hydro_estimate import build


def run(net, amplitude, cycles, hydrodynamics):
    sim = build(net, amplitude, hydrodynamics=hydrodynamics)
    t0 = time.perf_counter()
    ds = sim.advance(float(cycles), progress_every=60.0)
    wall = time.perf_counter() - t0
    c = fourier_coefficients(ds.time.values, ds.stress.values[:, 0, 1], amplitude,
                             n_cycles=1, n_modes=5)
    return c.b[1], c.a[1], c.magnitude[3] / c.magnitude[1], wall, sim


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fibres", type=int, default=100)
    ap.add_argument("--box", type=float, default=1.04)
    ap.add_argument("--cutoff", type=float, default=0.1)
    ap.add_argument("--clearance", type=float, default=0.016)
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--cycles", type=int, default=2)
    ap.add_argument("--amplitudes", type=float, nargs="+", default=[0.05, 1.0])
    ap.add_argument("--tol", type=float, default=1e-3)
    ap.add_argument("--rtol", type=float, default=1e-3)
    ap.add_argument("--radius", type=float,
                    help="blob radius of the inter-fibre sum (default twice the fibre radius)")
    args = ap.parse_args()
    logging.basicConfig(level=logging.INFO, format="# %(message)s")
    net = random_network(args.fibres, box=args.box, n_tangent=9, seed=args.seed,
                         link_cutoff=args.cutoff, clearance=args.clearance)
    print(f"# {args.fibres} fibres in a box of {args.box} (n l^3 / V = "
          f"{args.fibres / args.box ** 3:.1f}), {len(net.link_fibres)} links, clearance "
          f"{args.clearance}, {args.cycles} cycles, Ewald tol {args.tol}, GMRES rtol "
          f"{args.rtol}, blob radius {args.radius or 2 * net.radius}")
    print("| gamma_0 | model | G'_1 | G''_1 | I3/I1 | wall s | GMRES its / step |")
    print("|---:|---|---:|---:|---:|---:|---:|")
    for amp in args.amplitudes:
        for name, hyd in (("local", None),
                          ("inter-fibre HI", Hydrodynamics(tol=args.tol, rtol=args.rtol,
                                                           radius=args.radius))):
            g1, g2, i31, wall, sim = run(net, amp, args.cycles, hyd)
            its = (f"{sim.hydrodynamics.gmres_iterations / sim.hydrodynamics.steps:.1f}"
                   if hyd is not None else "-")
            print(f"| {amp:g} | {name} | {g1:.4g} | {g2:.4g} | {i31:.4f} | {wall:.0f} | {its} |",
                  flush=True)


if __name__ == "__main__":
    main()
