"""The public Python API for fibre dynamics: `straight_fibres` and `Simulation`.

A `Simulation` validates its input, builds the fixed operators once, and
advances all fibres with the batched numba kernel
``fibrenet.core.timestep.step_fibres`` (one call per time step, ``prange``
over fibres inside).  Sampled time, strain and stress come back as an
``xarray.Dataset``.
"""

from __future__ import annotations

import logging
import math
from dataclasses import replace
from typing import Callable

import numpy as np
import xarray as xr

from ..core.chebyshev import discretisation
from ..core.mobility import local_drag_coefficient
from ..core.sterics import StericPairList, steric_forces
from ..core.coupled import (implicit_pair_correction, link_ends_by_fibre, normal_jacobians,
                            point_jacobians, scatter_pair_forces)
from ..core.link_kernels import link_stress_by_group_into
from ..core.timestep import (add_extra_velocity, add_generalised_force, add_tension_stiffness,
                            assemble_fibres_at, combine_states, finish_fibres_at,
                            positions_from_state, solve_fibre_blocks,
                            step_fibres_at)
from ..core.schemes import SCHEMES, TimeScheme
from .contacts import linearise_contacts
from .datasets import FIBRE_MECHANISMS, simulation_dataset
from .guards import check_divergence, check_status
from .link_terms import LINK_SCHEMES, LinkTerms
from .loop import run_steps
from .coupled_solve import COARSE_REFRESH, CoupledSolver, default_rtol
from .flow import NoFlow, OscillatoryShear, SteadyShear
from .geometry import straight_fibres, tangents_from_positions
from .options import (FibreBlowUp, Mobility, Sterics, check_groups, check_positions,
                      check_positive, check_time_scheme, per_fibre_stiffness, steps_per_sample)

__all__ = ["straight_fibres", "Simulation", "Mobility", "Sterics", "FibreBlowUp",
           "tangents_from_positions"]

log = logging.getLogger(__name__)

#: a stopped step within this many steps of one already taken as sub-steps
#: raises (`Simulation`, ``substeps_on_stop``): sub-steps are for a single
#: violent event, not for a time step that is too large everywhere
SUBSTEP_MIN_GAP = 10

class Simulation:
    """Inextensible slender-body fibres in a background shear flow.

    Parameters
    ----------
    positions : array_like, (n_fibres, N + 1, 3)
        Positions on the type-2 Chebyshev nodes (e.g. from `straight_fibres`).
        Must be inextensible (unit tangents) to 1e-6.
    radius : float
        Fibre radius a (slenderness eps = a / length).
    bending_stiffness : float or array_like (n_fibres,)
        EI per fibre (>= 0).
    dt : float
        Time step (> 0).
    flow : SteadyShear, OscillatoryShear or NoFlow
        Background simple shear (flow x, gradient y).  Default: no flow.
    mobility : Mobility
        Slender-body options (finite part, end regularisation, viscosity).
    length : float
        Fibre length l.
    volume : float, optional
        Volume V normalising the stress ``sigma = -(1/V) sum X F^T``.
        Default: the periodic cell's ``box ** 3`` when ``box`` is given,
        else 1 (give it explicitly for free fibres).
    sample_interval : float, optional
        Time between stress samples; a multiple of dt.  Default: period/100
        for oscillatory shear when dt divides it, else every step.
    groups : array_like of int (n_fibres,), optional
        Subnetwork label per fibre; the stress is also reported per group.
    external_force : callable, optional
        ``external_force(positions, time) -> (n_fibres, N + 1, 3)`` nodal
        forces (explicit), e.g. cross-linkers.  If it returns a tuple
        ``(forces, stress)``, ``stress`` (n_groups, n_external, 3, 3) is
        recorded under the names ``external_mechanisms``.
    external_mechanisms : tuple of str
        Names of the stress contributions the external force reports.
    time : float
        Initial time.
    links : Links or mapping, optional
        Cross-linkers (fibres, sites, shifts, rest_lengths) between uniform
        binding sites; springs of stiffness ``crosslink_stiffness`` in a
        Lees-Edwards box of side ``box`` (flow x, gradient y).
    link_scheme : {"explicit", "implicit"}
        Explicit springs (dt limited by the link relaxation time) or the
        coupled implicit treatment of ``core.coupled`` (linearised springs,
        PCG over the whole network).
    solver_rtol : float, optional
        Relative residual of the coupled solve; default ``25 dt^2`` clipped
        to [1e-12, 1e-4], so the solver error stays far below the time-step
        error (at dt = 2e-3 rtol 1e-4 changes G''_1 by 7e-6 relative, the
        BDF2 time error is 3e-3; the PCG needs 8 instead of 14 iterations).
    solver_max_iter : int
        PCG iteration cap; exceeding it stops the run with an error.
    n_uniform : int
        Number of uniform binding sites per fibre (N_u).
    time_scheme : {"backward_euler", "crank_nicolson", "bdf2"}
        First-order backward Euler (bending and implicit links at t^{n+1}),
        or second-order Crank-Nicolson: mobility, K and explicit forces at the
        extrapolated midpoint ``3/2 X^n - 1/2 X^{n-1}``, bending and implicit
        links at ``(X^n + X^{n+1})/2`` (implicit links linearised about the
        extrapolated midpoint, at the midpoint strain).
        ``"bdf2"``: second-order backward differentiation, L-stable like
        backward Euler (the stiff bending modes are damped, not reflected as
        with Crank-Nicolson): mobility, K and explicit forces at the
        extrapolated end-of-step configuration ``2 X^n - X^{n-1}``, bending and
        implicit links at ``X^{n+1} = X_b + (2 dt / 3) U`` with the base
        ``X_b = (4 X^n - X^{n-1}) / 3`` (tangents: the normalised combination,
        i.e. the great-circle extrapolation to O(dt^3)); the shear rate is the
        BDF2 difference of the strain, so affine motion is exact.  The first
        step (no history) is backward Euler.  Stress is reported at the end
        of the step.  Measured (docs/validation.md): second order, 7x
        more accurate than backward Euler at dt = 1e-3 on a smooth random
        network, 12x at dt = 2e-4 on a Brownian-built one; stable there only
        with ``implicit_tension`` (without it a period-2 tangent oscillation
        grows on tensioned fibres at dt >= 1e-4).  Meant for implicit links
        (explicit ones are unstable from dt = 2e-4).
    implicit_tension : bool
        Treat the geometric stiffness of fibre tension implicitly
        (`fibrenet.core.timestep.add_tension_stiffness`; default).  Without
        it a fibre pulled with tension T is stable only for dt T below about
        0.05 (backward Euler), which stretched networks at large strain
        exceed.
    sterics : Sterics, optional
        Steric repulsion between fibres in the Lees-Edwards box of side
        ``box`` (required then); its stress is the mechanism ``"steric"``
        (after ``"crosslink"``) and `min_steric_distance` records the
        closest approach of quadrature points of different fibres.
    preconditioner : {"block_jacobi", "additive", "deflated"}
        Preconditioner of the coupled solve (`core.coupled.pcg`): each
        fibre's block (block-Jacobi), alone or with a coarse space of
        per-fibre rigid-body modes (`core.coarse`) added ``"additive"``-ly or
        ``"deflated"`` (A-DEF2).  The coarse space cuts the iterations with
        steric contacts about 2.5x (3 modes) to 5x (6 modes), but on the
        workflow's networks its factor fills in completely and costs more
        than the iterations it saves (docs/performance.md), hence the
        default.
    coarse_modes : {3, 6}
        Rigid modes per fibre in the coarse space: translations, or
        translations and rotations.
    coarse_refresh : int
        The coarse operator is assembled and factorised again only when the
        previous coupled solve took more than this many PCG iterations (or
        did not converge in twice as many with the kept factor; it then
        repeats with a fresh one); in between the rigid modes are those of the current
        frames and the factor that of an earlier step.  0: every step.
    theta : float
        Implicitness of ``crank_nicolson`` in [0.5, 1) (a theta-method: the
        assembly configuration is extrapolated to ``t_n + theta dt``).  0.5 is
        Crank-Nicolson proper, second order but only marginally stable for
        the stiff bending modes: measured to crumple the rough fibres of a
        Brownian-built network at gamma_0 = 1 (dt = 1e-3 and 5e-4).  0.6
        damps them (``|R_inf| = 2/3``) at a first-order error about 5x
        smaller than backward Euler's (docs/decisions.md D10).
    hydrodynamics : Hydrodynamics, optional
        Inter-fibre hydrodynamics (`fibrenet.dynamics.hydrodynamics`): the
        periodic sheared Ewald mobility between fibres, coupled to each step
        by GMRES.  Needs ``box`` (and ``volume = box**3``).  Default: off,
        each fibre moves with its own mobility only.
    max_step_displacement : float
        Divergence guard, in units of the fibre length: a step in which any
        node moves farther than this relative to the affine flow, or any link
        grows to half the box or more, is rejected with `FibreBlowUp`
        (the state stays that before the step).  Resolved dynamics moves
        nodes by at most a few radii per step (a = 0.008 l: the fastest
        fibres of a sheared network at gamma_0 = 1, dt = 2e-3 move about
        0.015 l); an unstable step grows geometrically, so the guard stops
        it long before any value overflows.

    substeps_on_stop : int
        0 (default): a step that fails or diverges raises `FibreBlowUp`.
        k >= 2: such a step is first taken again from the same state as k
        steps of dt/k, the first of them as the scheme's start (backward
        Euler for BDF2 and Crank-Nicolson), and the run goes on at dt with
        X^n and the new state as its history.  The step raises if a
        sub-step fails too, or if it comes within `SUBSTEP_MIN_GAP` steps
        of the last step so taken (then dt is too large there, not for one
        event).  Each retaken step is recorded in `substepped_steps`.  Not
        with ``hydrodynamics``.

    A step also fails with `FibreBlowUp` when a kernel reports a non-finite
    value or a singular system, when the coupled solve does not converge, or
    when the stress is not finite.
    """

    def __init__(self, positions, *, radius: float, bending_stiffness, dt: float,
                 flow=None, mobility: Mobility | None = None, length: float = 1.0,
                 volume: float | None = None, sample_interval: float | None = None,
                 groups=None, external_force: Callable | None = None,
                 external_mechanisms: tuple = ("external",), time: float = 0.0,
                 links=None, crosslink_stiffness: float = 0.0, box: float | None = None,
                 link_scheme: str = "explicit", solver_rtol: float | None = None,
                 solver_max_iter: int = 1000, n_uniform: int = 3,
                 time_scheme: TimeScheme = "backward_euler", theta: float = 0.5,
                 implicit_tension: bool = True, sterics: Sterics | None = None,
                 max_step_displacement: float = 0.25,
                 preconditioner: str = "block_jacobi", coarse_modes: int = 6,
                 coarse_refresh: int = COARSE_REFRESH, hydrodynamics=None,
                 substeps_on_stop: int = 0):
        X = check_positions(positions)
        n_tangent = X.shape[1] - 1
        if volume is None:  # the periodic cell (box is validated below)
            ok = isinstance(box, (int, float, np.integer, np.floating)) and box > 0
            volume = float(box) ** 3 if ok and math.isfinite(box) else 1.0
        for name, value in (("radius", radius), ("dt", dt), ("length", length), ("volume", volume),
                            ("max_step_displacement", max_step_displacement)):
            check_positive(name, value)
        self.max_step_displacement = float(max_step_displacement)
        if (isinstance(substeps_on_stop, bool) or not isinstance(substeps_on_stop, (int, np.integer))
                or substeps_on_stop < 0 or substeps_on_stop == 1):
            raise ValueError(f"substeps_on_stop must be 0 (off) or an integer >= 2, "
                             f"got {substeps_on_stop!r}")
        if substeps_on_stop and hydrodynamics is not None:
            raise ValueError("substeps_on_stop: not available with hydrodynamics (the coupled "
                             "step's GMRES start follows the sequence of steps)")
        self.substeps_on_stop = int(substeps_on_stop)
        #: the steps (step_count before each) retaken as `substeps_on_stop` sub-steps
        self.substepped_steps: list[int] = []
        if radius >= 0.5 * length:
            raise ValueError(f"radius must be much smaller than the length, got {radius!r}")
        ei = per_fibre_stiffness(bending_stiffness, X.shape[0])
        if flow is None:
            flow = NoFlow()
        if not isinstance(flow, (NoFlow, SteadyShear, OscillatoryShear)):
            raise ValueError(f"flow must be NoFlow, SteadyShear or OscillatoryShear, got {flow!r}")
        mobility = Mobility() if mobility is None else mobility
        groups = check_groups(groups, X.shape[0])

        self.disc = discretisation(n_tangent, n_uniform, float(length))
        self.tau, self.xmp = tangents_from_positions(X, self.disc)
        self.radius = float(radius)
        self.bending_stiffness = ei
        self.dt = float(dt)
        self.flow = flow
        self.mobility = mobility
        self.volume = float(volume)
        self.groups = groups.astype(np.int64)
        self.n_groups = int(self.groups.max()) + 1
        self.external_force = external_force
        check_time_scheme(time_scheme, theta)
        self.time_scheme = time_scheme
        self.theta = float(theta)
        self.implicit_tension = bool(implicit_tension)
        #: independent fibres take the one-pass kernel; False forces the
        #: three-kernel path (bitwise the same; the tests compare the two)
        self.fused_kernel = True
        self._coupling_dt = math.nan     # theta h of the last coupled solve
        # the coupled system of the last step, kept for `trial_step` while
        # `keep_step_system` is set (None: not kept, or not a kept kind)
        self.keep_step_system = False
        self._step_system = None
        self._tau_prev = None
        self._xmp_prev = None
        #: the coupled solve of implicit links and contacts, and its kept state
        self.solver = CoupledSolver(default_rtol(self.dt) if solver_rtol is None else solver_rtol,
                                    solver_max_iter, preconditioner, coarse_modes,
                                    coarse_refresh)
        if link_scheme not in LINK_SCHEMES:
            raise ValueError(f"link_scheme must be 'explicit' or 'implicit', "
                             f"got {link_scheme!r}")
        self.link_scheme = link_scheme
        #: the cross-linkers and their per-step arrays (None without links)
        self.link_terms = (None if links is None else
                           LinkTerms(links, crosslink_stiffness, box, link_scheme, X.shape[0],
                                     self.disc, 2 * n_tangent + 3))
        lt = self.link_terms
        self.links = None if lt is None else lt.links
        self._n_links = 0 if lt is None else len(lt)
        self.crosslink_stiffness = 0.0 if lt is None else lt.stiffness
        self.box = box if lt is None else lt.box
        if sterics is not None:
            if not isinstance(sterics, Sterics):
                raise ValueError(f"sterics must be a fibrenet.Sterics, got {type(sterics)!r}")
            if box is None or not (math.isfinite(box) and box > 0):
                raise ValueError(f"box must be a positive number when sterics are on, "
                                 f"got {box!r}")
            self.box = float(box)
        self.sterics = sterics
        #: the steric Verlet pair list, kept between steps (never checkpointed:
        #: a new list gives the same forces bitwise)
        self.steric_pairs = (None if sterics is None else StericPairList(
            sterics.skin * (self.radius if sterics.delta is None else sterics.delta)))
        #: closest approach of steric quadrature points of different fibres so far
        self.min_steric_distance = math.inf
        #: the same at the last step's assembly configuration
        self.last_steric_distance = math.inf
        self.mechanisms = (FIBRE_MECHANISMS + (("crosslink",) if self.links is not None else ())
                           + (("steric",) if sterics is not None else ())
                           + (tuple(external_mechanisms) if external_force is not None else ()))
        self.time = float(time)
        self._time0 = float(time)
        self.step_count = 0
        self.sample_every = steps_per_sample(sample_interval, self.dt, flow.period)
        self._build_operators()
        n = self.tau.shape[0]
        self._tau_new = np.empty_like(self.tau)
        # multistep work arrays: assembly (extrapolated) and base states
        self._tau_a, self._xmp_a = np.empty_like(self.tau), np.empty_like(self.xmp)
        self._tau_base, self._xmp_base = np.empty_like(self.tau), np.empty_like(self.xmp)
        self._xmp_new = np.empty_like(self.xmp)
        self._fibre_stress = np.zeros((n, 2, 3, 3))
        #: nodal (constraint, bending) forces of the last step, (nf, 2, N+1, 3)
        self.last_forces = np.zeros((n, 2, n_tangent + 1, 3))
        self._tension = np.zeros((n, n_tangent))
        #: nodal velocity K alpha of the last step, (nf, N+1, 3)
        self.last_velocity = np.zeros((n, n_tangent + 1, 3))
        self._last_ext = np.zeros((n, n_tangent + 1, 3))
        self._status = np.zeros(n, dtype=np.int64)
        self._n_clamped = np.zeros(n, dtype=np.int64)
        self._n_link_mech = ((1 if self.links is not None else 0)
                             + (1 if sterics is not None else 0))
        self._steric_mech = 1 if self.links is not None else 0
        #: contacts of the last implicit-steric step
        self.last_contact_count = 0
        self._zero_force = np.zeros((n, n_tangent + 1, 3))
        self.clamped_total = 0
        na = 2 * n_tangent + 3
        n3 = 3 * (n_tangent + 1)
        self._A = np.zeros((n, na, na))
        self._rhs = np.zeros((n, na))
        self._alpha = np.zeros((n, na))
        self._LG = np.zeros((n, n3, n3))
        self._V = np.zeros((n, na, 3))
        #: optional nodal velocities (nf, N+1, 3) added to the background flow
        #: for the next step (a hook for Brownian displacements and the
        #: inter-fibre hydrodynamics); None = none
        self.extra_velocity = None
        #: the coupled step with inter-fibre hydrodynamics (None: local only)
        self.hydrodynamics = None
        if hydrodynamics is not None:
            from .hydrodynamics import HydrodynamicStep

            self.hydrodynamics = HydrodynamicStep(self, hydrodynamics)

    # ------------------------------------------------------------------ setup
    def _build_operators(self):
        d = self.disc
        c_up = local_drag_coefficient(d.s_up, self.radius, self.mobility.delta, d.length)
        if np.any(c_up <= 1.0):
            raise ValueError("mobility: c(s) <= 1 somewhere (radius too large for the "
                             "regularisation delta); the local drag is not positive definite")
        inv8pimu = 1.0 / (8.0 * math.pi * self.mobility.viscosity)
        self._inv8pimu = inv8pimu
        self._G_scalar = np.ascontiguousarray(d.E_up.T @ ((d.w_up * (c_up + 1.0))[:, None] * d.E_up)
                                              * inv8pimu)
        self._coef_aniso = np.ascontiguousarray(d.w_up * (c_up - 3.0) * inv8pimu)
        self.c_up = c_up

    # ------------------------------------------------------------ properties
    @property
    def local_mobility_operands(self) -> tuple:
        """``(1/(8 pi mu), G_scalar, coef_aniso)``: the fixed operands of the local
        slender-body drag that the step kernels (`core.timestep.assemble_fibres`)
        take: the isotropic Galerkin block (N_tau square) and the anisotropic
        coefficient per upsampled node, both already scaled by 1/(8 pi mu)."""
        return self._inv8pimu, self._G_scalar, self._coef_aniso

    @property
    def n_fibres(self) -> int:
        return self.tau.shape[0]

    @property
    def n_tangent(self) -> int:
        return self.disc.n_tangent

    @property
    def positions(self) -> np.ndarray:
        """Current node positions, (n_fibres, N + 1, 3)."""
        return positions_from_state(self.tau, self.xmp, self.disc.chi)

    @property
    def tangents(self) -> np.ndarray:
        """Current unit tangents on the type-1 grid, (n_fibres, N, 3)."""
        return self.tau.copy()

    @property
    def midpoints(self) -> np.ndarray:
        """Current fibre midpoints, (n_fibres, 3)."""
        return self.xmp.copy()

    @property
    def strain(self) -> float:
        return self.flow.strain(self.time)

    @property
    def last_external_force(self) -> np.ndarray:
        """Nodal external forces of the last step, (n_fibres, N + 1, 3): links,
        sterics and ``external_force`` (implicit ones with their solved
        increment).  With `last_forces` it gives each node's total force on
        the fluid, constraint + bending + external."""
        return self._last_ext.copy()

    @property
    def tension(self) -> np.ndarray:
        """Fibre tension times quadrature weight at each tangent node, (n_fibres, N),
        from the last step's constraint forces (what the implicit tension
        stiffness of the next step uses)."""
        return self._tension.copy()

    @property
    def galerkin_factors(self) -> np.ndarray:
        """Cholesky factors of each fibre's Galerkin mobility G (eigenvalues
        clamped), (n_fibres, 3(N+1), 3(N+1)), from the last step that took the
        three-kernel path (zeros before)."""
        return self._LG.copy()

    def coupled_system(self) -> dict:
        """The coupled implicit system of the last step with implicit links (and
        no contacts), for inspection: ``A`` and ``rhs`` (the per-fibre blocks
        and right-hand sides), ``fibres``, ``rank``, ``hess``, ``J`` (the
        links' fibre pairs, their rank 3, Hessian blocks, site Jacobians),
        ``end_start``, ``ends`` (the links by fibre), ``coupling_dt`` and the
        solution ``alpha``: the arguments of
        `fibrenet.core.coupled.coupled_matvec`."""
        if (not (self._n_links and self.link_scheme == "implicit") or self.solver.solves == 0
                or self.last_contact_count):
            raise ValueError("coupled_system: the last step had no implicit links, or had "
                             "steric contacts")
        lt = self.link_terms
        return {"A": self._A.copy(), "rhs": self._rhs.copy(), "fibres": lt.links.fibres,
                "rank": np.full(self._n_links, 3, dtype=np.int64), "hess": lt.hess.copy(),
                "J": lt.J.copy(), "end_start": lt.end_start, "ends": lt.ends,
                "coupling_dt": self._coupling_dt, "alpha": self._alpha.copy()}

    def arc_lengths(self) -> np.ndarray:
        """Discrete arc length of each fibre: Fejer quadrature of |tau_k|."""
        return np.linalg.norm(self.tau, axis=2) @ self.disc.w_tangent

    # ------------------------------------------------------------- stepping
    @property
    def affine_in_extra_velocity(self) -> bool:
        """Whether a step's forces are affine in `extra_velocity` (one linear
        solve at a linearisation fixed by the state: links, contacts at X^n
        or at the extrapolated configuration, the lagged tension).  Not with
        ``Sterics(linearise="predicted")``: its corrector finds and
        linearises the contacts again at the predictor's solution, which
        moves with the extra velocity."""
        return self.sterics is None or self.sterics.linearise != "predicted"

    def assembly_configuration(self) -> tuple[np.ndarray, float]:
        """``(X_a, t_a)``: the node positions (n_fibres, N + 1, 3) and the time
        at which the coming step evaluates its mobility, its constraint
        operator and its explicit forces (the scheme's assembly
        configuration: X^n for backward Euler and first steps, 2 X^n - X^{n-1}
        at t_{n+1} for BDF2, `fibrenet.core.schemes`)."""
        t0 = self.time
        t1 = self._time0 + (self.step_count + 1) * self.dt
        plan = SCHEMES[self.time_scheme].plan(self.dt, self.theta, t0, t1,
                                              self._tau_prev is not None)
        if plan.assembly is None:
            return self.positions, plan.t_assembly
        tau_a, xmp_a = np.empty_like(self.tau), np.empty_like(self.xmp)
        combine_states(self.tau, self._tau_prev, self.xmp, self._xmp_prev, *plan.assembly,
                       tau_a, xmp_a)
        return positions_from_state(tau_a, xmp_a, self.disc.chi), plan.t_assembly

    def set_steric_strength(self, eps0: float) -> None:
        """Set the steric strength eps0 for the following steps (the other
        steric settings stay).  Used to ramp the sterics up from a network
        built without them, whose fibres cross: at full strength the first
        implicit step pushes crossing fibres apart by a large fraction of
        their length."""
        if self.sterics is None:
            raise ValueError("set_steric_strength: this simulation has no sterics")
        self.sterics = replace(self.sterics, eps0=float(eps0))

    def step(self) -> tuple[np.ndarray, np.ndarray]:
        """Advance one time step: `local_step`, or with ``hydrodynamics`` the
        coupled step of `fibrenet.dynamics.hydrodynamics` (which takes local
        steps from the same state until the inter-fibre velocity is
        consistent with the forces).  Returns and raises as `local_step`."""
        if self.hydrodynamics is not None:
            return self.hydrodynamics.step()
        if not self.substeps_on_stop:
            return self.local_step()
        try:
            return self.local_step()
        except FibreBlowUp as stop:
            return self._substepped_step(stop)

    def _substepped_step(self, stop: FibreBlowUp) -> tuple[np.ndarray, np.ndarray]:
        """The step that raised ``stop`` (the state is still that before
        it), taken as `substeps_on_stop` steps of dt/k from the same state,
        the first without history; then the state at t_{n+1} with X^n as
        its history, as after a step of dt.  The stress returned is the
        last sub-step's if the scheme reports it at the end of the step
        (BDF2), else the mean of the sub-steps' (their midpoints).  If a
        sub-step fails, the state before the step is restored and
        `FibreBlowUp` raised for the step."""
        k = self.substeps_on_stop
        n = self.step_count
        if self.substepped_steps and n - self.substepped_steps[-1] < SUBSTEP_MIN_GAP:
            raise FibreBlowUp(stop.step, stop.time, stop.fibre,
                              f"{stop.reason}; the step {n - self.substepped_steps[-1]} steps "
                              f"before was taken as sub-steps already: dt is too large here, "
                              f"not for one event", stop.hint) from None
        state = self.get_state()
        dt, time0 = self.dt, self._time0
        at_end = SCHEMES[self.time_scheme].stress_offset == 1.0
        self.dt = dt / k
        self._time0, self.step_count = self.time, 0
        self._tau_prev = self._xmp_prev = None
        try:
            for j in range(k):
                fibre, other = self.local_step()
                if j == 0 or at_end:
                    fibre_sum, other_sum = fibre, other
                else:
                    fibre_sum, other_sum = fibre_sum + fibre, other_sum + other
        except FibreBlowUp as sub:
            self.dt, self._time0 = dt, time0
            self.set_state(state)
            raise FibreBlowUp(stop.step, stop.time, stop.fibre,
                              f"{stop.reason}; taken again as {k} steps of dt/{k}, step "
                              f"{j + 1} of them failed too (fibre {sub.fibre}: {sub.reason})",
                              stop.hint) from None
        except BaseException:
            self.dt, self._time0 = dt, time0           # any other error: the state before
            self.set_state(state)
            raise
        self.dt, self._time0 = dt, time0
        self.step_count = n + 1
        self.time = time0 + self.step_count * dt
        if SCHEMES[self.time_scheme].history:
            self._tau_prev = np.array(state["tau"])
            self._xmp_prev = np.array(state["xmp"])
        self.substepped_steps.append(n)
        log.info("%s; taken as %d steps of dt/%d", stop, k, k)
        if at_end:
            return fibre_sum, other_sum
        return fibre_sum / k, other_sum / k

    def local_step(self, trial: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Advance one time step with each fibre's own mobility (plus
        `extra_velocity`, if set).

        ``trial``: an evaluation inside an outer solve (the GMRES of
        `fibrenet.dynamics.hydrodynamics`), not a step of the run: only a
        failed solve or a non-finite result raises, not the divergence
        bounds, which apply to the step the outer solve accepts.

        Returns the per-fibre stress contributions (n_fibres, 2, 3, 3)
        (constraint, bending; already divided by the volume) and the stress
        of the other mechanisms by group (n_groups, n_mechanisms - 2, 3, 3):
        cross-linkers (if any), then those the external force reports.

        Raises `FibreBlowUp` (step, time, fibre, reason) if the step fails or
        diverges (see ``max_step_displacement``); the simulation is then left
        exactly in its state before the step (`get_state` gives it), so it
        can be checkpointed or inspected.
        """
        saved = (self._alpha.copy(), self.last_forces.copy(), self._tension.copy(),
                 self.solver.counters(), self.min_steric_distance, self._last_ext)
        try:
            return self._step(trial)
        except FibreBlowUp:
            a, lf, tn, counters, self.min_steric_distance, self._last_ext = saved
            self._alpha[:], self.last_forces[:], self._tension[:] = a, lf, tn
            self.solver.restore_counters(counters)
            raise

    def _step(self, trial: bool = False) -> tuple[np.ndarray, np.ndarray]:
        d = self.disc
        t0 = self.time
        self._step_system = None
        # time from the step count, not by accumulating dt (no drift: t = 2.0
        # after 2000 steps of 1e-3, not 1.9999999999998905)
        t1 = self._time0 + (self.step_count + 1) * self.dt
        g0 = self.flow.strain(t0)
        # Each scheme is one constrained solve "from a base state (tau_b, xmp_b)
        # over an implicit step h": bending (and implicit links) at X_b + h U,
        # new state = tau_b rotated and xmp_b moved by h alpha; mobility, K and
        # explicit forces at an assembly configuration (tau_a, xmp_a) at time
        # t_a.  Backward Euler: base = assembly = X^n, h = dt.  Theta-method:
        # base X^n, assembly 3/2 X^n - 1/2 X^{n-1} (theta = 1/2), bending at
        # X^n + theta dt U, rotation over dt.  BDF2: base (4 X^n - X^{n-1})/3,
        # assembly 2 X^n - X^{n-1} at t_{n+1}, h = 2 dt/3.  Schemes with history
        # take their first step as backward Euler (Crank-Nicolson: with the
        # midpoint at X^n).  The registry `fibrenet.core.schemes` says which.
        have_history = self._tau_prev is not None
        scheme = SCHEMES[self.time_scheme]
        plan = scheme.plan(self.dt, self.theta, t0, t1, have_history)
        theta, h = plan.theta, plan.h     # bending at X_b + theta h U
        t_a, t_t = plan.t_assembly, plan.t_target   # assembly, implicit link force
        tau_a, xmp_a = self.tau, self.xmp
        tau_b, xmp_b = self.tau, self.xmp
        if plan.assembly is not None:
            tau_a, xmp_a = self._tau_a, self._xmp_a
            combine_states(self.tau, self._tau_prev, self.xmp, self._xmp_prev, *plan.assembly,
                           tau_a, xmp_a)
        if plan.base is not None:
            tau_b, xmp_b = self._tau_base, self._xmp_base
            combine_states(self.tau, self._tau_prev, self.xmp, self._xmp_prev, *plan.base,
                           tau_b, xmp_b)
        rate = scheme.rate(self.flow.strain, t0, t1, self.dt, have_history)
        g_a = self.flow.strain(t_a)
        n_other = len(self.mechanisms) - 2
        other = np.zeros((self.n_groups, n_other, 3, 3))
        X_a = None
        forces = self._zero_force
        if self.external_force is not None:
            X_a = positions_from_state(tau_a, xmp_a, d.chi)
            out = self.external_force(X_a, t_a)
            if isinstance(out, tuple):
                forces, ext_stress = out
                other[:, self._n_link_mech:] = np.asarray(ext_stress).reshape(
                    self.n_groups, n_other - self._n_link_mech, 3, 3)
            else:
                forces = out
            forces = np.ascontiguousarray(forces, dtype=float)
            if forces.shape != self._zero_force.shape:
                raise ValueError(f"external_force returned shape {forces.shape}, "
                                 f"expected {self._zero_force.shape}")
        implicit = self._n_links and self.link_scheme == "implicit"
        link_stress = r_a = f_lin = None
        if self._n_links:
            X_a = positions_from_state(tau_a, xmp_a, d.chi) if X_a is None else X_a
            X_n = g_t = None
            if implicit:
                # target: the link vectors at the base configuration and the
                # target strain, plus theta h J alpha (`LinkTerms.forces`)
                X_n = X_a if (tau_b is tau_a and xmp_b is xmp_a) else positions_from_state(
                    tau_b, xmp_b, d.chi)
                g_t = self.flow.strain(t_t)
            link_force, link_stress, r_a, f_lin = self.link_terms.forces(
                X_a, X_n, g_a, g_t, self.groups, self.n_groups)
            forces = forces + link_force
        contact = None
        forces_ns = forces
        if self.sterics is not None:
            if self.sterics.linearise in ("current", "predicted"):
                # about X^n: robust for stiff contacts (see `Sterics`)
                tau_l, xmp_l, g_l = self.tau, self.xmp, g0
                X_l = positions_from_state(tau_l, xmp_l, d.chi)
            else:
                X_a = positions_from_state(tau_a, xmp_a, d.chi) if X_a is None else X_a
                tau_l, xmp_l, g_l, X_l = tau_a, xmp_a, g_a, X_a
            forces, contact = self._steric_forces(X_l, tau_b, xmp_b, tau_l, xmp_l, g_l,
                                                  self.flow.strain(t_t), forces, other)
        self._status[:] = 0
        u_extra = self._zero_force if self.extra_velocity is None else self.extra_velocity
        if not implicit and contact is None and self.fused_kernel:
            # independent fibres: the whole step in one pass (fused kernel,
            # bitwise the same as the split kernels below)
            step_fibres_at(tau_a, xmp_a, tau_b, xmp_b, theta, self.bending_stiffness, forces,
                           u_extra, h, rate, self.mobility.finite_part, self._inv8pimu,
                           d.chi, d.W, d.W_chi, d.bending_force_tau, d.bending_tau,
                           d.tangent_to_position, d.tangent_to_up, d.E_up, self._G_scalar,
                           self._coef_aniso, d.D, d.finite_part_Q, d.s_position,
                           self.implicit_tension, self.last_forces[:, 0], self._tension,
                           self._alpha, self._V, self._tau_new, self._xmp_new,
                           self._fibre_stress, self.last_forces, self.last_velocity,
                           self._status, self._n_clamped)
            check_status(self._status, self.step_count, t0)
            self._last_ext = forces
            if self._n_links:
                other[:, 0] = link_stress
        else:
            self._split_step(tau_a, xmp_a, tau_b, xmp_b, theta, h, rate, forces, u_extra, t0,
                             implicit, r_a, f_lin, contact, other)
            if self.sterics is not None and self.sterics.linearise == "predicted":
                # corrector: the contacts again, found, evaluated and
                # linearised at the predicted X^{n+1} (strain at the target
                # time), the same step solved again from the predicted alpha.
                # Only the forces change, so the predictor's blocks (with its
                # lagged tension) are kept and only their right-hand side
                # is updated
                g_t = self.flow.strain(t_t)
                X_p = positions_from_state(self._tau_new, self._xmp_new, d.chi)
                tau_p, xmp_p = self._tau_new.copy(), self._xmp_new.copy()
                forces_p = forces
                forces, contact = self._steric_forces(X_p, tau_b, xmp_b, tau_p, xmp_p, g_t, g_t,
                                                      forces_ns, other)
                self._split_step(tau_a, xmp_a, tau_b, xmp_b, theta, h, rate, forces, u_extra,
                                 t0, implicit, r_a, f_lin, contact, other, blocks_for=forces_p)
            if self._n_links and not implicit:
                other[:, 0] = link_stress
        check_divergence(self, self._tau_new, self._xmp_new, t0, g0, self.flow.strain(t1),
                         self._fibre_stress, other, bounds=not trial)
        if SCHEMES[self.time_scheme].history:
            if self._tau_prev is None:
                self._tau_prev, self._xmp_prev = self.tau.copy(), self.xmp.copy()
            else:
                self._tau_prev[:], self._xmp_prev[:] = self.tau, self.xmp
        self.tau, self._tau_new = self._tau_new, self.tau
        self.xmp, self._xmp_new = self._xmp_new, self.xmp
        self.time = t1
        self.step_count += 1
        if self._n_clamped.any():
            self.clamped_total += int(self._n_clamped.sum())
            self._n_clamped[:] = 0
        return self._fibre_stress / self.volume, other

    def _steric_forces(self, X_a, tau_b, xmp_b, tau_a, xmp_a, g_a, g_t, forces, other):
        """Steric forces at the linearisation configuration X_a (state tau_a,
        xmp_a, strain g_a), added to ``forces`` (a new array), and their
        stress (into ``other``).  Implicit sterics also add each contact's
        offset term ``-h (r_t - r_a)`` (base configuration and target strain,
        as `link_kernels.linearised_link_forces_into`) and return the contact pairs for
        the coupled solve (None if there are none)."""
        st = self.sterics
        d = self.disc
        implicit = st.scheme == "implicit"
        out = steric_forces(X_a, d, self.box, g_a, self.radius, st.eps0, st.delta,
                            groups=self.groups, n_groups=self.n_groups, energy=False,
                            contacts=implicit, contact_bin=st.contact_bin,
                            pair_list=self.steric_pairs)
        res, con = out if implicit else (out, None)
        self.last_steric_distance = res.min_distance
        self.min_steric_distance = min(self.min_steric_distance, res.min_distance)
        # the kernel normalises by the box volume; the simulation by self.volume
        other[:, self._steric_mech] = res.stress * (self.box ** 3 / self.volume)
        forces = forces + res.forces
        self.last_contact_count = 0 if con is None else len(con.fibres)
        if not self.last_contact_count:
            return forces, None
        X_b = None if (tau_b is tau_a and xmp_b is xmp_a) else positions_from_state(
            tau_b, xmp_b, d.chi)
        return forces, linearise_contacts(con, d, X_a, X_b, self.box, g_a, g_t, forces)

    def _split_step(self, tau_a, xmp_a, tau_b, xmp_b, theta, h, rate, forces, u_extra, t0,
                    implicit, r_a, f_lin, contact, other, blocks_for=None):
        """The step as three kernels, with the coupled solve of implicit links and
        steric contacts (or independent per-fibre solves) between assembly and
        update.  ``contact``: the implicit steric contacts of `_steric_forces`.
        ``blocks_for``: the forces of a solve of this same step just made
        (the predictor); its blocks, mobility factors and frames are then
        kept, and only the right-hand side moves by ``K^T (forces -
        blocks_for)`` (the forces enter nothing else of the assembly)."""
        d = self.disc
        lt = self.link_terms
        if blocks_for is None:
            self._step_system = None
            assemble_fibres_at(tau_a, xmp_a, tau_b, theta, self.bending_stiffness, forces,
                               u_extra, h, rate, self.mobility.finite_part, self._inv8pimu,
                               d.chi, d.W, d.W_chi, d.bending_force_tau, d.bending_tau,
                               d.tangent_to_position, d.tangent_to_up, d.E_up, self._G_scalar,
                               self._coef_aniso, d.D, d.finite_part_Q, d.s_position,
                               self._A, self._rhs, self._LG, self._V, self._status,
                               self._n_clamped)
            check_status(self._status, self.step_count, t0)
            if self.implicit_tension:
                add_tension_stiffness(self._A, self._rhs, self._V, self.last_forces[:, 0],
                                      tau_a, tau_b, d.chi, theta * h, self._tension)
        else:
            add_generalised_force(forces - blocks_for, d.chi, self._V, self._status, self._rhs)
        if implicit or contact is not None:
            nl = self._n_links if implicit else 0
            if contact is None:
                fibres_all, hess_all, J_all = lt.links.fibres, lt.hess, lt.J
                end_start, ends = lt.end_start, lt.ends
                rank = np.full(nl, 3, dtype=np.int64)
                lt.jacobians(self._V, self.n_tangent)                # into J_all = lt.J
            else:
                # links and contacts as one list of point pairs (links first);
                # a contact k n n^T enters in the frame of its normal n, as the
                # rank-1 pair diag(k, 0, 0) with the Jacobian row n^T J
                nc = len(contact["fibres"])
                hess_c = np.zeros((nc, 3, 3))
                hess_c[:, 0, 0] = contact["k"]
                J_all = np.empty((nl + nc, 2, 3, self._A.shape[1]))
                if nl:
                    fibres_all = np.concatenate([lt.links.fibres, contact["fibres"]])
                    hess_all = np.concatenate([lt.hess, hess_c])
                    point_jacobians(lt.links.fibres, lt.site_rows(), self._V, self.n_tangent,
                                    J_all[:nl])
                else:
                    fibres_all, hess_all = contact["fibres"], hess_c
                normal_jacobians(contact["fibres"], contact["row_chi"], contact["normal"],
                                 self._V, self.n_tangent, J_all[nl:])
                rank = np.full(nl + nc, 3, dtype=np.int64)
                rank[nl:] = 1
                end_start, ends = link_ends_by_fibre(fibres_all, self.n_fibres)
            self._coupling_dt = theta * h
            keep = (self.keep_step_system and blocks_for is None
                    and self.solver.preconditioner == "block_jacobi"
                    and (self.sterics is None or self.sterics.linearise != "predicted"))
            rhs0 = self._rhs.copy() if keep else None
            self.solver.solve(self._A, self._rhs, self._V, self._alpha, fibres_all, rank,
                              hess_all, J_all, end_start, ends, theta * h, self.step_count, t0)
            if keep:
                # everything of this step's solve but the extra velocity
                self._step_system = (
                    tuple(a.copy() for a in (tau_a, xmp_a, tau_b, xmp_b)), theta, h, rate,
                    forces, u_extra.copy(), rhs0, fibres_all, rank, hess_all, J_all,
                    end_start, ends, nl, contact)
            force_impl = self._correction_forces(hess_all, J_all, nl, contact, theta * h,
                                                 (r_a, f_lin, other))
            forces = forces + force_impl
        else:
            solve_fibre_blocks(self._A, self._rhs, self._alpha, self._status)
            check_status(self._status, self.step_count, t0)
        self._finish(tau_a, xmp_a, tau_b, xmp_b, theta, h, rate, forces, u_extra, t0)

    def _correction_forces(self, hess_all, J_all, nl, contact, ch, stress=None):
        """The nodal forces of the implicit links (the first ``nl`` pairs)
        and contacts from the solved ``self._alpha``: the change of their
        forces over the step's motion, with coupling time ``ch``.  With
        ``stress = (r_a, f_lin, other)`` their stresses go into ``other``
        (links in column 0, contacts added to the steric column)."""
        r_a, f_lin, other = stress if stress is not None else (None, None, None)
        force_impl = np.zeros_like(self._zero_force)
        if nl:
            dforce = self.link_terms.correction(hess_all[:nl], J_all[:nl], self._alpha, ch,
                                                force_impl)
            if other is not None:
                other[:, 0] = self.link_terms.stress(r_a, f_lin + dforce, self.groups,
                                                     self.n_groups, self.volume)
        if contact is not None:
            dfn = np.empty((len(contact["fibres"]), 3))
            implicit_pair_correction(contact["fibres"], hess_all[nl:], J_all[nl:],
                                     self._alpha, ch, dfn)
            df = dfn[:, :1] * contact["normal"]        # back from the normal frame
            scatter_pair_forces(contact["fibres"], contact["rows"], df, force_impl)
            if other is not None:
                out = np.zeros((self.n_groups, 3, 3))
                link_stress_by_group_into(contact["r"], contact["f"] + df, contact["fibres"],
                                          self.groups, 1.0 / self.volume, out)
                other[:, self._steric_mech] += out
        return force_impl

    def _finish(self, tau_a, xmp_a, tau_b, xmp_b, theta, h, rate, forces, u_extra, t0):
        """The fibres' update from the solved ``self._alpha`` with the total
        external force ``forces``: new state, fibre stress, nodal forces and
        velocities."""
        d = self.disc
        self._last_ext = forces
        finish_fibres_at(tau_a, xmp_a, tau_b, xmp_b, theta, self.bending_stiffness, forces,
                         u_extra, h, rate, self._alpha, self._LG, self._V, d.chi, d.W,
                         d.bending_force_tau, self._tau_new, self._xmp_new, self._fibre_stress,
                         self.last_forces, self.last_velocity, self._status)
        check_status(self._status, self.step_count, t0)

    def trial_step(self, u_extra) -> bool:
        """The nodal forces (`last_forces`, `last_external_force`) of this
        step taken with the extra velocity ``u_extra`` instead of the one of
        the step just kept (`keep_step_system`), from the same state:
        only the right-hand side moves (``add_extra_velocity``) and the
        coupled system is solved again with the kept blocks and
        preconditioner.  The state is not advanced.  It is what
        `local_step` from the restored state would give, to the solver
        tolerance (the right-hand side is summed in another order).  Returns
        False (nothing done) if no system is kept: the step was not a
        block-Jacobi coupled solve (independent fibres, the two-level
        preconditioners, the predicted contact linearisation).  Raises
        `FibreBlowUp` if the solve fails or gives a non-finite result."""
        sysm = self._step_system
        if sysm is None:
            return False
        ((tau_a, xmp_a, tau_b, xmp_b), theta, h, rate, forces, u0, rhs0, fibres_all, rank,
         hess_all, J_all, end_start, ends, nl, contact) = sysm
        d = self.disc
        u = np.ascontiguousarray(u_extra, dtype=float).reshape(u0.shape)
        t0 = self.time
        self._status[:] = 0
        self._rhs[:] = rhs0
        add_extra_velocity(u - u0, d.chi, d.W, self._LG, self._V, self._status, self._rhs)
        self.solver.resolve(self._A, self._rhs, self._alpha, fibres_all, rank, hess_all,
                            J_all, end_start, ends, theta * h, self.step_count, t0)
        forces = forces + self._correction_forces(hess_all, J_all, nl, contact, theta * h)
        self._finish(tau_a, xmp_a, tau_b, xmp_b, theta, h, rate, forces, u, t0)
        if not (np.all(np.isfinite(self.last_forces)) and np.all(np.isfinite(forces))):
            raise FibreBlowUp(self.step_count, t0, -1, "non-finite force in a trial step")
        return True

    @property
    def stress_time_offset(self) -> float:
        """Time after t_n at which the stress of the step t_n -> t_n + dt is
        reported: the midpoint (dt/2) for backward Euler and the theta-method
        (their shear rate is the step's mean rate), the end of the step (dt)
        for BDF2 (its forces and rate are those of t_{n+1})."""
        return SCHEMES[self.time_scheme].stress_offset * self.dt

    def get_state(self) -> dict:
        """Everything the next step depends on, as arrays (for checkpoints):
        a run resumed with `set_state` continues bit for bit."""
        state = {"tau": self.tau.copy(), "xmp": self.xmp.copy(), "time": np.array(self.time),
                 "step_count": np.array(self.step_count),
                 # the PCG warm start: a different start gives a different
                 # (within-tolerance) solution
                 "alpha": self._alpha.copy(),
                 # the lagged tension of the implicit tension stiffness
                 "last_forces": self.last_forces.copy(),
                 # the counters and the kept coarse operator (a resumed run
                 # preconditions alike)
                 **self.solver.get_state(),
                 "substepped_steps": np.array(self.substepped_steps, dtype=np.int64)}
        if self._tau_prev is not None:
            state["tau_prev"] = self._tau_prev.copy()
            state["xmp_prev"] = self._xmp_prev.copy()
        if self.hydrodynamics is not None:
            # the GMRES start of the coupled step
            state.update(self.hydrodynamics.get_state())
        return state

    def set_state(self, state) -> None:
        """Restore a state from `get_state` (a dict or an open ``.npz``)."""
        if state["tau"].shape != self.tau.shape:
            raise ValueError(f"state: tangents of shape {state['tau'].shape}, this simulation "
                             f"has {self.tau.shape}")
        self.tau[:] = state["tau"]
        self.xmp[:] = state["xmp"]
        self.time = float(state["time"])
        self.step_count = int(state["step_count"])
        self.last_forces[:] = state["last_forces"]
        self._alpha[:] = state["alpha"]
        self.solver.set_state(state)
        self.substepped_steps = ([int(v) for v in state["substepped_steps"]]
                                 if "substepped_steps" in state else [])
        if "tau_prev" in state:
            self._tau_prev = np.array(state["tau_prev"])
            self._xmp_prev = np.array(state["xmp_prev"])
        else:
            self._tau_prev = self._xmp_prev = None
        if self.hydrodynamics is not None:
            self.hydrodynamics.set_state(state)

    @property
    def mean_solver_iterations(self) -> float:
        """Mean PCG iterations per step of the implicit-link solve (0 if unused)."""
        return self.solver.mean_iterations

    @property
    def solver_iterations(self) -> int:
        """PCG iterations of the coupled solve so far."""
        return self.solver.iterations

    @property
    def solver_solves(self) -> int:
        """Coupled solves so far (one per step with implicit links or contacts)."""
        return self.solver.solves

    @property
    def coarse_factorisations(self) -> int:
        """How often the two-level coarse operator was factorised."""
        return self.solver.factorisations

    @property
    def solver_rtol(self) -> float:
        """Relative residual at which the coupled solve stops."""
        return self.solver.rtol

    def stress_by_group(self, fibre_stress: np.ndarray) -> np.ndarray:
        """Sum per-fibre stress (nf, 2, 3, 3) into (n_groups, 2, 3, 3), fixed order."""
        out = np.zeros((self.n_groups,) + fibre_stress.shape[1:])
        for g in range(self.n_groups):
            out[g] = fibre_stress[self.groups == g].sum(axis=0)
        return out

    def advance(self, t_end: float, progress_every: float = 30.0) -> xr.Dataset:
        """Advance to time ``t_end`` and return the sampled stress.

        The stress of the step from t_n to t_n + dt is reported at
        ``t_n + stress_time_offset`` (the midpoint, where the step's mean shear
        rate applies; the end of the step for BDF2), with the strain at that
        time.

        Returns
        -------
        xarray.Dataset
            ``time``; ``strain``; ``stress`` (time, row, col) total network
            stress; ``stress_by_mechanism`` (time, group, mechanism, row, col).
        """
        if not math.isfinite(t_end):
            raise ValueError(f"t_end must be finite, got {t_end!r}")
        n_steps = int(round((t_end - self.time) / self.dt))
        if n_steps < 0:
            raise ValueError(f"t_end ({t_end}) is before the current time ({self.time})")
        times, strains, stresses = [], [], []

        def keep(k, tm, by_group):
            times.append(tm)
            strains.append(self.flow.strain(tm))
            stresses.append(by_group)

        run_steps(self, self.step_count + n_steps, keep, sample_every=self.sample_every,
                  progress_every=progress_every)
        n_mech = len(self.mechanisms)
        return simulation_dataset(self, np.array(times), np.array(strains),
                                  np.array(stresses).reshape(-1, self.n_groups, n_mech, 3, 3))

    def stress_sample(self, fibre_stress: np.ndarray, ext: np.ndarray) -> np.ndarray:
        """Stress by (group, mechanism) of one step: (n_groups, n_mechanisms, 3, 3)."""
        out = np.empty((self.n_groups, len(self.mechanisms), 3, 3))
        out[:, :2] = self.stress_by_group(fibre_stress)
        out[:, 2:] = ext
        return out
