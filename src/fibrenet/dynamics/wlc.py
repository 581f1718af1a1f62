"""Equilibrium references of the worm-like chain: the continuum formulas and
the exact equilibrium of the *discrete* chain by Metropolis Monte Carlo.

The Brownian integrator (`fibrenet.dynamics.brownian`) must reproduce the
discrete chain's equilibrium ``p(tau) ∝ exp(-E_bend / kT)`` on the N unit
spheres of the tangents; `discrete_wlc_reference` samples it independently
of any mobility or time step, and its difference from the continuum
formulas is the spatial discretisation error.  `equilibrium_fibres` runs
free Brownian fibres and time-averages the same observables, for the
comparison.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..core.chebyshev import discretisation

__all__ = ["equilibrium_fibres", "wlc_tangent_correlation", "wlc_mean_square_end_to_end",
           "fibre_statistics", "discrete_wlc_reference"]


# --------------------------------------------------------------------- exact WLC
def wlc_tangent_correlation(ds, persistence_length):
    """Continuum WLC ``<tau(s).tau(s')> = exp(-|s - s'| / l_p)``."""
    return np.exp(-np.abs(np.asarray(ds, dtype=float)) / persistence_length)


def wlc_mean_square_end_to_end(length, persistence_length):
    """Continuum WLC ``<R^2> = 2 l_p l - 2 l_p^2 (1 - exp(-l / l_p))``."""
    lp = persistence_length
    return 2.0 * lp * length - 2.0 * lp ** 2 * (1.0 - math.exp(-length / lp))


# --------------------------------------------------------------- statistics
def fibre_statistics(tau, positions):
    """Per fibre: tangent correlation matrix (nf, N, N) and R^2 (nf,)."""
    corr = np.einsum("fka,fma->fkm", tau, tau)
    r = positions[:, -1, :] - positions[:, 0, :]
    return corr, np.einsum("fa,fa->f", r, r)


# ------------------------------------------------- discrete reference (Monte Carlo)
@njit(cache=True, error_model="numpy")
def _metropolis(tau, B, beta_ei, n_sweeps, n_burn, step, seed, corr_out, r2_out, chi_end):
    """Single-tangent Metropolis on (S^2)^N for ``exp(-beta EI tau^T B tau / 2)``.

    Proposals rotate one tangent by a random small rotation (symmetric, so
    the uniform measure on the sphere is the reference measure).  ``chi_end``
    (N,) maps the tangents to ``X(l) - X(0)`` per component.
    """
    np.random.seed(seed)
    nf, n, _ = tau.shape
    for f in range(nf):
        t = tau[f]
        # local field h_k = sum_m B[k, m] t_m
        h = np.zeros((n, 3))
        for k in range(n):
            for m in range(n):
                for a in range(3):
                    h[k, a] += B[k, m] * t[m, a]
        count = 0
        for sweep in range(n_sweeps):
            for k in range(n):
                # proposal: t + step * gaussian, normalised (symmetric on the sphere)
                p = np.empty(3)
                nrm = 0.0
                for a in range(3):
                    p[a] = t[k, a] + step * np.random.standard_normal()
                    nrm += p[a] * p[a]
                nrm = math.sqrt(nrm)
                for a in range(3):
                    p[a] /= nrm
                # dE = EI [ (p - t) . h_k + B_kk (|p|^2 - |t|^2)/2 - B_kk (p - t).t ... ]
                dE = 0.0
                for a in range(3):
                    dd = p[a] - t[k, a]
                    dE += dd * (h[k, a] - B[k, k] * t[k, a]) + 0.5 * B[k, k] * (
                        p[a] * p[a] - t[k, a] * t[k, a])
                dE *= beta_ei
                if dE <= 0.0 or np.random.random() < math.exp(-dE):
                    for m in range(n):
                        for a in range(3):
                            h[m, a] += B[m, k] * (p[a] - t[k, a])
                    for a in range(3):
                        t[k, a] = p[a]
            if sweep >= n_burn:
                for k in range(n):
                    for m in range(n):
                        corr_out[f, k, m] += (t[k, 0] * t[m, 0] + t[k, 1] * t[m, 1]
                                              + t[k, 2] * t[m, 2])
                r2 = 0.0
                for a in range(3):
                    acc = 0.0
                    for k in range(n):
                        acc += chi_end[k] * t[k, a]
                    r2 += acc * acc
                r2_out[f] += r2
                count += 1
        for k in range(n):
            for m in range(n):
                corr_out[f, k, m] /= count
        r2_out[f] /= count


def discrete_wlc_reference(n_tangent, persistence_length, n_chains=64, n_sweeps=20000,
                           n_burn=2000, seed=0, length=1.0):
    """Exact equilibrium of the *discrete* chain by Metropolis Monte Carlo.

    Samples ``p(tau) ∝ exp(-(l_p/2) tau^T B tau)`` (``B`` = ``bending_tau``,
    the bending energy of the tangent interpolant, ``l_p = EI / kT``) with
    respect to the uniform measure on the N unit spheres: what the Brownian
    scheme must reproduce, independent of any mobility or time step.  The
    difference from the continuum WLC is the spatial discretisation error.

    Returns ``corr`` (n_chains, N, N), ``r2`` (n_chains,) chain averages.
    """
    d = discretisation(n_tangent, 3, length)
    B = np.ascontiguousarray(d.bending_tau[:n_tangent, :n_tangent])
    chi_end = np.ascontiguousarray(d.chi[-1, :n_tangent] - d.chi[0, :n_tangent])
    rng = np.random.default_rng(seed)
    tau = np.zeros((n_chains, n_tangent, 3))
    tau[:, :, 2] = 1.0
    # random global orientation does not matter; start straight
    corr = np.zeros((n_chains, n_tangent, n_tangent))
    r2 = np.zeros(n_chains)
    step = min(1.0, 0.9 / math.sqrt(max(persistence_length, 1e-3) * float(np.max(np.diag(B)))))
    _metropolis(tau, B, float(persistence_length), int(n_sweeps), int(n_burn), step,
                int(rng.integers(2 ** 31)), corr, r2, chi_end)
    return {"corr": corr, "r2": r2, "s_tangent": d.s_tangent.copy()}


def equilibrium_fibres(n_fibres, *, kT, bending_stiffness, n_tangent, dt, t_equilibrate,
                       t_sample, sample_every=1, radius=0.008, mobility=None, seed=0,
                       spacing=2.0, scheme="modified_backward_euler",
                       mobility_model="tangent_local"):
    """Run free Brownian fibres and time-average the WLC observables per fibre.

    Fibres start straight on a cubic lattice (``spacing`` apart; no
    fibre-fibre forces exist without links, so overlaps are harmless).

    Returns
    -------
    dict
        ``corr`` (nf, N, N) per-fibre time averages of ``tau_k . tau_m``,
        ``r2`` (nf,) of ``|X(l) - X(0)|^2``, ``s_tangent``, ``n_samples``,
        ``wall`` seconds.  Fibres are independent, so standard errors
        follow from the spread over fibres.
    """
    import time as _t

    from .brownian import BrownianFibres
    from .geometry import straight_fibres

    rng = np.random.default_rng(seed)
    m = int(math.ceil(n_fibres ** (1 / 3)))
    grid = np.stack(np.meshgrid(*(np.arange(m),) * 3, indexing="ij"), -1).reshape(-1, 3)
    mid = spacing * grid[:n_fibres].astype(float)
    dirs = rng.standard_normal((n_fibres, 3))
    X = straight_fibres(mid, dirs, n_tangent)
    bf = BrownianFibres(X, kT=kT, radius=radius, bending_stiffness=bending_stiffness, dt=dt,
                        mobility=mobility, seed=rng.integers(2 ** 63),
                        scheme=scheme, mobility_model=mobility_model)
    w0 = _t.perf_counter()
    for _ in range(int(round(t_equilibrate / dt))):
        bf.step()
    n_sample_steps = int(round(t_sample / dt))
    corr = np.zeros((n_fibres, n_tangent, n_tangent))
    r2 = np.zeros(n_fibres)
    count = 0
    for i in range(n_sample_steps):
        bf.step()
        if (i + 1) % sample_every == 0:
            c, r = fibre_statistics(bf.tau, bf.positions)
            corr += c
            r2 += r
            count += 1
    return {"corr": corr / count, "r2": r2 / count, "s_tangent": bf.disc.s_tangent.copy(),
            "n_samples": count, "wall": _t.perf_counter() - w0, "clamped": bf.clamped_total}
