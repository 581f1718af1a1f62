"""BDF2 against backward Euler: order on a smooth network, robustness on a built one.

Two measurements (docs/validation.md), implicit links, gamma_0 = 1:

1. ``random_network(20, box=0.7, n_tangent=8, seed=1)`` (straight fibres,
   links at rest), 0.5 time units: relative L2 error of sigma_xy (after
   t = 0.1) and max position error at t = 0.5, each scheme against itself
   at dt = 1.25e-4.
2. The default generated network of ``fibrenet generate`` at test size (40
   fibres, box 1.1, seed 1: rough thermal fibres, prestressed links):
   max node-position error every 0.05 time units up to t = 0.4 against
   BDF2 at dt = 2.5e-5.

    NUMBA_NUM_THREADS=1 python benchmarks/bdf2_study.py [--built-only]   # ~6 min, one core
"""

from __future__ import annotations

import logging
import tempfile
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

import fibrenet
from fibrenet.dynamics.flow import OscillatoryShear
from fibrenet.networks.generate import GenerateConfig, generate_network
from fibrenet.networks.random import random_network
from fibrenet.dynamics.simulation import FibreBlowUp, Mobility, Simulation


def smooth_network_order():
    net = random_network(20, box=0.7, n_tangent=8, seed=1, link_cutoff=0.1,
                         rest_length="initial")

    def run(dt, scheme):
        sim = fibrenet.Simulation(net.positions, radius=0.008, bending_stiffness=6.557, dt=dt,
                                  links=net.links, crosslink_stiffness=800.0, box=net.box,
                                  volume=net.box ** 3, link_scheme="implicit",
                                  time_scheme=scheme, flow=OscillatoryShear(1.0),
                                  sample_interval=dt)
        ds = sim.advance(0.5)
        return ds.time.values, ds.stress.values[:, 0, 1], sim.positions

    print("## smooth random network, 20 fibres: error against the same scheme at dt = 1.25e-4")
    print("| scheme | dt | rel. L2 sigma_xy | max position error |")
    print("|---|---:|---:|---:|")
    for scheme in ("backward_euler", "bdf2", "crank_nicolson"):
        tr, sr, Xr = run(1.25e-4, scheme)
        for dt in (2e-3, 1e-3, 5e-4):
            t, s, X = run(dt, scheme)
            keep = t > 0.1
            ref = CubicSpline(tr, sr)(t[keep])
            e = np.sqrt(np.mean((s[keep] - ref) ** 2)) / np.sqrt(np.mean(ref ** 2))
            print(f"| {scheme} | {dt:g} | {e:.2e} | {np.abs(X - Xr).max():.2e} |", flush=True)


def built_network_robustness(folder):
    cfg = GenerateConfig(n_fibres=40, box=1.1, t_min=0.2, window=0.1, t_max=2.0)
    net, _ = generate_network(cfg, seed=1, out=Path(folder) / "net.nc")
    links = {"fibres": net.link_fibres, "sites": net.link_sites, "shifts": net.link_shifts,
             "rest_lengths": net.rest_lengths}
    t_end, every = 0.4, 0.05

    def run(scheme, dt):
        sim = Simulation(net.positions, radius=0.008, bending_stiffness=6.557, dt=dt,
                         flow=OscillatoryShear(1.0, 1.0), mobility=Mobility(finite_part=True),
                         volume=cfg.box ** 3, links=links, crosslink_stiffness=800.0,
                         box=cfg.box, link_scheme="implicit", time_scheme=scheme)
        snaps = []
        per = int(round(every / dt))
        for k in range(int(round(t_end / dt))):
            sim.step()
            if (k + 1) % per == 0:
                snaps.append(sim.positions.copy())
        return np.array(snaps)

    ref = run("bdf2", 2.5e-5)
    times = np.arange(1, len(ref) + 1) * every
    print("\n## generated network, 40 fibres: max position error against BDF2 at dt = 2.5e-5")
    print("| scheme | dt | " + " | ".join(f"t = {t:.2f}" for t in times) + " |")
    print("|---|---:|" + "---:|" * len(times))
    for scheme, dt in (("bdf2", 5e-5), ("bdf2", 1e-4), ("bdf2", 2e-4), ("bdf2", 1e-3),
                       ("backward_euler", 5e-5), ("backward_euler", 2e-4),
                       ("backward_euler", 1e-3), ("crank_nicolson", 2e-4),
                       ("crank_nicolson", 1e-3)):
        try:
            X = run(scheme, dt)
        except FibreBlowUp as exc:
            print(f"| {scheme} | {dt:g} | blew up: {exc} |")
            continue
        err = np.abs(X - ref).max(axis=(1, 2, 3))
        print(f"| {scheme} | {dt:g} | " + " | ".join(f"{e:.1e}" for e in err) + " |", flush=True)


def main():
    import sys

    logging.basicConfig(level=logging.WARNING)
    if "--built-only" not in sys.argv:
        smooth_network_order()
    with tempfile.TemporaryDirectory() as folder:
        built_network_robustness(folder)


if __name__ == "__main__":
    main()
