"""Coarse space of per-fibre rigid-body modes for the coupled PCG (two-level).

The block-Jacobi preconditioner of `core.coupled` inverts each fibre's block
exactly but does not see the stiff links and contacts between fibres: a
cluster of fibres pressed together moves as a whole, a smooth mode that
block-Jacobi damps only slowly.  The coarse space holds, per fibre f, the
rigid motions in its kinematic unknowns alpha_f (`timestep`: two tangent
rates ``dtau_k = alpha_2k n1_k + alpha_2k+1 n2_k`` per tangent, then the
midpoint velocity):

* translations: ``alpha_mp = e_b`` (b = x, y, z), tangents fixed;
* rotations about the midpoint: ``dtau_k = omega x tau_k``.  With the frame
  of `timestep.fill_frame` (``n2 = tau x n1``, so ``tau x n1 = n2`` and
  ``tau x n2 = -n1``), ``alpha_2k = omega . n2_k``, ``alpha_2k+1 = -omega . n1_k``.

``Z`` (block diagonal, fibre f's columns ``Z_f`` (n_alpha x m), m = 3 or 6)
gives the Galerkin coarse operator ``E = Z^T K Z`` of the coupled operator
``K = A + dt sum_l B_l^T h_l B_l``, assembled exactly from its pieces:

    E_ff += Z_f^T A_f Z_f,
    E_ee' += s_e s_e' dt C_le^T h_l C_le'    (C_le = J_le Z_fe, s_0 = 1, s_1 = -1)

for the two ends e, e' of every link or contact l (`coarse_blocks`), stored
sparse (6 x 6 blocks between touching fibres) and factorised by SuperLU
(`scipy.sparse.linalg.splu`).  The factors are handed to numba as CSC arrays
(`CoarseFactor`) so that the PCG loop stays one compiled function; the
triangular solves are serial, in a fixed order.

Two ways of combining the levels (`core.coupled.pcg`, ``mode``):

* additive: ``M^-1 r = B^-1 r + Z E^-1 Z^T r`` (B the block-Jacobi blocks);
* deflated (A-DEF2, Tang et al. 2009): ``u = B^-1 r``,
  ``M^-1 r = u + Z E^-1 Z^T (r - K u)``, started from ``x0 + Z E^-1 Z^T r0``:
  one more operator product per iteration, and 2-3x fewer iterations than
  additive with the same coarse space.  It needs the exact E of the system:
  with the factor of an earlier step it is not symmetric, and its solves
  can stall (the additive form stays symmetric positive definite).

A fibre touches about 14 others through links and contacts on the
workflow's networks, and the factors fill in to about half of a dense LU:
the factorisation (40 ms with 3 modes, 250 ms with 6 at 300 fibres) costs
more than the PCG iterations it saves (docs/performance.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numba import njit, prange
from scipy.sparse.linalg import splu

from .jit import FASTMATH


#: relative norm below which a rotation mode of a fibre is dropped (`rigid_modes`)
DROP_TOL = 1e-4


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def rigid_modes(V, n_modes, Z):
    """``Z[f]`` (n_alpha, n_modes): fibre f's translations (columns 0-2) and, if
    ``n_modes == 6``, its rotations about the midpoint (columns 3-5,
    orthonormalised; a zero column for the rotation about a straight fibre's
    axis), in the kinematic unknowns of the frames ``V`` (nf, n_alpha, 3)."""
    nf, na, _ = V.shape
    n_tan = (na - 3) // 2
    for f in prange(nf):
        for c in range(na):
            for m in range(n_modes):
                Z[f, c, m] = 0.0
        for b in range(3):
            Z[f, 2 * n_tan + b, b] = 1.0
        if n_modes == 6:
            for k in range(n_tan):
                for b in range(3):
                    Z[f, 2 * k, 3 + b] = V[f, 2 * k + 1, b]
                    Z[f, 2 * k + 1, 3 + b] = -V[f, 2 * k, b]
            # orthonormalise the rotations (modified Gram-Schmidt); the one
            # about a straight fibre's axis does not move it (a zero column):
            # dropped when its part orthogonal to the others is below
            # DROP_TOL of a rotation's norm (sqrt(n_tan))
            for b in range(3, 6):
                for b2 in range(3, b):
                    acc = 0.0
                    for c in range(2 * n_tan):
                        acc += Z[f, c, b2] * Z[f, c, b]
                    for c in range(2 * n_tan):
                        Z[f, c, b] -= acc * Z[f, c, b2]
                nrm = 0.0
                for c in range(2 * n_tan):
                    nrm += Z[f, c, b] * Z[f, c, b]
                nrm = np.sqrt(nrm)
                scale = 1.0 / nrm if nrm > DROP_TOL * np.sqrt(n_tan) else 0.0
                for c in range(2 * n_tan):
                    Z[f, c, b] *= scale


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def coarse_blocks(A, Z, pair_fibres, hess, J, dt, diag_out, pair_out):
    """The pieces of ``E = Z^T K Z``: ``diag_out[f] = Z_f^T A_f Z_f`` and, per
    pair l, ``pair_out[l, 2 e + e'] = s_e s_e' dt C_le^T h_l C_le'`` with
    ``C_le = J_le Z_fe`` (3 x m).  Parallel over fibres and pairs, each entry
    a fixed serial sum (independent of the thread count)."""
    nf, na, m = Z.shape
    for f in prange(nf):
        AZ = np.empty((na, m))
        for c in range(na):
            for j in range(m):
                acc = 0.0
                for c2 in range(na):
                    acc += A[f, c, c2] * Z[f, c2, j]
                AZ[c, j] = acc
        for i in range(m):
            for j in range(m):
                acc = 0.0
                for c in range(na):
                    acc += Z[f, c, i] * AZ[c, j]
                diag_out[f, i, j] = acc
        # a dropped (zero) mode: unit diagonal, so that E stays nonsingular
        # (its restriction is 0, so it never contributes)
        for i in range(m):
            if diag_out[f, i, i] == 0.0:
                diag_out[f, i, i] = 1.0
    for l in prange(pair_fibres.shape[0]):
        C = np.empty((2, 3, m))
        for e in range(2):
            f = pair_fibres[l, e]
            for a in range(3):
                for j in range(m):
                    acc = 0.0
                    for c in range(na):
                        acc += J[l, e, a, c] * Z[f, c, j]
                    C[e, a, j] = acc
        HC = np.empty((3, m))
        for e2 in range(2):
            for a in range(3):
                for j in range(m):
                    HC[a, j] = dt * (hess[l, a, 0] * C[e2, 0, j] + hess[l, a, 1] * C[e2, 1, j]
                                     + hess[l, a, 2] * C[e2, 2, j])
            for e in range(2):
                s = 1.0 if e == e2 else -1.0
                for i in range(m):
                    for j in range(m):
                        pair_out[l, 2 * e + e2, i, j] = s * (C[e, 0, i] * HC[0, j]
                                                             + C[e, 1, i] * HC[1, j]
                                                             + C[e, 2, i] * HC[2, j])


def coarse_matrix(diag, pairs, pair_fibres):
    """``E`` as a CSC matrix from the blocks of `coarse_blocks` (duplicates,
    i.e. several pairs between the same fibres, are summed in a fixed order
    by scipy's COO -> CSC conversion)."""
    nf, m, _ = diag.shape
    ii, jj = np.meshgrid(np.arange(m), np.arange(m), indexing="ij")
    f = np.arange(nf)
    rows = [(f[:, None, None] * m + ii).ravel()]
    cols = [(f[:, None, None] * m + jj).ravel()]
    vals = [diag.ravel()]
    if len(pair_fibres):
        pf = np.asarray(pair_fibres, dtype=np.int64)
        for e in range(2):
            for e2 in range(2):
                rows.append((pf[:, e, None, None] * m + ii).ravel())
                cols.append((pf[:, e2, None, None] * m + jj).ravel())
                vals.append(pairs[:, 2 * e + e2].ravel())
    n = nf * m
    return sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(n, n)).tocsc()


@dataclass
class CoarseFactor:
    """SuperLU factors ``Pr E Pc = L U`` of the coarse operator as plain
    CSC arrays for `coarse_solve` (``E = Pr^T L U Pc^T``)."""

    perm_r: np.ndarray
    perm_c: np.ndarray
    L_ptr: np.ndarray
    L_idx: np.ndarray
    L_val: np.ndarray
    U_ptr: np.ndarray
    U_idx: np.ndarray
    U_val: np.ndarray

    @classmethod
    def empty(cls):
        i = np.zeros(1, dtype=np.int64)
        z = np.zeros(0, dtype=np.int64)
        return cls(z, z, i, z, np.zeros(0), i, z, np.zeros(0))

    @classmethod
    def factorise(cls, E):
        """Factorise the SPD coarse matrix E (CSC): symmetric ordering (minimum
        degree on E + E^T) and diagonal pivots, i.e. a Cholesky-like LU."""
        lu = splu(E, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                  options={"SymmetricMode": True})
        L = lu.L.tocsc()
        U = lu.U.tocsc()
        L.sort_indices()
        U.sort_indices()
        return cls(lu.perm_r.astype(np.int64), lu.perm_c.astype(np.int64),
                   L.indptr.astype(np.int64), L.indices.astype(np.int64), L.data,
                   U.indptr.astype(np.int64), U.indices.astype(np.int64), U.data)

    @property
    def arrays(self):
        return (self.perm_r, self.perm_c, self.L_ptr, self.L_idx, self.L_val,
                self.U_ptr, self.U_idx, self.U_val)

    @property
    def nnz(self) -> int:
        return len(self.L_val) + len(self.U_val)


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def coarse_solve(perm_r, perm_c, L_ptr, L_idx, L_val, U_ptr, U_idx, U_val, b, x, w):
    """x = E^-1 b with the factors of `CoarseFactor` (w: scratch of b's size).
    Serial column-oriented triangular solves (fixed order)."""
    n = b.shape[0]
    for i in range(n):
        w[perm_r[i]] = b[i]
    # L: unit lower triangular (its stored diagonal is 1)
    for j in range(n):
        wj = w[j]
        for k in range(L_ptr[j], L_ptr[j + 1]):
            i = L_idx[k]
            if i > j:
                w[i] -= L_val[k] * wj
    # U: upper triangular, the diagonal last in each sorted column
    for j in range(n - 1, -1, -1):
        end = U_ptr[j + 1] - 1
        wj = w[j] / U_val[end]
        w[j] = wj
        for k in range(U_ptr[j], end):
            w[U_idx[k]] -= U_val[k] * wj
    for i in range(n):
        x[i] = w[perm_c[i]]


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def restrict(Z, r, out):
    """out = Z^T r (coarse vector, fibre-major: out[f * m + j])."""
    nf, na, m = Z.shape
    for f in prange(nf):
        for j in range(m):
            acc = 0.0
            for c in range(na):
                acc += Z[f, c, j] * r[f, c]
            out[f * m + j] = acc


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def prolong_add(Z, w, y):
    """y += Z w."""
    nf, na, m = Z.shape
    for f in prange(nf):
        for c in range(na):
            acc = 0.0
            for j in range(m):
                acc += Z[f, c, j] * w[f * m + j]
            y[f, c] += acc


def coarse_operator(A, Z, pair_fibres, hess, J, dt):
    """The coarse operator ``E = Z^T K Z`` (CSC) of a coupled system with the
    rigid modes Z of `rigid_modes`."""
    nf, _, m = Z.shape
    diag = np.empty((nf, m, m))
    pairs = np.empty((len(pair_fibres), 4, m, m))
    coarse_blocks(A, Z, pair_fibres, hess, J, dt, diag, pairs)
    return coarse_matrix(diag, pairs, pair_fibres)


def build_coarse(A, V, pair_fibres, hess, J, dt, n_modes):
    """Rigid modes, the coarse operator and its factor for one coupled system.
    Returns (Z, E (CSC), CoarseFactor)."""
    nf, na, _ = A.shape
    Z = np.empty((nf, na, n_modes))
    rigid_modes(V, n_modes, Z)
    E = coarse_operator(A, Z, pair_fibres, hess, J, dt)
    return Z, E, CoarseFactor.factorise(E)
