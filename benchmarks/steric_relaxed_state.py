"""Relax a network once at zero strain with sterics and save it as a network file.

The workflow relaxes every shear run at the run's own time step, so runs at
different dt start from different states (docs/decisions.md D35).  A time
step study that compares time steps, not states, starts every run from one
relaxed state: this script makes it (BDF2, implicit links K_c = 800 and
contacts, EI = 6.557, eps0 ramped linearly to ``--eps0`` over the first half
of ``--time``), and ``steric_dt_study.py OUT --relax-time 0`` shears it.

    NUMBA_NUM_THREADS=1 python benchmarks/steric_relaxed_state.py NETWORK.nc OUT.nc \
        [--dt 5e-4 --time 0.1 --eps0 10 --linearise predicted]
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

import fibrenet
from fibrenet.networks.network import Network


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("network")
    p.add_argument("out")
    p.add_argument("--dt", type=float, default=5e-4)
    p.add_argument("--time", type=float, default=0.1)
    p.add_argument("--eps0", type=float, default=10.0)
    p.add_argument("--linearise", choices=["current", "predicted"], default="predicted")
    args = p.parse_args()
    net = Network.load(args.network)
    links = {"fibres": net.link_fibres, "sites": net.link_sites, "shifts": net.link_shifts,
             "rest_lengths": net.rest_lengths}
    sim = fibrenet.Simulation(
        net.positions, radius=net.radius, bending_stiffness=np.full(net.n_fibres, 6.557),
        dt=args.dt, flow=fibrenet.NoFlow(), length=net.length, volume=net.box ** 3,
        n_uniform=net.n_uniform, links=links, crosslink_stiffness=800.0, box=net.box,
        link_scheme="implicit", time_scheme="bdf2",
        sterics=fibrenet.Sterics(args.eps0, linearise=args.linearise))
    n = int(round(args.time / args.dt))
    n_ramp = n // 2
    for k in range(n):
        if k < n_ramp:
            sim.set_steric_strength(args.eps0 * (k + 1) / n_ramp)
        sim.step()
    print(f"{n} steps at dt = {args.dt:g}: closest approach {sim.last_steric_distance / net.radius:.3f} a "
          f"at the end ({sim.min_steric_distance / net.radius:.3f} a over the relaxation)")
    dataclasses.replace(net, positions=sim.positions).save(args.out)


if __name__ == "__main__":
    main()
