"""The small dense kernels of a step against their one-row loops (prints a table).

Each kernel of `core.dense` and `core.coupled` that sums into a variable
runs four rows (or fibres) side by side, each with its operations in the
order of a plain one-row loop; without re-association (`core/jit.py`) the
plain loop waits on one floating-point chain.  This script times both
forms on random SPD matrices of the sizes a step uses (21 and 27 for the
Schur blocks at N = 9 and 12, 30 and 39 for the mobility), checks that
they agree bitwise, and prints microseconds per call (best of ``--rounds``
blocks, the two forms alternately):

* ``cholesky``: `dense.cholesky_inplace` of one n x n matrix;
* ``solve``: `dense.cholesky_solve_vec` with that factor (forward and
  backward substitution of one vector);
* ``block product``: the block part of `coupled.coupled_matvec` (no pairs)
  for ``--fibres`` fibres;
* ``dot``: the PCG's `coupled._dot` of two (fibres, n) arrays.

    NUMBA_NUM_THREADS=1 python benchmarks/dense_kernels.py [--sizes 21 27 30 39]
        [--fibres 300] [--rounds 7]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from numba import njit

from fibrenet.core.coupled import _dot, coupled_matvec
from fibrenet.core.dense import cholesky_inplace, cholesky_solve_vec
from fibrenet.core.jit import FASTMATH
from hydro_estimate import machine_line


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _cholesky_one_row(A, n):
    for j in range(n):
        d = A[j, j]
        for k in range(j):
            d -= A[j, k] * A[j, k]
        if not d > 0.0:
            return False
        d = np.sqrt(d)
        A[j, j] = d
        inv = 1.0 / d
        for i in range(j + 1, n):
            v = A[i, j]
            for k in range(j):
                v -= A[i, k] * A[j, k]
            A[i, j] = v * inv
    for i in range(n):
        for j in range(i + 1, n):
            A[i, j] = 0.0
    return True


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _solve_one_row(L, b, n):
    for i in range(n):
        v = b[i]
        for k in range(i):
            v -= L[i, k] * b[k]
        b[i] = v / L[i, i]
    for i in range(n - 1, -1, -1):
        yi = b[i] / L[i, i]
        b[i] = yi
        for k in range(i):
            b[k] -= L[i, k] * yi


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _block_product_one_row(A, x, y):
    nf, na = x.shape
    for f in range(nf):
        for c in range(na):
            acc = 0.0
            for c2 in range(na):
                acc += A[f, c, c2] * x[f, c2]
            y[f, c] = acc


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _dot_one_row(a, b):
    acc = 0.0
    for f in range(a.shape[0]):
        part = 0.0
        for c in range(a.shape[1]):
            part += a[f, c] * b[f, c]
        acc += part
    return acc


@njit(cache=True)
def _repeat_cholesky(fn, A0, A, reps):
    n = A0.shape[0]
    for _ in range(reps):
        A[:, :] = A0
        fn(A, n)


@njit(cache=True)
def _repeat_solve(fn, L, b0, b, reps):
    n = b0.shape[0]
    for _ in range(reps):
        b[:] = b0
        fn(L, b, n)


@njit(cache=True)
def _repeat_copy(A0, A, reps):
    for _ in range(reps):
        A[:] = A0


def _best(call, reps, rounds):
    call(1)
    best = np.inf
    for _ in range(rounds):
        t0 = time.perf_counter()
        call(reps)
        best = min(best, (time.perf_counter() - t0) / reps)
    return best * 1e6


def _block_product(A, x, y):
    # coupled_matvec with no pairs is the block product alone
    no_pairs = np.zeros((0, 2), dtype=np.int64)
    start = np.zeros(x.shape[0] + 1, dtype=np.int64)
    coupled_matvec(A, no_pairs, np.zeros(0, dtype=np.int64), np.zeros((0, 3, 3)),
                   np.zeros((0, 2, 3, x.shape[1])), x, 0.0, start,
                   np.zeros(0, dtype=np.int64), np.zeros((0, 3)), y)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[21, 27, 30, 39])
    ap.add_argument("--fibres", type=int, default=300)
    ap.add_argument("--rounds", type=int, default=7)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    print(machine_line())
    print(f"{'kernel':<14} {'n':>3} {'one-row us':>11} {'kernel us':>10} {'ratio':>6}  bitwise")
    for n in args.sizes:
        B = rng.normal(size=(n, n))
        A0 = B @ B.T + n * np.eye(n)
        A = np.empty_like(A0)
        copy = _best(lambda r: _repeat_copy(A0, A, r), 20000, args.rounds)
        rows = []
        L1, L2 = A0.copy(), A0.copy()
        cholesky_inplace(L1, n)
        _cholesky_one_row(L2, n)
        old = _best(lambda r: _repeat_cholesky(_cholesky_one_row, A0, A, r), 20000,
                    args.rounds) - copy
        new = _best(lambda r: _repeat_cholesky(cholesky_inplace, A0, A, r), 20000,
                    args.rounds) - copy
        rows.append(("cholesky", old, new, np.array_equal(L1, L2)))
        b0 = rng.normal(size=n)
        b1, b2, b = b0.copy(), b0.copy(), np.empty(n)
        cholesky_solve_vec(L1, b1, n)
        _solve_one_row(L1, b2, n)
        old = _best(lambda r: _repeat_solve(_solve_one_row, L1, b0, b, r), 50000, args.rounds)
        new = _best(lambda r: _repeat_solve(cholesky_solve_vec, L1, b0, b, r), 50000,
                    args.rounds)
        rows.append(("solve", old, new, np.array_equal(b1, b2)))
        nf = args.fibres
        Ab = rng.normal(size=(nf, n, n))
        x = rng.normal(size=(nf, n))
        y1, y2 = np.empty_like(x), np.empty_like(x)
        _block_product(Ab, x, y1)
        _block_product_one_row(Ab, x, y2)

        def loop(fn, reps, *a):
            for _ in range(reps):
                fn(*a)

        old = _best(lambda r: loop(_block_product_one_row, r, Ab, x, y2), 200, args.rounds)
        new = _best(lambda r: loop(_block_product, r, Ab, x, y1), 200, args.rounds)
        rows.append(("block product", old, new, np.array_equal(y1, y2)))
        old = _best(lambda r: loop(_dot_one_row, r, x, y1), 2000, args.rounds)
        new = _best(lambda r: loop(_dot, r, x, y1), 2000, args.rounds)
        rows.append(("dot", old, new, _dot(x, y1) == _dot_one_row(x, y1)))
        for name, old, new, same in rows:
            print(f"{name:<14} {n:>3} {old:>11.3f} {new:>10.3f} {old / new:>6.2f}  {same}")
    print(f"# block product and dot over {args.fibres} fibres; one-row loops in this script")


if __name__ == "__main__":
    main()
