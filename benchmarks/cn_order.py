"""Convergence order of the time schemes on a small sheared network, by mechanism.

A random cross-linked network (``random_network(--n, box=--box, link_cutoff=0.1,
rest_length="initial", seed=--seed)``, K_c = 800, EI = 6.557, finite part on,
sterics off) in oscillatory shear for ``--cycles`` cycles.  Each ``--dts`` run is
compared with a reference run at ``--ref`` (its own link/time scheme): sigma_xy
over the last cycle (relative L2, the reference interpolated by a cubic spline
to the compared run's sample times; every step is sampled), split into the
constraint, bending and cross-linker contributions (each relative to the total),
and the max node-position difference at the final time.  Ratios per halving of
dt: ~4 is second order.

    NUMBA_NUM_THREADS=1 python benchmarks/cn_order.py            # ~4 min on one core

Use ``--cycles`` >= 2: with one cycle the "last cycle" includes the first step,
whose stress is first order (no history for the extrapolated midpoint).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.interpolate import CubicSpline

import fibrenet
from fibrenet.networks.random import random_network


def run(net, dt, links, time_scheme, amplitude, cycles):
    sim = fibrenet.Simulation(net.positions, radius=net.radius, bending_stiffness=6.557, dt=dt,
                              flow=fibrenet.OscillatoryShear(amplitude), length=net.length,
                              volume=net.box ** 3, n_uniform=net.n_uniform, links=net.links,
                              crosslink_stiffness=800.0, box=net.box, link_scheme=links,
                              time_scheme=time_scheme, sample_interval=dt)
    wall = time.perf_counter()
    ds = sim.advance(cycles)
    return dict(t=ds.time.values, s=ds.stress_by_mechanism.values[:, :, :, 0, 1].sum(axis=1),
                X=sim.positions, mech=sim.mechanisms, wall=time.perf_counter() - wall)


def errors(run_, ref):
    t = run_["t"]
    last = t > t[-1] - 1.0
    b = CubicSpline(ref["t"], ref["s"])(t[last])
    a = run_["s"][last]
    scale = np.sqrt(np.mean(b.sum(axis=1) ** 2))
    out = [np.sqrt(np.mean((a.sum(axis=1) - b.sum(axis=1)) ** 2)) / scale]
    out += [np.sqrt(np.mean((a[:, m] - b[:, m]) ** 2)) / scale for m in range(a.shape[1])]
    return out + [np.abs(run_["X"] - ref["X"]).max()]


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--n", type=int, default=60)
    p.add_argument("--box", type=float, default=1.0)
    p.add_argument("--n-tangent", type=int, default=10)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--amplitude", type=float, default=1.0)
    p.add_argument("--cycles", type=float, default=2.0)
    p.add_argument("--dts", type=float, nargs="+", default=[2e-3, 1e-3, 5e-4, 2.5e-4])
    p.add_argument("--ref", type=float, default=3.125e-5)
    p.add_argument("--links", default="implicit")
    p.add_argument("--time-scheme", default="crank_nicolson")
    p.add_argument("--ref-links", default=None, help="default: --links")
    p.add_argument("--ref-time-scheme", default=None, help="default: --time-scheme")
    a = p.parse_args()
    net = random_network(a.n, box=a.box, n_tangent=a.n_tangent, n_uniform=3, seed=a.seed,
                         link_cutoff=0.1, rest_length="initial")
    print(f"{a.n} fibres, {net.n_links} links "
          f"({np.count_nonzero(net.link_shifts[:, 1])} across the gradient boundary)")
    ref_links, ref_ts = a.ref_links or a.links, a.ref_time_scheme or a.time_scheme
    ref = run(net, a.ref, ref_links, ref_ts, a.amplitude, a.cycles)
    print(f"reference {ref_links}/{ref_ts} dt = {a.ref:g} ({ref['wall']:.0f} s)")
    head = ["total"] + list(ref["mech"]) + ["positions"]
    print(f"{a.links}/{a.time_scheme}: sigma_xy error by mechanism (relative to the total)")
    print("| dt | " + " | ".join(head) + " | ratios | wall s |")
    print("|---" * (len(head) + 3) + "|")
    prev = None
    for dt in a.dts:
        r = run(net, dt, a.links, a.time_scheme, a.amplitude, a.cycles)
        e = errors(r, ref)
        ratios = " ".join(f"{x / y:.2f}" for x, y in zip(prev, e)) if prev else "-"
        print(f"| {dt:g} | " + " | ".join(f"{x:.3e}" for x in e) + f" | {ratios} | "
              f"{r['wall']:.0f} |", flush=True)
        prev = e


if __name__ == "__main__":
    main()
