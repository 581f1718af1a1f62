"""Cost of a network shear step relative to the bare core step (issue: networks).

For random networks at the paper's density (300 fibres in a cube of side 1.5;
3000 fibres in a cube of side 1.5 * 10^(1/3)), N = 12, N_u = 3, prints the
wall time per fibre-step of

* the bare core step (no links, no sterics),
* links explicit + sterics explicit,
* links implicit (coupled PCG) + sterics implicit (contacts in the PCG; the
  workflow's schemes),

and the time spent in the link-force and steric kernels alone, so that their
linear scaling with the number of fibres can be read off: the steric forces
with a fresh pair search, and with a kept pair list (`StericPairList`, what a
time loop does between searches).

The random networks start out of equilibrium (overlapping fibres, links at
their initial length under shear): each simulation first runs ``--warmup``
steps, so that the timings are of the settled run rather than the transient
in which the pair list is searched almost every step.  The number of pair
searches per 100 timed steps is printed too.

    NUMBA_NUM_THREADS=1 python benchmarks/shear_cost.py
"""

from __future__ import annotations

import time

import numba
import numpy as np

from fibrenet.core.links import link_forces
from fibrenet.core.steric_pairs import StericPairList
from fibrenet.core.sterics import steric_forces
from fibrenet.flow import OscillatoryShear
from fibrenet.network import random_network
from fibrenet.simulation import Simulation, Sterics


def per_fibre_step(sim, n_steps, warmup):
    """Best of 3 timings of n_steps steps after warmup steps, us per fibre-step,
    and the steric pair searches per 100 timed steps."""
    for _ in range(max(warmup, 3)):
        sim.step()
    best = np.inf
    pl = getattr(sim, "steric_pairs", None)
    b0 = pl.builds if pl is not None else 0
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(n_steps):
            sim.step()
        best = min(best, (time.perf_counter() - t0) / n_steps)
    searches = 100.0 * (pl.builds - b0) / (3 * n_steps) if pl is not None else 0.0
    return best / sim.n_fibres * 1e6, searches


def kernel_time(fn, n_rep=5):
    fn()
    t0 = time.perf_counter()
    for _ in range(n_rep):
        fn()
    return (time.perf_counter() - t0) / n_rep


def main():
    import argparse

    p = argparse.ArgumentParser()
    p.add_argument("--warmup", type=int, default=300,
                   help="steps run before timing (the random network's transient)")
    p.add_argument("--fibres", type=int, nargs="+", default=[300, 3000])
    args = p.parse_args()
    print(f"# threads = {numba.get_num_threads()}, warm-up {args.warmup} steps")
    print("| fibres | links | core us/fibre-step | explicit links + sterics | ratio | searches "
          "/ 100 steps | implicit links + sterics | ratio | PCG its | searches / 100 steps | "
          "link kernel ms | steric: search + sum ms | steric: kept list ms |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for nf in args.fibres:
        box = 1.5 * (nf / 300) ** (1 / 3)
        net = random_network(nf, box=box, n_tangent=12, n_uniform=3, seed=1, link_cutoff=0.1,
                             rest_length="initial")
        flow = OscillatoryShear(1.0)
        n_steps = max(20, 6000 // nf)
        base = dict(radius=net.radius, bending_stiffness=6.557, dt=1e-4, flow=flow,
                    volume=box ** 3, groups=net.groups)
        core, _ = per_fibre_step(Simulation(net.positions, **base), n_steps, 3)
        res = {}
        for scheme in ("explicit", "implicit"):
            sim = Simulation(net.positions, links=net.links, crosslink_stiffness=800.0, box=box,
                             link_scheme=scheme, sterics=Sterics(1.0, scheme=scheme), **base)
            t, searches = per_fibre_step(sim, n_steps, args.warmup)
            res[scheme] = (t, sim.mean_solver_iterations, searches)
        X = net.positions
        t_link = kernel_time(lambda: link_forces(X, net.links, net.discretisation, 800.0, box, 0.3,
                                                 groups=net.groups))
        t_ster = kernel_time(lambda: steric_forces(X, net.discretisation, box, 0.3, net.radius,
                                                   1.0, groups=net.groups, energy=False))
        kept = StericPairList(2.0 * net.radius)
        t_kept = kernel_time(lambda: steric_forces(X, net.discretisation, box, 0.3, net.radius,
                                                   1.0, groups=net.groups, energy=False,
                                                   pair_list=kept))
        e, i = res["explicit"], res["implicit"]
        print(f"| {nf} | {net.n_links} | {core:.1f} | {e[0]:.1f} | {e[0] / core:.2f} | "
              f"{e[2]:.0f} | {i[0]:.1f} | {i[0] / core:.2f} | {i[1]:.1f} | {i[2]:.0f} | "
              f"{t_link * 1e3:.2f} | {t_ster * 1e3:.2f} | {t_kept * 1e3:.2f} |", flush=True)


if __name__ == "__main__":
    main()
