"""Typed options of a `Simulation`: the mobility, the sterics, and the error a
failing step raises."""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["FibreBlowUp", "Mobility", "Sterics"]


class FibreBlowUp(FloatingPointError):
    """A time step produced a non-finite value or an unsolvable system."""

    def __init__(self, step: int, time: float, fibre: int, reason: str):
        self.step, self.time, self.fibre = step, time, fibre
        super().__init__(f"step {step} (t = {time:.6g}): fibre {fibre}: {reason}")


@dataclass(frozen=True)
class Mobility:
    """Slender-body mobility options.

    Parameters
    ----------
    finite_part : bool
        Include the intra-fibre finite-part integral (else local drag only).
    delta : float
        End regularisation of c(s) (Maxian et al. 2021): the fraction of the
        length over which the log is blended.  0.1 as in Maxian's papers;
        ``delta >= 0.5`` gives the constant ``c = ln(1/eps^2)``.
    viscosity : float
        Fluid viscosity mu.
    """

    finite_part: bool = True
    delta: float = 0.1
    viscosity: float = 1.0

    def __post_init__(self):
        if not (math.isfinite(self.delta) and self.delta >= 0):
            raise ValueError(f"mobility.delta must be finite and >= 0, got {self.delta!r}")
        if not (math.isfinite(self.viscosity) and self.viscosity > 0):
            raise ValueError(f"mobility.viscosity must be > 0, got {self.viscosity!r}")


@dataclass(frozen=True)
class Sterics:
    """Steric repulsion between fibres (docs/model.md section 6; `core.sterics`).

    Parameters
    ----------
    eps0 : float
        Strength (>= 0): energy density ``(eps0/a^2) erfc(r/(delta sqrt 2))``.
    delta : float, optional
        Kernel width (default: the fibre radius).
    scheme : {"implicit", "explicit"}
        ``"explicit"``: the forces at the assembly configuration, like any
        external force (stable only for ``dt`` below about ``0.02 / eps0 x
        2e-3`` at a = 0.008, docs/decisions.md D17).  ``"implicit"``: the same
        forces plus, for every contact (`core.sterics.StericContacts`), the
        linearised change of the contact force with the step's motion, in
        the coupled solve with the implicit links: a contact acts like a
        link between the two contact points with the summed
        positive-semidefinite pair Hessian as its stiffness.
    contact_bin : int
        Length of a contact bin along each fibre in units of the cut-off
        4 delta (`core.sterics.CONTACT_BIN`).
    linearise : {"current", "assembly"}
        Where the steric forces are evaluated and linearised: at the current
        state X^n, or at the step's assembly configuration (the
        extrapolation ``2 X^n - X^{n-1}`` of BDF2, the extrapolated midpoint
        of Crank-Nicolson; the same as X^n for backward Euler).  The
        extrapolation overshoots into stiff contacts: with BDF2 at dt = 2e-3
        and eps0 = 10 "assembly" let fibres come within 0.02 a, "current"
        kept them about 2 a apart (docs/decisions.md D18).  Both are consistent;
        "current" is first order in the steric force's Hessian error.
    skin : float
        Reach of the steric pair list beyond the cut-off, in units of delta
        (`core.steric_pairs.StericPairList`): the pair search runs again only
        when some point may have closed that gap since the last one (and
        searches go without skin for a while when a list with one was not
        reused: large, fast strains).  The forces do not depend on it
        (bitwise); only the cost does.  0 searches at every step.
    """

    eps0: float
    delta: float | None = None
    scheme: str = "implicit"
    contact_bin: int = 4
    linearise: str = "current"
    skin: float = 2.0

    def __post_init__(self):
        if not (math.isfinite(self.eps0) and self.eps0 >= 0):
            raise ValueError(f"sterics.eps0 must be finite and >= 0, got {self.eps0!r}")
        if self.delta is not None and not (math.isfinite(self.delta) and self.delta > 0):
            raise ValueError(f"sterics.delta must be positive, got {self.delta!r}")
        if self.scheme not in ("implicit", "explicit"):
            raise ValueError(f"sterics.scheme must be 'implicit' or 'explicit', "
                             f"got {self.scheme!r}")
        if self.linearise not in ("current", "assembly"):
            raise ValueError(f"sterics.linearise must be 'current' or 'assembly', "
                             f"got {self.linearise!r}")
        if int(self.contact_bin) < 1:
            raise ValueError(f"sterics.contact_bin must be >= 1, got {self.contact_bin!r}")
        if not (math.isfinite(self.skin) and self.skin >= 0):
            raise ValueError(f"sterics.skin must be finite and >= 0, got {self.skin!r}")
