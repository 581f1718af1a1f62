"""The checks that reject a failed or diverging step with `FibreBlowUp`.

A step is rejected (and `Simulation.step` restores the state before it) when
a kernel reports a non-finite value or a singular per-fibre system
(`check_status`), or when the new configuration is not finite, moved a node
farther than ``max_step_displacement`` lengths off the affine flow, stretched
a link to half the box or more, or gave a non-finite stress
(`check_divergence`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..core.link_kernels import link_vectors_into
from ..core.timestep import STATUS_NONFINITE, STATUS_OK, positions_from_state
from .options import FibreBlowUp

__all__ = ["check_status", "check_divergence"]


def check_status(status: np.ndarray, step: int, t0: float) -> None:
    """`FibreBlowUp` for the first fibre whose kernel status is not OK."""
    if np.any(status != STATUS_OK):
        f = int(np.flatnonzero(status)[0])
        reason = ("non-finite velocity" if status[f] == STATUS_NONFINITE
                  else "constrained solve failed (matrix not positive definite)")
        raise FibreBlowUp(step, t0, f, reason)


@njit(cache=True, error_model="numpy")
def _nonaffine_moves(tau, xmp, tau_new, xmp_new, chi, dg, out):
    """out[f]: the largest distance a node of fibre f moved off the affine
    flow (flow x, gradient y, strain change dg) from (tau, xmp) to
    (tau_new, xmp_new), in one pass without temporaries.  Serial: the work
    (about 10 us for 300 fibres) is below the cost of a parallel region."""
    nf = tau.shape[0]
    n_pos = chi.shape[0]
    n_tan = n_pos - 1
    for f in range(nf):
        best = 0.0
        for j in range(n_pos):
            x0 = xmp[f, 0]
            y0 = xmp[f, 1]
            z0 = xmp[f, 2]
            x1 = xmp_new[f, 0]
            y1 = xmp_new[f, 1]
            z1 = xmp_new[f, 2]
            for k in range(n_tan):
                c = chi[j, k]
                x0 += c * tau[f, k, 0]
                y0 += c * tau[f, k, 1]
                z0 += c * tau[f, k, 2]
                x1 += c * tau_new[f, k, 0]
                y1 += c * tau_new[f, k, 1]
                z1 += c * tau_new[f, k, 2]
            dx = x1 - x0 - dg * y0
            dy = y1 - y0
            dz = z1 - z0
            m = np.sqrt(dx * dx + dy * dy + dz * dz)
            if best == best and not m <= best:     # a NaN is kept
                best = m
        out[f] = best


def check_divergence(sim, tau_new, xmp_new, t0, g0, g1, fibre_stress, other,
                     bounds: bool = True) -> None:
    """`FibreBlowUp` if the step of ``sim`` from its current state to
    ``(tau_new, xmp_new)`` (strain g0 -> g1) gave a non-finite position or
    stress, or (``bounds``) moved a node too far from the affine flow or
    stretched a link to half the box."""
    step = sim.step_count
    if not (np.all(np.isfinite(tau_new)) and np.all(np.isfinite(xmp_new))):
        bad = ~(np.isfinite(tau_new).all(axis=(1, 2)) & np.isfinite(xmp_new).all(axis=1))
        raise FibreBlowUp(step, t0, int(np.flatnonzero(bad)[0]), "non-finite position")
    if not bounds:
        _check_stress(step, t0, fibre_stress, other)
        return
    chi = sim.disc.chi
    move = np.empty(tau_new.shape[0])
    _nonaffine_moves(sim.tau, sim.xmp, tau_new, xmp_new, chi, g1 - g0, move)
    bound = sim.max_step_displacement * sim.disc.length
    if not move.max() <= bound:
        f = int(np.argmax(np.where(np.isfinite(move), move, np.inf)))
        raise FibreBlowUp(step, t0, f,
                          f"a node moved {move[f]:.3g} off the affine flow in one step "
                          f"(bound {bound:.3g}): the step diverges", hint="reduce dt")
    lk = sim.links
    if lk is not None and len(lk):
        r = np.empty((len(lk), 3))
        X1 = positions_from_state(tau_new, xmp_new, chi)
        link_vectors_into(X1, sim.disc.R_uniform, lk.fibres, lk.sites, lk.shifts, sim.box, g1, r)
        length = np.sqrt(np.einsum("la,la->l", r, r))
        if not length.max() < 0.5 * sim.box:
            k = int(np.argmax(np.where(np.isfinite(length), length, np.inf)))
            raise FibreBlowUp(step, t0, int(lk.fibres[k, 0]),
                              f"link {k} stretched to {length[k]:.3g} >= box/2 "
                              f"({0.5 * sim.box:.3g}): the step diverges",
                              hint="reduce dt")
    _check_stress(step, t0, fibre_stress, other)


def _check_stress(step, t0, fibre_stress, other) -> None:
    if not (np.all(np.isfinite(fibre_stress)) and np.all(np.isfinite(other))):
        bad = ~np.isfinite(fibre_stress).all(axis=(1, 2, 3))
        f = int(np.flatnonzero(bad)[0]) if bad.any() else -1
        raise FibreBlowUp(step, t0, f, "non-finite stress")
