"""What the Ewald splitting parameter xi costs and buys on a sheared network's
blobs (prints a table).

The network is sheared with the local model (`hydro_estimate.build`, flow x)
for ``--local-steps`` and then with the inter-fibre hydrodynamics for three
steps; the blobs and forces of the last step's assembly configuration are
the system.  For each factor of ``--factors`` the sum runs at xi = factor x
the default xi (`core.ewald.ewald_parameters`: about 100 points within r_c),
same tol, in interleaved rounds (median of ``--rounds``):

* *direct*: `EwaldOperator` set up without writing the near-field pairs, and
  one `apply` (what a coupled step costs in M_I when its start is accepted);
* *written*: set up with the pairs written out, and the time of one further
  `apply` over them (a step with k GMRES iterations costs the set-up and
  k + 1 such applies);
* the error of the direct velocities against the same sum at tol 1e-9,
  relative to their largest component, in units of tol.

    NUMBA_NUM_THREADS=1 python benchmarks/ewald_split.py NETWORK.nc --amplitude A \\
        [--factors 1 1.2 1.4 1.6] [--tol 1e-3] [--rounds 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fibrenet.core.ewald import EwaldOperator, ewald_parameters
from fibrenet.dynamics.hydrodynamics import Hydrodynamics
from hydro_estimate import add_network_arguments, local_then_coupled, machine_line


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_network_arguments(ap)
    ap.add_argument("--factors", type=float, nargs="+", default=[1.0, 1.2, 1.4, 1.6])
    ap.add_argument("--tol", type=float, default=1e-3)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    print(machine_line())
    _, sim = local_then_coupled(args, Hydrodynamics(args.tol, 1e-2, 100, start="extrapolated"))
    for _ in range(3):
        sim.step()
    hs = sim.hydrodynamics
    X_a, t_a = sim.assembly_configuration()
    points = np.einsum("qj,fjc->fqc", hs._interp, X_a).reshape(-1, 3)
    forces = np.einsum("qj,fjc->fqc", hs._spread, hs._total_force()).reshape(-1, 3)
    g = sim.flow.strain(t_a)
    kw = dict(box=sim.box, strain=g, radius=hs.radius, viscosity=sim.mobility.viscosity,
              groups=hs._groups)
    ref = EwaldOperator(points, tol=1e-9, max_pair_bytes=0, **kw).apply(forces)
    scale = np.abs(ref).max()
    p0 = ewald_parameters(points.shape[0], box=sim.box, strain=g, radius=hs.radius,
                          tol=args.tol)
    print(f"# {points.shape[0]} blobs of radius {hs.radius:g}, box {sim.box:g}, strain "
          f"{g:+.3f}; default xi {p0.xi:.3f}, r_c {p0.r_cut:.4f}, {p0.n_modes} modes")
    rows = {f: [] for f in args.factors}
    for f in args.factors:                       # compile and warm every size first
        EwaldOperator(points, tol=args.tol, split=f * p0.xi, **kw).apply(forces)
    for _ in range(args.rounds):
        for f in args.factors:
            xi = f * p0.xi
            t0 = time.perf_counter()
            op = EwaldOperator(points, tol=args.tol, split=xi, max_pair_bytes=0, **kw)
            u = op.apply(forces)
            t1 = time.perf_counter()
            opw = EwaldOperator(points, tol=args.tol, split=xi, **kw)
            t2 = time.perf_counter()
            opw.apply(forces)
            t3 = time.perf_counter()
            err = np.abs(u - ref).max() / scale / args.tol
            rows[f].append((t1 - t0, t2 - t1, t3 - t2, err, op.parameters.n_modes,
                            op.parameters.r_cut, opw.n_pairs))
    print("| xi / default | modes | r_c | near pairs | direct: set-up + apply ms "
          "| written: set-up ms | apply ms | M_I of a step, k = 0 / 2 / 5, ms | error / tol |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for f in args.factors:
        direct, setup, apply, err, modes, rc, pairs = np.median(np.array(rows[f]), axis=0)
        k2, k5 = (1e3 * (setup + (k + 1) * apply) for k in (2, 5))
        print(f"| {f:.2f} | {int(modes)} | {rc:.4f} | {int(pairs)} | {1e3 * direct:.1f} | "
              f"{1e3 * setup:.1f} | {1e3 * apply:.1f} | {1e3 * direct:.1f} / {k2:.1f} / "
              f"{k5:.1f} | {err:.3f} |", flush=True)


if __name__ == "__main__":
    main()
