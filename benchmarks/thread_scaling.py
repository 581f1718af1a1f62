"""Two threads against one on the same network steps (prints a table).

Runs the workflow's shear step (BDF2, dt = 2e-3, implicit links K_c = 800,
l_p/l = 10; implicit steric contacts at ``--eps0``, 0 for none) on a network
file, twice from one relaxed state: one simulation always on one numba
thread, the other on ``--threads`` threads (`numba.set_num_threads`). The
results do not depend on the thread count, so both take bitwise the same
steps: each block of ``--block`` steps is the same work on both, and the
blocks alternate between them so that drifts of the machine's speed hit both
alike. Prints per amplitude the median over blocks of the ms per step on each
thread count, the median of the per-block speed-ups, and whether the two
final states are bitwise equal.

    NUMBA_NUM_THREADS=2 python benchmarks/thread_scaling.py NETWORK.nc \\
        [--amplitudes 1 0.05] [--eps0 10 0] [--steps 100] [--block 10]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numba
import numpy as np

import fibrenet
from fibrenet.networks.network import Network


def main():
    p = argparse.ArgumentParser()
    p.add_argument("network")
    p.add_argument("--amplitudes", type=float, nargs="+", default=[1.0, 0.05])
    p.add_argument("--eps0", type=float, nargs="+", default=[10.0, 0.0])
    p.add_argument("--relax-steps", type=int, default=50)
    p.add_argument("--warmup", type=int, default=10)
    p.add_argument("--steps", type=int, default=100)
    p.add_argument("--block", type=int, default=10)
    p.add_argument("--threads", type=int, default=2)
    args = p.parse_args()
    if numba.config.NUMBA_NUM_THREADS < args.threads:
        raise SystemExit(f"set NUMBA_NUM_THREADS >= {args.threads}")
    net = Network.load(args.network)
    links = {"fibres": net.link_fibres, "sites": net.link_sites, "shifts": net.link_shifts,
             "rest_lengths": net.rest_lengths}

    def make(flow, X, eps0):
        return fibrenet.Simulation(
            X, radius=net.radius, bending_stiffness=np.full(net.n_fibres, 6.557), dt=2e-3,
            flow=flow, length=net.length, volume=net.box ** 3, n_uniform=net.n_uniform,
            links=links, crosslink_stiffness=800.0, box=net.box, link_scheme="implicit",
            time_scheme="bdf2", sterics=fibrenet.Sterics(eps0) if eps0 > 0 else None)

    print(f"# {args.network}: {net.n_fibres} fibres, N = {net.positions.shape[1] - 1}, "
          f"{net.n_links} links; {args.steps} steps after {args.warmup} in blocks of "
          f"{args.block}; {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} CPUs, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    print(f"| gamma_0 | eps0 | ms / step, 1 thread | ms / step, {args.threads} threads "
          "| speed-up (median of blocks) | speed-up range | same bits |")
    print("|---:|---:|---:|---:|---:|---:|---|")
    for eps0 in args.eps0:
        numba.set_num_threads(1)
        X = net.positions
        if args.relax_steps:
            relax = make(fibrenet.NoFlow(), X, 1.0 if eps0 > 0 else 0.0)
            for _ in range(args.relax_steps):
                relax.step()
            X = relax.positions
        for amp in args.amplitudes:
            sims = [make(fibrenet.OscillatoryShear(amp), X, eps0) for _ in range(2)]
            counts = [1, args.threads]
            for s, n in zip(sims, counts):
                numba.set_num_threads(n)
                for _ in range(args.warmup):
                    s.step()
            times = np.zeros((2, args.steps // args.block))
            for b in range(times.shape[1]):
                for i in ((0, 1) if b % 2 == 0 else (1, 0)):
                    numba.set_num_threads(counts[i])
                    t0 = time.perf_counter()
                    for _ in range(args.block):
                        sims[i].step()
                    times[i, b] = (time.perf_counter() - t0) / args.block
            ratio = times[0] / times[1]
            same = np.array_equal(sims[0].positions, sims[1].positions)
            print(f"| {amp:g} | {eps0:g} | {np.median(times[0]) * 1e3:.2f} | "
                  f"{np.median(times[1]) * 1e3:.2f} | {np.median(ratio):.2f} | "
                  f"{ratio.min():.2f}-{ratio.max():.2f} | {'yes' if same else 'NO'} |",
                  flush=True)


if __name__ == "__main__":
    main()
