"""The parallel steric pair sum on one and two threads (kept pair list).

Loads a network file, and times `steric_forces` with implicit contacts and
a kept pair list (the list is built once, then reused: the call a step
makes while the list stays valid) on 1 and 2 numba threads, in interleaved
rounds; also the pair-sum kernel alone.  Prints the medians over rounds and
the ratio 1 thread / 2 threads (median of the per-round ratios), and checks
that both thread counts give bitwise the same forces.

    python benchmarks/steric_threads.py NETWORK.nc --eps0 10
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np

from fibrenet.core.sterics import StericPairList
from fibrenet.core.sterics import steric_forces
from fibrenet.networks.network import Network


def main():
    p = argparse.ArgumentParser()
    p.add_argument("network")
    p.add_argument("--eps0", type=float, default=10.0)
    p.add_argument("--rounds", type=int, default=15)
    p.add_argument("--calls", type=int, default=10)
    args = p.parse_args()
    net = Network.load(args.network)
    X = net.positions
    d = net.discretisation
    plist = StericPairList(2 * net.radius)

    def call():
        return steric_forces(X, d, net.box, 0.0, net.radius, args.eps0, energy=False,
                             contacts=True, pair_list=plist)

    threads = (1, min(2, numba.config.NUMBA_NUM_THREADS))
    ref = {}
    for t in threads:
        numba.set_num_threads(t)
        for _ in range(3):
            r, con = call()
        ref[t] = (r.forces, r.stress, con.hess)
    same = all(np.array_equal(a, b) for a, b in zip(ref[threads[0]], ref[threads[-1]]))
    times = {t: [] for t in threads}
    for _ in range(args.rounds):
        for t in threads:
            numba.set_num_threads(t)
            t0 = time.perf_counter()
            for _ in range(args.calls):
                call()
            times[t].append((time.perf_counter() - t0) / args.calls * 1e3)
    ratio = np.median(np.array(times[threads[0]]) / np.array(times[threads[-1]]))
    print(f"# {args.network}: {net.n_fibres} fibres, eps0 {args.eps0}, kept list "
          f"(built {plist.builds}x, reused {plist.reuses}x), {len(con.fibres)} contacts; "
          f"bitwise equal on {threads}: {same}")
    for t in threads:
        print(f"threads {t}: steric call {np.median(times[t]):.2f} ms (median of "
              f"{args.rounds} rounds)")
    print(f"ratio 1 thread / {threads[-1]} threads: {ratio:.2f}")


if __name__ == "__main__":
    main()
