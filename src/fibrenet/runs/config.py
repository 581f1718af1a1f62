"""The parameters of one shear run (`ShearConfig`): everything that changes
its numbers, their checks, and the hash that identifies a run."""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field

from ..core.schemes import TIME_SCHEMES, TimeScheme
from ..dynamics.hydrodynamics import Hydrodynamics
from .frame import DIRECTION_PERMUTATION

__all__ = ["ShearConfig"]

#: options added after runs existed, with the value those runs used: a run at
#: that value keeps the digest it had before the option existed (for
#: ``hydro_start`` this is not today's default, "extrapolated")
_LATE_DEFAULTS = {"steric_linearise": "current", "relax_dt": None, "hydro_start": "previous",
                  "hydro_recycle": 0, "hydro_relax": True, "substeps_on_stop": 0}


@dataclass
class ShearConfig:
    """Parameters of one shear run (everything that changes the numbers).

    Attributes
    ----------
    bending_stiffness : list of float
        EI per subnetwork label (one value applies to every label).
    amplitude : float
        Strain amplitude gamma_0 (> 0).
    direction : str
        Flow direction "x", "y" or "z" (gradient: the next axis cyclically).
    frequency, cycles, dt, samples_per_cycle
        Shear frequency f, number of cycles, time step, stress samples per
        cycle (dt must divide the sampling interval).
    crosslink_stiffness : float
        K_c.
    finite_part, delta, viscosity
        Mobility options.
    sterics : bool
        Steric repulsion on/off; ``steric_eps0`` its strength,
        ``steric_delta`` its width (default: the fibre radius),
        ``steric_scheme`` "implicit" (contacts in the coupled solve, default)
        or "explicit" (see `fibrenet.Sterics`); ``steric_linearise`` where
        implicit contacts are linearised: "current" (X^n, default) or
        "predicted" (again at the step's first solution, second order; see
        `fibrenet.Sterics`).
    relax_time : float
        Time at zero strain (no flow, links and sterics as in the run) before
        the shear starts: with sterics it removes overlaps, not the prestress
        a frozen Brownian network carries (docs/decisions.md D19).  0: none.
    relax_ramp : float
        Fraction of the relaxation over which the steric strength rises
        linearly from eps0 / n to eps0 (n the ramp's steps); full strength
        after it.  0: full strength from the first step.  A network built
        without sterics has crossing fibres, which full strength pushes
        apart by a large fraction of their length in one step (the
        divergence guard stops the run); the ramp moves them apart gradually.
    relax_dt : float or None
        Time step of the relaxation (None: the run's ``dt``).  The relaxed
        state depends on the relaxation's time step; a fixed small one
        gives every run of a network, at any ``dt`` and after a fallback to
        a smaller one, the same starting state (docs/decisions.md D35).
    link_scheme : {"explicit", "implicit"}
        Cross-linker time stepping (see ``fibrenet.core.coupled``).
    time_scheme : {"backward_euler", "crank_nicolson", "bdf2"}
        First- or second-order time stepping (see ``Simulation``).
    theta : float
        Implicitness of the ``crank_nicolson`` (theta-method) step, in
        [0.5, 1): 0.5 is Crank-Nicolson proper (second order, not L-stable:
        measured unstable on Brownian-built networks), 0.6 damps the stiff
        bending modes (see docs/decisions.md D10).
    implicit_tension : bool
        Implicit geometric stiffness of fibre tension (see ``Simulation``);
        False only to reproduce the older, conditionally stable treatment.
    solver_rtol : float, optional
        Relative residual of the coupled implicit-link solve (default: the
        ``Simulation`` default, 25 dt^2 clipped to [1e-12, 1e-4]).
    fallback_dt : tuple of float
        Smaller time steps, decreasing, each of which must divide the
        sampling interval: if the divergence guard stops the run
        (`FibreBlowUp`), it starts again from the network at the next one.
        The output records the time step used (``dt`` of its ``config``), the
        one asked for (``dt_requested``) and every stop (``guard_stops``).
        Empty (default): a stop ends the run.
    substeps_on_stop : int
        0 (default): a shear step that the divergence guard stops (or whose
        solve fails) stops the attempt at this dt. k >= 2: that step is
        first taken again from the same state as k steps of dt/k and the
        run goes on at dt (`Simulation`, ``substeps_on_stop``); the output
        lists the steps so taken (``substepped_steps``). Only a step whose
        sub-steps fail too stops the attempt. The zero-strain relaxation
        is not sub-stepped. Not with ``hydrodynamics``.
    hydrodynamics : bool
        Inter-fibre hydrodynamics (`fibrenet.Hydrodynamics`: the periodic
        sheared Ewald sum over the other fibres and the images, coupled by
        GMRES) in every step, the zero-strain relaxation included unless
        ``hydro_relax`` is False; off: each fibre's own slender-body mobility
        only, as the paper.
        ``hydro_tol``, ``hydro_rtol``, ``hydro_max_iter``, ``hydro_radius``,
        ``hydro_start`` and ``hydro_recycle`` are its ``tol``, ``rtol``,
        ``max_iter``, ``radius`` (None: twice the fibre radius), ``start``
        (the GMRES start of a step: "previous" or "extrapolated") and
        ``recycle`` (GMRES directions kept from earlier steps).
    hydro_relax : bool
        Whether the zero-strain relaxation of a run with ``hydrodynamics``
        includes them (default).  False relaxes with each fibre's own
        mobility, as a run without them does, so that the two runs of a
        network start their shear from the same state and differ only in
        the shear's hydrodynamics (a relaxation with them ends elsewhere:
        docs/results.md, "Inter-fibre hydrodynamics with sterics").
    """

    bending_stiffness: list = field(default_factory=lambda: [6.557])
    amplitude: float = 0.05
    direction: str = "x"
    frequency: float = 1.0
    cycles: float = 20.0
    dt: float = 1e-4
    samples_per_cycle: int = 100
    crosslink_stiffness: float = 800.0
    finite_part: bool = True
    delta: float = 0.1
    viscosity: float = 1.0
    sterics: bool = False
    steric_eps0: float = 1.0
    steric_delta: float | None = None
    steric_scheme: str = "implicit"
    steric_linearise: str = "current"
    relax_time: float = 0.0
    relax_ramp: float = 0.0
    relax_dt: float | None = None
    link_scheme: str = "explicit"
    time_scheme: TimeScheme = "backward_euler"
    theta: float = 0.5
    implicit_tension: bool = True
    solver_rtol: float | None = None
    fallback_dt: tuple = ()
    hydrodynamics: bool = False
    hydro_tol: float = Hydrodynamics.tol
    hydro_rtol: float = Hydrodynamics.rtol
    hydro_max_iter: int = Hydrodynamics.max_iter
    hydro_radius: float | None = None
    hydro_start: str = Hydrodynamics.start
    hydro_recycle: int = Hydrodynamics.recycle
    hydro_relax: bool = True
    substeps_on_stop: int = 0

    def validate(self) -> None:
        """Raise ValueError naming the first bad field."""
        if self.direction not in DIRECTION_PERMUTATION:
            raise ValueError(f"direction must be one of x, y, z, got {self.direction!r}")
        for name in ("amplitude", "frequency", "cycles", "dt", "viscosity"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive finite number, got {v!r}")
        if not (isinstance(self.samples_per_cycle, int) and self.samples_per_cycle >= 1):
            raise ValueError(f"samples_per_cycle must be a positive integer, "
                             f"got {self.samples_per_cycle!r}")
        self._check_divides("dt", self.dt)
        if not isinstance(self.fallback_dt, (tuple, list)):
            raise ValueError(f"fallback_dt must be a sequence of time steps, "
                             f"got {self.fallback_dt!r}")
        previous = self.dt
        for v in self.fallback_dt:
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0 < v < previous):
                raise ValueError(f"fallback_dt must decrease from dt ({self.dt}) and stay "
                                 f"positive, got {list(self.fallback_dt)!r}")
            self._check_divides("fallback_dt", v)
            previous = v
        if not isinstance(self.hydrodynamics, bool):
            raise ValueError(f"hydrodynamics must be true or false, got {self.hydrodynamics!r}")
        k = self.substeps_on_stop
        if isinstance(k, bool) or not isinstance(k, int) or k < 0 or k == 1:
            raise ValueError(f"substeps_on_stop must be 0 (off) or an integer >= 2, got {k!r}")
        if k and self.hydrodynamics:
            raise ValueError("substeps_on_stop is not available with hydrodynamics (the "
                             "coupled step's GMRES start follows the sequence of steps)")
        if not isinstance(self.hydro_relax, bool):
            raise ValueError(f"hydro_relax must be true or false, got {self.hydro_relax!r}")
        self.hydrodynamics_options()
        if not self.bending_stiffness or any(not (math.isfinite(e) and e >= 0)
                                             for e in self.bending_stiffness):
            raise ValueError(f"bending_stiffness must be finite values >= 0, "
                             f"got {self.bending_stiffness!r}")
        if not (math.isfinite(self.crosslink_stiffness) and self.crosslink_stiffness >= 0):
            raise ValueError(f"crosslink_stiffness must be >= 0, got {self.crosslink_stiffness!r}")
        if self.time_scheme not in TIME_SCHEMES:
            raise ValueError(f"time_scheme must be one of {', '.join(TIME_SCHEMES)}, "
                             f"got {self.time_scheme!r}")
        if self.solver_rtol is not None and not (
                isinstance(self.solver_rtol, (int, float)) and 0.0 < self.solver_rtol < 1.0):
            raise ValueError(f"solver_rtol must be in (0, 1), got {self.solver_rtol!r}")
        if not (isinstance(self.theta, (int, float)) and 0.5 <= self.theta < 1.0):
            raise ValueError(f"theta must be in [0.5, 1), got {self.theta!r}")
        if self.theta != 0.5 and self.time_scheme != "crank_nicolson":
            raise ValueError(f"theta ({self.theta}) has no effect with time_scheme "
                             f"{self.time_scheme}: it sets the implicitness of "
                             f"crank_nicolson only")
        if self.link_scheme not in ("explicit", "implicit"):
            raise ValueError(f"link_scheme must be explicit or implicit, got {self.link_scheme!r}")
        if not (math.isfinite(self.steric_eps0) and self.steric_eps0 >= 0):
            raise ValueError(f"steric_eps0 must be >= 0, got {self.steric_eps0!r}")
        if not (isinstance(self.relax_time, (int, float)) and math.isfinite(self.relax_time)
                and self.relax_time >= 0):
            raise ValueError(f"relax_time must be >= 0, got {self.relax_time!r}")
        if not (isinstance(self.relax_ramp, (int, float)) and 0 <= self.relax_ramp <= 1):
            raise ValueError(f"relax_ramp must be in [0, 1], got {self.relax_ramp!r}")
        if self.relax_dt is not None and not (isinstance(self.relax_dt, (int, float))
                                              and math.isfinite(self.relax_dt)
                                              and self.relax_dt > 0):
            raise ValueError(f"relax_dt must be > 0 (or None: the run's dt), "
                             f"got {self.relax_dt!r}")
        if self.steric_scheme not in ("explicit", "implicit"):
            raise ValueError(f"steric_scheme must be explicit or implicit, "
                             f"got {self.steric_scheme!r}")
        if self.steric_linearise not in ("current", "predicted"):
            raise ValueError(f"steric_linearise must be current or predicted, "
                             f"got {self.steric_linearise!r}")

    def hydrodynamics_options(self) -> Hydrodynamics | None:
        """The `Hydrodynamics` of the run, or None when ``hydrodynamics`` is off
        (the ``hydro_*`` values are checked either way)."""
        try:
            options = Hydrodynamics(self.hydro_tol, self.hydro_rtol, self.hydro_max_iter,
                                    self.hydro_radius, self.hydro_start, self.hydro_recycle)
        except ValueError as exc:
            raise ValueError(str(exc).replace("hydrodynamics.", "hydro_")) from None
        return options if self.hydrodynamics else None

    def _check_divides(self, name, dt):
        steps_per_sample = 1.0 / (self.frequency * self.samples_per_cycle * dt)
        if abs(steps_per_sample - round(steps_per_sample)) > 1e-6 * steps_per_sample \
                or round(steps_per_sample) < 1:
            raise ValueError(f"{name} ({dt}) must divide the sampling interval "
                             f"1/(frequency*samples_per_cycle)")

    def digest(self, network_digest: str) -> str:
        """Hash identifying this run (config + network) for checkpoint matching.

        Options added after runs existed (`_LATE_DEFAULTS`) are left out at
        the value those runs used, so a run that does not use them keeps its
        identity; ``hydro_start``, ``hydro_recycle`` and ``hydro_relax`` are
        also left out while ``hydrodynamics`` is off, where they do nothing,
        and ``hydro_relax`` without a relaxation (``relax_time`` 0)."""
        cfg = {k: v for k, v in asdict(self).items()
               if not (k in _LATE_DEFAULTS and v == _LATE_DEFAULTS[k])}
        if not self.hydrodynamics:
            cfg.pop("hydro_start", None)
            cfg.pop("hydro_recycle", None)
            cfg.pop("hydro_relax", None)
        if self.relax_time == 0:
            cfg.pop("hydro_relax", None)
        blob = json.dumps({"config": cfg, "network": network_digest}, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]
