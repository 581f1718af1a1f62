"""Backward-Euler constrained step of many fibres at once (docs/model.md section 4).

Per fibre, with kinematic unknowns alpha = (Omega_k in the plane normal to
tau_k, 2 per tangent; U_mp) and ``U = K alpha``:

    (K^T N^-1 K - dt K^T L_b K) alpha = K^T (L_b X^n + F_ext + N^-1 u0)

where ``N^-1 = W G^-1 W`` (Galerkin mobility, see ``mobility``) and
``L_b = -EI D2^T W D2`` the free-end bending force.  This is the Schur
complement of the saddle-point system of docs/model.md on alpha: symmetric
positive definite, solved by Cholesky.  The columns of K are separable,
``K[:, c] = chi[:, k_c] ⊗ v_c`` with v_c a unit normal of tau_k (or a
Cartesian axis for the midpoint), which makes every product with K cheap.

The step is three kernels so that the per-fibre blocks can be coupled
(implicit cross-linkers) between assembly and update:
``assemble_fibres`` -> a solve (``solve_fibre_blocks``, or a coupled
solver) -> ``finish_fibres``.  Without coupling, ``step_fibres_at`` runs
the same per-fibre functions in one pass (bitwise the same result, less
memory traffic).

After the solve each tangent is rotated by the angle ``|Omega_k| dt``
(Rodrigues), which keeps ``|tau_k| = 1`` to round-off, and
``X_mp += dt U_mp``.

Forces reported per fibre (for the stress):
  total  F_tot = N^-1 (U - u0)
  bending F_b  = L_b (X^n + dt U)        (the implicit bending force,
                                          evaluated in tau coordinates)
  constraint Lambda = F_tot - F_b - F_ext
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .jit import FASTMATH

from .dense import (cholesky_inplace, cholesky_solve_vec, clamp_spd, forward_substitution,
                    forward_vec, gram_lower)
from .mobility import (add_local_galerkin_pairs_into, add_symmetrised_projection_into,
                       finite_part_collocation_into, pair_products_into)

#: status codes written per fibre by the step kernel
STATUS_OK = 0
STATUS_NONFINITE = 1
STATUS_SOLVE_FAILED = 2

#: fibres per work chunk of the assembly kernel (scratch reuse)
CHUNK = 8

#: eigenvalue floor (relative to the largest) if the mobility must be clamped
CLAMP_FLOOR = 1e-10


@njit(cache=True, error_model="numpy", inline="always", fastmath=FASTMATH)
def _normal_basis(t, n1, n2):
    """Two unit normals of t (deterministic: cross with the least aligned axis)."""
    ax = abs(t[0])
    ay = abs(t[1])
    az = abs(t[2])
    if ax <= ay and ax <= az:
        e0, e1, e2 = 1.0, 0.0, 0.0
    elif ay <= az:
        e0, e1, e2 = 0.0, 1.0, 0.0
    else:
        e0, e1, e2 = 0.0, 0.0, 1.0
    c0 = t[1] * e2 - t[2] * e1
    c1 = t[2] * e0 - t[0] * e2
    c2 = t[0] * e1 - t[1] * e0
    nrm = np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
    n1[0] = c0 / nrm
    n1[1] = c1 / nrm
    n1[2] = c2 / nrm
    n2[0] = t[1] * n1[2] - t[2] * n1[1]
    n2[1] = t[2] * n1[0] - t[0] * n1[2]
    n2[2] = t[0] * n1[1] - t[1] * n1[0]
    nrm = np.sqrt(n2[0] ** 2 + n2[1] ** 2 + n2[2] ** 2)
    for a in range(3):
        n2[a] /= nrm


@njit(cache=True, error_model="numpy", inline="always", fastmath=FASTMATH)
def fill_frame(tau_f, V):
    """The kinematic frame of one fibre: rows 2k, 2k+1 two unit normals of tau_k, then x, y, z."""
    n_tan = tau_f.shape[0]
    n1 = np.empty(3)
    n2 = np.empty(3)
    for k in range(n_tan):
        _normal_basis(tau_f[k], n1, n2)
        for a in range(3):
            V[2 * k, a] = n1[a]
            V[2 * k + 1, a] = n2[a]
    for b in range(3):
        for a in range(3):
            V[2 * n_tan + b, a] = 1.0 if a == b else 0.0


@njit(cache=True, error_model="numpy", inline="always", fastmath=FASTMATH)
def _positions(tau, xmp, chi, X):
    """X = chi [tau; X_mp] for one fibre."""
    n_pos = chi.shape[0]
    n_tan = n_pos - 1
    for j in range(n_pos):
        for a in range(3):
            acc = xmp[a]
            for k in range(n_tan):
                acc += chi[j, k] * tau[k, a]
            X[j, a] = acc


@njit(cache=True, error_model="numpy", inline="always", fastmath=FASTMATH)
def rotate_tangent(alpha, V, k, tau_frame, tau_base, h, out):
    """Rotate ``tau_base`` by ``Omega h``, ``Omega = tau_frame x dtau_k``.

    ``dtau_k = alpha[2k] V[2k] + alpha[2k+1] V[2k+1]`` is the tangent velocity,
    normal to ``tau_frame`` (the configuration the step was assembled at);
    Rodrigues' formula keeps |tau| exactly.  Written to ``out`` (3,).
    """
    d0 = alpha[2 * k] * V[2 * k, 0] + alpha[2 * k + 1] * V[2 * k + 1, 0]
    d1 = alpha[2 * k] * V[2 * k, 1] + alpha[2 * k + 1] * V[2 * k + 1, 1]
    d2 = alpha[2 * k] * V[2 * k, 2] + alpha[2 * k + 1] * V[2 * k + 1, 2]
    s0, s1, s2 = tau_frame[0], tau_frame[1], tau_frame[2]
    o0 = s1 * d2 - s2 * d1
    o1 = s2 * d0 - s0 * d2
    o2 = s0 * d1 - s1 * d0
    t0, t1, t2 = tau_base[0], tau_base[1], tau_base[2]
    om = np.sqrt(o0 * o0 + o1 * o1 + o2 * o2)
    if om > 0.0:
        o0 /= om
        o1 /= om
        o2 /= om
        c0 = o1 * t2 - o2 * t1  # omega_hat x tau
        c1 = o2 * t0 - o0 * t2
        c2 = o0 * t1 - o1 * t0
        dot = o0 * t0 + o1 * t1 + o2 * t2
        ct = np.cos(om * h)
        st = np.sin(om * h)
        out[0] = t0 * ct + c0 * st + o0 * dot * (1.0 - ct)
        out[1] = t1 * ct + c1 * st + o1 * dot * (1.0 - ct)
        out[2] = t2 * ct + c2 * st + o2 * dot * (1.0 - ct)
    else:
        out[0] = t0
        out[1] = t1
        out[2] = t2


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def combine_states(tau, tau_prev, xmp, xmp_prev, a, b, c, tau_out, xmp_out):
    """A multistep state from X^n and X^{n-1}: unit tangents along
    ``a tau + b tau_prev`` and midpoints ``(a xmp + b xmp_prev) / c``
    (BDF2 base: a, b, c = 4, -1, 3; extrapolation: 2, -1, 1)."""
    nf, n_tan, _ = tau.shape
    for f in range(nf):
        for k in range(n_tan):
            t0 = a * tau[f, k, 0] + b * tau_prev[f, k, 0]
            t1 = a * tau[f, k, 1] + b * tau_prev[f, k, 1]
            t2 = a * tau[f, k, 2] + b * tau_prev[f, k, 2]
            inv = 1.0 / np.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
            tau_out[f, k, 0] = t0 * inv
            tau_out[f, k, 1] = t1 * inv
            tau_out[f, k, 2] = t2 * inv
        for d in range(3):
            xmp_out[f, d] = (a * xmp[f, d] + b * xmp_prev[f, d]) / c


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def positions_from_state(tau, xmp, chi):
    """Positions (n_fibres, N+1, 3) from tangents and midpoints (parallel
    over fibres, each fibre's arithmetic in a fixed order)."""
    nf = tau.shape[0]
    X = np.empty((nf, chi.shape[0], 3))
    for f in prange(nf):
        _positions(tau[f], xmp[f], chi, X[f])
    return X


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def assemble_fibres_at(tau, xmp, tau_b, theta, ei, f_ext, u_extra, dt, shear_rate,
                       use_finite_part, inv8pimu,
                    chi, W, Wchi, bending_force_tau, bending_tau, T2, Tup, E_up, G_scalar,
                    coef_aniso, D, Q, s_pos,
                    A_out, rhs_out, LG_out, V_out, status, n_clamped):
    """Per fibre: the Schur complement ``A alpha = rhs`` of the constrained step.

    ``A = K^T N^-1 K - theta dt K^T L_b K`` (n_alpha square, SPD),
    ``rhs = K^T (L_b X_b + F_ext + N^-1 u0)``.  Mobility, K and u0 are taken
    at the configuration (tau, xmp); the bending force at ``tau_b``
    (backward Euler: the same configuration and theta = 1; Crank-Nicolson:
    tau the extrapolated midpoint, tau_b = tau^n, theta = 1/2).  Also stores the Cholesky
    factor of the Galerkin mobility G (``LG_out``) and the kinematic
    directions v_c (``V_out``) that `finish_fibres` needs.  The background
    velocity is simple shear ``u0 = shear_rate * y e_x`` plus the nodal
    velocities ``u_extra`` (e.g. Brownian displacements; zeros otherwise).
    """
    nf = tau.shape[0]
    n_pos = chi.shape[0]
    n_tan = n_pos - 1
    n3 = 3 * n_pos
    n_alpha = 2 * n_tan + 3
    # fibres in chunks: the 39 x 39 work arrays are allocated once per chunk
    # and reused for its fibres (every entry is overwritten per fibre, so the
    # result does not depend on the chunking or the thread count)
    n_chunks = (nf + CHUNK - 1) // CHUNK
    for chunk in prange(n_chunks):
        M, work, Y, HH, wab, X, tau_up, tau_pos, xss, force, z = _assembly_scratch(
            n_pos, E_up, Tup.shape[0])
        for f in range(chunk * CHUNK, min(nf, (chunk + 1) * CHUNK)):
            _assemble_one(f, tau, xmp, tau_b, theta, ei, f_ext, u_extra, dt, shear_rate,
                          use_finite_part, inv8pimu, chi, W, Wchi, bending_force_tau,
                          bending_tau, T2, Tup, E_up, G_scalar, coef_aniso, D, Q, s_pos,
                          A_out[f], rhs_out[f], LG_out[f], V_out[f], status, n_clamped, M,
                          work, Y, HH, wab, X, tau_up, tau_pos, xss, force, z)


@njit(cache=True, error_model="numpy")
def _assembly_scratch(n_pos, E_up, n_tau_up):
    """Per-chunk work arrays of `_assemble_one` (all overwritten per fibre) and
    the fixed node-pair products HH of `pair_products_into`."""
    n3 = 3 * n_pos
    n_alpha = 2 * (n_pos - 1) + 3
    HH = np.empty((n_pos * (n_pos + 1) // 2, E_up.shape[0]))
    pair_products_into(E_up, HH)
    return (np.empty((n3, n3)), np.empty((n3, n3)), np.empty((n3, n_alpha)), HH,
            np.empty((6, E_up.shape[0])), np.empty((n_pos, 3)), np.empty((n_tau_up, 3)),
            np.empty((n_pos, 3)), np.empty((n_pos, 3)), np.empty((n_pos, 3)), np.empty(n3))


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _galerkin_mobility(f, tau, X, tau_up, use_finite_part, inv8pimu, W, T2, G_scalar,
                       coef_aniso, D, Q, s_pos, HH, wab, M, work, G, tau_pos, xss):
    """Overwrite G with fibre f's Galerkin mobility: local drag (+ finite part)."""
    n_pos = X.shape[0]
    n_tan = n_pos - 1
    G[:, :] = 0.0
    add_local_galerkin_pairs_into(G, tau_up, HH, coef_aniso, G_scalar, wab)
    if use_finite_part:
        for j in range(n_pos):
            for a in range(3):
                acc = 0.0
                for k in range(n_tan):
                    acc += T2[j, k] * tau[f, k, a]
                tau_pos[j, a] = acc
        for j in range(n_pos):
            for a in range(3):
                acc = 0.0
                for m in range(n_pos):
                    acc += D[j, m] * tau_pos[m, a]
                xss[j, a] = acc
        finite_part_collocation_into(M, X, tau_pos, xss, s_pos, D, Q, inv8pimu)
        add_symmetrised_projection_into(G, W, M, work)


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _assemble_one(f, tau, xmp, tau_b, theta, ei, f_ext, u_extra, dt, shear_rate,
                  use_finite_part, inv8pimu, chi, W, Wchi, bending_force_tau, bending_tau, T2,
                  Tup, E_up, G_scalar, coef_aniso, D, Q, s_pos, A, rhs, L, V,
                  status, n_clamped, M, work, Y, HH, wab, X, tau_up, tau_pos, xss, force, z):
    """One fibre of `assemble_fibres_at`, written to the views A, rhs, L
    (the mobility factor) and V (M, work, Y, wab: scratch, overwritten; HH:
    the fixed node-pair products of `pair_products_into`; X (the positions, kept
    for `_finish_one`), tau_up, tau_pos, xss, force, z: per-fibre scratch,
    allocated once per chunk by the caller)."""
    n_pos = chi.shape[0]
    n_tan = n_pos - 1
    n3 = 3 * n_pos
    n_alpha = 2 * n_tan + 3
    _positions(tau[f], xmp[f], chi, X)
    # tangents on the upsampled grid
    for q in range(Tup.shape[0]):
        for a in range(3):
            acc = 0.0
            for k in range(n_tan):
                acc += Tup[q, k] * tau[f, k, a]
            tau_up[q, a] = acc
    # --- mobility in Galerkin form: G (3(N+1) square, SPD), built in place of
    # its Cholesky factor (no copy); rebuilt only if the factorisation fails
    _galerkin_mobility(f, tau, X, tau_up, use_finite_part, inv8pimu, W, T2, G_scalar,
                       coef_aniso, D, Q, s_pos, HH, wab, M, work, L, tau_pos, xss)
    if not cholesky_inplace(L, n3):
        _galerkin_mobility(f, tau, X, tau_up, use_finite_part, inv8pimu, W, T2, G_scalar,
                           coef_aniso, D, Q, s_pos, HH, wab, M, work, L, tau_pos, xss)
        n_clamped[f] = clamp_spd(L, n3, CLAMP_FLOOR)
        if not cholesky_inplace(L, n3):
            status[f] = STATUS_SOLVE_FAILED
            return
    # --- kinematic directions v_c: two normals per tangent, then x, y, z
    fill_frame(tau[f], V)
    # --- Y = L^-1 (W K), with K[:, c] = chi[:, k_c] ⊗ v_c
    for j in range(n_pos):
        for a in range(3):
            for c in range(n_alpha):
                Y[3 * j + a, c] = Wchi[j, _node_basis(c, n_tan)] * V[c, a]
    forward_substitution(L, Y, n3, n_alpha)
    # --- A = Y^T Y + dt EI (chi^T B chi)[k, k'] (v . v')
    dtei = theta * dt * ei[f]
    gram_lower(Y, A, n3, n_alpha)
    for c in range(n_alpha):
        kc = _node_basis(c, n_tan)
        for c2 in range(c + 1):
            vv = V[c, 0] * V[c2, 0] + V[c, 1] * V[c2, 1] + V[c, 2] * V[c2, 2]
            A[c, c2] += dtei * bending_tau[kc, _node_basis(c2, n_tan)] * vv
            A[c2, c] = A[c, c2]
    # --- right-hand side: K^T (L_b X + F_ext) + Y^T L^-1 W u0
    for j in range(n_pos):
        for a in range(3):
            acc = 0.0
            for k in range(n_tan):
                acc += bending_force_tau[j, k] * tau_b[f, k, a]
            force[j, a] = -ei[f] * acc + f_ext[f, j, a]
    for j in range(n_pos):
        # u0 = shear_rate * y e_x + u_extra
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        for m in range(n_pos):
            a0 += W[j, m] * (shear_rate * X[m, 1] + u_extra[f, m, 0])
            a1 += W[j, m] * u_extra[f, m, 1]
            a2 += W[j, m] * u_extra[f, m, 2]
        z[3 * j] = a0
        z[3 * j + 1] = a1
        z[3 * j + 2] = a2
    forward_vec(L, z, n3)
    for c in range(n_alpha):
        k = _node_basis(c, n_tan)
        acc = 0.0
        for j in range(n_pos):
            acc += chi[j, k] * (force[j, 0] * V[c, 0] + force[j, 1] * V[c, 1]
                                + force[j, 2] * V[c, 2])
        rhs[c] = acc
    # + Y^T z, row by row (contiguous rows of Y)
    for r in range(n3):
        zr = z[r]
        for c in range(n_alpha):
            rhs[c] += Y[r, c] * zr


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def step_fibres_at(tau, xmp, tau_b, xmp_b, theta, ei, f_ext, u_extra, dt, shear_rate,
                   use_finite_part, inv8pimu, chi, W, Wchi, bending_force_tau, bending_tau, T2,
                   Tup, E_up, G_scalar, coef_aniso, D, Q, s_pos, implicit_tension, lam,
                   tension_out, alpha_out, V_out, tau_new, xmp_new, stress_out, forces_out,
                   velocity_out, status, n_clamped):
    """The whole step of independent fibres in one pass over the fibres.

    The same arithmetic as `assemble_fibres_at` -> `add_tension_stiffness`
    (if ``implicit_tension``, with the constraint forces ``lam`` of the
    previous step) -> `solve_fibre_blocks` -> `finish_fibres_at`, in the
    same order, so the results are bitwise identical to that sequence.
    Used when nothing couples the fibres' solves (no implicit links).  Why
    fused: the split kernels store every fibre's 39 x 39 mobility factor
    and Schur block (3.6 MB at 300 fibres, 36 MB at 3000) only to read them
    back in the next kernel; here they live in per-chunk scratch that stays
    in cache, so the cost per fibre no longer grows with the fibre count.
    Only alpha and the frames V are written out (solver state).
    """
    nf = tau.shape[0]
    n_pos = chi.shape[0]
    n_tan = n_pos - 1
    n3 = 3 * n_pos
    n_alpha = 2 * n_tan + 3
    n_chunks = (nf + CHUNK - 1) // CHUNK
    for chunk in prange(n_chunks):
        M, work, Y, HH, wab, X, tau_up, tau_pos, xss, force, z = _assembly_scratch(
            n_pos, E_up, Tup.shape[0])
        L = np.empty((n3, n3))
        A = np.empty((n_alpha, n_alpha))
        rhs = np.empty(n_alpha)
        U = np.empty((n_pos, 3))
        tau_lin = np.empty((n_tan, 3))
        for f in range(chunk * CHUNK, min(nf, (chunk + 1) * CHUNK)):
            V = V_out[f]
            _assemble_one(f, tau, xmp, tau_b, theta, ei, f_ext, u_extra, dt, shear_rate,
                          use_finite_part, inv8pimu, chi, W, Wchi, bending_force_tau,
                          bending_tau, T2, Tup, E_up, G_scalar, coef_aniso, D, Q, s_pos,
                          A, rhs, L, V, status, n_clamped, M, work, Y, HH, wab, X, tau_up,
                          tau_pos, xss, force, z)
            if status[f] != STATUS_OK:
                continue
            if implicit_tension:
                _tension_one(f, A, rhs, V, lam, tau, tau_b, chi, theta * dt, tension_out)
            if not _solve_one(A, rhs, alpha_out[f]):
                status[f] = STATUS_SOLVE_FAILED
                continue
            _finish_one(f, tau, xmp, tau_b, xmp_b, theta, ei, f_ext, u_extra, dt, shear_rate,
                        alpha_out[f], L, V, chi, W, bending_force_tau, tau_new, xmp_new,
                        stress_out, forces_out, velocity_out, status, X, U, z, tau_lin)


@njit(cache=True, error_model="numpy", inline="always")
def _node_basis(c, n_tan):
    """Column c of K acts through chi's column k_c: tangent c // 2, or the midpoint."""
    return c // 2 if c < 2 * n_tan else n_tan


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def add_generalised_force(F, chi, V, status, rhs):
    """``rhs += K^T F`` per fibre, with ``K[:, c] = chi[:, k_c] ⊗ v_c`` (the
    nodal forces F (n_fibres, N+1, 3) as generalised forces on the step
    unknowns alpha); fibres whose ``status`` is not OK are skipped."""
    nf = F.shape[0]
    n_pos = chi.shape[0]
    n_tan = n_pos - 1
    n_alpha = 2 * n_tan + 3
    for f in prange(nf):
        if status[f] != STATUS_OK:
            continue
        for c in range(n_alpha):
            k = c // 2 if c < 2 * n_tan else n_tan
            acc = 0.0
            for j in range(n_pos):
                acc += chi[j, k] * (F[f, j, 0] * V[f, c, 0] + F[f, j, 1] * V[f, c, 1]
                                    + F[f, j, 2] * V[f, c, 2])
            rhs[f, c] += acc


def add_extra_velocity(du, chi, W, LG, V, status, rhs):
    """``rhs += K^T W^T G^-1 W du`` per fibre: the change of the right-hand
    side of `assemble_fibres_at` when its nodal velocities ``u_extra``
    change by ``du`` (n_fibres, N+1, 3), with the Galerkin mobility
    ``G = LG LG^T`` and the directions V of that assembly (the term
    ``Y^T L^-1 W u0`` there, for the part of u0 that changed): the nodal
    force ``W^T G^-1 W du`` through `add_generalised_force`; fibres whose
    ``status`` is not OK are skipped."""
    F = np.empty_like(du)
    _mobility_force(du, W, LG, status, F)
    add_generalised_force(F, chi, V, status, rhs)


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def _mobility_force(du, W, LG, status, F):
    """F[f] = W^T G_f^-1 W du[f] (nodal, G_f = LG[f] LG[f]^T) for the fibres
    whose ``status`` is OK."""
    nf = du.shape[0]
    n_pos = W.shape[0]
    n3 = 3 * n_pos
    for f in prange(nf):
        if status[f] != STATUS_OK:
            continue
        z = np.empty(n3)
        for j in range(n_pos):
            a0 = 0.0
            a1 = 0.0
            a2 = 0.0
            for m in range(n_pos):
                a0 += W[j, m] * du[f, m, 0]
                a1 += W[j, m] * du[f, m, 1]
                a2 += W[j, m] * du[f, m, 2]
            z[3 * j] = a0
            z[3 * j + 1] = a1
            z[3 * j + 2] = a2
        cholesky_solve_vec(LG[f], z, n3)
        for m in range(n_pos):
            for a in range(3):
                acc = 0.0
                for j in range(n_pos):
                    acc += W[j, m] * z[3 * j + a]
                F[f, m, a] = acc


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def add_tension_stiffness(A, rhs, V, lam, tau, tau_b, chi, h, tension_out):
    """Treat the geometric stiffness of fibre tension implicitly (in place on A).

    The step projects the force balance on the kinematic directions K of
    the assembly configuration, so the constraint force Lambda stays normal
    to K there; at the new configuration it must be normal to the rotated
    directions K'.  Rotating tangent k by ``dtau_k = h sum_d alpha_kd v_kd``
    turns its normals by ``-(v . dtau_k) tau_k``, so ``K^T Lambda' = h T_k
    alpha_c`` with ``T_k = -sum_j chi_jk (Lambda_j . tau_k)``: the tension
    at tangent node k times its quadrature weight (positive when the fibre
    is pulled; the nodal forces Lambda_j are weighted too).  Moving it to
    the left adds ``h T_k`` to the two diagonal entries of tangent k.  Left
    explicit (the default before), a tensioned fibre is a string whose
    transverse modes are integrated by forward Euler: measured unstable for
    dt T > ~0.05 (docs/decisions.md D9).  T_k comes from ``lam`` (the
    previous step's constraint forces, (nf, N+1, 3)), an O(dt) lag.  Only
    tension is added (``max(T_k, 0)``): compression's negative stiffness is
    the physical buckling instability and stays explicit, as in the link
    Hessian, so A stays SPD.  ``tension_out`` (nf, N) receives T_k.

    When the frame configuration ``tau`` is not the base ``tau_b`` (the
    extrapolated frames of Crank-Nicolson and BDF2), the constraint
    configuration is ``tau_b + h dtau``, whose offset from the frame adds the
    constant ``-T_k v_c . (tau_b - tau)_k`` to ``rhs`` (zero for backward
    Euler).
    """
    for f in prange(A.shape[0]):
        _tension_one(f, A[f], rhs[f], V[f], lam, tau, tau_b, chi, h, tension_out)


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _tension_one(f, A, rhs, V, lam, tau, tau_b, chi, h, tension_out):
    """Fibre f of `add_tension_stiffness`, on its views A, rhs and V."""
    n_pos = chi.shape[0]
    n_tan = n_pos - 1
    for k in range(n_tan):
        acc = 0.0
        for j in range(n_pos):
            acc += chi[j, k] * (lam[f, j, 0] * tau[f, k, 0] + lam[f, j, 1] * tau[f, k, 1]
                                + lam[f, j, 2] * tau[f, k, 2])
        t = -acc
        tension_out[f, k] = t
        if t > 0.0:
            for c in range(2 * k, 2 * k + 2):
                A[c, c] += h * t
                rhs[c] -= t * (V[c, 0] * (tau_b[f, k, 0] - tau[f, k, 0])
                               + V[c, 1] * (tau_b[f, k, 1] - tau[f, k, 1])
                               + V[c, 2] * (tau_b[f, k, 2] - tau[f, k, 2]))


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def solve_fibre_blocks(A, rhs, alpha_out, status):
    """Independent per-fibre solves ``A_f alpha_f = rhs_f`` (explicit coupling)."""
    nf, n_alpha = rhs.shape
    for f in prange(nf):
        if status[f] != STATUS_OK:
            continue
        Lf = A[f].copy()
        if not _solve_one(Lf, rhs[f], alpha_out[f]):
            status[f] = STATUS_SOLVE_FAILED


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _solve_one(A, rhs, alpha):
    """alpha = A^-1 rhs by Cholesky, factorising A in place; False if A is not SPD."""
    n_alpha = rhs.shape[0]
    if not cholesky_inplace(A, n_alpha):
        return False
    for c in range(n_alpha):
        alpha[c] = rhs[c]
    cholesky_solve_vec(A, alpha, n_alpha)
    return True


@njit(parallel=True, cache=True, error_model="numpy", fastmath=FASTMATH)
def finish_fibres_at(tau, xmp, tau_b, xmp_b, theta, ei, f_ext, u_extra, dt, shear_rate,
                     alpha_all, LG, V_all,
                  chi, W, bending_force_tau,
                  tau_new, xmp_new, stress_out, forces_out, velocity_out, status):
    """Per fibre, from the solved alpha: forces, stress, and the update.

    ``stress_out[f, 0]`` and ``stress_out[f, 1]`` receive
    ``-sum_j (X_j - X_mp) ⊗ F_j`` for the constraint and bending forces (not
    yet divided by the volume); ``forces_out[f, 0/1]`` the nodal constraint
    and bending forces; ``velocity_out[f]`` the nodal velocity ``K alpha``.
    ``f_ext`` must be the external force the solve used (including any
    implicit part), so that ``Lambda = F_tot - F_b - F_ext``.  Arms and
    mobility are those of the assembly configuration (tau, xmp); the
    tangents ``tau_b`` are rotated and ``xmp_b`` translated to give the new
    state, and ``F_b = L_b (X_b + theta dt U)``.
    """
    nf = tau.shape[0]
    n_pos = chi.shape[0]
    n_chunks = (nf + CHUNK - 1) // CHUNK
    for chunk in prange(n_chunks):
        X = np.empty((n_pos, 3))
        U = np.empty((n_pos, 3))
        h = np.empty(3 * n_pos)
        tau_lin = np.empty((n_pos - 1, 3))
        for f in range(chunk * CHUNK, min(nf, (chunk + 1) * CHUNK)):
            if status[f] == STATUS_OK:
                _positions(tau[f], xmp[f], chi, X)
                _finish_one(f, tau, xmp, tau_b, xmp_b, theta, ei, f_ext, u_extra, dt,
                            shear_rate, alpha_all[f], LG[f], V_all[f], chi, W,
                            bending_force_tau, tau_new, xmp_new, stress_out, forces_out,
                            velocity_out, status, X, U, h, tau_lin)


@njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _finish_one(f, tau, xmp, tau_b, xmp_b, theta, ei, f_ext, u_extra, dt, shear_rate,
                alpha, L, V, chi, W, bending_force_tau, tau_new, xmp_new, stress_out,
                forces_out, velocity_out, status, X, U, h, tau_lin):
    """Fibre f of `finish_fibres_at`, from its views alpha, L (mobility factor) and V.

    X must hold the fibre's positions at (tau, xmp) (as `_assemble_one`
    leaves them); U, h, tau_lin are scratch.
    """
    n_pos = chi.shape[0]
    n_tan = n_pos - 1
    n3 = 3 * n_pos
    n_alpha = 2 * n_tan + 3
    for c in range(n_alpha):
        if not np.isfinite(alpha[c]):
            status[f] = STATUS_NONFINITE
            return
    # --- nodal velocity U = K alpha
    U[:, :] = 0.0
    for c in range(n_alpha):
        k = _node_basis(c, n_tan)
        ac = alpha[c]
        for j in range(n_pos):
            w = chi[j, k] * ac
            for a in range(3):
                U[j, a] += w * V[c, a]
    # --- forces for the stress: F_tot = W G^-1 W (U - u0 - u_extra)
    for j in range(n_pos):
        for a in range(3):
            acc = 0.0
            for m in range(n_pos):
                rel = U[m, a] - u_extra[f, m, a]
                if a == 0:
                    rel -= shear_rate * X[m, 1]
                acc += W[j, m] * rel
            h[3 * j + a] = acc
    cholesky_solve_vec(L, h, n3)
    for a in range(3):
        for b in range(3):
            stress_out[f, 0, a, b] = 0.0
            stress_out[f, 1, a, b] = 0.0
    # tangent velocities dtau_k = sum_d alpha_kd v_kd (bending at X^n + dt U)
    for k in range(n_tan):
        for a in range(3):
            tau_lin[k, a] = tau_b[f, k, a] + theta * dt * (
                alpha[2 * k] * V[2 * k, a] + alpha[2 * k + 1] * V[2 * k + 1, a])
    for j in range(n_pos):
        for a in range(3):
            ftot = 0.0
            for m in range(n_pos):
                ftot += W[j, m] * h[3 * m + a]
            fb = 0.0
            for k in range(n_tan):
                fb += bending_force_tau[j, k] * tau_lin[k, a]
            fb = -ei[f] * fb
            lam = ftot - fb - f_ext[f, j, a]
            forces_out[f, 0, j, a] = lam
            forces_out[f, 1, j, a] = fb
            velocity_out[f, j, a] = U[j, a]
            for b in range(3):
                arm = X[j, b] - xmp[f, b]
                # sigma_ba = -sum arm_b F_a
                stress_out[f, 0, b, a] -= arm * lam
                stress_out[f, 1, b, a] -= arm * fb
    # --- Rodrigues rotation of the tangents, midpoint translation
    for k in range(n_tan):
        rotate_tangent(alpha, V, k, tau[f, k], tau_b[f, k], dt, tau_new[f, k])
    for b in range(3):
        xmp_new[f, b] = xmp_b[f, b] + dt * alpha[2 * n_tan + b]


@njit(cache=True, error_model="numpy")
def assemble_fibres(tau, xmp, ei, f_ext, u_extra, dt, shear_rate, use_finite_part, inv8pimu,
                    chi, W, Wchi, bending_force_tau, bending_tau, T2, Tup, E_up, G_scalar,
                    coef_aniso, D, Q, s_pos, A_out, rhs_out, LG_out, V_out, status, n_clamped):
    """Backward-Euler assembly: `assemble_fibres_at` with everything at X^n."""
    assemble_fibres_at(tau, xmp, tau, 1.0, ei, f_ext, u_extra, dt, shear_rate, use_finite_part,
                       inv8pimu, chi, W, Wchi, bending_force_tau, bending_tau, T2, Tup, E_up,
                       G_scalar, coef_aniso, D, Q, s_pos, A_out, rhs_out, LG_out, V_out, status,
                       n_clamped)


@njit(cache=True, error_model="numpy")
def finish_fibres(tau, xmp, ei, f_ext, u_extra, dt, shear_rate, alpha_all, LG, V_all,
                  chi, W, bending_force_tau, tau_new, xmp_new, stress_out, forces_out,
                  velocity_out, status):
    """Backward-Euler update: `finish_fibres_at` with everything at X^n."""
    finish_fibres_at(tau, xmp, tau, xmp, 1.0, ei, f_ext, u_extra, dt, shear_rate, alpha_all,
                     LG, V_all, chi, W, bending_force_tau, tau_new, xmp_new, stress_out,
                     forces_out, velocity_out, status)
