"""Cost and convergence of the coupled step with inter-fibre hydrodynamics
(prints a table).

A network (a file, or `random_network(n, box=1.5, n_tangent=9, seed=5,
link_cutoff, clearance)` for ``--random n [--cutoff 0.1] [--clearance 0]``;
``--cutoff 0`` gives free fibres) at the workflow's settings (BDF2,
dt = 2e-3, implicit links, K_c = 800, finite part, l_p/l = 10, flow x) is
sheared with the local model for ``--warmup`` steps; then ``--steps`` steps
are taken from that state with `Simulation(hydrodynamics=Hydrodynamics(tol,
rtol))`, the first from u_I = 0, the others from the previous step's u_I.
For each step: GMRES iterations, wall time, the time in the Ewald
sums and in the local steps, the relative residual reached, the range of the
Ritz values of I - J (eigenvalue estimates of the system GMRES solves) and
the rms of the coupled u_I against the local non-affine velocity.  A local
step alone is timed in the same process for the ratio.

    NUMBA_NUM_THREADS=1 python benchmarks/hydro_coupled.py [NETWORK.nc | --random N] \\
        [--amplitude 1] [--warmup 20] [--steps 3] [--tol 1e-3] [--rtol 1e-3] [--max-iter 200]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fibrenet.dynamics.hydrodynamics import Hydrodynamics
from fibrenet.dynamics.options import FibreBlowUp
from fibrenet.networks.network import Network
from fibrenet.networks.random import random_network
from hydro_estimate import build


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("network", nargs="?")
    ap.add_argument("--random", type=int)
    ap.add_argument("--cutoff", type=float, default=0.1, help="link cutoff of --random")
    ap.add_argument("--clearance", type=float, default=0.0, help="clearance of --random")
    ap.add_argument("--amplitude", type=float, default=1.0)
    ap.add_argument("--warmup", type=int, default=20)
    ap.add_argument("--steps", type=int, default=3)
    ap.add_argument("--tol", type=float, default=1e-3)
    ap.add_argument("--rtol", type=float, default=1e-3)
    ap.add_argument("--max-iter", type=int, default=200)
    ap.add_argument("--radius", type=float,
                    help="blob radius of the inter-fibre sum (default twice the fibre radius)")
    args = ap.parse_args()
    if args.random:
        net = random_network(args.random, box=1.5, n_tangent=9, seed=5,
                             link_cutoff=args.cutoff, clearance=args.clearance)
        name = f"random {args.random} (clearance {args.clearance})"
    else:
        net = Network.load(args.network)
        name = args.network
    local = build(net, args.amplitude)
    for _ in range(args.warmup):
        local.step()
    state = local.get_state()
    t0 = time.perf_counter()
    for _ in range(5):
        local.set_state(state)
        local.step()
    t_local = (time.perf_counter() - t0) / 5
    V = local.last_velocity.copy()
    X = local.positions
    V[..., 0] -= local.flow.strain_rate(local.time) * X[..., 1]
    v_rms = np.sqrt(np.mean(np.sum(V ** 2, axis=-1)))
    sim = build(net, args.amplitude,
                hydrodynamics=Hydrodynamics(tol=args.tol, rtol=args.rtol,
                                            max_iter=args.max_iter, radius=args.radius))
    print(f"# {name}: {net.n_fibres} fibres, {len(net.link_fibres)} links, gamma_0 = "
          f"{args.amplitude}, Ewald tol {args.tol}, GMRES rtol {args.rtol}, blob radius "
          f"{sim.hydrodynamics.radius}; local step "
          f"{t_local * 1e3:.1f} ms")
    print("| step | GMRES its | wall s | Ewald s | local s | ratio to a local step | "
          "residual | Ritz values of I - J (min..max of the real parts) | rms u_I / rms V |")
    print("|---:|---:|---:|---:|---:|---:|---:|---|---:|")
    sim.set_state(state)
    for k in range(args.steps):
        hs = sim.hydrodynamics
        its0, e0, l0 = hs.gmres_iterations, hs.ewald_seconds, hs.local_seconds
        t0 = time.perf_counter()
        ok = True
        try:
            sim.step()
        except FibreBlowUp as exc:
            ok = False
            print(f"# step {k}: {exc}")
        wall = time.perf_counter() - t0
        ritz = np.linalg.eigvals(hs.last_hessenberg[:-1]) if hs.last_hessenberg.size else []
        rr = f"{min(ritz.real):.3g}..{max(ritz.real):.3g}" if len(ritz) else "-"
        u = hs.last_induced
        print(f"| {k} | {hs.gmres_iterations - its0}{'' if ok else ' (not converged)'} | "
              f"{wall:.2f} | {hs.ewald_seconds - e0:.2f} | {hs.local_seconds - l0:.2f} | "
              f"{wall / t_local:.0f} | {hs.last_residual:.1e} | {rr} | "
              f"{np.sqrt(np.mean(np.sum(u ** 2, axis=-1))) / v_rms:.2f} |", flush=True)
        if not ok:
            break


if __name__ == "__main__":
    main()
