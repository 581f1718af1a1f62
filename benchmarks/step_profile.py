"""Where the time of one network shear step goes (prints a table).

Builds the simulation exactly as ``fibrenet shear`` does, at the workflow's
settings (BDF2, dt = 2e-3, implicit links, K_c = 800, l_p/l = 10), warms up,
then profiles a block of steps with cProfile and prints the wall time per
step of every kernel (numba kernels show up as single calls).

    NUMBA_NUM_THREADS=1 python benchmarks/step_profile.py NETWORK.nc [--steps 300]
        [--eps0 10]     # implicit sterics, ramped up over the warm-up
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time

import numba
import numpy as np

from fibrenet.dynamics.flow import OscillatoryShear
from fibrenet.networks.network import Network
from fibrenet.dynamics.simulation import Mobility, Simulation, Sterics


def build(network_path, dt=2e-3, ei=6.557, amplitude=1.0, eps0=0.0):
    net = Network.load(network_path)
    links = {"fibres": net.link_fibres, "sites": net.link_sites, "shifts": net.link_shifts,
             "rest_lengths": net.rest_lengths}
    return Simulation(net.positions, radius=net.radius,
                      bending_stiffness=np.full(net.positions.shape[0], ei), dt=dt,
                      flow=OscillatoryShear(amplitude), mobility=Mobility(True, 0.1, 1.0),
                      length=net.length, volume=net.box ** 3, n_uniform=net.n_uniform,
                      links=links, crosslink_stiffness=800.0, box=net.box,
                      link_scheme="implicit", time_scheme="bdf2",
                      sterics=Sterics(eps0) if eps0 > 0 else None)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("network")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--top", type=int, default=14)
    ap.add_argument("--eps0", type=float, default=0.0, help="steric strength (0: no sterics)")
    ap.add_argument("--amplitude", type=float, default=1.0)
    args = ap.parse_args()
    sim = build(args.network, eps0=args.eps0, amplitude=args.amplitude)
    for k in range(50):  # compile, ramp the sterics up, leave the start-up transient
        if args.eps0 > 0:
            sim.set_steric_strength(args.eps0 * min(1.0, (k + 1) / 40))
        sim.step()
    t0 = time.perf_counter()
    for _ in range(args.steps):
        sim.step()
    wall = (time.perf_counter() - t0) / args.steps
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(args.steps):
        sim.step()
    prof.disable()
    print(f"# {sim.n_fibres} fibres, numba threads {numba.get_num_threads()}: "
          f"{wall * 1e3:.2f} ms per step unprofiled, "
          f"{sim.mean_solver_iterations:.1f} PCG iterations per step"
          + (f", {sim.last_contact_count} contacts" if args.eps0 > 0 else ""))
    st = pstats.Stats(prof)
    rows = sorted(st.stats.items(), key=lambda kv: -kv[1][2])[:args.top]
    print(f"{'ms/step (self)':>15} {'ms/step (cum)':>14}  function")
    for (file, line, name), (cc, nc, tt, ct, callers) in rows:
        print(f"{tt / args.steps * 1e3:>15.3f} {ct / args.steps * 1e3:>14.3f}  "
              f"{name} ({file.split('/')[-1]}:{line})")


if __name__ == "__main__":
    main()
