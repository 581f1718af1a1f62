"""Periodic Rotne-Prager-Yamakawa mobility in the sheared box, by Ewald splitting.

The velocity of blob i (radius a, viscosity mu) under point forces f_j is the
lattice sum

    u_i = sum_j sum_n M(x_i - x_j - R_n) f_j,      R_n = B n,
    B = L [[1, g, 0], [0, 1, 0], [0, 0, 1]]

(Lees-Edwards in deforming coordinates, ``core.periodic``; g and g + 1 give
the same lattice, so g is reduced to [-1/2, 1/2] first).  M is the RPY tensor
with its overlap form,

    r >= 2a:  M = [(1 + 2a^2/(3r^2)) I + (1 - 2a^2/r^2) rr/r^2] / (8 pi mu r),
    r <  2a:  M = [(1 - 9r/(32a)) I + (3r/(32a)) rr/r^2] / (6 pi mu a),

whose Fourier transform is exactly ``sinc(ka)^2 (I - kk/k^2) / (mu k^2)``;
the k = 0 mode is left out (the net force is balanced by a mean pressure
gradient), which is what makes the conditionally convergent sum definite.

**Splitting** (Hasimoto's function on the whole RPY kernel, the positively
split Ewald of Fiore et al. 2017): with ``H(k) = (1 + k^2/(4 xi^2))
exp(-k^2/(4 xi^2))``, M = w + (M - w) where w has the Fourier transform
``sinc(ka)^2 H(k) (I - kk/k^2) / (mu k^2)``.  Both parts are positive
semi-definite (0 <= H <= 1); a truncated Fourier sum stays so, the real-space
cut-off perturbs the operator by its truncation error.

* Far field: ``u_i += (1/V) sum_{n != 0} w_hat(k_n) F(n) exp(i k_n . x_i)``
  with ``k_n = 2 pi B^-T n = (2 pi/L)(n_x, n_y - g n_x, n_z)`` and
  ``k_n . x = 2 pi n . B^-1 x``: a type-1 NUFFT of the forces at the deforming
  (unit-cube) coordinates ``B^-1 x``, the kernel, a type-2 NUFFT back.
* Near field: ``sum_j sum_n (M - w)(x_i - x_j - R_n) f_j`` over the images
  closer than r_c, through the cell list of ``core.periodic``, including
  j = i, n = 0: ``(1/(6 pi mu a) - w(0)) f_i``.

w in real space: ``w = (grad grad - I lap) chi`` with chi radial and
``psi(r) = r chi(r)`` the triangle-smoothed (the 1-D form of sinc^2, width
4a) point wave function
``psi_0(s) = -(s^2 erf(xi s) + s exp(-xi^2 s^2) / (xi sqrt(pi))) / (8 pi)``:
``psi = [P(r + 2a) + P(r - 2a) - 2 P(r)] / (4 a^2)`` with P'' = psi_0 in
closed form; then ``A_w = -(psi''/r - psi'/r^2 + psi/r^3)``,
``B_w = psi''/r - 3 psi'/r^2 + 3 psi/r^3`` (w = A_w I + B_w rr/r^2).  The
closed form cancels badly at small xi r (psi/r^3) and small xi a (the second
difference), so it is evaluated as a power series in (xi r)^2 for xi r <= 1,
a series in (2 xi a)^2 (moments of the triangle times Hermite derivatives of
psi_0) for xi a <= 1/2, else in closed form: about 1e-14 relative throughout.
The near field reads A_w and B_w / r^2 from a piecewise Chebyshev table of
these evaluations on [0, r_c] (`_wave_table`: intervals of 1/(16 xi), degree
7), built once per sum; it equals them to round-off (2e-15 to 1.6e-14 of max|A_w|
measured, tests/core/test_ewald.py), and saves the erf, exp and series of
every pair.

**Parameters from tol.**  The screened real-space kernel decays like
``exp(-xi^2 (r - 2a)^2)`` (the smoothing reaches 2a past the point kernel,
whose size against the Oseen tensor is ``(4/sqrt(pi)) (xi r)^3
exp(-xi^2 r^2)``), the Fourier kernel like ``exp(-k^2 / (4 xi^2))``.  With
``s = sqrt(ln(1/tol))`` both are cut where the exponential is tol:
``r_c = 2a + s / xi``, and the grid holds every mode with ``|k| <= 2 xi s``,
``N = 2 ceil(xi s L sqrt(1 + g^2) / pi) + 2`` per direction (``sqrt(1 +
g^2)``: the sheared reciprocal lattice, |g| <= 1/2).  FINUFFT runs at
``eps = tol / 2`` on one thread, in single precision (upsampling 1.25) from
eps = 2e-5 (`SINGLE_PRECISION_EPS`): the velocities at tol 1e-3 and 1e-4 then
have the errors of double precision, and the far field costs 2.4-2.9 times
less.  The polynomial prefactors are left out; the
velocity errors measured against an independent lattice sum, relative to the
largest velocity without the self term, are 0.004-0.6 tol for tol = 1e-1 ..
1e-12 (6 to 150 random points, tests/core/test_ewald.py).  Default xi: about 100
points within r_c of each point, r_c <= L/2, N <= 512.

Every kernel writes its own target's output in a fixed order, so results do
not depend on the numba thread count.  With more than one thread the near
field runs in a second Python thread (numba, without the GIL) beside the
single-threaded NUFFTs; each writes its own array and the result is their
sum, the same bits as one after the other.
"""

from __future__ import annotations

import math
import threading
from typing import NamedTuple

import finufft
import numba
import numpy as np
from numba import njit, prange

from .periodic import cell_list, check_box, check_strain, neighbour_cell, reduce_strain

__all__ = ["EwaldOperator", "EwaldParameters", "ewald_parameters", "ewald_rpy_velocities",
           "rpy_tensor"]

_SQPI = math.sqrt(math.pi)
_PI15 = math.pi * _SQPI
_N_R_SERIES = 20          # terms of the (xi r)^2 series, used for xi r <= 1
_A_SERIES_MAX = 0.5       # the (2 xi a)^2 series is used for xi a <= 1/2
_NEIGHBOURS = 100         # default xi: about this many points within r_c
_MAX_MODES = 512
_TABLE_DEGREE = 7         # Chebyshev degree per interval of the near-field table
_TABLE_STEP = 0.0625      # interval width of that table, in units of 1/xi


class EwaldParameters(NamedTuple):
    """Splitting parameter xi (1/length), real-space cut-off r_c, Fourier
    modes per direction and FINUFFT's eps."""
    xi: float
    r_cut: float
    n_modes: int
    nufft_eps: float


# ---------------------------------------------------------------------------
# numba kernels
# ---------------------------------------------------------------------------

@njit(cache=True, error_model="numpy", inline="always")
def _psi012(s, xi):
    """psi_0 and its first two derivatives at s."""
    z = xi * s
    e = math.erf(z)
    g = math.exp(-z * z)
    p0 = -(s * s * e + s * g / (xi * _SQPI)) / (8.0 * math.pi)
    p1 = -s * e / (4.0 * math.pi) - g / (8.0 * _PI15 * xi)
    p2 = -(e + z * g / _SQPI) / (4.0 * math.pi)
    return p0, p1, p2


@njit(cache=True, error_model="numpy", inline="always")
def _antiderivatives(s, xi):
    """P1 = int psi_0 and P = int P1 (entire; P1 even, P odd)."""
    z = xi * s
    e = math.erf(z)
    g = math.exp(-z * z)
    q1 = (-s ** 3 * e / (24.0 * math.pi) - s * s * g / (24.0 * _PI15 * xi)
          + g / (48.0 * _PI15 * xi ** 3))
    q2 = (-s ** 4 * e / (96.0 * math.pi) - s ** 3 * g / (96.0 * _PI15 * xi)
          + s * g / (192.0 * _PI15 * xi ** 3) + e / (128.0 * math.pi * xi ** 4))
    return q1, q2


@njit(cache=True, error_model="numpy")
def _wave_ab(r, a, xi, cA, cB, nu):
    """(A_w, B_w / r^2) of the wave part w at distance r, for mu = 1."""
    x = xi * r
    if x <= 1.0:
        # A_w = -sum 4 m^2 c_m r^(2m-2), B_w = sum 4 m (m-1) c_m r^(2m-2), with
        # psi = sum c_m r^(2m+1) (coefficients from `_series_coefficients`)
        t = x * x
        A = 0.0
        for m in range(cA.shape[0] - 1, -1, -1):
            A = A * t + cA[m]
        B = 0.0
        for m in range(cB.shape[0] - 1, 0, -1):
            B = B * t + cB[m]
        return xi * A, xi ** 3 * B
    if a * xi <= _A_SERIES_MAX:
        # Taylor expansion under the triangle: psi^(k) = sum_i nu_i xi^-2i
        # psi_0^(2i+k) (nu_i xi^-2i: its moments int t^2i / (2i)!), and for
        # n >= 3 psi_0^(n) = -(xi^(n-2) (-1)^(n-1) / (4 pi^1.5))
        # (2 H_(n-3) - H_(n-1)/2)(x) exp(-x^2): s_k collects the Hermite terms
        # of psi^(k), generated by the recurrence H_(n+1) = 2x H_n - 2n H_(n-1)
        p0, p1, p2 = _psi012(r, xi)
        n_i = nu.shape[0] - 1
        s0 = 0.0
        s1 = 2.0 * nu[1]
        s2 = 0.0
        hm = 1.0
        h = 2.0 * x
        for n in range(1, 2 * n_i + 2):
            if n % 2 == 0:
                i = n // 2 + 1
                if i <= n_i:
                    s1 += 2.0 * nu[i] * h
                if n // 2 <= n_i:
                    s1 -= 0.5 * nu[n // 2] * h
            else:
                i = (n + 3) // 2
                if i <= n_i:
                    s0 += 2.0 * nu[i] * h
                i = (n + 1) // 2
                if i <= n_i:
                    s2 += 2.0 * nu[i] * h
                    if i >= 2:
                        s0 -= 0.5 * nu[i] * h
                i = (n - 1) // 2
                if 1 <= i <= n_i:
                    s2 -= 0.5 * nu[i] * h
            hn = 2.0 * x * h - 2.0 * n * hm
            hm = h
            h = hn
        gk = math.exp(-x * x) / (4.0 * _PI15)
        q0 = p0 + nu[1] * p2 / (xi * xi) + gk * s0 / (xi * xi)
        q1 = p1 - gk * s1 / xi
        q2 = p2 + gk * s2
    else:
        d = 4.0 * a * a
        # psi'' is the second difference of psi_0, psi' of P1, psi of P
        pa = _psi012(r + 2.0 * a, xi)[0]
        pb = _psi012(r - 2.0 * a, xi)[0]
        pc = _psi012(r, xi)[0]
        u1a, u2a = _antiderivatives(r + 2.0 * a, xi)
        u1b, u2b = _antiderivatives(r - 2.0 * a, xi)
        u1c, u2c = _antiderivatives(r, xi)
        q0 = (u2a + u2b - 2.0 * u2c) / d
        q1 = (u1a + u1b - 2.0 * u1c) / d
        q2 = (pa + pb - 2.0 * pc) / d
    A = -(q2 / r - q1 / (r * r) + q0 / (r * r * r))
    B = q2 / r - 3.0 * q1 / (r * r) + 3.0 * q0 / (r * r * r)
    return A, B / (r * r)


@njit(cache=True, error_model="numpy", inline="always")
def _rpy_ab(r, a):
    """(A, B / r^2) of the free-space RPY tensor at distance r, for mu = 1."""
    if r >= 2.0 * a:
        q = a * a / (r * r)
        return ((1.0 + 2.0 * q / 3.0) / (8.0 * math.pi * r),
                (1.0 - 2.0 * q) / (8.0 * math.pi * r ** 3))
    if r > 0.0:
        return ((1.0 - 9.0 * r / (32.0 * a)) / (6.0 * math.pi * a),
                1.0 / (64.0 * math.pi * a * a * r))
    return 1.0 / (6.0 * math.pi * a), 0.0


@njit(cache=True, error_model="numpy")
def _rpy_tensors(r, a, inv_mu, out):
    """out[k] = M_RPY(r[k]) (`_rpy_ab`), for `rpy_tensor`."""
    for k in range(r.shape[0]):
        d = math.sqrt(r[k, 0] * r[k, 0] + r[k, 1] * r[k, 1] + r[k, 2] * r[k, 2])
        am, bm = _rpy_ab(d, a)
        for p in range(3):
            for q in range(3):
                out[k, p, q] = (bm * r[k, p] * r[k, q] + (am if p == q else 0.0)) * inv_mu


@njit(cache=True, error_model="numpy")
def _wave_ab_many(r, a, xi, cA, cB, nu, out_a, out_b):
    """`_wave_ab` at every r[k], for the table of `_wave_table`."""
    for k in range(r.shape[0]):
        out_a[k], out_b[k] = _wave_ab(r[k], a, xi, cA, cB, nu)


@njit(cache=True, error_model="numpy", inline="always")
def _table_ab(r, inv_h, TA, TB):
    """(A_w, B_w / r^2) from the piecewise Chebyshev table of `_wave_table`
    (Clenshaw's recurrence on the interval holding r)."""
    u = r * inv_h
    i = int(u)
    x = 2.0 * (u - i) - 1.0
    x2 = 2.0 * x
    a1 = 0.0
    a2 = 0.0
    b1 = 0.0
    b2 = 0.0
    for m in range(TA.shape[1] - 1, 0, -1):
        ta = x2 * a1 - a2 + TA[i, m]
        tb = x2 * b1 - b2 + TB[i, m]
        a2 = a1
        a1 = ta
        b2 = b1
        b1 = tb
    return x * a1 - a2 + TA[i, 0], x * b1 - b2 + TB[i, 0]


#: what a pass of `_near_field` does
_NEAR_SUM, _NEAR_COUNT, _NEAR_WRITE = 0, 1, 2


@njit(parallel=True, cache=True, error_model="numpy", nogil=True)
def _near_field(W, forces, nc0, nc1, nc2, cell_of, start, order, box, g, a, r_cut,
                inv_h, TA, TB, inv_mu, out, mode, index, src, coef, Wc):
    """The near field over sources and images within r_c (cell list of
    `periodic.cell_list`, the full 27-cell stencil per target; w from the
    table of `_wave_table`), in one of three passes over the same pairs:

    - ``_NEAR_SUM``: out[i] += sum of (M - w) f;
    - ``_NEAR_COUNT``: index[i] = the number of pairs of target i;
    - ``_NEAR_WRITE``: target i's pairs written from ``index[i]`` on, the
      source into ``src`` and (ca, cb, dx, dy, dz) into the rows of
      ``coef``, so that `_near_apply` repeats the sum term by term.

    ``forces`` and ``out`` are read only by the sum, ``index``, ``src`` and
    ``coef`` only by the other two passes.  ``Wc`` is ``W[order]``, and in
    the sum ``forces`` are in that order too (``forces[order]``), so that
    the sources of a cell are read contiguously; the terms and their order
    are the same as through ``order``."""
    rc2 = r_cut * r_cut
    for i in prange(W.shape[0]):
        c = cell_of[i]
        c2 = c % nc2
        c1 = (c // nc2) % nc1
        c0 = c // (nc1 * nc2)
        ux = 0.0
        uy = 0.0
        uz = 0.0
        k = index[i] if mode == _NEAR_WRITE else 0
        for o0 in range(-1, 2):
            t0, i0 = neighbour_cell(c0 + o0, nc0)
            for o1 in range(-1, 2):
                t1, i1 = neighbour_cell(c1 + o1, nc1)
                for o2 in range(-1, 2):
                    t2, i2 = neighbour_cell(c2 + o2, nc2)
                    cn = (t0 * nc1 + t1) * nc2 + t2
                    for idx in range(start[cn], start[cn + 1]):
                        dy = W[i, 1] - (Wc[idx, 1] + box * i1)
                        dx = W[i, 0] - (Wc[idx, 0] + box * i0) + g * dy
                        dz = W[i, 2] - (Wc[idx, 2] + box * i2)
                        r2 = dx * dx + dy * dy + dz * dz
                        if r2 >= rc2:
                            continue
                        if mode == _NEAR_COUNT:
                            k += 1
                            continue
                        r = math.sqrt(r2)
                        am, bm = _rpy_ab(r, a)
                        aw, bw = _table_ab(r, inv_h, TA, TB)
                        ca = (am - aw) * inv_mu
                        cb = (bm - bw) * inv_mu
                        if mode == _NEAR_WRITE:
                            src[k] = order[idx]
                            coef[k, 0] = ca
                            coef[k, 1] = cb
                            coef[k, 2] = dx
                            coef[k, 3] = dy
                            coef[k, 4] = dz
                            k += 1
                            continue
                        rf = cb * (dx * forces[idx, 0] + dy * forces[idx, 1]
                                   + dz * forces[idx, 2])
                        ux += ca * forces[idx, 0] + rf * dx
                        uy += ca * forces[idx, 1] + rf * dy
                        uz += ca * forces[idx, 2] + rf * dz
        if mode == _NEAR_COUNT:
            index[i] = k
        elif mode == _NEAR_SUM:
            out[i, 0] += ux
            out[i, 1] += uy
            out[i, 2] += uz


@njit(parallel=True, cache=True, error_model="numpy", nogil=True)
def _near_apply(ptr, src, coef, forces, out):
    """out[i] += the near field of the written-out pairs (`_near_field`'s
    write pass): its sums, term by term in the same order."""
    for i in prange(ptr.shape[0] - 1):
        ux = 0.0
        uy = 0.0
        uz = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            j = src[k]
            ca = coef[k, 0]
            dx = coef[k, 2]
            dy = coef[k, 3]
            dz = coef[k, 4]
            rf = coef[k, 1] * (dx * forces[j, 0] + dy * forces[j, 1] + dz * forces[j, 2])
            ux += ca * forces[j, 0] + rf * dx
            uy += ca * forces[j, 1] + rf * dy
            uz += ca * forces[j, 2] + rf * dz
        out[i, 0] += ux
        out[i, 1] += uy
        out[i, 2] += uz


@njit(parallel=True, cache=True, error_model="numpy")
def _subtract_own_group(points, forces, members, group_start, group_of, a, inv_mu, out):
    """out[i] -= sum over j of i's group (i included) of M_RPY(x_i - x_j) f_j,
    separations as given (unwrapped)."""
    for i in prange(points.shape[0]):
        gi = group_of[i]
        ux = 0.0
        uy = 0.0
        uz = 0.0
        for k in range(group_start[gi], group_start[gi + 1]):
            j = members[k]
            dx = points[i, 0] - points[j, 0]
            dy = points[i, 1] - points[j, 1]
            dz = points[i, 2] - points[j, 2]
            am, bm = _rpy_ab(math.sqrt(dx * dx + dy * dy + dz * dz), a)
            rf = bm * (dx * forces[j, 0] + dy * forces[j, 1] + dz * forces[j, 2])
            ux += am * forces[j, 0] + rf * dx
            uy += am * forces[j, 1] + rf * dy
            uz += am * forces[j, 2] + rf * dz
        out[i, 0] -= ux * inv_mu
        out[i, 1] -= uy * inv_mu
        out[i, 2] -= uz * inv_mu


# ---------------------------------------------------------------------------
# set-up (plain Python)
# ---------------------------------------------------------------------------

def _scaled_psi_derivative(n, z):
    """xi^(2-n) psi_0^(n) at x = z (n odd), dimensionless."""
    if n == 1:
        return -z * math.erf(z) / (4.0 * math.pi) - math.exp(-z * z) / (8.0 * _PI15)
    h = np.polynomial.hermite.hermval(z, np.eye(n)[[n - 3, n - 1]].T)
    return -((-1.0) ** (n - 1) / (4.0 * _PI15)) * (2.0 * h[0] - 0.5 * h[1]) * math.exp(-z * z)


def _series_coefficients(alpha):
    """Dimensionless coefficients: (cA, cB) of the (xi r)^2 series of A_w / xi and
    B_w / (xi^3 r^2), and nu_i = 2 (2 alpha)^(2i) / (2i + 2)!, alpha = xi a."""
    # terms until (2 alpha)^2i 2^i / sqrt((2i)!) (a bound of nu_i max|H_2i e^-x^2|
    # against the first term) is below 1e-17: 5 terms at alpha = 0.01, 20 at 1/2
    n_a = 2
    while (alpha <= _A_SERIES_MAX and (2.0 * alpha) ** (2 * n_a) * 2.0 ** n_a
           / math.sqrt(math.factorial(2 * n_a)) > 1e-17):
        n_a += 1
    nu = np.array([2.0 * (2.0 * alpha) ** (2 * i) / math.factorial(2 * i + 2)
                   for i in range(n_a + 1)])
    c = np.empty(_N_R_SERIES)          # c[m-1]: coefficient of (xi r)^(2m+1) in xi^2 psi
    for m in range(1, _N_R_SERIES + 1):
        if alpha <= 0.25:
            # psi = sum_i nu_i xi^-2i psi_0^(2i) with psi_0 = sum_j d_j s^(2j+1),
            # d_j = (-1)^j xi^(2j-1) / (8 pi^1.5 j! (2j - 1)): c = sum_i T_i with
            # T_i = nu_i (-1)^(m+i) (2m+2i+1)! / ((2m+1)! (m+i)! (2m+2i-1))
            t = (-1.0) ** m / (math.factorial(m) * (2 * m - 1))
            total = t
            for i in range(80):
                j = m + i
                t *= (-(2.0 * alpha) ** 2 / ((2 * i + 3) * (2 * i + 4)) * (2 * j + 2) * (2 * j + 3)
                      / (j + 1) * (2 * j - 1) / (2 * j + 1))
                total += t
                if abs(t) < 1e-18 * abs(total):
                    break
            c[m - 1] = total / (8.0 * _PI15)
        else:
            n = 2 * m - 1
            c[m - 1] = ((_scaled_psi_derivative(n, 2.0 * alpha) - _scaled_psi_derivative(n, 0.0))
                        / (2.0 * alpha * alpha * math.factorial(2 * m + 1)))
    mm = np.arange(1, _N_R_SERIES + 1)
    return -4.0 * mm ** 2 * c, 4.0 * mm * (mm - 1) * c, nu


def _wave_table(a, xi, r_cut):
    """Piecewise Chebyshev table of the wave part on [0, r_c]: ``(inv_h, TA, TB)``.

    Intervals of width h = `_TABLE_STEP` / xi, on each the degree-p
    (`_TABLE_DEGREE`) interpolant of A_w and B_w / r^2 (`_wave_ab`, mu = 1) at
    the p + 1 Chebyshev points of the first kind, stored as Chebyshev
    coefficients for `_table_ab`.  Both functions are entire in r with length
    scale 1/xi (their derivatives grow like those of exp(-xi^2 r^2)), so the
    interpolation error on an interval of width h is about
    ``(xi h / 2)^(p+1) sqrt((p+1)!) 2^((p+1)/2) / (2^p (p+1)!)`` of their size:
    6e-16 for xi h = 1/16, p = 7, below round-off (degree 7 on these
    intervals costs a pair 30% less than degree 11 on intervals four times
    as wide, at the same round-off accuracy); the tests bound it by
    1e-13 of max|A_w| over the whole range of xi a."""
    cA, cB, nu = _series_coefficients(xi * a)
    h = _TABLE_STEP / xi
    n_int = int(math.ceil(r_cut / h)) + 1
    p = _TABLE_DEGREE
    theta = math.pi * (np.arange(p + 1) + 0.5) / (p + 1)
    x = np.cos(theta)
    r = ((np.arange(n_int)[:, None] + 0.5 * (x[None, :] + 1.0)) * h).ravel()
    va = np.empty_like(r)
    vb = np.empty_like(r)
    _wave_ab_many(r, a, xi, cA, cB, nu, va, vb)
    T = np.cos(np.outer(np.arange(p + 1), theta)) * (2.0 / (p + 1))
    T[0] *= 0.5
    TA = np.ascontiguousarray(va.reshape(n_int, p + 1) @ T.T)
    TB = np.ascontiguousarray(vb.reshape(n_int, p + 1) @ T.T)
    return 1.0 / h, TA, TB


def _check_positive(value, name):
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be positive and finite, got {value!r}")
    return value


def _check_tol(tol):
    tol = float(tol)
    if not (1e-12 <= tol <= 1e-1):
        raise ValueError(f"tol must lie in [1e-12, 1e-1], got {tol!r}")
    return tol


def ewald_parameters(n_points: int, *, box: float, strain: float, radius: float,
                     tol: float = 1e-6, split: float | None = None) -> EwaldParameters:
    """Splitting parameter, cut-off and grid of the Ewald sum (module docstring).

    Parameters
    ----------
    n_points : int
        Number of blobs (sets the default xi).
    box, strain, radius, tol, split
        As for `ewald_rpy_velocities`.

    Returns
    -------
    EwaldParameters

    Raises
    ------
    ValueError
        Bad values, ``radius >= box / 8``, or a ``split`` whose cut-off exceeds
        L/2 or whose grid exceeds 512 modes per direction.
    """
    box = check_box(box)
    g = reduce_strain(check_strain(strain))
    a = _check_positive(radius, "radius")
    tol = _check_tol(tol)
    if a >= box / 8.0:
        raise ValueError(f"radius {a!r} too large for the box {box!r} (must be below box/8)")
    s = math.sqrt(math.log(1.0 / tol))
    stretch = box * math.sqrt(1.0 + g * g) / math.pi

    def modes(xi):          # every |k| <= 2 xi s: |n| <= xi s L sqrt(1 + g^2) / pi
        return 2 * math.ceil(xi * s * stretch) + 2

    if split is None:
        rho = max(int(n_points), 1) / box ** 3
        reach = (3.0 * _NEIGHBOURS / (4.0 * math.pi * rho)) ** (1.0 / 3.0)
        xi = s / max(reach - 2.0 * a, 1e-300)
        xi = max(xi, s / (0.5 * box - 2.0 * a))             # r_c <= L/2
        xi = min(xi, (_MAX_MODES / 2 - 2) / (s * stretch))  # at most 512 modes
    else:
        xi = _check_positive(split, "split")
    r_cut = 2.0 * a + s / xi
    n_modes = modes(xi)
    if r_cut > 0.5 * box * (1.0 + 1e-12):
        raise ValueError(f"split {xi!r} too small: the cut-off {r_cut!r} exceeds box/2")
    if n_modes > _MAX_MODES:
        raise ValueError(f"split {xi!r} too large: {n_modes} Fourier modes per direction")
    return EwaldParameters(xi, r_cut, n_modes, max(tol / 2.0, 1e-14))


class _Worker(threading.Thread):
    """Runs ``fn(*args)`` in a thread; `finish` joins it and re-raises its error."""

    def __init__(self, fn, args):
        super().__init__(daemon=True)
        self._fn, self._args, self._error = fn, args, None

    def run(self):
        try:
            self._fn(*self._args)
        except BaseException as exc:              # re-raised in the caller's thread
            self._error = exc

    def finish(self):
        self.join()
        if self._error is not None:
            raise self._error


def _as_points(a, name, n=None):
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3 or (n is not None and arr.shape[0] != n):
        want = "(n, 3)" if n is None else f"({n}, 3)"
        raise ValueError(f"{name} must have shape {want}, got {np.shape(a)}")
    if arr.shape[0] == 0:
        raise ValueError(f"{name} must hold at least one point")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return np.ascontiguousarray(arr)


#: FINUFFT tolerances from which the far field runs in single precision
#: (float32 points, complex64 transforms and multiplier), 2.4-2.9 times
#: faster at tol 1e-3: its round-off, about 1e-6 of the far field, is far
#: below such an eps.  At eps 1e-5 FINUFFT narrows its single-precision
#: kernel (and says so on stderr) to avoid cancellation, hence 2e-5
SINGLE_PRECISION_EPS = 2e-5
#: FINUFFT's upsampling factor in single precision.  1.25 (a smaller grid, a
#: wider kernel) gives the sum the error of double precision at tol 1e-3 and
#: 1e-4 (0.04-0.11 tol on 3000 and 6000 blobs); with FINUFFT's default the
#: error was 0.9-1.1 tol (the kernel's larger dynamic range in float32) and
#: the transforms were slower
SINGLE_UPSAMPLING = 1.25


class _FarField:
    """The wave part at fixed points (W: wrapped deforming coordinates) and
    strain: FINUFFT plans with the points set, and the Fourier multiplier,
    for any number of force vectors (`apply`)."""

    def __init__(self, W, box, g, a, xi, n_modes, eps, inv_mu):
        single = eps >= SINGLE_PRECISION_EPS
        real = np.float32 if single else np.float64
        self._complex = np.complex64 if single else np.complex128
        theta = (2.0 * math.pi / box) * W - math.pi
        x, y, z = (np.ascontiguousarray(theta[:, d], dtype=real) for d in range(3))
        opts = {"upsampfac": SINGLE_UPSAMPLING} if single else {}
        self._spread = finufft.Plan(1, (n_modes,) * 3, n_trans=3, eps=eps, isign=-1,
                                    nthreads=1, dtype=self._complex, **opts)
        self._spread.setpts(x, y, z)
        self._interp = finufft.Plan(2, (n_modes,) * 3, n_trans=3, eps=eps, isign=1,
                                    nthreads=1, dtype=self._complex, **opts)
        self._interp.setpts(x, y, z)
        m = np.arange(-(n_modes // 2), n_modes - n_modes // 2, dtype=np.float64)
        q = 2.0 * math.pi / box
        k1 = q * m[:, None, None]
        k2 = q * (m[None, :, None] - g * m[:, None, None])
        k3 = q * m[None, None, :]
        ksq = k1 * k1 + k2 * k2 + k3 * k3
        centre = (n_modes // 2,) * 3
        ksq[centre] = 1.0
        fac = (np.sinc(np.sqrt(ksq) * (a / math.pi)) ** 2 * (1.0 + ksq / (4 * xi * xi))
               * np.exp(-ksq / (4 * xi * xi)) * (inv_mu / box ** 3) / ksq)
        fac[centre] = 0.0
        self._k = tuple(np.asarray(v, dtype=real) for v in (k1, k2, k3, ksq, fac))

    def apply(self, forces):
        k1, k2, k3, ksq, fac = self._k
        c = np.ascontiguousarray(forces.T, dtype=self._complex)
        F = self._spread.execute(c)
        kf = (k1 * F[0] + k2 * F[1] + k3 * F[2]) / ksq
        U = np.stack([fac * (F[0] - k1 * kf), fac * (F[1] - k2 * kf), fac * (F[2] - k3 * kf)])
        u = self._interp.execute(U)
        return np.ascontiguousarray(u.real.T, dtype=np.float64)


# ---------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------

def rpy_tensor(r, *, radius: float, viscosity: float) -> np.ndarray:
    """Free-space RPY tensor (with its overlap form) of separations r, shape (..., 3, 3):
    the kernel the Ewald sums and the group subtraction evaluate."""
    a = _check_positive(radius, "radius")
    mu = _check_positive(viscosity, "viscosity")
    r = np.asarray(r, dtype=np.float64)
    if r.shape[-1:] != (3,) or not np.all(np.isfinite(r)):
        raise ValueError(f"r must be finite with shape (..., 3), got {r.shape}")
    flat = np.ascontiguousarray(r.reshape(-1, 3))
    out = np.empty((flat.shape[0], 3, 3))
    _rpy_tensors(flat, a, 1.0 / mu, out)
    return out.reshape(r.shape[:-1] + (3, 3))


def ewald_rpy_velocities(points, forces, *, box: float, strain: float, radius: float,
                         viscosity: float, tol: float = 1e-6, split: float | None = None,
                         groups=None) -> np.ndarray:
    """Velocities of RPY blobs in the periodic sheared box (module docstring).

    Parameters
    ----------
    points : array_like, shape (n, 3)
        Lab-frame blob positions (any image; a group's points as given, see
        ``groups``).
    forces : array_like, shape (n, 3)
        Force on each blob.
    box : float
        Side L of the periodic cube.
    strain : float
        Lees-Edwards strain g (g and g +- 1 give the same result).
    radius : float
        Blob radius a, below box/8.
    viscosity : float
        Fluid viscosity mu.
    tol : float
        Requested relative accuracy, in [1e-12, 1e-1].
    split : float, optional
        Ewald parameter xi (1/length); the default is chosen for cost
        (`ewald_parameters`).  The result does not depend on it beyond tol.
    groups : array_like of int, shape (n,), optional
        Group (fibre) of each point.  If given, the free-space RPY
        interactions between points of the same group, the self term
        included, are subtracted: the result is the velocity induced by the
        other groups and by all periodic images.  The subtraction uses the
        separations as given, so a group's points must be unwrapped.

    Returns
    -------
    ndarray, float64, shape (n, 3)
    """
    pts = _as_points(points, "points")
    frc = _as_points(forces, "forces", pts.shape[0])
    return EwaldOperator(pts, box=box, strain=strain, radius=radius, viscosity=viscosity,
                         tol=tol, split=split, groups=groups, max_pair_bytes=0).apply(frc)


#: the largest near-field pair list an `EwaldOperator` writes out (bytes, 48
#: per pair: 34 MB for the 6000 blobs of the 300-fibre network at the default xi)
MAX_PAIR_BYTES = 512 * 2 ** 20


class EwaldOperator:
    """`ewald_rpy_velocities` at fixed points and strain, as a linear map of
    the forces applied any number of times (`apply`).

    The set-up is done once: the cell list, the FINUFFT plans with the points
    set and the Fourier multiplier, and the near-field pairs written out
    with their tensor coefficients (if they fit in ``max_pair_bytes``;
    otherwise the near field is evaluated anew at each apply).  Each `apply`
    then costs the two NUFFTs and one pass over the pairs.  The result is
    bitwise that of `ewald_rpy_velocities` with the same arguments: the same
    terms, summed in the same order.

    Parameters
    ----------
    points, box, strain, radius, viscosity, tol, split, groups
        As for `ewald_rpy_velocities`.
    max_pair_bytes : int
        Memory for the written-out near-field pairs (default
        `MAX_PAIR_BYTES`); 0 never writes them out.
    """

    def __init__(self, points, *, box: float, strain: float, radius: float,
                 viscosity: float, tol: float = 1e-6, split: float | None = None,
                 groups=None, max_pair_bytes: int = MAX_PAIR_BYTES):
        pts = _as_points(points, "points")
        n = pts.shape[0]
        mu = _check_positive(viscosity, "viscosity")
        par = ewald_parameters(n, box=box, strain=strain, radius=radius, tol=tol, split=split)
        if isinstance(max_pair_bytes, bool) or not isinstance(max_pair_bytes, (int, np.integer)) \
                or max_pair_bytes < 0:
            raise ValueError(f"max_pair_bytes must be an integer >= 0, got {max_pair_bytes!r}")
        box = float(box)
        a = float(radius)
        g = reduce_strain(float(strain))
        self.n_points = n
        self.parameters = par
        self._group = None
        if groups is not None:
            grp = np.asarray(groups)
            if grp.shape != (n,) or grp.dtype.kind not in "iu":
                raise ValueError(f"groups must be integers of shape ({n},), "
                                 f"got {grp.dtype} {grp.shape}")
            labels, group_of = np.unique(grp, return_inverse=True)
            members = np.argsort(group_of, kind="stable").astype(np.int64)
            group_start = np.zeros(labels.size + 1, dtype=np.int64)
            np.cumsum(np.bincount(group_of, minlength=labels.size), out=group_start[1:])
            self._group = (pts, members, group_start, group_of.astype(np.int64), a, 1.0 / mu)
        inv_h, TA, TB = _wave_table(a, par.xi, par.r_cut)
        W, _, nc0, nc1, nc2, cell_of, start, order = cell_list(pts, box, g, par.r_cut,
                                                                max(27, 4 * n))
        self._W = W
        self._far = _FarField(W, box, g, a, par.xi, par.n_modes, par.nufft_eps, 1.0 / mu)
        no_int = np.zeros(1, dtype=np.int64)
        no_coef = np.zeros((1, 5))
        # the near field's arguments up to its pass: (W, forces, ..., out)
        self._near = (W, nc0, nc1, nc2, cell_of, start, order, box, g, a, par.r_cut, inv_h,
                      TA, TB, 1.0 / mu)
        # the points in the cell list's order, for `_near_field`
        self._order = order
        self._Wc = np.ascontiguousarray(W[order])
        self._no_pairs = (no_int, no_int, no_coef)
        self._pairs = None
        if max_pair_bytes > 0:
            count = np.empty(n, dtype=np.int64)
            _near_field(W, no_coef, *self._near[1:], no_coef, _NEAR_COUNT, count, no_int,
                        no_coef, self._Wc)
            n_pairs = int(count.sum())
            if 48 * n_pairs <= max_pair_bytes:
                ptr = np.zeros(n + 1, dtype=np.int64)
                np.cumsum(count, out=ptr[1:])
                src = np.empty(n_pairs, dtype=np.int64)
                coef = np.empty((n_pairs, 5))
                _near_field(W, no_coef, *self._near[1:], no_coef, _NEAR_WRITE, ptr, src, coef,
                            self._Wc)
                self._pairs = (ptr, src, coef)
        #: near-field pairs written out (0: evaluated at each apply)
        self.n_pairs = 0 if self._pairs is None else int(self._pairs[1].size)

    def apply(self, forces) -> np.ndarray:
        """Velocities (n, 3) of the blobs under ``forces`` (n, 3)."""
        frc = _as_points(forces, "forces", self.n_points)
        # the near field (numba threads, without the GIL) runs beside the far
        # field (single-threaded NUFFTs) when there is more than one thread;
        # each writes its own array, and out = far + near is the same sum
        near = np.zeros_like(self._W)
        if self._pairs is not None:
            fn, args = _near_apply, (*self._pairs, frc, near)
        else:
            fn, args = _near_field, (self._near[0], np.ascontiguousarray(frc[self._order]),
                                     *self._near[1:], near, _NEAR_SUM, *self._no_pairs,
                                     self._Wc)
        if numba.get_num_threads() > 1:
            worker = _Worker(fn, args)
            worker.start()
            far = self._far.apply(frc)
            worker.finish()
        else:
            far = self._far.apply(frc)
            fn(*args)
        out = far + near
        if self._group is not None:
            pts, members, group_start, group_of, a, inv_mu = self._group
            _subtract_own_group(pts, frc, members, group_start, group_of, a, inv_mu, out)
        return out
