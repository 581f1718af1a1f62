"""Brownian dynamics of inextensible fibres (docs/model.md section 9).

Target
------
Overdamped Langevin dynamics on the constraint manifold (unit tangents
``tau_k`` on N spheres, free midpoint) whose equilibrium is the discrete
worm-like chain ``p ∝ exp(-E_bend / kT)`` with respect to the *uniform*
measure on the tangents (and Lebesgue measure for the midpoint), the
discrete analogue of ``<tau(s).tau(s')> = exp(-|s - s'| / l_p)``.
:func:`fibrenet.dynamics.wlc.discrete_wlc_reference` samples that target exactly (Metropolis),
independently of any mobility or time step.

Notation (per fibre)
--------------------
``x = (tau_1..tau_N, X_mp)``, ``X = chi x`` the nodes, ``alpha`` the
components of ``dx/dt`` in the frame ``v_c`` (two unit normals per tangent,
then the three axes), ``E_bend = (EI/2) tau^T B tau``.

Time step: modified backward Euler (default)
--------------------------------------------
Bending implicit (backward Euler, L-stable) plus an O(1) extra noise term
of covariance ``kT EI B_v`` (Maxian's "modified backward Euler"): for every
linear bending mode, rate lambda, the stationary variance is then exactly
``kT / k`` at any dt (plain BE gives ``kT / k / (1 + lambda dt / 2)``; the
trapezoidal rule is exact for linear modes but only marginally stable and
was measured to heat the chain to E_bend ~ 850 kT instead of ~ 11 kT at
N = 12, l_p = 4, dt = 1e-4).

Mobility models
---------------
``tangent_local`` (default, used by ``fibrenet generate``)
    A configuration-independent resistance per tangent, ``zeta_t w_k``
    isotropic in the tangent's normal plane, and an isotropic midpoint
    resistance (:func:`tangent_local_resistance`: a straight rod's rigid
    rotation and mean translation match local slender-body theory).  Its
    Ito drift ``kT div M`` is exactly zero on the product of spheres, the
    noise is diagonal, and each tangent's update is a geodesic (Rodrigues)
    step, so the scheme converges to the exact discrete equilibrium
    (measured: ``tests/dynamics/test_brownian.py``, docs/decisions.md D3).  It is not the
    hydrodynamics of the shear runs: dynamics during construction are
    approximate (bending relaxation rates differ from SBT by O(1) factors),
    equilibrium structure is exact.
``slender_body``
    The core's Galerkin SBT mobility with the Ito drift by a random finite
    difference on the manifold (one-step covariance exact, RFD matches the
    exact divergence).  MEASURED BIASED: at N = 6, l_p = 1 it gives
    ``<tau_1.tau_N>`` = 0.59 (dt = 1e-4) and 0.56 (1e-5) against the exact
    0.40; without the drift 0.09.  Free fibres without bending converge
    only slowly with dt (<tau_3.tau_4> = -0.44, -0.31, -0.06 at dt = 1e-3,
    1e-4, 1e-5 against 0): the end-localised Chebyshev modes have a mobility
    ~1e5 times the rigid-body one, so the Euler-Maruyama weak error of the
    configuration-dependent drift is huge.  Kept for study only; a midpoint
    scheme (Maxian et al.) is the known remedy, not implemented.

Reproducibility: one ``numpy.random.Generator`` draws the whole noise array
per step in C order (fibre, component); every kernel is per fibre with a
fixed operation order, so results do not depend on the thread count.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..core.jit import FASTMATH
from ..core.dense import backward_vec, cholesky_inplace, cholesky_solve_vec
from ..core.mobility import straight_rod_mobility
from ..core.timestep import (STATUS_OK, STATUS_SOLVE_FAILED, add_generalised_force,
                            assemble_fibres, fill_frame, positions_from_state, rotate_tangent,
                            solve_fibre_blocks)
from .simulation import FibreBlowUp, Mobility, Simulation

#: mobility of the Brownian step (see the module docstring)
MOBILITY_MODELS = ("tangent_local", "slender_body")

#: Brownian schemes -> implicitness of the bending force
SCHEMES = {"modified_backward_euler": 1.0, "backward_euler": 1.0, "trapezoidal": 0.5}

__all__ = ["BrownianFibres"]


# ------------------------------------------------------------- tangent-local mobility
def tangent_local_resistance(disc, radius: float, length: float = 1.0,
                             viscosity: float = 1.0) -> tuple[np.ndarray, float]:
    """Resistances of the tangent-local Brownian mobility.

    Tangent k: ``zeta_t w_k`` (w_k the quadrature weight of the tangent node,
    ``zeta_t = zeta_perp l^2 / 12``), so that a rigid rotation of a straight
    rod has the local-SBT resistance ``zeta_perp l^3 / 12``; midpoint: the
    isotropic resistance whose mobility is the orientation average
    ``(1/(zeta_par l) + 2/(zeta_perp l)) / 3``.  ``zeta`` from Keller-Rubinow
    local drag with ``c = ln(1/eps^2)``.

    Returns
    -------
    (ndarray (N,), float)
    """
    c = math.log((length / radius) ** 2)
    par, perp = straight_rod_mobility(c, viscosity)   # velocity per force density
    zeta_perp = 1.0 / perp
    n = disc.n_tangent
    w = disc.chi[-1, :n] - disc.chi[0, :n]            # int of the Lagrange basis
    res_tan = np.ascontiguousarray(zeta_perp * length ** 2 / 12.0 * w)
    mob_mp = (par + 2.0 * perp) / (3.0 * length)
    return res_tan, 1.0 / mob_mp


# ------------------------------------------------------------------- kernels
@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def _projected_brownian_force(LG, xi, W, chi, chi_inv, tau, scale, status, out):
    """Per fibre: ``out = chi^-T P chi^T (scale W L^-T xi)`` (see module docstring)."""
    nf = tau.shape[0]
    n_pos = chi.shape[0]
    n_tan = n_pos - 1
    n3 = 3 * n_pos
    for f in prange(nf):
        if status[f] != STATUS_OK:
            continue
        h = np.empty(n3)
        for r in range(n3):
            h[r] = xi[f, r]
        backward_vec(LG[f], h, n3)
        FB = np.empty((n_pos, 3))
        for j in range(n_pos):
            for a in range(3):
                acc = 0.0
                for m in range(n_pos):
                    acc += W[j, m] * h[3 * m + a]
                FB[j, a] = scale * acc
        y = np.empty((n_pos, 3))
        for k in range(n_pos):
            for a in range(3):
                acc = 0.0
                for j in range(n_pos):
                    acc += chi[j, k] * FB[j, a]
                y[k, a] = acc
        for k in range(n_tan):
            d = y[k, 0] * tau[f, k, 0] + y[k, 1] * tau[f, k, 1] + y[k, 2] * tau[f, k, 2]
            for a in range(3):
                y[k, a] -= d * tau[f, k, a]
        for j in range(n_pos):
            for a in range(3):
                acc = 0.0
                for k in range(n_pos):
                    acc += chi_inv[k, j] * y[k, a]
                out[f, j, a] = acc


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def _rotate(tau_base, xmp_base, tau_frame, alpha, V, h, status, tau_out, xmp_out):
    """Rotate ``tau_base`` by ``Omega_k = tau_frame_k x (alpha . v)_k`` over h.

    Rodrigues rotation of each tangent (renormalised to round-off), and
    ``xmp_out = xmp_base + h U_mp``.
    """
    nf = tau_base.shape[0]
    n_tan = tau_base.shape[1]
    for f in prange(nf):
        if status[f] != STATUS_OK:
            for k in range(n_tan):
                for a in range(3):
                    tau_out[f, k, a] = tau_base[f, k, a]
            for a in range(3):
                xmp_out[f, a] = xmp_base[f, a]
            continue
        for k in range(n_tan):
            rotate_tangent(alpha[f], V[f], k, tau_frame[f, k], tau_base[f, k], h, tau_out[f, k])
            nrm = math.sqrt(tau_out[f, k, 0] ** 2 + tau_out[f, k, 1] ** 2 + tau_out[f, k, 2] ** 2)
            for a in range(3):
                tau_out[f, k, a] /= nrm
        for a in range(3):
            xmp_out[f, a] = xmp_base[f, a] + h * alpha[f, 2 * n_tan + a]


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def _tangent_local_solve(tau, ei, f_ext, xi, xi_bend, chi, B, B_sqrt, res_tan, res_mp,
                         kT, dt, modified, status, alpha_out, V_out):
    """The velocities of one (modified) backward-Euler Brownian step, tangent-local mobility.

    Per fibre, in the frame ``v_c`` (two unit normals per tangent, then the
    axes), solve ``(R + dt EI B_v) alpha = g`` with ``R = diag(res)`` and

    ``g = K^T F_ext - EI B_v tau^n + sqrt(2 kT R / dt) xi
    [+ sqrt(kT EI) (B^1/2 xi_bend) . v]``,

    writing ``alpha`` and the frame to ``alpha_out``, ``V_out`` (:func:`_rotate`
    then moves the fibres).  ``R`` does not depend on the configuration and is isotropic in
    each tangent's normal plane, so the Ito drift ``kT div M`` is exactly
    zero and the step needs no random finite difference.
    """
    nf, n = tau.shape[0], tau.shape[1]
    na = 2 * n + 3
    n_pos = n + 1
    for f in prange(nf):
        V = V_out[f]
        fill_frame(tau[f], V)
        # generalised tangent forces y_k (3-vectors) and the midpoint force
        y = np.zeros((n_pos, 3))
        for k in range(n_pos):
            for a in range(3):
                acc = 0.0
                for j in range(n_pos):
                    acc += chi[j, k] * f_ext[f, j, a]
                y[k, a] = acc
        amp_bend = math.sqrt(kT * ei[f]) if modified else 0.0
        for k in range(n):
            for a in range(3):
                acc = 0.0
                nz = 0.0
                for m in range(n):
                    acc += B[k, m] * tau[f, m, a]
                    nz += B_sqrt[k, m] * xi_bend[f, m, a]
                y[k, a] += -ei[f] * acc + amp_bend * nz
        A = np.zeros((na, na))
        rhs = np.zeros(na)
        dtei = dt * ei[f]
        for c in range(na):
            if c < 2 * n:
                k = c // 2
                r = res_tan[k]
                for c2 in range(2 * n):
                    k2 = c2 // 2
                    vv = V[c, 0] * V[c2, 0] + V[c, 1] * V[c2, 1] + V[c, 2] * V[c2, 2]
                    A[c, c2] += dtei * B[k, k2] * vv
            else:
                k = n
                r = res_mp
            A[c, c] += r
            rhs[c] = (V[c, 0] * y[k, 0] + V[c, 1] * y[k, 1] + V[c, 2] * y[k, 2]
                      + math.sqrt(2.0 * kT * r / dt) * xi[f, c])
        if not cholesky_inplace(A, na):
            status[f] = STATUS_SOLVE_FAILED
            continue
        cholesky_solve_vec(A, rhs, na)
        for c in range(na):
            alpha_out[f, c] = rhs[c]


# ------------------------------------------------------------------ integrator
class BrownianFibres:
    """Brownian inextensible fibres, no background flow (network construction).

    Parameters
    ----------
    positions : array_like (n_fibres, N + 1, 3)
        Initial node positions (inextensible, e.g. ``straight_fibres``).
    kT : float
        Thermal energy (>= 0; 0 gives deterministic relaxation).
    radius, bending_stiffness, dt, mobility, length, n_uniform
        As for :class:`fibrenet.dynamics.simulation.Simulation` (which validates them
        and provides the operators).
    seed : int, SeedSequence or None
        Seed of the one ``numpy.random.default_rng`` stream of the noise.
    scheme : {"modified_backward_euler", "backward_euler", "trapezoidal"}
        Treatment of the bending force (see the module docstring).
    mobility_model : {"tangent_local", "slender_body"}
        ``slender_body`` is measured biased (module docstring).
    """

    def __init__(self, positions, *, kT: float, radius: float, bending_stiffness, dt: float,
                 mobility: Mobility | None = None, length: float = 1.0, seed=None,
                 n_uniform: int = 3, scheme: str = "modified_backward_euler",
                 mobility_model: str = "tangent_local"):
        if isinstance(kT, bool) or not isinstance(kT, (int, float, np.floating)) \
                or not math.isfinite(kT) or kT < 0:
            raise ValueError(f"kT must be a finite number >= 0, got {kT!r}")
        if mobility_model not in MOBILITY_MODELS:
            raise ValueError(f"mobility_model must be one of {MOBILITY_MODELS}, "
                             f"got {mobility_model!r}")
        if scheme not in SCHEMES:
            raise ValueError(f"scheme must be one of {sorted(SCHEMES)}, got {scheme!r}")
        self.sim = Simulation(positions, radius=radius, bending_stiffness=bending_stiffness,
                              dt=dt, mobility=mobility, length=length, n_uniform=n_uniform)
        self.kT = float(kT)
        self.scheme = scheme
        self.bending_theta = SCHEMES[scheme]
        self.modified_noise = scheme == "modified_backward_euler"
        self.mobility_model = mobility_model
        self.rng = np.random.default_rng(seed)
        s = self.sim
        nf, n = s.n_fibres, s.n_tangent
        self.tau = s.tau.copy()
        self.xmp = s.xmp.copy()
        self.time = 0.0
        self.step_count = 0
        na, n3 = 2 * n + 3, 3 * (n + 1)
        self._A = np.zeros((nf, na, na))
        self._rhs = np.zeros((nf, na))
        self._alpha = np.zeros((nf, na))
        self._LG = np.zeros((nf, n3, n3))
        self._V = np.zeros((nf, na, 3))
        self._status = np.zeros(nf, dtype=np.int64)
        self._n_clamped = np.zeros(nf, dtype=np.int64)
        self._zero = np.zeros((nf, n + 1, 3))
        self._ei0 = np.zeros(nf)
        self._FP = np.zeros((nf, n + 1, 3))
        self._tau_half = np.empty_like(self.tau)
        self._xmp_half = np.empty_like(self.xmp)
        self._tau_new = np.empty_like(self.tau)
        self._xmp_new = np.empty_like(self.xmp)
        self.clamped_total = 0
        #: step of the random finite difference (radians of tangent rotation)
        self.rfd_delta = 1e-4
        self._A2 = np.zeros_like(self._A)
        self._rhs2 = np.zeros_like(self._rhs)
        self._alpha2 = np.zeros_like(self._alpha)
        self._LG2 = np.zeros_like(self._LG)
        self._V2 = np.zeros_like(self._V)
        self._tau_pm = np.empty_like(self.tau)
        self._xmp_pm = np.empty_like(self.xmp)
        # symmetric square root of the tangent bending matrix B (PSD, rank N - 1):
        # the modified-backward-Euler noise has generalised-force covariance kT EI B_v
        B = self.disc.bending_tau[:n, :n]
        lam, vec = np.linalg.eigh(0.5 * (B + B.T))
        self._bending_sqrt = np.ascontiguousarray((vec * np.sqrt(np.clip(lam, 0.0, None))) @ vec.T)
        self._bending_tangent = np.ascontiguousarray(B)
        # tangent-local resistances (see the module docstring): straight-rod drag with
        # the ellipsoidal constant c = ln(1/eps^2); rigid rotation and mean translation
        # of a straight rod come out as in local slender-body theory
        self.resistance_tangent, self.resistance_midpoint = tangent_local_resistance(
            self.disc, radius, length, s.mobility.viscosity)

    # -------------------------------------------------------------- access
    @property
    def disc(self):
        return self.sim.disc

    @property
    def dt(self) -> float:
        return self.sim.dt

    @property
    def n_fibres(self) -> int:
        return self.tau.shape[0]

    @property
    def positions(self) -> np.ndarray:
        """Current node positions (n_fibres, N + 1, 3)."""
        return positions_from_state(self.tau, self.xmp, self.disc.chi)

    # ------------------------------------------------------------ stepping
    def mobility_system(self) -> tuple[np.ndarray, np.ndarray]:
        """``(A, V)`` at the current state, without bending: ``A = K^T N^-1 K``
        per fibre (n_fibres, 2N + 3, 2N + 3), the inverse of the constrained
        mobility whose one-step covariance ``2 kT dt A^-1`` the noise must
        reproduce, and the frame vectors ``V`` (n_fibres, 2N + 3, 3) in which
        the tangent rotations are expressed (rows 2k, 2k + 1: the two normals
        of tangent k)."""
        self._status[:] = 0
        self._assemble(self.tau, self.xmp, self._ei0, self._zero, 0.0)
        return self._A.copy(), self._V.copy()

    def _assemble(self, tau, xmp, ei, force, dt_implicit):
        s, d = self.sim, self.disc
        inv8pimu, G_scalar, coef_aniso = s.local_mobility_operands
        assemble_fibres(tau, xmp, ei, force, self._zero, dt_implicit, 0.0,
                        s.mobility.finite_part, inv8pimu,
                        d.chi, d.W, d.W_chi, d.bending_force_tau, d.bending_tau,
                        d.tangent_to_position, d.tangent_to_up, d.E_up, G_scalar,
                        coef_aniso, d.D, d.finite_part_Q, d.s_position,
                        self._A, self._rhs, self._LG, self._V, self._status, self._n_clamped)
        self._check("mobility factorisation failed")

    def _check(self, reason):
        if np.any(self._status != STATUS_OK):
            f = int(np.flatnonzero(self._status)[0])
            raise FibreBlowUp(self.step_count, self.time, f, reason)

    def step(self, forces=None) -> None:
        """Advance one step (see the module docstring for the scheme).

        Parameters
        ----------
        forces : ndarray (n_fibres, N + 1, 3), optional
            Explicit nodal forces evaluated at the current positions (e.g.
            cross-linkers).
        """
        d = self.disc
        dt = self.dt
        nf = self.n_fibres
        na = self._A.shape[1]
        self._status[:] = 0
        if self.mobility_model == "tangent_local":
            self._step_tangent_local(forces)
            return
        # random numbers, one stream, fixed order: nodal noise, then RFD direction
        xi = self.rng.standard_normal((nf, 3 * d.n_position))
        w = self.rng.standard_normal((nf, na))
        xi_bend = self.rng.standard_normal((nf, self.tau.shape[1], 3)) if self.modified_noise else None
        ei = self.sim.bending_stiffness
        f_ext = self._zero if forces is None else np.ascontiguousarray(forces, dtype=float)
        # 1. system at X^n: mobility, K, implicit bending, explicit forces
        self._assemble(self.tau, self.xmp, ei, f_ext, self.bending_theta * dt)
        # 2. Brownian force sqrt(2 kT/dt) W L^-T xi (covariance (2kT/dt) N^-1)
        if self.kT > 0:
            _projected_brownian_force(self._LG, xi, d.W, d.chi, d.chi_inv, self.tau,
                                      math.sqrt(2.0 * self.kT / dt), self._status, self._FP)
            add_generalised_force(self._FP, d.chi, self._V, self._status, self._rhs)
            if self.modified_noise:
                # 2b. modified backward Euler: an O(1) extra generalised force with
                # covariance kT EI B_v makes the stationary variance of every linear
                # bending mode exactly kT / k at any dt (plain BE gives
                # kT / k / (1 + lambda dt / 2)) while keeping BE's L-stability.
                t = np.einsum("km,fma->fka", self._bending_sqrt, xi_bend)
                t *= np.sqrt(self.kT * ei)[:, None, None]
                n2 = 2 * self.tau.shape[1]
                self._rhs[:, :n2] += np.einsum("fca,fca->fc", self._V[:, :n2],
                                               np.repeat(t, 2, axis=1))
            # 3. Ito drift kT div(M_c) by a random finite difference on the manifold
            alpha_drift = self._rfd_drift(w)
            _add_mobility_times(self._A, alpha_drift, d.bending_tau, self._V,
                                self.bending_theta * dt, ei, self._rhs)
        solve_fibre_blocks(self._A, self._rhs, self._alpha, self._status)
        self._check("constrained solve failed")
        if not np.all(np.isfinite(self._alpha)):
            f = int(np.flatnonzero(~np.isfinite(self._alpha).all(axis=1))[0])
            raise FibreBlowUp(self.step_count, self.time, f, "non-finite velocity")
        _rotate(self.tau, self.xmp, self.tau, self._alpha, self._V, dt, self._status,
                self._tau_new, self._xmp_new)
        self.tau, self._tau_new = self._tau_new, self.tau
        self.xmp, self._xmp_new = self._xmp_new, self.xmp
        self.step_count += 1
        self.time = self.step_count * dt
        if self._n_clamped.any():
            self.clamped_total += int(self._n_clamped.sum())
            self._n_clamped[:] = 0

    def _step_tangent_local(self, forces):
        n = self.tau.shape[1]
        nf = self.n_fibres
        # one stream, fixed order: frame noise (nf, 2N + 3), then bending noise (nf, N, 3)
        xi = self.rng.standard_normal((nf, 2 * n + 3))
        xi_bend = (self.rng.standard_normal((nf, n, 3)) if self.modified_noise
                   else np.zeros((nf, n, 3)))
        f_ext = self._zero if forces is None else np.ascontiguousarray(forces, dtype=float)
        if f_ext.shape != self._zero.shape:
            raise ValueError(f"forces must have shape {self._zero.shape}, got {f_ext.shape}")
        _tangent_local_solve(self.tau, self.sim.bending_stiffness, f_ext, xi, xi_bend,
                             self.disc.chi, self._bending_tangent, self._bending_sqrt,
                             self.resistance_tangent, self.resistance_midpoint, self.kT,
                             self.dt, self.modified_noise, self._status, self._alpha, self._V)
        self._check("constrained solve failed")
        _rotate(self.tau, self.xmp, self.tau, self._alpha, self._V, self.dt, self._status,
                self._tau_new, self._xmp_new)
        self.tau, self._tau_new = self._tau_new, self.tau
        self.xmp, self._xmp_new = self._xmp_new, self.xmp
        self.step_count += 1
        self.time = self.step_count * self.dt

    def _rfd_drift(self, w):
        """``alpha_drift = K_x^T kT [M_c(x+) - M_c(x-)] K_x w / delta`` at X^n.

        ``x± = exp_x(± delta/2 K_x w)`` (geodesic rotations of the tangents),
        ``M_c(x±) t = K_x± A±^-1 K_x±^T t``.  Its mean is ``kT div_M M_c``.
        """
        d, s = self.disc, self.sim
        inv8pimu, G_scalar, coef_aniso = s.local_mobility_operands
        delta = self.rfd_delta
        nf = self.n_fibres
        # the direction t = K_x w as a nodal force whose generalised force is t
        F_t = np.empty_like(self._FP)
        _direction_force(w, self._V, d.chi_inv, self._status, F_t)
        u = []
        for sign in (1.0, -1.0):
            _rotate(self.tau, self.xmp, self.tau, w, self._V, sign * 0.5 * delta,
                    self._status, self._tau_pm, self._xmp_pm)
            assemble_fibres(self._tau_pm, self._xmp_pm, self._ei0, self._zero, self._zero,
                            0.0, 0.0, s.mobility.finite_part, inv8pimu,
                            d.chi, d.W, d.W_chi, d.bending_force_tau, d.bending_tau,
                            d.tangent_to_position, d.tangent_to_up, d.E_up, G_scalar,
                            coef_aniso, d.D, d.finite_part_Q, d.s_position,
                            self._A2, self._rhs2, self._LG2, self._V2, self._status,
                            self._n_clamped)
            self._check("mobility factorisation failed (RFD)")
            self._rhs2[:] = 0.0
            add_generalised_force(F_t, d.chi, self._V2, self._status, self._rhs2)
            solve_fibre_blocks(self._A2, self._rhs2, self._alpha2, self._status)
            self._check("RFD solve failed")
            u.append(_ambient_velocity(self._alpha2, self._V2))
        du = (u[0] - u[1]) * (self.kT / delta)
        out = np.empty((nf, self._A.shape[1]))
        _frame_components(du, self._V, out)
        return out


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def _direction_force(w, V, chi_inv, status, out):
    """Nodal force F with ``chi^T F = t``, ``t_k = sum_d w_{2k+d} v_{2k+d}``, t_mp = w_mp."""
    nf = w.shape[0]
    n_pos = chi_inv.shape[0]
    n_tan = n_pos - 1
    for f in prange(nf):
        t = np.empty((n_pos, 3))
        for k in range(n_tan):
            for a in range(3):
                t[k, a] = w[f, 2 * k] * V[f, 2 * k, a] + w[f, 2 * k + 1] * V[f, 2 * k + 1, a]
        for a in range(3):
            t[n_tan, a] = w[f, 2 * n_tan + a]
        for j in range(n_pos):
            for a in range(3):
                acc = 0.0
                for k in range(n_pos):
                    acc += chi_inv[k, j] * t[k, a]
                out[f, j, a] = acc


@njit(cache=True, error_model="numpy")
def _ambient_velocity(alpha, V):
    """``K_x alpha`` as (nf, N + 1, 3): tangent velocities, then the midpoint's."""
    nf, na = alpha.shape
    n_tan = (na - 3) // 2
    u = np.zeros((nf, n_tan + 1, 3))
    for f in range(nf):
        for k in range(n_tan):
            for a in range(3):
                u[f, k, a] = alpha[f, 2 * k] * V[f, 2 * k, a] + alpha[f, 2 * k + 1] * V[f, 2 * k + 1, a]
        for a in range(3):
            u[f, n_tan, a] = alpha[f, 2 * n_tan + a]
    return u


@njit(cache=True, error_model="numpy")
def _frame_components(u, V, out):
    """``K_x^T u``: components of an ambient (tau, X_mp) vector in the frame V."""
    nf, na = out.shape
    n_tan = (na - 3) // 2
    for f in range(nf):
        for c in range(na):
            k = c // 2 if c < 2 * n_tan else n_tan
            out[f, c] = u[f, k, 0] * V[f, c, 0] + u[f, k, 1] * V[f, c, 1] + u[f, k, 2] * V[f, c, 2]


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def _add_mobility_times(A, x, bending_tau, V, dt_implicit, ei, rhs):
    """``rhs += (A - dt EI B_v) x``: the resistance K^T N^-1 K (without bending) times x."""
    nf, na = x.shape
    n_tan = (na - 3) // 2
    for f in prange(nf):
        dtei = dt_implicit * ei[f]
        for c in range(na):
            kc = c // 2 if c < 2 * n_tan else n_tan
            acc = 0.0
            for c2 in range(na):
                k2 = c2 // 2 if c2 < 2 * n_tan else n_tan
                vv = V[f, c, 0] * V[f, c2, 0] + V[f, c, 1] * V[f, c2, 1] + V[f, c, 2] * V[f, c2, 2]
                acc += (A[f, c, c2] - dtei * bending_tau[kc, k2] * vv) * x[f, c2]
            rhs[f, c] += acc
