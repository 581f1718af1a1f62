"""A coupled hydrodynamic run stopped by the divergence guard: what its
checkpoint (the state before the failed step) says (prints a report).

The run is rebuilt with `hydro_estimate.build` (the workflow's shear
settings, EI ``--ei``, flow ``--direction``, amplitude ``--amplitude``) and restored from
the checkpoint.  Printed: the inter-fibre velocity u_I of the last step
(largest per fibre, median); the failed step retried with the local model
alone; then ``--steps`` coupled steps from u_I = 0 with, per step, the
GMRES iterations, the largest |u_I| and the smallest real part of the Ritz
values of I - J (the Arnoldi Hessenberg matrix of the solve: a negative
value means the combined mobility is not positive definite), with blobs of
``--radius``.

    NUMBA_NUM_THREADS=1 python benchmarks/hydro_diagnose.py NETWORK.nc RUN.nc.ckpt.npz \\
        --ei 1.311 --amplitude 1 [--direction x] [--steps 3] [--radius 0.024]
"""

from __future__ import annotations

import argparse

import numpy as np

from fibrenet.core.periodic import minimum_image, reduce_strain
from fibrenet.dynamics.hydrodynamics import Hydrodynamics
from fibrenet.dynamics.options import FibreBlowUp
from fibrenet.networks.network import Network
from hydro_estimate import build


def per_fibre(u):
    m = np.abs(u).max(axis=(1, 2))
    top = np.argsort(m)[::-1][:6]
    return (", ".join(f"{int(f)}: {m[f]:.1f}" for f in top), float(np.median(m)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("network")
    ap.add_argument("checkpoint")
    ap.add_argument("--ei", type=float, nargs="+", default=[6.557])
    ap.add_argument("--amplitude", type=float, required=True)
    ap.add_argument("--direction", choices=["x", "y", "z"], default="x")
    ap.add_argument("--tol", type=float, default=1e-3)
    ap.add_argument("--rtol", type=float, default=1e-2)
    ap.add_argument("--steps", type=int, default=3)
    ap.add_argument("--radius", type=float, default=None,
                    help="blob radius of the coupled steps (default: Hydrodynamics' 2a)")
    args = ap.parse_args()
    net = Network.load(args.network)
    with np.load(args.checkpoint) as d:
        state = {k[4:]: d[k] for k in d.files if k.startswith("sim_")}
    print(f"# {args.checkpoint}: step {int(state['step_count'])}, t = {float(state['time']):.4f}")
    if "hydro_u" in state:
        top, med = per_fibre(state["hydro_u"])
        print(f"u_I of the last step, largest per fibre: {top}; median {med:.2f}")
    local = build(net, args.amplitude, direction=args.direction, ei=args.ei)
    local.set_state(state)
    if "hydro_u" in state:
        # the fibres nearest to the fastest one (closest node pair, periodic)
        f = int(np.abs(state["hydro_u"]).max(axis=(1, 2)).argmax())
        X = local.positions
        g = reduce_strain(local.strain)
        near = []
        for h in range(X.shape[0]):
            if h != f:
                dr, _ = minimum_image((X[f][:, None, :] - X[h][None, :, :]).reshape(-1, 3),
                                      net.box, g)
                near.append((np.sqrt((dr ** 2).sum(axis=1)).min() / net.radius, h))
        near.sort()
        print(f"fibres nearest to fibre {f} (closest nodes, in fibre radii a): "
              + ", ".join(f"{h}: {dist:.2f}" for dist, h in near[:6]))
    try:
        local.step()
        print("the next step with the local model alone: taken")
    except FibreBlowUp as exc:
        print(f"the next step with the local model alone: {exc}")
    hyd = Hydrodynamics(args.tol, args.rtol, 100, radius=args.radius)
    sim = build(net, args.amplitude, direction=args.direction, ei=args.ei, hydrodynamics=hyd)
    state = dict(state, hydro_u=np.zeros_like(state.get("hydro_u", sim.hydrodynamics.last_induced)))
    sim.set_state(state)
    print("| coupled step from u_I = 0 | GMRES its | largest |u_I| (fibre) | median | min Re Ritz(I - J) |")
    print("|---:|---:|---|---:|---:|")
    for k in range(args.steps):
        hs = sim.hydrodynamics
        its0 = hs.gmres_iterations
        try:
            sim.step()
        except FibreBlowUp as exc:
            print(f"| {k + 1} | stopped: {exc} | | | |")
            break
        H = hs.last_hessenberg
        n = H.shape[1]
        ritz = np.linalg.eigvals(H[:n, :n]).real.min() if n else float("nan")
        m = np.abs(hs.last_induced).max(axis=(1, 2))
        print(f"| {k + 1} | {hs.gmres_iterations - its0} | {m.max():.1f} ({int(m.argmax())}) | "
              f"{np.median(m):.2f} | {ritz:.3f} |", flush=True)


if __name__ == "__main__":
    main()
