"""The moduli of a constructed network with and without inter-fibre
hydrodynamics, one cycle each from the same periodic state (prints a table).

The network is sheared with the local model at the workflow's settings
(BDF2, dt = 2e-3, implicit links, K_c = 800, finite part, flow along
``--direction``, EI of ``--ei``: one value, or one per subnetwork label)
for ``--local-cycles`` cycles; from that state, one more cycle is run
with the local model, and once per ``--start`` with the coupled
inter-fibre hydrodynamics (`Hydrodynamics(tol, rtol, radius, start)`).  The table gives G'_1 =
b_1, G''_1 = a_1 of sigma_fg / gamma_0 (flow, gradient) and I3/I1 of the
last local cycle before the split and of each continuation, and the GMRES
iterations per step.

    NUMBA_NUM_THREADS=1 python benchmarks/hydro_network.py NETWORK.nc --amplitude A \\
        [--ei 6.557 [1.311]] [--direction x] [--local-cycles 2] [--tol 1e-3] \\
        [--rtol 1e-2] [--radius 0.016] [--start previous extrapolated]
"""

from __future__ import annotations

import argparse
import logging
import time


from fibrenet.analysis.rheology import fourier_coefficients
from fibrenet.dynamics.hydrodynamics import Hydrodynamics
from fibrenet.networks.network import Network
from hydro_estimate import build


def moduli(ds, amplitude):
    c = fourier_coefficients(ds.time.values, ds.stress.values[:, 0, 1], amplitude,
                             n_cycles=1, n_modes=5)
    return c.b[1], c.a[1], c.magnitude[3] / c.magnitude[1]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("network")
    ap.add_argument("--amplitude", type=float, required=True)
    ap.add_argument("--ei", type=float, nargs="+", default=[6.557],
                    help="EI: one value, or one per subnetwork label (double network)")
    ap.add_argument("--direction", choices=["x", "y", "z"], default="x")
    ap.add_argument("--local-cycles", type=int, default=2)
    ap.add_argument("--tol", type=float, default=1e-3)
    ap.add_argument("--rtol", type=float, default=1e-2)
    ap.add_argument("--radius", type=float, default=0.016)
    ap.add_argument("--start", nargs="+", default=["previous"],
                    choices=["previous", "extrapolated"],
                    help="GMRES start(s) of the coupled cycle (one cycle each)")
    args = ap.parse_args()
    logging.basicConfig(level=logging.INFO, format="# %(message)s")
    net = Network.load(args.network)
    amp = args.amplitude
    local = build(net, amp, ei=args.ei, direction=args.direction)
    ds = local.advance(float(args.local_cycles), progress_every=120.0)
    rows = [("local, cycle %d" % args.local_cycles, *moduli(ds, amp), "-", "-")]
    state = local.get_state()
    t_end = float(args.local_cycles + 1)
    t0 = time.perf_counter()
    ds = local.advance(t_end)
    rows.append(("local, cycle %d" % (args.local_cycles + 1), *moduli(ds, amp),
                 f"{time.perf_counter() - t0:.0f}", "-"))
    for start in args.start:
        hyd = Hydrodynamics(tol=args.tol, rtol=args.rtol, max_iter=100, radius=args.radius,
                            start=start)
        coupled = build(net, amp, ei=args.ei, hydrodynamics=hyd, direction=args.direction)
        coupled.set_state(state)
        t0 = time.perf_counter()
        ds = coupled.advance(t_end, progress_every=120.0)
        hs = coupled.hydrodynamics
        rows.append((f"inter-fibre HI ({start} start), cycle {args.local_cycles + 1}",
                     *moduli(ds, amp), f"{time.perf_counter() - t0:.0f}",
                     f"{hs.gmres_iterations / hs.steps:.2f}"))
    print(f"# {args.network}: {net.n_fibres} fibres, {len(net.link_fibres)} links, gamma_0 = "
          f"{amp}, flow {args.direction}, EI {args.ei}, Ewald tol {args.tol}, GMRES rtol "
          f"{args.rtol}, blob radius {args.radius}; {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    print("| run | G'_1 | G''_1 | I3/I1 | wall s | GMRES its / step |")
    print("|---|---:|---:|---:|---:|---:|")
    for name, g1, g2, i31, wall, its in rows:
        print(f"| {name} | {g1:.5g} | {g2:.5g} | {i31:.4f} | {wall} | {its} |")


if __name__ == "__main__":
    main()
