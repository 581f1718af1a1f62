"""Cost of a network shear step relative to the bare core step.

For random networks at the paper's density (300 fibres in a cube of side 1.5;
n fibres in a cube of side 1.5 (n/300)^(1/3)), N_u = 3, prints the
wall time per fibre-step (N = 12 unless ``--n-tangent``) of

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
in which the pair list is searched almost every step; the steric strength
rises linearly to its value over the first half of the warm-up.  The number of pair
searches per 100 timed steps is printed too.

    NUMBA_NUM_THREADS=1 python benchmarks/shear_cost.py
"""

from __future__ import annotations

import time

import numba
import numpy as np

from fibrenet.core.links import link_forces
from fibrenet.core.sterics import StericPairList
from fibrenet.core.sterics import steric_forces
from fibrenet.dynamics.flow import OscillatoryShear
from fibrenet.networks.random import random_network
from fibrenet.dynamics.simulation import Simulation, Sterics


def block_time(sim, n_steps):
    """Wall time per fibre-step (us) of n_steps steps."""
    t0 = time.perf_counter()
    for _ in range(n_steps):
        sim.step()
    return (time.perf_counter() - t0) / n_steps / sim.n_fibres * 1e6


def interleaved(sims, n_steps, rounds):
    """Best block time of each simulation, the blocks taken in turn (core,
    explicit, implicit, core, ...) so that the VM's drifting speed (10-30%
    here) hits all of them alike; and pair searches per 100 timed steps."""
    best = {k: np.inf for k in sims}
    b0 = {k: getattr(s, "steric_pairs", None) and s.steric_pairs.builds for k, s in sims.items()}
    for _ in range(rounds):
        for k, s in sims.items():
            best[k] = min(best[k], block_time(s, n_steps))
    searches = {k: (100.0 * (s.steric_pairs.builds - b0[k]) / (rounds * n_steps)
                    if getattr(s, "steric_pairs", None) is not None else 0.0)
                for k, s in sims.items()}
    return best, searches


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
    p.add_argument("--rounds", type=int, default=5, help="timed blocks per simulation")
    p.add_argument("--n-tangent", type=int, default=12, help="N, tangent points per fibre")
    args = p.parse_args()
    print(f"# threads = {numba.get_num_threads()}, N = {args.n_tangent}, warm-up {args.warmup} "
          f"steps, best of {args.rounds} interleaved blocks")
    print("| fibres | links | core us/fibre-step | explicit links + sterics | ratio | searches "
          "/ 100 steps | implicit links + sterics | ratio | PCG its | searches / 100 steps | "
          "link kernel ms | steric: search + sum ms | steric: kept list ms |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for nf in args.fibres:
        box = 1.5 * (nf / 300) ** (1 / 3)
        net = random_network(nf, box=box, n_tangent=args.n_tangent, n_uniform=3, seed=1, link_cutoff=0.1,
                             rest_length="initial")
        flow = OscillatoryShear(1.0)
        n_steps = max(20, 6000 // nf)
        base = dict(radius=net.radius, bending_stiffness=6.557, dt=1e-4, flow=flow,
                    volume=box ** 3, groups=net.groups)
        sims = {"core": Simulation(net.positions, **base)}
        for scheme in ("explicit", "implicit"):
            sims[scheme] = Simulation(net.positions, links=net.links, crosslink_stiffness=800.0,
                                      box=box, link_scheme=scheme,
                                      sterics=Sterics(1.0, scheme=scheme), **base)
        n_warm = max(args.warmup, 3)
        for s in sims.values():
            for k in range(n_warm):
                if s.sterics is not None:
                    # random fibres cross: the sterics ramp up over the
                    # warm-up (at full strength the first step can move a
                    # crossing by more than the divergence guard allows)
                    s.set_steric_strength(1.0 * min(1.0, (k + 1) / (0.5 * n_warm)))
                s.step()
        best, searches = interleaved(sims, n_steps, args.rounds)
        core = best["core"]
        res = {k: (best[k], sims[k].mean_solver_iterations, searches[k])
               for k in ("explicit", "implicit")}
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
