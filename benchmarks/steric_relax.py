"""Implicit sterics on a generated network: relaxation at zero strain, then shear.

Loads a network file, switches on implicit sterics (contacts in the coupled
solve with the implicit links, BDF2), relaxes it at zero strain for
``--relax`` time units, then shears it at ``--amplitude`` for ``--cycles``;
prints, every ``--every`` steps, the closest approach of steric quadrature
points of different fibres (in units of a), the number of contacts, PCG
iterations and wall time per step (docs/decisions.md D19), and how often
the steric pair list had to be searched again (``--skin``).

    NUMBA_NUM_THREADS=1 python benchmarks/steric_relax.py NETWORK.nc --eps0 1
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import fibrenet
from fibrenet.core.sterics import steric_grid
from fibrenet.networks.network import Network


def close_fibre_pairs(X, disc, box, radius, within):
    """Closest approach per pair of fibres closer than ``within`` (on the steric
    grid, unsheared box: call at zero strain); returns (n pairs, n linked
    pairs among them, their distances) with ``linked`` a set of fibre pairs."""
    from scipy.spatial import cKDTree

    E, _ = steric_grid(disc, radius)
    n_pts = E.shape[0]
    P = np.matmul(E, X).reshape(-1, 3) % box
    pr = cKDTree(P, boxsize=box).query_pairs(within, output_type="ndarray")
    fi, fj = pr[:, 0] // n_pts, pr[:, 1] // n_pts
    keep = fi != fj
    pr, fi, fj = pr[keep], fi[keep], fj[keep]
    r = (P[pr[:, 0]] - P[pr[:, 1]] + box / 2) % box - box / 2
    d = np.linalg.norm(r, axis=1)
    best = {}
    for k in np.argsort(d):
        best.setdefault((min(fi[k], fj[k]), max(fi[k], fj[k])), d[k])
    return best


def main():
    p = argparse.ArgumentParser()
    p.add_argument("network")
    p.add_argument("--eps0", type=float, default=1.0)
    p.add_argument("--relax-eps0", type=float, default=None,
                   help="eps0 of the relaxation (default: --eps0)")
    p.add_argument("--scheme", default="implicit", choices=["implicit", "explicit"])
    p.add_argument("--dt", type=float, default=2e-3)
    p.add_argument("--relax", type=float, default=0.1)
    p.add_argument("--amplitude", type=float, default=1.0)
    p.add_argument("--cycles", type=float, default=1.0)
    p.add_argument("--every", type=int, default=25)
    p.add_argument("--skin", type=float, default=2.0,
                   help="steric pair-list skin in units of delta (fibrenet.Sterics.skin)")
    p.add_argument("--ei", type=float, default=6.557)
    p.add_argument("--time-scheme", default="bdf2",
                   choices=["bdf2", "backward_euler", "crank_nicolson"])
    args = p.parse_args()
    net = Network.load(args.network)
    a = net.radius
    links = {"fibres": net.link_fibres, "sites": net.link_sites, "shifts": net.link_shifts,
             "rest_lengths": net.rest_lengths}

    def make(flow, positions, eps0):
        return fibrenet.Simulation(
            positions, radius=a, bending_stiffness=np.full(net.n_fibres, args.ei), dt=args.dt,
            flow=flow, length=net.length, volume=net.box ** 3, n_uniform=net.n_uniform,
            links=links, crosslink_stiffness=800.0, box=net.box, link_scheme="implicit",
            time_scheme=args.time_scheme, sterics=fibrenet.Sterics(eps0, scheme=args.scheme, skin=args.skin))

    relax_eps0 = args.eps0 if args.relax_eps0 is None else args.relax_eps0
    print(f"# eps0 {args.eps0} (relaxation {relax_eps0}), scheme {args.scheme}, "
          f"{args.time_scheme}, "
          f"dt {args.dt}, network {args.network}")
    print("phase  time  strain  min_dist/a(step)  min_dist/a(so far)  contacts  its  ms/step  "
          "|sigma_xy|")
    phases = [("relax", fibrenet.NoFlow(), args.relax, relax_eps0),
              ("shear", fibrenet.OscillatoryShear(args.amplitude), args.cycles, args.eps0)]
    X = net.positions
    linked = set(map(tuple, np.sort(net.link_fibres, axis=1)))
    for w in (1.0, 2.0):
        best = close_fibre_pairs(X, net.discretisation, net.box, a, w * a)
        print(f"# start: {len(best)} fibre pairs closer than {w:g} a "
              f"({sum(k in linked for k in best)} of them linked)", flush=True)
    for name, flow, duration, eps0 in phases:
        if duration <= 0:
            continue
        sim = make(flow, X, eps0)
        n_steps = int(round(duration / args.dt))
        t_wall = t_phase = time.perf_counter()
        per_step = np.empty(n_steps)
        for k in range(1, n_steps + 1):
            fs, other = sim.step()
            per_step[k - 1] = sim.last_steric_distance / a
            if k % args.every == 0 or k == n_steps:
                ms = (time.perf_counter() - t_wall) / args.every * 1e3
                t_wall = time.perf_counter()
                sig = fs.sum(axis=0)[:, 0, 1].sum() + other[..., 0, 1].sum()
                print(f"{name}  {sim.time:.4f}  {sim.strain:+.3f}  "
                      f"{sim.last_steric_distance / a:.3f}  {sim.min_steric_distance / a:.3f}  "
                      f"{sim.last_contact_count}  {sim.mean_solver_iterations:.1f}  {ms:.1f}  "
                      f"{abs(sig):.4g}", flush=True)
        X = sim.positions
        q = np.quantile(per_step, [0.0, 0.01, 0.1, 0.5])
        print(f"# {name}: {n_steps} steps, {time.perf_counter() - t_phase:.1f} s; closest "
              f"approach per step / a: min {q[0]:.3f}, 1% {q[1]:.3f}, 10% {q[2]:.3f}, median "
              f"{q[3]:.3f}; steps below 1 a: {np.mean(per_step < 1):.1%}, below 2 a: "
              f"{np.mean(per_step < 2):.1%}; pair-list searches {sim.steric_pairs.builds} "
              f"(skin {args.skin:g} delta)", flush=True)
        if abs(sim.strain) < 1e-9:
            linked = set(map(tuple, np.sort(net.link_fibres, axis=1)))
            for w in (1.0, 2.0):
                best = close_fibre_pairs(X, net.discretisation, net.box, a, w * a)
                n_link = sum(k in linked for k in best)
                print(f"# end of {name}: {len(best)} fibre pairs closer than {w:g} a "
                      f"({n_link} of them linked)", flush=True)


if __name__ == "__main__":
    main()
