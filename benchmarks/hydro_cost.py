"""Cost of the inter-fibre mobility M_I against a local step, from 300 to
10^4 fibres at the paper's density (prints a table).

Free straight fibres (`random_network(n, box, n_tangent=9, link_cutoff=0)`,
box 1.5 (n / 300)^(1/3), so n l^3 / V = 89 throughout), steady shear, BDF2,
dt = 2e-3.  For each size: the best of ``--rounds`` local steps
(`Simulation.local_step`) and of as many evaluations of u_I = M_I F at the
last step's forces (`HydrodynamicStep.induced_velocity`: spreading, the
periodic sheared Ewald sum on the 20-point upsampled grid, the fit back to
the nodes), timed alternately, and the process's peak resident memory.  A
coupled step with k GMRES iterations costs k + 2 local steps and k + 1
evaluations of M_I; the last column is that ratio to a local step for
k = 1, the fewest a step that does not converge from its start needs.

    NUMBA_NUM_THREADS=T python benchmarks/hydro_cost.py [--fibres 300 3000 10000] \\
        [--tol 1e-3] [--rounds 3]
"""

from __future__ import annotations

import argparse
import platform
import resource
import time

import numba

from fibrenet.dynamics.flow import SteadyShear
from fibrenet.dynamics.hydrodynamics import Hydrodynamics
from fibrenet.dynamics.simulation import Mobility, Simulation
from fibrenet.networks.random import random_network


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fibres", type=int, nargs="+", default=[300, 3000, 10000])
    ap.add_argument("--tol", type=float, default=1e-3)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    print(f"# {platform.machine()} {platform.processor()}, numba {numba.__version__}, "
          f"{numba.get_num_threads()} thread(s), Ewald tol {args.tol}, "
          f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    print("| fibres | box | local step ms | M_I ms | M_I / local step | M_I us per fibre | "
          "peak memory GB | coupled step (1 GMRES iteration) / local step |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|")
    for n in args.fibres:
        box = 1.5 * (n / 300.0) ** (1.0 / 3.0)
        net = random_network(n, box=box, n_tangent=9, seed=5, link_cutoff=0.0)
        sim = Simulation(net.positions, radius=net.radius, bending_stiffness=6.557, dt=2e-3,
                         flow=SteadyShear(1.0), mobility=Mobility(True, 0.1, 1.0), box=box,
                         time_scheme="bdf2", hydrodynamics=Hydrodynamics(tol=args.tol))
        hs = sim.hydrodynamics
        for _ in range(2):
            sim.local_step()
        X, t_a = sim.assembly_configuration()
        F = sim.last_forces.sum(axis=1) + sim.last_external_force
        hs.induced_velocity(X, F, sim.flow.strain(t_a))           # compile, plan
        t_local, t_mi = [], []
        for _ in range(args.rounds):
            t0 = time.perf_counter()
            sim.local_step()
            t_local.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            hs.induced_velocity(X, F, sim.flow.strain(t_a))
            t_mi.append(time.perf_counter() - t0)
        tl, tm = min(t_local), min(t_mi)
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6
        print(f"| {n} | {box:.2f} | {tl * 1e3:.1f} | {tm * 1e3:.0f} | {tm / tl:.1f} | "
              f"{tm / n * 1e6:.0f} | {rss:.2f} | {3 + 2 * tm / tl:.0f} |", flush=True)


if __name__ == "__main__":
    main()
