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


def check_divergence(sim, tau_new, xmp_new, t0, g0, g1, fibre_stress, other) -> None:
    """`FibreBlowUp` if the step of ``sim`` from its current state to
    ``(tau_new, xmp_new)`` (strain g0 -> g1) moved a node too far from the
    affine flow, stretched a link to half the box, or produced a non-finite
    stress."""
    step = sim.step_count
    if not (np.all(np.isfinite(tau_new)) and np.all(np.isfinite(xmp_new))):
        bad = ~(np.isfinite(tau_new).all(axis=(1, 2)) & np.isfinite(xmp_new).all(axis=1))
        raise FibreBlowUp(step, t0, int(np.flatnonzero(bad)[0]), "non-finite position")
    chi = sim.disc.chi
    X0 = positions_from_state(sim.tau, sim.xmp, chi)
    X1 = positions_from_state(tau_new, xmp_new, chi)
    dX = X1 - X0
    dX[..., 0] -= (g1 - g0) * X0[..., 1]         # the affine part (flow x, gradient y)
    move = np.sqrt(np.einsum("fja,fja->fj", dX, dX)).max(axis=1)
    bound = sim.max_step_displacement * sim.disc.length
    if not move.max() <= bound:
        f = int(np.argmax(np.where(np.isfinite(move), move, np.inf)))
        raise FibreBlowUp(step, t0, f,
                          f"a node moved {move[f]:.3g} off the affine flow in one step "
                          f"(bound {bound:.3g}): the step diverges; reduce dt")
    lk = sim.links
    if lk is not None and len(lk):
        r = np.empty((len(lk), 3))
        link_vectors_into(X1, sim.disc.R_uniform, lk.fibres, lk.sites, lk.shifts, sim.box, g1, r)
        length = np.sqrt(np.einsum("la,la->l", r, r))
        if not length.max() < 0.5 * sim.box:
            k = int(np.argmax(np.where(np.isfinite(length), length, np.inf)))
            raise FibreBlowUp(step, t0, int(lk.fibres[k, 0]),
                              f"link {k} stretched to {length[k]:.3g} >= box/2 "
                              f"({0.5 * sim.box:.3g}): the step diverges; reduce dt")
    if not (np.all(np.isfinite(fibre_stress)) and np.all(np.isfinite(other))):
        bad = ~np.isfinite(fibre_stress).all(axis=(1, 2, 3))
        f = int(np.flatnonzero(bad)[0]) if bad.any() else -1
        raise FibreBlowUp(step, t0, f, "non-finite stress")
