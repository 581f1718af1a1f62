"""What a coupled hydrodynamic step costs against a local step on a network
(prints a table).

The network is sheared with the local model (`hydro_estimate.build`: the
workflow's shear settings, EI ``--ei``, flow x) for ``--local-steps``, then
with the inter-fibre hydrodynamics for ``--warmup`` steps not counted (so
that the GMRES start and the Ewald set-up have a history).  Then blocks of
``--block`` coupled steps and of as many local steps from the same state
(the coupled run's state before the block) are timed alternately,
``--blocks`` times.  Printed per block and in total: wall ms per local and
per coupled step, their ratio, GMRES iterations, Ewald evaluations and
local steps per coupled step, and the share of the Ewald sums in it.

    NUMBA_NUM_THREADS=1 python benchmarks/hydro_step_cost.py NETWORK.nc --amplitude A \\
        [--ei 6.557] [--local-steps 250] [--warmup 10] [--blocks 4] [--block 5] \\
        [--rtol 1e-2] [--start previous] [--recycle 0]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fibrenet.dynamics.hydrodynamics import Hydrodynamics
from hydro_estimate import add_network_arguments, local_then_coupled, machine_line


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_network_arguments(ap)
    ap.add_argument("--warmup", type=int, default=10)
    ap.add_argument("--blocks", type=int, default=4)
    ap.add_argument("--block", type=int, default=5)
    ap.add_argument("--tol", type=float, default=1e-3)
    ap.add_argument("--rtol", type=float, default=1e-2)
    ap.add_argument("--start", choices=["previous", "extrapolated"], default="previous")
    ap.add_argument("--recycle", type=int, default=0,
                    help="GMRES directions kept from earlier steps (Hydrodynamics.recycle)")
    args = ap.parse_args()
    print(machine_line())
    hyd = Hydrodynamics(args.tol, args.rtol, 100, start=args.start, recycle=args.recycle)
    local, coupled = local_then_coupled(args, hyd)
    for _ in range(args.warmup):
        coupled.step()
    hs = coupled.hydrodynamics
    print("| block | local ms / step | coupled ms / step | ratio | GMRES its / step "
          "| Ewald evaluations / step | local steps / step | Ewald share |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|")
    tot = np.zeros(6)
    for b in range(args.blocks):
        state = coupled.get_state()
        local.set_state({k: v for k, v in state.items() if not k.startswith("hydro_")})
        t0 = time.perf_counter()
        for _ in range(args.block):
            local.step()
        t_local = time.perf_counter() - t0
        its, ls, ew = hs.gmres_iterations, hs.local_steps, hs.ewald_seconds
        t0 = time.perf_counter()
        for _ in range(args.block):
            coupled.step()
        t_coupled = time.perf_counter() - t0
        row = np.array([t_local, t_coupled, hs.gmres_iterations - its, hs.local_steps - ls,
                        hs.ewald_seconds - ew, args.block])
        tot += row
        _print(b + 1, row)
    _print("all", tot)


def _print(name, row):
    t_local, t_coupled, its, ls, ew, n = row
    print(f"| {name} | {1e3 * t_local / n:.1f} | {1e3 * t_coupled / n:.1f} | "
          f"{t_coupled / t_local:.1f} | {its / n:.2f} | {(its + n) / n:.2f} | {ls / n:.2f} | "
          f"{ew / t_coupled:.2f} |", flush=True)


if __name__ == "__main__":
    main()
