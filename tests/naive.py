"""Brute-force references for the tests (plain Python, no shortcuts).

Each function restates a rule of the model by direct enumeration, written
independently of the code it checks, so the two can be compared.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections import Counter

import numpy as np
from scipy.special import erfc


# ---------------------------------------------------------------------------
# site-capacity linker kinetics (fibrenet.networks.kinetics.SiteCapacityKinetics)
# ---------------------------------------------------------------------------
def window_pairs(sites, fibre_of_site, box, r_min, r_max):
    """All site pairs (s, t), s < t, on different fibres with r_min <= r <= r_max,
    r the smallest distance over the 27 images, and their distances: every
    pair and every image checked."""
    sites = np.asarray(sites, float)
    shifts = box * np.array(list(itertools.product((-1, 0, 1), repeat=3)), float)
    out = {}
    for s in range(len(sites)):
        d = sites[s][None, None, :] - sites[s + 1:][:, None, :] - shifts[None, :, :]
        r = np.sqrt((d ** 2).sum(axis=2)).min(axis=1)
        for k in range(len(r)):
            t = s + 1 + k
            if fibre_of_site[s] != fibre_of_site[t] and r_min <= r[k] <= r_max:
                out[(s, t)] = float(r[k])
    return out


def capacity_state(n_single, links):
    """Hashable state: dangling counts per site and the multiset of links
    (each a sorted site pair)."""
    c = Counter(tuple(sorted(map(int, p))) for p in links)
    return tuple(int(v) for v in n_single), tuple(sorted(c.items()))


def capacity_ends(state, n_sites):
    """Bound ends per site (dangling plus link ends) of a state."""
    n_single, links = state
    ends = list(n_single)
    for (a, b), m in links:
        ends[a] += m
        ends[b] += m
    return ends


def capacity_transitions(state, pairs, rates, capacity, K_c, ell, kT):
    """Every transition out of ``state`` with its rate, as {new_state: rate}.

    ``pairs``: {(s, t): r} of the in-window site pairs (s < t).  ``rates``:
    dict of the per-site rates ``k_on_site`` (= k_on ds), ``k_off``,
    ``k_on_s_site`` (= k_on_s ds) and ``k_off_s``.  The rules:

    * a reservoir linker binds a site with fewer than ``capacity`` bound ends,
      at ``k_on_site``;
    * each dangling linker unbinds at ``k_off``;
    * each dangling linker on s binds t (either direction of every in-window
      pair) if t has fewer than ``capacity`` ends, at
      ``k_on_s_site exp(-K_c (r - ell)^2 / (2 kT))``;
    * each link releases each of its two ends at ``k_off_s`` (2 k_off_s per
      link, an end picked with probability 1/2); the other end dangles.
    """
    n_single, links = state
    n_sites = len(n_single)
    ends = capacity_ends(state, n_sites)
    link_count = dict(links)
    out: dict = {}

    def add(n1, lc, rate):
        if rate <= 0:
            return
        key = (tuple(n1), tuple(sorted((p, m) for p, m in lc.items() if m > 0)))
        out[key] = out.get(key, 0.0) + rate

    for s in range(n_sites):
        if ends[s] < capacity:
            n1 = list(n_single)
            n1[s] += 1
            add(n1, dict(link_count), rates["k_on_site"])
        if n_single[s] > 0:
            n1 = list(n_single)
            n1[s] -= 1
            add(n1, dict(link_count), rates["k_off"] * n_single[s])
    for (a, b), r in pairs.items():
        w = math.exp(-K_c * (r - ell) ** 2 / (2.0 * kT)) if kT > 0 else 1.0
        for s, t in ((a, b), (b, a)):
            if n_single[s] > 0 and ends[t] < capacity:
                n1 = list(n_single)
                n1[s] -= 1
                lc = dict(link_count)
                lc[(a, b)] = lc.get((a, b), 0) + 1
                add(n1, lc, rates["k_on_s_site"] * w * n_single[s])
    for (a, b), m in links:
        for keep in (a, b):
            n1 = list(n_single)
            n1[keep] += 1
            lc = dict(link_count)
            lc[(a, b)] -= 1
            add(n1, lc, rates["k_off_s"] * m)
    return out


def capacity_state_space(n_sites, pairs, rates, capacity, K_c, ell, kT):
    """All states reachable from the empty state (breadth first)."""
    start = capacity_state([0] * n_sites, [])
    seen = {start: 0}
    order = [start]
    k = 0
    while k < len(order):
        for nxt in capacity_transitions(order[k], pairs, rates, capacity, K_c, ell, kT):
            if nxt not in seen:
                seen[nxt] = len(order)
                order.append(nxt)
        k += 1
    return order


def capacity_generator(states, pairs, rates, capacity, K_c, ell, kT):
    """Generator matrix Q (rows sum to zero) on the enumerated states."""
    index = {s: i for i, s in enumerate(states)}
    Q = np.zeros((len(states), len(states)))
    for i, s in enumerate(states):
        for nxt, rate in capacity_transitions(s, pairs, rates, capacity, K_c, ell, kT).items():
            Q[i, index[nxt]] += rate
    Q -= np.diag(Q.sum(axis=1))
    return Q


def capacity_product_weights(states, pairs, rates, K_c, ell, kT):
    """Unnormalised product-form weights prod x^n/n! prod y^m/m! of the states,
    x = k_on_site / k_off, y_st = x k_on_s_site w_st / k_off_s."""
    x = rates["k_on_site"] / rates["k_off"]
    y = {}
    for p, r in pairs.items():
        w = math.exp(-K_c * (r - ell) ** 2 / (2.0 * kT)) if kT > 0 else 1.0
        y[p] = x * rates["k_on_s_site"] * w / rates["k_off_s"]
    out = np.empty(len(states))
    for i, (n_single, links) in enumerate(states):
        v = 1.0
        for n in n_single:
            v *= x ** n / math.factorial(n)
        for p, m in links:
            v *= y[p] ** m / math.factorial(m)
        out[i] = v
    return out


# ---------------------------------------------------------------------------
# sterics (fibrenet.core.sterics)
# ---------------------------------------------------------------------------


def steric_kernel(rho, delta):
    """The force-shifted erfc kernel without its prefactor (0 with zero slope at r_c)."""
    rc = 4 * delta
    g_c = np.sqrt(2 / np.pi) / delta * np.exp(-0.5 * (rc / delta) ** 2)
    return erfc(rho / (delta * np.sqrt(2))) - erfc(rc / (delta * np.sqrt(2))) - (rc - rho) * g_c


def steric_kernel_force(rho, delta):
    """-d steric_kernel / d rho (>= 0, zero at r_c)."""
    rc = 4 * delta
    return np.sqrt(2 / np.pi) / delta * (np.exp(-0.5 * (rho / delta) ** 2)
                                         - np.exp(-0.5 * (rc / delta) ** 2))


def steric_sums(X, E_up, w_up, box, eps0, strain, radius, delta, groups=None, n_groups=None):
    """Steric force per node, energy, stress per group and closest distance
    (fibrenet.core.sterics.steric_forces): all fine point pairs ``E_up X``
    with weights ``w_up``, every image that can come within r_c, strain as given.

    For each pair separation dr the images are ``n_y = round(dr_y/L) + o_y``,
    ``n_x = round((dr_x - g L n_y)/L) + o_x``, ``n_z = round(dr_z/L) + o_z`` for
    all 27 offsets o in {-1, 0, 1}^3.  Any image within ``r_c < L`` of dr has
    ``|o| <= 1`` in every component, so this is every image that matters,
    each exactly once (o -> n is one-to-one for a given pair).
    """
    nf = X.shape[0]
    groups = np.zeros(nf, int) if groups is None else np.asarray(groups)
    ng = groups.max() + 1 if n_groups is None else n_groups
    Y = np.matmul(E_up, X)
    n_up = Y.shape[1]
    Yf = Y.reshape(-1, 3)
    w = np.tile(w_up, nf)
    fib = np.repeat(np.arange(nf), n_up)
    rc = 4 * delta
    assert rc < box
    pre = eps0 / radius ** 2
    ecut = erfc(rc / (delta * np.sqrt(2)))
    energy = 0.0
    f = np.zeros_like(Yf)
    stress = np.zeros((ng, 3, 3))
    dmin = np.inf
    same = fib[:, None] == fib[None, :]
    ww = w[:, None] * w[None, :]
    dr = Yf[:, None, :] - Yf[None, :, :]
    ny0 = np.round(dr[..., 1] / box)
    nz0 = np.round(dr[..., 2] / box)
    for oy, ox, oz in itertools.product((-1, 0, 1), repeat=3):
        ny = ny0 + oy
        nx = np.round((dr[..., 0] - strain * box * ny) / box) + ox
        nz = nz0 + oz
        r = dr - box * np.stack([nx + strain * ny, ny, nz], axis=-1)   # P - (Q + image)
        d = np.linalg.norm(r, axis=2)
        mask = (d < rc) & ~(same & (nx == 0) & (ny == 0) & (nz == 0))
        if not mask.any():
            continue
        dmin = min(dmin, d[mask].min())
        e = np.where(mask, pre * steric_kernel(d, delta) * ww, 0.0)
        energy += 0.5 * e.sum()
        mag = np.where(mask, pre * steric_kernel_force(d, delta) * ww / np.where(d > 0, d, 1), 0.0)
        fP = mag[:, :, None] * r                       # force on P from each Q
        f += fP.sum(axis=1)
        s = -0.5 / box ** 3 * np.einsum("pqa,pqb->pab", r, fP)
        np.add.at(stress, groups[fib], s)
    F = np.matmul(E_up.T, f.reshape(nf, n_up, 3))
    return F, energy, stress, dmin


def steric_contact_sums(X, E, w, length, box, g, delta, eps0, radius):
    """Contact sums of the implicit sterics (fibrenet.core.sterics): every fine
    point pair ``E X`` (weights ``w``) of different fibres over 27 images,
    summed per fibre pair: (PSD Hessian, weight, weight s_i, weight s_j, force on i)."""
    Y = np.matmul(E, X)
    s = np.linspace(0.0, length, E.shape[0])
    pre = eps0 / radius ** 2 * math.sqrt(2 / math.pi) / delta
    rc = 4.0 * delta
    out = {}
    nf = X.shape[0]
    for i in range(nf):
        for j in range(i + 1, nf):
            for n0 in (-1, 0, 1):
                for n1 in (-1, 0, 1):
                    for n2 in (-1, 0, 1):
                        o = box * np.array([n0 + g * n1, n1, n2])
                        r = Y[i][:, None, :] - Y[j][None, :, :] - o
                        d = np.linalg.norm(r, axis=2)
                        m = d < rc
                        if not m.any():
                            continue
                        ww = np.outer(w, w)
                        inv_d = 1 / np.where(d > 0, d, 1)
                        gauss = np.exp(-d ** 2 / (2 * delta ** 2))
                        # force-shifted kernel; e'' is the erfc's
                        c_f = pre * (gauss - np.exp(-0.5 * (rc / delta) ** 2)) * ww * inv_d
                        c_h = np.where(m, pre * gauss * ww * inv_d / delta ** 2, 0.0)
                        H = np.einsum("pq,pqa,pqb->ab", c_h, r, r)
                        tr = c_h * d ** 2
                        acc = out.setdefault((i, j), [np.zeros((3, 3)), 0.0, 0.0, 0.0,
                                                      np.zeros(3)])
                        acc[0] += H
                        acc[4] += np.einsum("pq,pqa->a", np.where(m, c_f, 0.0), r)
                        acc[1] += tr.sum()
                        acc[2] += (tr * s[:, None]).sum()
                        acc[3] += (tr * s[None, :]).sum()
    return out


# ---------------------------------------------------------------------------
# periodic RPY mobility (fibrenet.core.ewald)
# ---------------------------------------------------------------------------


def rpy_free(r, a, mu):
    """Free-space Rotne-Prager-Yamakawa tensor of one separation r (3,), the
    overlap form for |r| < 2a (Rotne & Prager 1969; Wajnryb et al. 2013)."""
    r = np.asarray(r, float)
    d = math.sqrt(float(r @ r))
    if d == 0.0:
        return np.eye(3) / (6 * math.pi * mu * a)
    rr = np.outer(r, r) / d ** 2
    if d >= 2 * a:
        return ((1 + 2 * a * a / (3 * d * d)) * np.eye(3) + (1 - 2 * a * a / (d * d)) * rr) / (
            8 * math.pi * mu * d)
    return ((1 - 9 * d / (32 * a)) * np.eye(3) + 3 * d / (32 * a) * rr) / (6 * math.pi * mu * a)


def rpy_free_sum(points, forces, a, mu, groups=None):
    """sum_j M(x_i - x_j) f_j over all j (self included) or, with groups, over
    the j of i's group only; separations as given."""
    points = np.asarray(points, float)
    u = np.zeros_like(points)
    for i in range(len(points)):
        for j in range(len(points)):
            if groups is None or groups[i] == groups[j]:
                u[i] += rpy_free(points[i] - points[j], a, mu) @ forces[j]
    return u


def _beenakker_split(k, eta):
    """H(k) = (1 + x + x^2/2) exp(-x), x = k^2/(4 eta^2): a splitting function
    other than the module's Hasimoto (1 + x) exp(-x); 1 - H = O(k^6)."""
    x = k * k / (4 * eta * eta)
    return (1 + x + x * x / 2) * np.exp(-x)


@functools.lru_cache(maxsize=4)
def _gauss_legendre(n_nodes):
    return np.polynomial.legendre.leggauss(n_nodes)


def hasimoto_split(k, xi):
    """Hasimoto's splitting function (1 + x) exp(-x), x = k^2/(4 xi^2)."""
    x = k * k / (4 * xi * xi)
    return (1 + x) * np.exp(-x)


def wave_real_space(r, a, mu, eta, k_cut, split=None, n_nodes=800):
    """(A, B) of the inverse Fourier transform of sinc(ka)^2 H(k) (I - kk/k^2)/(mu k^2)
    (H: ``split``, default `_beenakker_split`) at distances r, by Gauss-Legendre
    quadrature of
    A = int phi (j0(kr) - j1(kr)/(kr)) dk / (2 pi^2),  B = int phi j2(kr) dk / (2 pi^2)."""
    from scipy.special import spherical_jn

    t, w = _gauss_legendre(n_nodes)
    k = 0.5 * k_cut * (t + 1)
    w = 0.5 * k_cut * w
    phi = np.sinc(k * a / np.pi) ** 2 * (split or _beenakker_split)(k, eta) / mu
    x = np.asarray(r, float)[:, None] * k[None, :]
    xs = np.where(x > 1e-3, x, 1.0)
    j1x = np.where(x > 1e-3, spherical_jn(1, xs) / xs, 1 / 3 - x * x / 30)
    A = ((spherical_jn(0, x) - j1x) * phi * w).sum(axis=1) / (2 * np.pi ** 2)
    B = (spherical_jn(2, x) * phi * w).sum(axis=1) / (2 * np.pi ** 2)
    return A, B


def rpy_lattice_sum(points, forces, box, strain, a, mu, eta=None):
    """u_i = sum_j sum_n M(x_i - x_j - B n) f_j in the sheared lattice
    B = box [[1, g, 0], [0, 1, 0], [0, 0, 1]] (g as given, not reduced), k = 0
    mode left out, by an Ewald sum of its own: the splitting `_beenakker_split`
    with eta = 8 / box, the Fourier sum over every reciprocal vector
    2 pi B^-T n with H > 3e-17 relative to 1 (k^2 / (4 eta^2) < 45), the real
    sum over every lattice image within 2a + 7.5 / eta of the free-space RPY
    tensor minus the quadrature of the wave kernel."""
    points = np.asarray(points, float)
    forces = np.asarray(forces, float)
    eta = 8.0 / box if eta is None else eta
    g = strain
    Bm = box * np.array([[1.0, g, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    G = 2 * np.pi * np.linalg.inv(Bm).T
    vol = abs(np.linalg.det(Bm))
    # Fourier part
    k_cut = 2 * eta * math.sqrt(45.0)
    nmax = int(math.ceil(k_cut * box * (1 + abs(g)) / (2 * np.pi))) + 1
    rng = np.arange(-nmax, nmax + 1)
    n = np.array(np.meshgrid(rng, rng, rng, indexing="ij")).reshape(3, -1).T
    k = n @ G.T
    kk = (k * k).sum(axis=1)
    keep = (kk > 0) & (kk <= k_cut * k_cut)
    k, kk = k[keep], kk[keep]
    kn = np.sqrt(kk)
    fac = np.sinc(kn * a / np.pi) ** 2 * _beenakker_split(kn, eta) / (mu * kk * vol)
    phase = np.exp(-1j * points @ k.T)                    # (n_pts, n_k)
    S = phase.T @ forces                                  # sum_j f_j e^{-ik.x_j}
    S = S - k * ((k * S).sum(axis=1) / kk)[:, None]       # (I - kk/k^2) S
    u = np.real(np.conj(phase) @ (fac[:, None] * S))
    # real part
    r_cut = 2 * a + 7.5 / eta
    m = np.array(list(itertools.product(range(-5, 6), range(-3, 4), range(-3, 4))), float)
    shifts = m @ Bm.T
    rows = []
    for i in range(len(points)):
        for j in range(len(points)):
            d = points[i] - points[j] - shifts
            r = np.sqrt((d * d).sum(axis=1))
            rows += [(i, j, dv) for dv in d[r < r_cut]]
    r = np.array([math.sqrt(float(dv @ dv)) for _, _, dv in rows])
    Aw, Bw = wave_real_space(r, a, mu, eta, k_cut)
    for (i, j, dv), rv, aw, bw in zip(rows, r, Aw, Bw):
        rr = np.outer(dv, dv) / rv ** 2 if rv > 0 else np.zeros((3, 3))
        u[i] += (rpy_free(dv, a, mu) - aw * np.eye(3) - bw * rr) @ forces[j]
    return u


#: Hasimoto's (1959) constant of the simple cubic lattice of point forces
HASIMOTO_SC = 2.8372974794806


def nonaffine_moves(tau, xmp, tau_new, xmp_new, chi, dg):
    """Largest node displacement off the affine shear (flow x, gradient y,
    strain change dg) per fibre, from positions X = chi [tau; X_mp]."""
    n_tan = tau.shape[1]
    X0 = np.einsum("jk,fka->fja", chi[:, :n_tan], tau) + xmp[:, None, :]
    X1 = np.einsum("jk,fka->fja", chi[:, :n_tan], tau_new) + xmp_new[:, None, :]
    d = X1 - X0
    d[..., 0] -= dg * X0[..., 1]
    return np.linalg.norm(d, axis=2).max(axis=1)


# ---------------------------------------------------------------------------
# implicit steric contacts as point pairs (fibrenet.dynamics.contacts)
# ---------------------------------------------------------------------------
def linearise_contacts(con, nodes, chi, X_a, X_b, box, g_a, g_t):
    """Contact by contact, with Lagrange interpolation written out: the two
    points' node rows, the stiffness k_n n n^T along the force direction n
    (k_n = n^T H n), the offset force -k_n n n^T e of the points' relative
    motion e from X_a to X_b (plus the image's strain shift in x), the
    contact vector at X_a, and the nodal forces the offsets spread."""
    nodes = np.asarray(nodes, dtype=float)

    def row(t):
        out = np.empty(len(nodes))
        for m, xm in enumerate(nodes):
            out[m] = np.prod([(t - xk) / (xm - xk) for k, xk in enumerate(nodes) if k != m])
        return out

    nc = len(con.fibres)
    rows = np.array([[row(t) for t in con.s[l]] for l in range(nc)]).reshape(nc, 2, len(nodes))
    hess, f_off, r = [], [], []
    forces = np.zeros_like(X_a)
    for l in range(nc):
        i, j = con.fibres[l]
        pa = [rows[l, 0] @ X_a[i], rows[l, 1] @ X_a[j]]
        e = np.zeros(3)
        if X_b is not None:
            e = (rows[l, 0] @ X_b[i] - pa[0]) - (rows[l, 1] @ X_b[j] - pa[1])
        e[0] -= box * con.image_y[l] * (g_t - g_a)
        fn = np.linalg.norm(con.force[l])
        n = con.force[l] / fn if fn > 0 else np.zeros(3)
        h = (n @ con.hess[l] @ n) * np.outer(n, n)
        f = -h @ e
        hess.append(h)
        f_off.append(f)
        r.append(pa[0] - pa[1] - con.offset[l])
        forces[i] += np.outer(rows[l, 0], f)
        forces[j] -= np.outer(rows[l, 1], f)
    return {"rows": rows, "row_chi": rows @ chi, "hess": np.array(hess), "f": np.array(f_off),
            "r": np.array(r), "forces": forces}


# ---------------------------------------------------------------------------
# steric contact records (fibrenet.core.sterics.contacts.merge_contact_records)
# ---------------------------------------------------------------------------
def merge_contact_records(rec_int, rec_real, n_rec, bin_size):
    """The contact records merged with numpy: one orientation per fibre pair,
    lexsort on (P, Q, image, bins), reduceat sums; returns the fields of
    `StericContacts` as a tuple."""
    ri = rec_int[:n_rec].copy()
    rr = rec_real[:n_rec].copy()
    # one orientation per fibre pair (first fibre the lower index), so that the
    # records of a contact merge whatever order the search met them in:
    # swapping the sides negates the image, the offset and the force
    flip = ri[:, 0] > ri[:, 1]
    ri[flip] = ri[flip][:, [1, 0, 2, 3, 4, 6, 5]]
    ri[flip, 2:5] *= -1
    rr[flip] = rr[flip][:, [0, 1, 2, 3, 4, 5, 6, 8, 7, 9, 10, 11, 12, 13, 14]]
    rr[flip, 9:15] *= -1
    key = np.column_stack([ri[:, :5], ri[:, 5] // bin_size, ri[:, 6] // bin_size])
    order = np.lexsort(key.T[::-1])
    key = key[order]
    rr = rr[order]
    new = np.ones(n_rec, dtype=bool)
    new[1:] = np.any(key[1:] != key[:-1], axis=1)
    first = np.flatnonzero(new)
    cols = [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 13, 14]
    sums = np.add.reduceat(rr[:, cols], first, axis=0) if n_rec else np.zeros((0, 12))
    nc = len(first)
    hess = np.empty((nc, 3, 3))
    hess[:, 0, 0] = sums[:, 0]
    hess[:, 0, 1] = hess[:, 1, 0] = sums[:, 1]
    hess[:, 0, 2] = hess[:, 2, 0] = sums[:, 2]
    hess[:, 1, 1] = sums[:, 3]
    hess[:, 1, 2] = hess[:, 2, 1] = sums[:, 4]
    hess[:, 2, 2] = sums[:, 5]
    s_c = np.column_stack([sums[:, 7] / sums[:, 6], sums[:, 8] / sums[:, 6]])
    return (key[first, :2], s_c, hess, rr[first, 9:12], key[first, 3], sums[:, 9:12])



# ---------------------------------------------------------------------------
# the coupled operator of implicit links and contacts (fibrenet.core.coupled)
# ---------------------------------------------------------------------------

def coupled_operator(A, fibres, hess, J, dt):
    """Dense ``K = blockdiag(A_f) + dt sum_l B_l^T h_l B_l``, with
    ``B_l x = J_l0 x_i - J_l1 x_j`` for every pair l (full 3 x n_alpha point
    Jacobians ``J[l, e]`` and 3 x 3 blocks ``hess[l]``)."""
    nf, na, _ = A.shape
    K = np.zeros((nf * na, nf * na))
    for f in range(nf):
        K[f * na:(f + 1) * na, f * na:(f + 1) * na] = A[f]
    for l, (i, j) in enumerate(fibres):
        B = np.zeros((3, nf * na))
        B[:, i * na:(i + 1) * na] += J[l, 0]
        B[:, j * na:(j + 1) * na] -= J[l, 1]
        K += dt * B.T @ hess[l] @ B
    return K


def link_ends_by_fibre(link_fibres, n_fibres):
    """The pair ends ``2 l + e`` grouped by fibre, each fibre's in increasing
    order, as (CSR start, ends): a stable argsort of the flattened fibres."""
    flat = np.asarray(link_fibres, dtype=np.int64).reshape(-1)
    start = np.zeros(n_fibres + 1, dtype=np.int64)
    start[1:] = np.cumsum(np.bincount(flat, minlength=n_fibres))
    return start, np.argsort(flat, kind="stable")


def secant_preconditioner(Z, W, v):
    """The recycled GMRES preconditioner applied to ``v``, densely:
    ``P^-1 = I + (Z - W) (W^T W)^-1 W^T`` for pairs ``W[j] = A Z[j]`` (rows,
    linearly independent W's)."""
    Zc, Wc = np.asarray(Z).T, np.asarray(W).T
    return v + (Zc - Wc) @ np.linalg.solve(Wc.T @ Wc, Wc.T @ v)
