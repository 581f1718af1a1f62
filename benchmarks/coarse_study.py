"""Preconditioners of the coupled solve with implicit sterics: PCG iterations and cost.

On a network file (the generated seed-1 network of the workflow), with the
workflow's shear settings (BDF2, dt = 2e-3, implicit links K_c = 800,
implicit steric contacts), first relax ``--relax-steps`` at zero strain with
eps0 = ``--relax-eps0``, then start one simulation per preconditioner
(``--variants``, name:coarse_modes[:coarse_refresh[:linearise[:eps0]]],
linearise the contacts' linearisation point of `fibrenet.Sterics`,
"current" unless given, eps0 the steric strength of that variant, 0 for
none, ``--eps0`` unless given) from the relaxed positions and shear them
at ``--amplitude`` with eps0 = ``--eps0``.  The simulations advance in
interleaved blocks of ``--block`` steps (so the machine's load drifts hit
all alike); after ``--warmup`` steps, ``--steps`` steps are counted.

Prints per variant the mean PCG iterations per step (deterministic), the
median over blocks of the wall time per step, its ratio to the first
variant's (block by block), and the final shear stress (all variants solve
the same equations to the solver tolerance).

    NUMBA_NUM_THREADS=1 python benchmarks/coarse_study.py NETWORK.nc --amplitude 1
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import fibrenet
from fibrenet.networks.network import Network


def main():
    p = argparse.ArgumentParser()
    p.add_argument("network")
    p.add_argument("--amplitude", type=float, default=1.0)
    p.add_argument("--eps0", type=float, default=10.0)
    p.add_argument("--relax-eps0", type=float, default=1.0)
    p.add_argument("--relax-steps", type=int, default=50)
    p.add_argument("--dt", type=float, default=2e-3)
    p.add_argument("--warmup", type=int, default=10)
    p.add_argument("--steps", type=int, default=100)
    p.add_argument("--block", type=int, default=10)
    p.add_argument("--rtol", type=float, default=None, help="solver rtol (default: Simulation's)")
    p.add_argument("--variants", nargs="+",
                   default=["block_jacobi:6", "additive:3", "additive:6", "deflated:6"])
    args = p.parse_args()
    net = Network.load(args.network)
    links = {"fibres": net.link_fibres, "sites": net.link_sites, "shifts": net.link_shifts,
             "rest_lengths": net.rest_lengths}

    def make(flow, positions, eps0, pc="block_jacobi", modes=6, refresh=0, lin="current"):
        return fibrenet.Simulation(
            positions, radius=net.radius, bending_stiffness=np.full(net.n_fibres, 6.557),
            dt=args.dt, flow=flow, length=net.length, volume=net.box ** 3,
            n_uniform=net.n_uniform, links=links, crosslink_stiffness=800.0, box=net.box,
            link_scheme="implicit", time_scheme="bdf2", solver_rtol=args.rtol,
            sterics=fibrenet.Sterics(eps0, linearise=lin) if eps0 > 0 else None,
            preconditioner=pc, coarse_modes=modes, coarse_refresh=refresh)

    X = net.positions
    if args.relax_steps:
        sim = make(fibrenet.NoFlow(), X, args.relax_eps0)
        for _ in range(args.relax_steps):
            sim.step()
        X = sim.positions
    sims = []
    for v in args.variants:
        name, modes, *refresh = v.split(":")
        eps0 = float(refresh[2]) if len(refresh) > 2 else args.eps0
        sims.append(make(fibrenet.OscillatoryShear(args.amplitude), X, eps0, name,
                         int(modes), int(refresh[0]) if refresh else 0,
                         refresh[1] if len(refresh) > 1 else "current"))
    for s in sims:
        for _ in range(args.warmup):
            s.step()
        s.solver.iterations = s.solver.solves = s.solver.factorisations = 0
    times = np.zeros((len(sims), args.steps // args.block))
    contacts = np.zeros(len(sims))
    stress = [None] * len(sims)
    for b in range(times.shape[1]):
        for i, s in enumerate(sims):
            t0 = time.perf_counter()
            for _ in range(args.block):
                fs, other = s.step()
                contacts[i] += s.last_contact_count
            times[i, b] = (time.perf_counter() - t0) / args.block
            stress[i] = fs.sum(axis=0)[:, 0, 1].sum() + other[..., 0, 1].sum()
    print(f"# {args.network}: gamma_0 {args.amplitude}, eps0 {args.eps0}, dt {args.dt}, "
          f"rtol {sims[0].solver_rtol:.1e}, {args.steps} steps after {args.warmup}, "
          f"blocks of {args.block}")
    print("| preconditioner | linearise | eps0 | coarse modes | refresh above its | factorisations / step "
          "| coupled solves / step | PCG its / step | ms / step (median) "
          "| ratio to first (median of blocks) | contacts / step | sigma_xy at end |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for i, (v, s) in enumerate(zip(args.variants, sims)):
        name, modes, *refresh = v.split(":")
        two = name != "block_jacobi"
        lin = refresh[1] if len(refresh) > 1 else "current"
        eps0 = float(refresh[2]) if len(refresh) > 2 else args.eps0
        print(f"| {name} | {lin} | {eps0:g} | {modes if two else '-'} | {(refresh[0] if refresh else 0) if two else '-'} | "
              f"{s.coarse_factorisations / args.steps:.2f} | "
              f"{s.solver_solves / args.steps:.0f} | "
              f"{s.solver_iterations / args.steps:.2f} | {np.median(times[i]) * 1e3:.1f} | "
              f"{np.median(times[i] / times[0]):.3f} | {contacts[i] / args.steps:.0f} | "
              f"{stress[i]:.10g} |", flush=True)


if __name__ == "__main__":
    main()
