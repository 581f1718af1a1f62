"""fibrenet on the problem that SlenderBody's CPU timing script solves, for side-by-side ratios.

The problem (the same fibres and links as the timing script of the CPU build
of Maxian's SlenderBody, an external code; it is built and run outside this
repository): 300 straight fibres of length 1 drawn one after another with
``numpy.random.seed(1)`` (u = 1 - 2 r, w = 2 pi r, tangent
(sqrt(1-u^2) cos w, sqrt(1-u^2) sin w, u), then the midpoint L_d r for each
axis), periodic box L_d = 1.5, eps = a/l = 0.008, EI = 0.01, mu = 1,
oscillatory shear gamma_0 = 0.1 at f = 1, backward Euler, dt = 1e-3, no
inter-fibre hydrodynamics, no sterics.  Links: 10 uniform sites per fibre
(s = 0 ... l), every pair of sites on different fibres closer than 0.1 at
t = 0 is a candidate, visited in lexicographic order of the global site
indices and accepted when neither site has a link yet; permanent springs
K_c = 10, rest length 0.02.  Mobility: local slender-body drag (delta = 0.1)
plus the intra-fibre finite part.

Prints the number of links (1195 at N = 12 for the default problem) and
microseconds per fibre-step of ``Simulation.step`` (total over the timed
steps and the median step), one line per N.

    NUMBA_NUM_THREADS=1 python benchmarks/slenderbody_problem.py --n-tangent 9 12
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np
from scipy.spatial import cKDTree

import fibrenet
from fibrenet.core.chebyshev import discretisation
from fibrenet.core.periodic import minimum_image


def problem(n_fibres=300, box=1.5, n_tangent=12, n_sites=10, cut=0.1, seed=1):
    """Positions and link table of the benchmark problem."""
    np.random.seed(seed)
    tangents = np.zeros((n_fibres, 3))
    mids = np.zeros((n_fibres, 3))
    for f in range(n_fibres):  # the draw order of SlenderBody's DiscretizedFiber.initFib
        u = 1 - 2 * np.random.rand()
        v = np.sqrt(1 - u * u)
        w = 2 * np.pi * np.random.rand()
        tangents[f] = v * np.cos(w), v * np.sin(w), u
        mids[f] = box * np.random.rand(3)
    X = fibrenet.straight_fibres(mids, tangents, n_tangent=n_tangent)
    disc = discretisation(n_tangent, n_sites, 1.0)
    sites = np.matmul(disc.R_uniform, X).reshape(-1, 3)
    wrapped = np.mod(sites, box)
    wrapped[wrapped >= box] = 0.0
    pairs = np.sort(cKDTree(wrapped, boxsize=box).query_pairs(cut, output_type="ndarray"), axis=1)
    dr, shifts = minimum_image(sites[pairs[:, 0]] - sites[pairs[:, 1]], box, 0.0)
    keep = (np.linalg.norm(dr, axis=1) < cut) & (pairs[:, 0] // n_sites != pairs[:, 1] // n_sites)
    pairs, shifts = pairs[keep], shifts[keep]
    order = np.lexsort((pairs[:, 1], pairs[:, 0]))
    used = np.zeros(n_fibres * n_sites, dtype=bool)
    chosen = []
    for k in order:
        i, j = pairs[k]
        if not used[i] and not used[j]:
            used[i] = used[j] = True
            chosen.append(k)
    pairs, shifts = pairs[chosen], shifts[chosen]
    links = {"fibres": pairs // n_sites, "sites": pairs % n_sites, "shifts": shifts,
             "rest_lengths": np.full(len(pairs), 0.02)}
    return X, links


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n-tangent", type=int, nargs="+", default=[12])
    p.add_argument("--steps", type=int, default=150)
    p.add_argument("--warmup", type=int, default=5)
    p.add_argument("--link-scheme", default="explicit", choices=["explicit", "implicit"])
    args = p.parse_args()
    import numba
    print(f"# {platform.machine()} {platform.processor()}, numba {numba.__version__}, "
          f"{numba.get_num_threads()} thread(s), {args.link_scheme} links, backward Euler")
    for n in args.n_tangent:
        X, links = problem(n_tangent=n)
        sim = fibrenet.Simulation(
            X, radius=0.008, bending_stiffness=0.01, dt=1e-3, box=1.5,
            flow=fibrenet.OscillatoryShear(0.1), mobility=fibrenet.Mobility(delta=0.1),
            links=links, crosslink_stiffness=10.0, n_uniform=10,
            link_scheme=args.link_scheme, time_scheme="backward_euler")
        for _ in range(args.warmup):
            sim.step()
        wall = np.zeros(args.steps)
        for i in range(args.steps):
            t0 = time.perf_counter()
            sim.step()
            wall[i] = time.perf_counter() - t0
        nf = X.shape[0]
        print(f"N = {n:2d}: {len(links['fibres'])} links, {wall.sum() / (nf * args.steps) * 1e6:.1f} "
              f"us per fibre-step (median step {np.median(wall) / nf * 1e6:.1f})", flush=True)


if __name__ == "__main__":
    main()
