"""Typed options of a `Simulation`: the mobility, the sterics, the error a
failing step raises, and the checks of the other arguments (each raises
ValueError naming the argument)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.schemes import TIME_SCHEMES

__all__ = ["FibreBlowUp", "Mobility", "Sterics", "check_positions", "check_positive",
           "per_fibre_stiffness", "check_groups", "check_time_scheme", "steps_per_sample"]


class FibreBlowUp(FloatingPointError):
    """A time step produced a non-finite value or an unsolvable system.

    ``reason`` says what was found, ``hint`` (optional) what to change; the
    message is ``step S (t = T): fibre F: reason; hint``."""

    def __init__(self, step: int, time: float, fibre: int, reason: str, hint: str = ""):
        self.step, self.time, self.fibre = step, time, fibre
        self.reason, self.hint = reason, hint
        super().__init__(f"step {step} (t = {time:.6g}): fibre {fibre}: {reason}"
                         + (f"; {hint}" if hint else ""))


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
    linearise : {"current", "assembly", "predicted"}
        Where the steric forces are evaluated and linearised: at the current
        state X^n, or at the step's assembly configuration (the
        extrapolation ``2 X^n - X^{n-1}`` of BDF2, the extrapolated midpoint
        of Crank-Nicolson; the same as X^n for backward Euler).  The
        extrapolation overshoots into stiff contacts: with BDF2 at dt = 2e-3
        and eps0 = 10 "assembly" let fibres come within 0.02 a, "current"
        kept them about 2 a apart (docs/decisions.md D18).  Both are consistent;
        "current" is first order in the steric force's Hessian error.
        "predicted": "current", then the contacts found, evaluated and
        linearised again at that solution (the predicted X^{n+1}) and the
        step solved again: a predictor-corrector whose linearisation error is
        second order (two coupled solves per step; docs/decisions.md D35).
        A step without implicit links and without contacts at X^n takes the
        fused one-pass kernel and no corrector.
    skin : float
        Reach of the steric pair list beyond the cut-off, in units of delta
        (`core.sterics.pairs.StericPairList`): the pair search runs again only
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
        if self.linearise not in ("current", "assembly", "predicted"):
            raise ValueError(f"sterics.linearise must be 'current', 'assembly' or 'predicted', "
                             f"got {self.linearise!r}")
        if int(self.contact_bin) < 1:
            raise ValueError(f"sterics.contact_bin must be >= 1, got {self.contact_bin!r}")
        if not (math.isfinite(self.skin) and self.skin >= 0):
            raise ValueError(f"sterics.skin must be finite and >= 0, got {self.skin!r}")


# ------------------------------------------------------------ argument checks
def check_positions(positions) -> np.ndarray:
    """Fibre node positions as a float array (n_fibres >= 1, N + 1 >= 5, 3), finite."""
    X = np.asarray(positions, dtype=float)
    if X.ndim != 3 or X.shape[2] != 3:
        raise ValueError(f"positions must have shape (n_fibres, N + 1, 3), got {X.shape}")
    if X.shape[0] < 1:
        raise ValueError("positions must hold at least one fibre")
    n_tangent = X.shape[1] - 1
    if n_tangent < 4:
        raise ValueError(f"positions: N = {n_tangent} tangent points; need N >= 4 "
                         f"(N + 1 >= 5 nodes per fibre)")
    if not np.all(np.isfinite(X)):
        f = int(np.argwhere(~np.isfinite(X))[0, 0])
        raise ValueError(f"positions: fibre {f} has non-finite coordinates")
    return X


def check_positive(name: str, value) -> None:
    """``value`` must be a real (not bool), finite and > 0."""
    if not (np.isscalar(value) and not isinstance(value, (bool, np.bool_, str))
            and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")


def per_fibre_stiffness(bending_stiffness, n_fibres: int) -> np.ndarray:
    """A scalar or one value per fibre, as (n_fibres,) floats, finite and >= 0."""
    ei = np.asarray(bending_stiffness, dtype=float)
    if ei.ndim == 0:
        ei = np.full(n_fibres, float(ei))
    if ei.shape != (n_fibres,):
        raise ValueError(f"bending_stiffness must be a scalar or shape ({n_fibres},), "
                         f"got {ei.shape}")
    if not np.all(np.isfinite(ei)) or np.any(ei < 0):
        raise ValueError("bending_stiffness must be finite and >= 0")
    return ei


def check_groups(groups, n_fibres: int) -> np.ndarray:
    """Subnetwork labels (n_fibres,) as int64, all >= 0 (None: one group)."""
    if groups is None:
        return np.zeros(n_fibres, dtype=np.int64)
    groups = np.asarray(groups)
    if groups.shape != (n_fibres,) or not np.issubdtype(groups.dtype, np.integer) \
            or groups.min() < 0:
        raise ValueError(f"groups must be non-negative integers of shape ({n_fibres},)")
    return groups.astype(np.int64)


def check_time_scheme(time_scheme, theta) -> None:
    """A registered scheme name (`fibrenet.core.schemes`) and theta in [0.5, 1)."""
    if time_scheme not in TIME_SCHEMES:
        raise ValueError(f"time_scheme must be one of {', '.join(TIME_SCHEMES)}, "
                         f"got {time_scheme!r}")
    if isinstance(theta, bool) or not isinstance(theta, (int, float, np.floating)) \
            or not 0.5 <= theta < 1.0:
        raise ValueError(f"theta must be in [0.5, 1), got {theta!r}")


def steps_per_sample(sample_interval, dt: float, period: float | None) -> int:
    """Steps between stress samples.  ``sample_interval`` must be a whole
    multiple of ``dt``; None gives 100 samples per period when dt divides
    it, else one sample per step."""
    if sample_interval is None:
        sample_interval = dt
        if period:
            r = period / 100.0 / dt
            if round(r) >= 1 and abs(r - round(r)) < 1e-9 * r:
                sample_interval = period / 100.0
    ratio = sample_interval / dt
    if not (sample_interval > 0 and abs(ratio - round(ratio)) < 1e-9 * max(1.0, ratio)
            and round(ratio) >= 1):
        raise ValueError(f"sample_interval ({sample_interval!r}) must be a positive "
                         f"multiple of dt ({dt!r})")
    return int(round(ratio))
