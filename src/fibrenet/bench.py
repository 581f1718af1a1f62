"""Benchmark of the core step: microseconds per fibre-step (prints a table).

Not a timed test: run ``fibrenet bench`` on an idle machine and record the
output in docs/performance.md with the machine and thread count.
"""

from __future__ import annotations

import platform
import time

import numpy as np

from .dynamics.flow import OscillatoryShear
from .dynamics.simulation import Mobility, Simulation, straight_fibres


def time_core_step(n_fibres: int, n_tangent: int, finite_part: bool = True,
                   n_steps: int = 20, seed: int = 0, repeats: int = 5) -> float:
    """Wall time per fibre-step (microseconds) of the bare core step: the
    best of ``repeats`` blocks of ``n_steps`` steps.  The best block is the
    code's speed; a shared VM has slow phases of a second or more
    (docs/performance.md), which 3 short blocks did not always escape."""
    rng = np.random.default_rng(seed)
    X = straight_fibres(rng.uniform(0, 1.5, (n_fibres, 3)), rng.normal(size=(n_fibres, 3)),
                        n_tangent=n_tangent)
    sim = Simulation(X, radius=0.008, bending_stiffness=1.311, dt=1e-3,
                     flow=OscillatoryShear(1.0), mobility=Mobility(finite_part=finite_part))
    for _ in range(3):  # compile and warm up
        sim.step()
    best = np.inf
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        for _ in range(n_steps):
            sim.step()
        best = min(best, (time.perf_counter() - t0) / n_steps)
    return best / n_fibres * 1e6


def run(n_tangents=(8, 12, 16), n_fibres=(300, 3000), threads=(1, 2), finite_part=True,
        n_steps=20) -> list[dict]:
    """Print and return the benchmark table."""
    import numba

    rows = []
    print(f"# fibrenet core step, {platform.processor() or platform.machine()}, "
          f"numba {numba.__version__}, finite part {'on' if finite_part else 'off'}")
    print(f"{'N':>4} {'fibres':>7} {'threads':>7} {'us/fibre-step':>14}")
    for n in n_tangents:
        for nf in n_fibres:
            for t in threads:
                numba.set_num_threads(min(t, numba.config.NUMBA_NUM_THREADS))
                us = time_core_step(nf, n, finite_part, n_steps=max(4, n_steps * 300 // nf))
                rows.append(dict(n_tangent=n, n_fibres=nf, threads=numba.get_num_threads(),
                                 us_per_fibre_step=us))
                print(f"{n:>4} {nf:>7} {numba.get_num_threads():>7} {us:>14.1f}", flush=True)
    return rows
