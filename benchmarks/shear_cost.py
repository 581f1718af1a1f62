"""Cost of a network shear step relative to the bare core step (issue: networks).

For random networks at the paper's density (300 fibres in a cube of side 1.5;
3000 fibres in a cube of side 1.5 * 10^(1/3)), N = 12, N_u = 3, prints the
wall time per fibre-step of

* the bare core step (no links, no sterics),
* links explicit + sterics explicit,
* links implicit (coupled PCG) + sterics implicit (contacts in the PCG; the
  workflow's schemes),

and the time spent in the link-force and steric kernels alone, so that their
linear scaling with the number of fibres can be read off.

    NUMBA_NUM_THREADS=1 python benchmarks/shear_cost.py
"""

from __future__ import annotations

import time

import numba
import numpy as np

from fibrenet.core.links import link_forces
from fibrenet.core.sterics import steric_forces
from fibrenet.flow import OscillatoryShear
from fibrenet.network import random_network
from fibrenet.simulation import Simulation, Sterics


def per_fibre_step(sim, n_steps):
    for _ in range(3):
        sim.step()
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(n_steps):
            sim.step()
        best = min(best, (time.perf_counter() - t0) / n_steps)
    return best / sim.n_fibres * 1e6


def kernel_time(fn, n_rep=5):
    fn()
    t0 = time.perf_counter()
    for _ in range(n_rep):
        fn()
    return (time.perf_counter() - t0) / n_rep


def main():
    print(f"# threads = {numba.get_num_threads()}")
    print("| fibres | links | core us/fibre-step | explicit links + sterics | ratio | "
          "implicit links + sterics | ratio | PCG its | link kernel ms | steric kernel ms |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for nf in (300, 3000):
        box = 1.5 * (nf / 300) ** (1 / 3)
        net = random_network(nf, box=box, n_tangent=12, n_uniform=3, seed=1, link_cutoff=0.1,
                             rest_length="initial")
        flow = OscillatoryShear(1.0)
        n_steps = max(2, 6000 // nf)
        base = dict(radius=net.radius, bending_stiffness=6.557, dt=1e-4, flow=flow,
                    volume=box ** 3, groups=net.groups)
        core = per_fibre_step(Simulation(net.positions, **base), n_steps)
        res = {}
        for scheme in ("explicit", "implicit"):
            sim = Simulation(net.positions, links=net.links, crosslink_stiffness=800.0, box=box,
                             link_scheme=scheme, sterics=Sterics(1.0, scheme=scheme), **base)
            res[scheme] = (per_fibre_step(sim, n_steps), sim.mean_solver_iterations)
        X = net.positions
        t_link = kernel_time(lambda: link_forces(X, net.links, net.discretisation, 800.0, box, 0.3,
                                                 groups=net.groups))
        t_ster = kernel_time(lambda: steric_forces(X, net.discretisation, box, 0.3, net.radius,
                                                   1.0, groups=net.groups, energy=False))
        e, i = res["explicit"], res["implicit"]
        print(f"| {nf} | {net.n_links} | {core:.1f} | {e[0]:.1f} | {e[0] / core:.2f} | "
              f"{i[0]:.1f} | {i[0] / core:.2f} | {i[1]:.1f} | {t_link * 1e3:.2f} | "
              f"{t_ster * 1e3:.2f} |", flush=True)


if __name__ == "__main__":
    main()
