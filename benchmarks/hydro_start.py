"""The GMRES start of the coupled hydrodynamic step: the previous step's
velocity against its linear extrapolation (prints a table).

The network is sheared with the local model at the workflow's settings
(`hydro_estimate.build`: BDF2, dt = 2e-3, implicit links, K_c = 800) for
``--local-cycles`` cycles; from that state ``--steps`` coupled steps are
taken with each start (`Hydrodynamics(start=...)`) after ``--warmup``
coupled steps that are not counted, and optionally with a
tighter GMRES tolerance as the reference.  Per start: GMRES iterations and
Ewald sums per step, wall time, and the largest difference of the shear
stress sigma_xy over the steps from the reference (or from the first start),
relative to the largest |sigma_xy|.

    NUMBA_NUM_THREADS=1 python benchmarks/hydro_start.py NETWORK.nc --amplitude A \\
        [--ei 6.557 [1.311]] [--warmup 30] [--steps 100] [--rtol 1e-2 [3e-3 ...]] [--reference-rtol 1e-4]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fibrenet.dynamics.hydrodynamics import Hydrodynamics
from fibrenet.networks.network import Network
from hydro_estimate import build


def run(net, args, state, start, rtol):
    hyd = Hydrodynamics(tol=args.tol, rtol=rtol, max_iter=100, radius=args.radius, start=start)
    sim = build(net, args.amplitude, ei=args.ei, hydrodynamics=hyd)
    sim.set_state(state)
    hs = sim.hydrodynamics
    for _ in range(args.warmup):
        sim.step()
    hs.gmres_iterations = hs.steps = 0
    sxy = np.empty(args.steps)
    t0 = time.perf_counter()
    for k in range(args.steps):
        fs, other = sim.step()
        sxy[k] = fs.sum(axis=0)[:, 0, 1].sum() + other[..., 0, 1].sum()
    wall = time.perf_counter() - t0
    return sxy, hs.gmres_iterations / hs.steps, (hs.gmres_iterations + hs.steps) / hs.steps, wall


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("network")
    ap.add_argument("--amplitude", type=float, required=True)
    ap.add_argument("--ei", type=float, nargs="+", default=[6.557])
    ap.add_argument("--local-cycles", type=float, default=1.0)
    ap.add_argument("--warmup", type=int, default=30,
                    help="coupled steps before the count (the runs start from u_I = 0)")
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--tol", type=float, default=1e-3)
    ap.add_argument("--rtol", type=float, nargs="+", default=[1e-2],
                    help="GMRES rtol of the compared runs (each start at each)")
    ap.add_argument("--reference-rtol", type=float, default=None)
    ap.add_argument("--radius", type=float, default=0.016)
    args = ap.parse_args()
    net = Network.load(args.network)
    local = build(net, args.amplitude, ei=args.ei)
    local.advance(args.local_cycles)
    state = local.get_state()
    rows = []
    ref = None
    if args.reference_rtol is not None:
        ref = run(net, args, state, "extrapolated", args.reference_rtol)
        rows.append((f"extrapolated, rtol {args.reference_rtol:g} (reference)", *ref[1:]))
    out = {}
    for rtol in args.rtol:
        for start in ("previous", "extrapolated"):
            out[start, rtol] = run(net, args, state, start, rtol)
    base = ref[0] if ref is not None else out["previous", args.rtol[0]][0]
    scale = np.abs(base).max()
    print(f"# {args.network}: {net.n_fibres} fibres, gamma_0 = {args.amplitude}, EI {args.ei}, "
          f"{args.steps} coupled steps after {args.local_cycles:g} local cycles and {args.warmup} coupled, Ewald tol "
          f"{args.tol}; {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    print("| start | GMRES its / step | Ewald sums / step | wall s | max dsigma_xy / max sigma_xy |")
    print("|---|---:|---:|---:|---:|")
    for name, its, sums, wall in rows:
        print(f"| {name} | {its:.2f} | {sums:.2f} | {wall:.0f} | - |")
    for (start, rtol), (sxy, its, sums, wall) in out.items():
        d = np.abs(sxy - base).max() / scale
        print(f"| {start}, rtol {rtol:g} | {its:.2f} | {sums:.2f} | {wall:.0f} | {d:.2e} |")


if __name__ == "__main__":
    main()
