"""Offline study of coarse spaces on one captured coupled system with contacts.

Relaxes the network (``--relax-steps`` at zero strain, eps0 = 1), shears it
at ``--amplitude`` with eps0 = ``--eps0`` for ``--steps`` steps (BDF2,
dt = 2e-3, implicit links and contacts, block-Jacobi), captures the
coupled system of the next step, and on it reports:

* the sparsity of the coarse operator E = Z^T K Z (3 and 6 rigid modes per
  fibre) and of its SuperLU factors for each ordering SuperLU offers, and
  the cost of each piece (best of a few calls), and beside them LAPACK's
  dense Cholesky of E and its triangular solves;
* PCG iterations (`core.coupled.pcg`, rtol of the run) from the previous
  step's alpha and from zero, for block-Jacobi, additive and deflated;
* deflated and additive PCG (in Python) with *aggregated* coarse spaces:
  fibres matched in pairs by the strength of their translation coupling
  (heavy-edge matching, repeated), the aggregate's modes the sums of its
  fibres' modes.

    NUMBA_NUM_THREADS=1 python benchmarks/coarse_offline.py NETWORK.nc [--no-aggregates]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import scipy.sparse as sp
from scipy.linalg import cho_factor, cho_solve
from scipy.sparse.linalg import splu

import fibrenet
import fibrenet.dynamics.coupled_solve as coupled_solve
from fibrenet.core.coarse import CoarseFactor, coarse_operator, coarse_solve, rigid_modes
from fibrenet.core.coupled import PRECONDITIONER_MODES, apply_preconditioner, coupled_matvec, pcg
from fibrenet.networks.network import Network


def best_ms(fn, n=3):
    t = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        t.append(time.perf_counter() - t0)
    return min(t) * 1e3


def capture(args):
    net = Network.load(args.network)
    links = {"fibres": net.link_fibres, "sites": net.link_sites, "shifts": net.link_shifts,
             "rest_lengths": net.rest_lengths}

    def make(flow, X, eps0):
        return fibrenet.Simulation(
            X, radius=net.radius, bending_stiffness=np.full(net.n_fibres, 6.557), dt=2e-3,
            flow=flow, length=net.length, volume=net.box ** 3, n_uniform=net.n_uniform,
            links=links, crosslink_stiffness=800.0, box=net.box, link_scheme="implicit",
            time_scheme="bdf2", sterics=fibrenet.Sterics(eps0))

    sim = make(fibrenet.NoFlow(), net.positions, 1.0)
    for _ in range(args.relax_steps):
        sim.step()
    sim = make(fibrenet.OscillatoryShear(args.amplitude), sim.positions, args.eps0)
    for _ in range(args.steps):
        sim.step()
    cap = {}

    def spy(*a):
        cap["args"] = [x.copy() if isinstance(x, np.ndarray) else x for x in a]
        return pcg(*a)

    solve = sim.solver.solve

    def solve_spy(A, rhs, V, *rest, **kw):
        cap["V"] = V.copy()          # the fibre frames the solve's operator uses
        return solve(A, rhs, V, *rest, **kw)

    coupled_solve.pcg = spy
    sim.solver.solve = solve_spy
    try:
        sim.step()
    finally:
        coupled_solve.pcg = pcg
        del sim.solver.solve
    keys = ("A", "fib", "rank", "hess", "J", "es", "ends", "rhs", "dt", "P")
    d = dict(zip(keys, cap["args"][:10]))
    d.update(x=cap["args"][13], rtol=cap["args"][14], V=cap["V"],
             contacts=sim.last_contact_count)
    return d


def main():
    p = argparse.ArgumentParser()
    p.add_argument("network")
    p.add_argument("--amplitude", type=float, default=1.0)
    p.add_argument("--eps0", type=float, default=10.0)
    p.add_argument("--relax-steps", type=int, default=50)
    p.add_argument("--steps", type=int, default=30)
    p.add_argument("--no-aggregates", action="store_true",
                   help="leave out the aggregated coarse spaces (the slow part)")
    args = p.parse_args()
    d = capture(args)
    A, fib, rank, hess, J, es, ends, rhs, dt, P = (
        d[k] for k in ("A", "fib", "rank", "hess", "J", "es", "ends", "rhs", "dt", "P"))
    nf, na = rhs.shape
    print(f"# {args.network}: step {args.steps + 1} of the gamma_0 = {args.amplitude} shear, "
          f"{d['contacts']} contacts, {len(fib)} links + contacts, rtol {d['rtol']:.1e}")
    g = np.empty((len(fib), 3))
    y = np.empty((nf, na))
    print(f"operator product K x: {best_ms(lambda: coupled_matvec(A, fib, rank, hess, J, d['x'], dt, es, ends, g, y), 20):.2f} ms")

    def K(x):
        out = np.empty((nf, na))
        coupled_matvec(A, fib, rank, hess, J, x.reshape(nf, na), dt, es, ends, g, out)
        return out.ravel()

    def B(r):
        z = np.empty((nf, na))
        apply_preconditioner(P, r.reshape(nf, na).copy(), z)
        return z.ravel()

    def py_pcg(Zd, E, mode, x0, maxit=1000):
        """PCG in Python with a dense coarse operator E on the columns Zd."""
        Ei = np.linalg.inv(E)

        def Q(r):
            return Zd @ (Ei @ (Zd.T @ r))

        b = rhs.ravel()
        x = x0.ravel().copy()
        r = b - K(x)
        bn = np.linalg.norm(b)
        if mode == 2:
            q = Q(r)
            x += q
            r -= K(q)

        def M(r):
            u = B(r)
            return u + Q(r) if mode == 1 else u + Q(r - K(u))

        z = M(r)
        pp = z.copy()
        rz = r @ z
        for it in range(1, maxit):
            q = K(pp)
            a = rz / (pp @ q)
            x += a * pp
            r -= a * q
            if np.linalg.norm(r) / bn <= d["rtol"]:
                return it
            z = M(r)
            rzn = r @ z
            pp = z + rzn / rz * pp
            rz = rzn
        return -1

    for m in (3, 6):
        Z = np.empty((nf, na, m))
        print(f"\n## {m} modes per fibre")
        t_modes = best_ms(lambda: rigid_modes(d["V"], m, Z))
        E = coarse_operator(A, Z, fib, hess, J, dt)
        t_E = best_ms(lambda: coarse_operator(A, Z, fib, hess, J, dt))
        print(f"rigid modes {t_modes:.2f} ms; coarse operator (blocks + CSC) {t_E:.1f} ms; "
              f"E: {E.shape[0]} unknowns, {E.nnz} entries")
        for spec in ("MMD_AT_PLUS_A", "COLAMD", "MMD_ATA"):
            lu = splu(E, permc_spec=spec, diag_pivot_thresh=0.0, options={"SymmetricMode": True})
            t = best_ms(lambda: splu(E, permc_spec=spec, diag_pivot_thresh=0.0,
                                     options={"SymmetricMode": True}))
            print(f"SuperLU {spec}: factors {lu.L.nnz + lu.U.nnz} entries "
                  f"({(lu.L.nnz + lu.U.nnz) / (E.shape[0] ** 2 + E.shape[0]):.0%} of dense), "
                  f"{t:.1f} ms")
        fac = CoarseFactor.factorise(E)
        b = np.ones(E.shape[0])
        xs, w = np.empty_like(b), np.empty_like(b)
        print(f"coarse solve {best_ms(lambda: coarse_solve(*fac.arrays, b, xs, w), 20):.2f} ms")
        # the dense alternative: LAPACK's Cholesky of E as a full matrix
        Ed = E.toarray()
        t_f = best_ms(lambda: cho_factor(Ed, lower=True, check_finite=False), 10)
        cf = cho_factor(Ed, lower=True, check_finite=False)
        t_s = best_ms(lambda: cho_solve(cf, b, check_finite=False), 20)
        print(f"dense LAPACK Cholesky (E.toarray(), potrf) {t_f:.1f} ms, its triangular solves "
              f"(potrs) {t_s:.2f} ms")
        for start in ("previous alpha", "zero"):
            its = {}
            for name, mode in PRECONDITIONER_MODES.items():
                x = d["x"].copy() if start != "zero" else np.zeros((nf, na))
                its[name] = pcg(A, fib, rank, hess, J, es, ends, rhs, dt, P, Z, fac.arrays, mode,
                                x, d["rtol"], 1000)[0]
            print(f"PCG its from {start}: {its}")
        if args.no_aggregates:
            continue
        # aggregated coarse spaces
        Zd = sp.block_diag([Z[f] for f in range(nf)]).tocsr()
        Ec = E.tocoo()
        keep = (Ec.row % m < 3) & (Ec.col % m < 3)
        S = np.zeros((nf, nf))
        np.add.at(S, (Ec.row[keep] // m, Ec.col[keep] // m), Ec.data[keep] ** 2)
        dg = np.sqrt(np.diag(S).copy())
        S = np.sqrt(S) / np.outer(dg, dg)
        np.fill_diagonal(S, 0.0)
        agg = np.arange(nf)
        for _ in range(3):
            n_agg = agg.max() + 1
            Pm = sp.csr_matrix((np.ones(nf), (np.arange(nf), agg)), shape=(nf, n_agg))
            W = sp.coo_matrix(sp.triu(Pm.T @ sp.csr_matrix(S) @ Pm, 1))
            new = -np.ones(n_agg, dtype=int)
            k = 0
            for e in np.argsort(-W.data, kind="stable"):
                i, j = W.row[e], W.col[e]
                if new[i] < 0 and new[j] < 0:
                    new[i] = new[j] = k
                    k += 1
            for i in range(n_agg):
                if new[i] < 0:
                    new[i] = k
                    k += 1
            agg = new[agg]
            n_agg = agg.max() + 1
            Pa = sp.csr_matrix((np.ones(nf * m), (np.arange(nf * m),
                                                  agg.repeat(m) * m + np.tile(np.arange(m), nf))),
                               shape=(nf * m, n_agg * m))
            Za = Zd @ Pa
            Ea = (Pa.T @ E @ Pa).toarray()
            print(f"aggregates: {n_agg} ({nf / n_agg:.1f} fibres each): PCG its from previous "
                  f"alpha: deflated {py_pcg(Za, Ea, 2, d['x'])}, "
                  f"additive {py_pcg(Za, Ea, 1, d['x'])}")


if __name__ == "__main__":
    main()
