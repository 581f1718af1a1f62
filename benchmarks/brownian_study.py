"""Free Brownian fibres against the exact discrete worm-like chain.

For each persistence length, prints the exact discrete equilibrium
(Metropolis on the discrete chain, no dynamics), the continuum WLC, and the
Brownian scheme's ``<tau_1 . tau_N>`` and ``<R^2>`` at a ladder of time steps,
with standard errors over independent fibres (chains).  ``--scheme`` and
``--mobility-model`` select the Brownian step (defaults: the construction's).

    NUMBA_NUM_THREADS=2 python benchmarks/brownian_study.py --n-tangent 9

docs/validation.md holds the numbers (400 fibres, 0.2 + 2.0 time units,
128 chains x 40000 sweeps: about 3 minutes per persistence length).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fibrenet.dynamics.wlc import equilibrium_fibres
from fibrenet.dynamics.wlc import discrete_wlc_reference, wlc_mean_square_end_to_end


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n-tangent", type=int, default=9)
    p.add_argument("--lp", type=float, nargs="+", default=[4.0, 1.0])
    p.add_argument("--dt", type=float, nargs="+", default=[2e-3, 1e-3, 5e-4, 2.5e-4, 1e-4])
    p.add_argument("--n-fibres", type=int, default=400)
    p.add_argument("--t-equilibrate", type=float, default=0.2)
    p.add_argument("--t-sample", type=float, default=2.0)
    p.add_argument("--chains", type=int, default=128)
    p.add_argument("--sweeps", type=int, default=40000)
    p.add_argument("--scheme", default="modified_backward_euler")
    p.add_argument("--mobility-model", default="tangent_local")
    args = p.parse_args()
    n = args.n_tangent
    print(f"| l_p/l | dt | <tau_1.tau_N> | <R^2> | wall s |")
    print("|---|---|---|---|---|")
    for lp in args.lp:
        t0 = time.perf_counter()
        ref = discrete_wlc_reference(n, lp, n_chains=args.chains, n_sweeps=args.sweeps,
                                     n_burn=args.sweeps // 10, seed=2)
        c, r2 = ref["corr"][:, 0, -1], ref["r2"]
        se = np.sqrt(len(c))
        s = ref["s_tangent"]
        print(f"| {lp:g} | exact discrete | {c.mean():.4f} +- {c.std(ddof=1) / se:.4f} | "
              f"{r2.mean():.4f} +- {r2.std(ddof=1) / se:.4f} | {time.perf_counter() - t0:.0f} |")
        print(f"| {lp:g} | continuum WLC | {np.exp(-(s[-1] - s[0]) / lp):.4f} | "
              f"{wlc_mean_square_end_to_end(1.0, lp):.4f} | |", flush=True)
        for dt in args.dt:
            t0 = time.perf_counter()
            res = equilibrium_fibres(args.n_fibres, kT=1.0 / lp, bending_stiffness=1.0,
                                     n_tangent=n, dt=dt, t_equilibrate=args.t_equilibrate,
                                     t_sample=args.t_sample,
                                     sample_every=max(1, int(2e-3 / dt)), seed=3,
                                     scheme=args.scheme, mobility_model=args.mobility_model)
            c, r2 = res["corr"][:, 0, -1], res["r2"]
            se = np.sqrt(len(c))
            print(f"| {lp:g} | {dt:g} | {c.mean():.4f} +- {c.std(ddof=1) / se:.4f} | "
                  f"{r2.mean():.4f} +- {r2.std(ddof=1) / se:.4f} | "
                  f"{time.perf_counter() - t0:.0f} |", flush=True)


if __name__ == "__main__":
    main()
