"""Small dense linear algebra for the per-fibre solves (numba, no LAPACK calls).

The matrices are 20-60 wide; hand-written loops avoid LAPACK's call and
allocation overhead inside ``prange`` and keep every fibre's arithmetic in a
fixed order (results independent of the thread count).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .jit import FASTMATH


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def cholesky_inplace(A, n):
    """Lower Cholesky factor of the leading n x n block of A, in place.

    Only the lower triangle is read.  Returns False (and leaves A partly
    overwritten) if a pivot is not positive.

    Column j below the diagonal is formed four rows at a time: four
    independent chains of subtractions share each load of row j, instead of
    one chain whose every step waits for the one before.  Each entry still
    receives its subtractions in the order k = 0, 1, ..., so the factor is
    bitwise that of the one-row loop (1.4-1.6 times faster at n = 30 and 39,
    `benchmarks/dense_kernels.py`).
    """
    for j in range(n):
        d = A[j, j]
        for k in range(j):
            d -= A[j, k] * A[j, k]
        if not d > 0.0:
            return False
        d = np.sqrt(d)
        A[j, j] = d
        inv = 1.0 / d
        i = j + 1
        while i + 4 <= n:
            v0 = A[i, j]
            v1 = A[i + 1, j]
            v2 = A[i + 2, j]
            v3 = A[i + 3, j]
            for k in range(j):
                ajk = A[j, k]
                v0 -= A[i, k] * ajk
                v1 -= A[i + 1, k] * ajk
                v2 -= A[i + 2, k] * ajk
                v3 -= A[i + 3, k] * ajk
            A[i, j] = v0 * inv
            A[i + 1, j] = v1 * inv
            A[i + 2, j] = v2 * inv
            A[i + 3, j] = v3 * inv
            i += 4
        while i < n:
            v = A[i, j]
            for k in range(j):
                v -= A[i, k] * A[j, k]
            A[i, j] = v * inv
            i += 1
    for i in range(n):
        for j in range(i + 1, n):
            A[i, j] = 0.0
    return True


@njit(cache=True, error_model="numpy", inline="always", fastmath=FASTMATH)
def add_row_combination(out, i, coef, sign, X, k_end, m):
    """``out[i, :m] += sign * sum_{k < k_end} coef[k] X[k, :m]``.

    Four rows of X per pass over ``out[i]``: one load and store of the
    output row per four multiply-adds instead of per one (2.3x faster for
    the 39 x 27 forward substitution, 1.7x for the finite-part projection).
    The order of additions is fixed.
    """
    k = 0
    while k + 4 <= k_end:
        c0 = sign * coef[k]
        c1 = sign * coef[k + 1]
        c2 = sign * coef[k + 2]
        c3 = sign * coef[k + 3]
        for c in range(m):
            out[i, c] += (c0 * X[k, c] + c1 * X[k + 1, c]
                          + c2 * X[k + 2, c] + c3 * X[k + 3, c])
        k += 4
    while k < k_end:
        ck = sign * coef[k]
        for c in range(m):
            out[i, c] += ck * X[k, c]
        k += 1


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def forward_substitution(L, B, n, m):
    """Solve L Y = B in place (B is n x m), L lower triangular (row i updated
    from the finished rows above it, `add_row_combination`)."""
    for i in range(n):
        add_row_combination(B, i, L[i], -1.0, B, i, m)
        inv = 1.0 / L[i, i]
        for c in range(m):
            B[i, c] *= inv


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def gram_lower(Y, A, n, m):
    """Lower triangle of ``A = Y^T Y`` (Y is n x m, A m x m; the upper is not set).

    Four rows of Y per pass over A, for the same reason as
    `forward_substitution` (1.5x faster at n = 39, m = 27).
    """
    for c in range(m):
        for c2 in range(c + 1):
            A[c, c2] = 0.0
    r = 0
    while r + 4 <= n:
        for c in range(m):
            y0 = Y[r, c]
            y1 = Y[r + 1, c]
            y2 = Y[r + 2, c]
            y3 = Y[r + 3, c]
            for c2 in range(c + 1):
                A[c, c2] += (y0 * Y[r, c2] + y1 * Y[r + 1, c2]
                             + y2 * Y[r + 2, c2] + y3 * Y[r + 3, c2])
        r += 4
    while r < n:
        for c in range(m):
            yrc = Y[r, c]
            for c2 in range(c + 1):
                A[c, c2] += yrc * Y[r, c2]
        r += 1


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def forward_vec(L, b, n):
    """Solve L y = b in place for a vector.

    Four rows at a time: their subtractions of the finished entries k < i
    run as four independent chains, then the rows finish one after the
    other within the block.  Every row subtracts in the order k = 0, 1, ...,
    so the result is bitwise that of the one-row loop.
    """
    i = 0
    while i + 4 <= n:
        v0 = b[i]
        v1 = b[i + 1]
        v2 = b[i + 2]
        v3 = b[i + 3]
        for k in range(i):
            bk = b[k]
            v0 -= L[i, k] * bk
            v1 -= L[i + 1, k] * bk
            v2 -= L[i + 2, k] * bk
            v3 -= L[i + 3, k] * bk
        y0 = v0 / L[i, i]
        v1 -= L[i + 1, i] * y0
        y1 = v1 / L[i + 1, i + 1]
        v2 -= L[i + 2, i] * y0
        v2 -= L[i + 2, i + 1] * y1
        y2 = v2 / L[i + 2, i + 2]
        v3 -= L[i + 3, i] * y0
        v3 -= L[i + 3, i + 1] * y1
        v3 -= L[i + 3, i + 2] * y2
        b[i] = y0
        b[i + 1] = y1
        b[i + 2] = y2
        b[i + 3] = v3 / L[i + 3, i + 3]
        i += 4
    while i < n:
        v = b[i]
        for k in range(i):
            v -= L[i, k] * b[k]
        b[i] = v / L[i, i]
        i += 1


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def backward_vec(L, b, n):
    """Solve L^T y = b in place for a vector (L lower triangular)."""
    # column-oriented: once y_i is known, remove it from the earlier rows
    # using row i of L (contiguous), not column i (a strided gather)
    for i in range(n - 1, -1, -1):
        yi = b[i] / L[i, i]
        b[i] = yi
        for k in range(i):
            b[k] -= L[i, k] * yi


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def cholesky_solve_vec(L, b, n):
    """Solve (L L^T) y = b in place."""
    forward_vec(L, b, n)
    backward_vec(L, b, n)


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def clamp_spd(A, n, rel_floor):
    """Replace symmetric A by its nearest matrix with eigenvalues >= floor.

    ``floor = rel_floor * max eigenvalue``.  Used only when a Cholesky
    factorisation fails (a curved fibre whose finite-part operator has a
    slightly negative eigenvalue, as reported by Maxian et al.).
    Returns the number of clamped eigenvalues.
    """
    S = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            S[i, j] = 0.5 * (A[i, j] + A[j, i])
    lam, V = np.linalg.eigh(S)
    floor = rel_floor * lam[n - 1]
    count = 0
    for i in range(n):
        if lam[i] < floor:
            lam[i] = floor
            count += 1
    for i in range(n):
        for j in range(n):
            acc = 0.0
            for k in range(n):
                acc += V[i, k] * lam[k] * V[j, k]
            A[i, j] = acc
    return count
