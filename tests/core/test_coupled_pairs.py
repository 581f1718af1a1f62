"""The coupled operator's pairs of rank 1 (contacts in their normal frame)
against the full 3 x 3 form of the same pairs (`tests/naive.py`)."""

import numpy as np
import pytest

from fibrenet.core.coarse import CoarseFactor
from fibrenet.core.coupled import (build_preconditioner, coupled_matvec, link_ends_by_fibre,
                                   normal_jacobians, pcg, point_jacobians)

import naive


@pytest.fixture(scope="module")
def system():
    """12 fibres, n_alpha = 2 n_tan + 3 with n_tan = 5; 20 links (full PSD
    3 x 3 blocks) and 30 contacts ``k n n^T``, random but reproducible."""
    rng = np.random.default_rng(7)
    nf, n_tan, n_pos = 12, 5, 6
    na = 2 * n_tan + 3
    A = np.empty((nf, na, na))
    for f in range(nf):
        M = rng.normal(size=(na, na))
        A[f] = M @ M.T + na * np.eye(na)
    V = rng.normal(size=(nf, na, 3))
    nl, nc = 20, 30

    def pairs(n):
        i = rng.integers(0, nf, n)
        j = (i + rng.integers(1, nf, n)) % nf
        return np.column_stack([i, j]).astype(np.int64)

    fl, fc = pairs(nl), pairs(nc)
    L = rng.normal(size=(nl, 3, 3))
    h_links = np.einsum("lab,lcb->lac", L, L)
    n = rng.normal(size=(nc, 3))
    n /= np.linalg.norm(n, axis=1)[:, None]
    k = rng.uniform(0.5, 50.0, nc)
    k[3] = 0.0                                   # a contact without force
    rows = rng.normal(size=(nl + nc, 2, n_pos))
    fibres = np.concatenate([fl, fc])
    J_full = np.empty((nl + nc, 2, 3, na))
    point_jacobians(fibres, rows, V, n_tan, J_full)
    h_full = np.concatenate([h_links, k[:, None, None] * n[:, :, None] * n[:, None, :]])
    J_mixed = J_full.copy()
    normal_jacobians(fc, rows[nl:], n, V, n_tan, J_mixed[nl:])
    h_mixed = h_full.copy()
    h_mixed[nl:] = 0.0
    h_mixed[nl:, 0, 0] = k
    rank = np.full(nl + nc, 3, dtype=np.int64)
    rank[nl:] = 1
    es, ends = link_ends_by_fibre(fibres, nf)
    dt = 0.3
    K = naive.coupled_operator(A, fibres, h_full, J_full, dt)
    return dict(A=A, fibres=fibres, rank=rank, hess=h_mixed, J=J_mixed, es=es, ends=ends,
                dt=dt, K=K, nf=nf, na=na, rng=rng)


def test_rank_one_pairs_give_the_full_operator(system):
    """Column by column, `coupled_matvec` with the contacts as rank-1 pairs
    is the dense operator of their full 3 x 3 form to 1e-13 of its largest
    entry (a sum of O(10^2) products: round-off)."""
    s = system
    nf, na = s["nf"], s["na"]
    e = np.zeros((nf, na))
    y = np.empty((nf, na))
    g = np.empty((len(s["fibres"]), 3))
    K = np.empty_like(s["K"])
    for col in range(nf * na):
        e[:] = 0.0
        e.flat[col] = 1.0
        coupled_matvec(s["A"], s["fibres"], s["rank"], s["hess"], s["J"], e, s["dt"], s["es"],
                       s["ends"], g, y)
        K[:, col] = y.ravel()
    scale = np.abs(s["K"]).max()
    assert np.abs(K - s["K"]).max() <= 1e-13 * scale
    assert np.abs(K - K.T).max() <= 1e-13 * scale


def test_rank_one_preconditioner_blocks(system):
    """Each factorised block L L^T is the dense operator's diagonal block
    (links' and contacts' own terms included) to 1e-13 of its largest entry."""
    s = system
    nf, na = s["nf"], s["na"]
    P = np.zeros((nf, na, na))
    assert build_preconditioner(s["A"], s["rank"], s["hess"], s["J"], s["dt"], s["es"],
                                s["ends"], P) == -1
    for f in range(nf):
        Lf = np.tril(P[f])
        block = s["K"][f * na:(f + 1) * na, f * na:(f + 1) * na]
        assert np.abs(Lf @ Lf.T - block).max() <= 1e-13 * np.abs(block).max()


def test_rank_one_pcg_reaches_the_dense_solution(system):
    """PCG (block-Jacobi) at rtol 1e-12 reaches the dense solve of the full
    operator within cond(K) x rtol."""
    s = system
    nf, na = s["nf"], s["na"]
    P = np.zeros((nf, na, na))
    build_preconditioner(s["A"], s["rank"], s["hess"], s["J"], s["dt"], s["es"], s["ends"], P)
    rhs = s["rng"].normal(size=(nf, na))
    x = np.zeros((nf, na))
    rtol = 1e-12
    its, res = pcg(s["A"], s["fibres"], s["rank"], s["hess"], s["J"], s["es"], s["ends"], rhs,
                   s["dt"], P, np.zeros((nf, na, 0)), CoarseFactor.empty().arrays, 0, x, rtol, 1000)
    assert its > 0 and res <= rtol
    exact = np.linalg.solve(s["K"], rhs.ravel())
    cond = np.linalg.cond(s["K"])
    assert np.linalg.norm(x.ravel() - exact) <= cond * rtol * np.linalg.norm(exact)


@pytest.mark.parametrize("n_pairs", [0, 1, 7, 2000])
def test_ends_by_fibre_is_the_stable_argsort(n_pairs):
    """The CSR list of pair ends per fibre equals the stable argsort of
    `tests/naive.py` (no pairs, one, and many with repeated fibres)."""
    rng = np.random.default_rng(n_pairs)
    fibres = rng.integers(0, 40, (n_pairs, 2))
    start, ends = link_ends_by_fibre(fibres, 40)
    ref_start, ref_ends = naive.link_ends_by_fibre(fibres, 40)
    assert np.array_equal(start, ref_start)
    assert np.array_equal(ends, ref_ends)


def test_ends_by_fibre_rejects_fibres_out_of_range():
    """A pair naming a fibre outside 0..n-1 is refused with the range, not
    written out of bounds."""
    with pytest.raises(ValueError, match="link_fibres must index fibres 0..39"):
        link_ends_by_fibre(np.array([[0, 40]]), 40)
    with pytest.raises(ValueError, match="got -1"):
        link_ends_by_fibre(np.array([[-1, 3]]), 40)


@pytest.mark.parametrize("nf", [1, 3, 4, 5, 7, 300])
def test_pcg_dot_product_sums_in_fibre_order(nf):
    """The PCG's serial dot product against math.fsum of the same products:
    within the bound of recursive summation, (nf + na) eps sum |a b|."""
    import math

    from fibrenet.core.coupled import _dot

    rng = np.random.default_rng(nf)
    a, b = rng.normal(size=(2, nf, 21))
    exact = math.fsum((a * b).ravel())
    bound = (nf + 21) * np.finfo(float).eps * np.abs(a * b).sum()
    assert abs(_dot(a, b) - exact) <= bound
