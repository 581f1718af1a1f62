"""Inter-fibre hydrodynamics in the sheared periodic box: the coupled step.

The local model moves the nodes of each fibre with its own slender-body
mobility, ``U = u_0 + M_f F_f``.  With the interactions, every fibre also
moves with the velocity that the forces of all fibres induce through the
fluid,

    U = u_0 + u_I + M_f F_f,      u_I = M_I F,

where ``M_I`` is the periodic Lees-Edwards Rotne-Prager-Yamakawa sum of
`fibrenet.core.ewald` over blobs on each fibre's upsampled grid (radius 2a
by default, `Hydrodynamics.radius`), minus each fibre's own free-space sum (already in M_f, so
nothing is counted twice).  The forces are the fibres' total forces on the
fluid (constraint, bending, links, sterics), spread from the nodes to the
upsampled grid as a density (``F_up = w_up E_up W^-1 F``, which keeps each
fibre's total force); the velocities come back to the nodes by the weighted
least-squares fit of the Chebyshev polynomial (exact for polynomials of the
fibre's degree).  ``M_I`` is evaluated at the step's assembly configuration
and time (`Simulation.assembly_configuration`), where the step also
evaluates ``M_f``.

**The coupled step.**  Within one step the forces depend affinely on the
extra velocity given to the local step (`Simulation.extra_velocity`): the
step is one linear solve at a fixed linearisation (links, contacts, tension
stiffness).  With ``T(u) = M_I F(u)`` the coupled velocity solves the
linear system

    (I - J) u = ...,     J v = T(u_0 + v) - T(u_0),

which GMRES solves from a start ``u_0`` (`Hydrodynamics.start`: the
previous step's velocity, or its extrapolation from the last two; each
iteration: one local step from the same state, the local step's own PCG
preconditioned by the per-fibre blocks, and one Ewald sum).  The step is
then taken with the converged velocity.  Links, contacts and bending stay
implicit as in the local step.

With the second-order contacts (``Sterics(linearise="predicted")``) the
local step is not affine in u: its corrector finds and linearises the
contacts again at the predictor's solution, which moves with u.  GMRES then
solves the linearisation about its start, with its directions probed at a
thousandth of the velocity's size (a finite-difference Jacobian), and the
step is an inexact Newton iteration: the velocity GMRES returns is
evaluated (one local step and one Ewald sum), and GMRES runs again from it
until the true residual ``|u - T(u)|`` meets ``rtol`` (within the same
``max_iter``; `HydrodynamicStep.newton_updates` counts the evaluations).
GMRES once would stop at its linear residual, which there is not the
step's: on two fibres pushing apart it left true residuals of 6e-3 and
5e-2 at rtol 1e-8.  The divergence guard of the local step
(`Simulation.max_step_displacement`) judges the accepted step only, not
GMRES's trial evaluations, whose velocities can be far from the answer.
The GMRES inner products run in a fixed
order (a sequential numba loop), the Ewald sum is thread-count independent,
so the coupled step is bitwise the same on any number of threads.
"""

from __future__ import annotations

import logging
import math
import time as _time
from dataclasses import dataclass, replace

import numpy as np
from numba import njit

from ..core.ewald import MAX_PAIR_BYTES, EwaldOperator
from .options import FibreBlowUp

__all__ = ["Hydrodynamics", "HydrodynamicStep"]

log = logging.getLogger(__name__)

#: length of GMRES's probes where the local step is not affine in u,
#: relative to the size of the velocity (`HydrodynamicStep.step`)
_PROBE = 1e-3


class _Unconverged(Exception):
    """GMRES (or the Newton iteration around it) did not meet rtol in max_iter."""


@dataclass(frozen=True)
class Hydrodynamics:
    """Options of the inter-fibre hydrodynamics.

    tol : float
        Relative accuracy of the Ewald sum (`core.ewald.ewald_rpy_velocities`),
        in [1e-12, 1e-1].
    rtol : float
        GMRES stops when the residual ``|u - T(u)|`` is at most ``rtol`` times
        ``|T(u)|``; in (0, 1).
    max_iter : int
        GMRES iterations per step; more stops the run with an error.
    start : {"extrapolated", "previous"}
        The GMRES start of a step: the linear extrapolation
        ``2 u_I^n - u_I^(n-1)`` of the last two coupled velocities (the
        default), or the previous step's u_I^n.  A step whose start already
        meets ``rtol`` is taken with it, so at a loose ``rtol`` the start
        sets the error: at 1e-2 and 5% strain the previous velocity puts
        G''_1 5.5% low over a whole run, the extrapolation 0.5%
        (docs/decisions.md D36).  The
        extrapolation is used only where the history is smooth,
        ``|u_I^n - u_I^(n-1)| <= |u_I^n|``, and u_I^n otherwise: where
        there is no earlier solved velocity (the first two steps, or after
        a restore from a state without one), and after an event in which
        the velocity jumped (two fibres passing through each other).  The
        start changes where GMRES begins, not what it solves; a step whose
        start already meets ``rtol`` costs one local step and one Ewald sum.
    radius : float, optional
        Radius of the RPY blobs of the inter-fibre sum; default twice the
        fibre radius (docs/decisions.md D31).  With blobs of the fibre
        radius, two nearly parallel fibres closer than about 2a give the
        local slender-body mobility plus the inter-fibre sum a negative
        eigenvalue (a force that does negative work); blobs of 2a keep it
        positive.  Beyond a few radii the sum is the same to
        O(radius^2 / r^2).
    recycle : int
        Directions kept from earlier steps' GMRES solves to precondition the
        next ones (0, the default: none).  Each GMRES iteration applies the
        system matrix ``A = I - J`` to a direction z; the last ``recycle``
        pairs ``(z, A z)`` of the solved steps define the right
        preconditioner ``P^-1 = I + (Z - W) (W^T W)^-1 W^T`` (``W = A Z``),
        which maps every kept ``A z`` back to its z and leaves the
        complement of span(W) alone.  The matrix changes little from one
        step to the next, so the directions in which the last solves
        converged slowly are nearly solved before GMRES starts.  It changes
        how GMRES gets to ``rtol``, not what it solves.
    """

    tol: float = 1e-3
    rtol: float = 1e-3
    max_iter: int = 40
    radius: float | None = None
    start: str = "extrapolated"
    recycle: int = 0

    def __post_init__(self):
        if not (isinstance(self.tol, (int, float)) and 1e-12 <= self.tol <= 1e-1):
            raise ValueError(f"hydrodynamics.tol must be in [1e-12, 1e-1], got {self.tol!r}")
        if not (isinstance(self.rtol, (int, float)) and 0.0 < self.rtol < 1.0):
            raise ValueError(f"hydrodynamics.rtol must be in (0, 1), got {self.rtol!r}")
        if (isinstance(self.max_iter, bool) or not isinstance(self.max_iter, int)
                or self.max_iter < 1):
            raise ValueError(f"hydrodynamics.max_iter must be an integer >= 1, "
                             f"got {self.max_iter!r}")
        if self.start not in ("previous", "extrapolated"):
            raise ValueError(f"hydrodynamics.start must be 'previous' or 'extrapolated', "
                             f"got {self.start!r}")
        if (isinstance(self.recycle, bool) or not isinstance(self.recycle, int)
                or self.recycle < 0):
            raise ValueError(f"hydrodynamics.recycle must be an integer >= 0, "
                             f"got {self.recycle!r}")
        if self.radius is not None and not (isinstance(self.radius, (int, float))
                                            and math.isfinite(self.radius) and self.radius > 0):
            raise ValueError(f"hydrodynamics.radius must be positive, got {self.radius!r}")


@njit(cache=True, error_model="numpy")
def _dot(a, b):
    """a . b summed in index order (no threads: the same bits everywhere)."""
    s = 0.0
    for i in range(a.size):
        s += a[i] * b[i]
    return s


@njit(cache=True, error_model="numpy")
def _extend_pairs(Z, W, gram, Z_new, W_new, keep):
    """The kept pairs of `Hydrodynamics.recycle` (rows ``W[j] = A Z[j]``,
    oldest first) with the new ones appended, the oldest beyond ``keep``
    dropped, and the Gram matrix ``gram[i, j] = W[i] . W[j]`` carried along
    (the new entries only are computed, each by `_dot`)."""
    p0, n = W.shape
    p1 = W_new.shape[0]
    first = max(0, p0 + p1 - keep)
    q = p0 + p1 - first
    Zn = np.empty((q, n))
    Wn = np.empty((q, n))
    G = np.empty((q, q))
    for c in range(first, p0 + p1):
        Zn[c - first] = Z[c] if c < p0 else Z_new[c - p0]
        Wn[c - first] = W[c] if c < p0 else W_new[c - p0]
    for r in range(q):
        for i in range(r + 1):
            if r + first < p0:          # both kept: known
                G[r, i] = G[i, r] = gram[r + first, i + first]
            else:
                G[r, i] = G[i, r] = _dot(Wn[r], Wn[i])
    return Zn, Wn, G


@njit(cache=True, error_model="numpy")
def _factor_pairs(gram):
    """Cholesky factor of the Gram matrix over the kept pairs, newest first,
    leaving out a pair whose ``A z`` is within 1e-6 (relative) of the span
    of the newer ones: ``(order, L)`` with ``L L^T = gram[order][:, order]``."""
    p = gram.shape[0]
    order = np.empty(p, dtype=np.int64)
    L = np.zeros((p, p))
    q = 0
    for j in range(p - 1, -1, -1):
        d = gram[j, j]
        if d <= 0.0:
            continue
        row = np.empty(q)
        for i in range(q):
            s = gram[j, order[i]]
            for k in range(i):
                s -= row[k] * L[i, k]
            row[i] = s / L[i, i]
        piv = d
        for k in range(q):
            piv -= row[k] * row[k]
        if piv <= 1e-12 * d:
            continue
        for k in range(q):
            L[q, k] = row[k]
        L[q, q] = math.sqrt(piv)
        order[q] = j
        q += 1
    return order[:q].copy(), L[:q, :q].copy()


@njit(cache=True, error_model="numpy")
def _precondition(Z, W, order, L, v):
    """``P^-1 v = v + (Z - W) (W^T W)^-1 W^T v`` over the kept pairs
    ``order`` (`_factor_pairs`), in a fixed order."""
    q = order.size
    y = np.empty(q)
    for i in range(q):
        s = _dot(W[order[i]], v)
        for k in range(i):
            s -= L[i, k] * y[k]
        y[i] = s / L[i, i]
    for i in range(q - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, q):
            s -= L[k, i] * y[k]
        y[i] = s / L[i, i]
    z = v.copy()
    for i in range(q):
        j = order[i]
        z += y[i] * (Z[j] - W[j])
    return z


class HydrodynamicStep:
    """Steps a `Simulation` with inter-fibre hydrodynamics (module docstring).

    Parameters
    ----------
    sim : Simulation
        A simulation in a periodic box (``box`` given, ``volume = box**3``).
    options : Hydrodynamics

    `Simulation(hydrodynamics=Hydrodynamics(...))` makes one, and its
    ``step`` then calls this one's; ``step()`` returns what
    `Simulation.local_step` returns.
    Counters: ``gmres_iterations``, ``local_steps`` (all local steps,
    trials included), ``steps``, ``extrapolated_starts`` (steps started from
    the extrapolated velocity), ``newton_updates`` (velocities GMRES
    returned and the step evaluated for their true residual, one per GMRES
    run, where the local step is not affine in u),
    ``ewald_seconds``, ``local_seconds``;
    ``last_residual``, ``last_induced`` (the coupled velocity u_I at the
    nodes, (n_fibres, N + 1, 3)) and ``last_hessenberg``.

    ``reuse_system`` (True): GMRES's trial evaluations re-solve the coupled
    system kept by the start's evaluation with only the extra velocity
    changed (`Simulation.trial_step`), instead of assembling the step again;
    False assembles every trial.  Both give the step to the solver
    tolerance.
    """

    reuse_system = True

    def __init__(self, sim, options: Hydrodynamics | None = None):
        options = Hydrodynamics() if options is None else options
        if not isinstance(options, Hydrodynamics):
            raise TypeError(f"options must be a Hydrodynamics, got {type(options).__name__}")
        if sim.box is None:
            raise ValueError("inter-fibre hydrodynamics needs a periodic box (Simulation box)")
        if not math.isclose(sim.volume, sim.box ** 3, rel_tol=1e-12):
            raise ValueError(f"inter-fibre hydrodynamics: the stress volume {sim.volume} must "
                             f"be the box volume {sim.box ** 3}")
        if sim.extra_velocity is not None:
            raise ValueError("inter-fibre hydrodynamics sets Simulation.extra_velocity; it "
                             "must be unset")
        self.sim = sim
        self.options = options
        self._radius = (float(options.radius) if options.radius is not None
                        else 2.0 * sim.radius)
        d = sim.disc
        w = np.asarray(d.w_up, dtype=float)
        E = np.asarray(d.E_up, dtype=float)
        self._spread = np.ascontiguousarray(w[:, None] * (E @ np.linalg.inv(d.W)))
        self._interp = np.ascontiguousarray(E)
        self._fit = np.ascontiguousarray(np.linalg.solve(E.T @ (w[:, None] * E), E.T * w))
        n_up = E.shape[0]
        self._groups = np.repeat(np.arange(sim.n_fibres, dtype=np.int64), n_up)
        self._u = np.zeros((sim.n_fibres, E.shape[1], 3))
        # the coupled velocity of the step before (for the extrapolated start)
        self._u_prev = None
        # the recycled pairs (`_extend_pairs`), oldest first, and their Gram
        # matrix; replaced, never changed in place, so states can share them
        self._rz = self._rw = np.zeros((0, self._u.size))
        self._gram = np.zeros((0, 0))
        self.gmres_iterations = 0
        self.local_steps = 0
        self.steps = 0
        self.extrapolated_starts = 0
        #: velocities GMRES returned and the step evaluated (one per GMRES
        #: run where the local step is not affine in u)
        self.newton_updates = 0
        #: steps of a run with the predicted contacts whose Newton iteration
        #: did not converge, taken with the contacts at X^n instead
        self.current_contact_steps = 0
        self._last_iterations = 0
        self.last_residual = 0.0
        self.last_induced = self._u
        #: wall seconds in Ewald sums and in local steps (trials included)
        self.ewald_seconds = 0.0
        self.local_seconds = 0.0
        #: the Arnoldi Hessenberg matrix of the last GMRES solve (k + 1, k):
        #: its square part's eigenvalues are Ritz values of I - J (of
        #: (I - J) P^-1 with recycled directions)
        self.last_hessenberg = np.zeros((1, 0))

    def get_state(self) -> dict:
        """The GMRES start of the next step (the last coupled u_I), for
        `Simulation.get_state`: a resumed run starts from the same vector."""
        state = {"hydro_u": self._u.copy()}
        if self.options.start == "extrapolated" and self._u_prev is not None:
            state["hydro_u_prev"] = self._u_prev.copy()
        if self.options.recycle:
            state["hydro_recycle_z"] = self._rz
            state["hydro_recycle_w"] = self._rw
            state["hydro_recycle_gram"] = self._gram
        return state

    def set_state(self, state) -> None:
        """Restore `get_state`'s entry (absent: start from u_I = 0)."""
        if "hydro_u" in state:
            u = np.asarray(state["hydro_u"], dtype=float)
            if u.shape != self._u.shape:
                raise ValueError(f"state: hydro_u of shape {u.shape}, this simulation has "
                                 f"{self._u.shape}")
            self._u = u.copy()
        else:
            self._u = np.zeros_like(self._u)
        self._u_prev = None
        if self.options.start == "extrapolated" and "hydro_u_prev" in state:
            self._u_prev = np.asarray(state["hydro_u_prev"], dtype=float).reshape(
                self._u.shape).copy()
        self._rz = self._rw = np.zeros((0, self._u.size))
        self._gram = np.zeros((0, 0))
        if self.options.recycle and "hydro_recycle_z" in state:
            rz = np.asarray(state["hydro_recycle_z"], dtype=float)
            rw = np.asarray(state["hydro_recycle_w"], dtype=float)
            gram = np.asarray(state["hydro_recycle_gram"], dtype=float)
            p = rz.shape[0] if rz.ndim == 2 else -1
            if (rz.ndim != 2 or rz.shape[1] != self._u.size or rw.shape != rz.shape
                    or gram.shape != (p, p)):
                raise ValueError(f"state: hydro_recycle_z/w/gram of shapes {rz.shape}/"
                                 f"{rw.shape}/{gram.shape}, this simulation has (k, "
                                 f"{self._u.size}) and (k, k)")
            first = max(0, p - self.options.recycle)
            self._rz, self._rw, self._gram = rz[first:], rw[first:], gram[first:, first:]
        self.last_induced = self._u

    @property
    def radius(self) -> float:
        """Radius of the blobs of the inter-fibre sum."""
        return self._radius

    # ------------------------------------------------------------ operator
    def induced_velocity(self, X, F, strain: float) -> np.ndarray:
        """u_I at the nodes (n_fibres, N + 1, 3) for nodal forces ``F`` on the
        fibres at node positions ``X`` and Lees-Edwards strain ``strain``."""
        return self._apply(self.operator(X, strain, write_pairs=False), F)

    def operator(self, X, strain: float, write_pairs: bool = True) -> EwaldOperator:
        """The Ewald sum of `induced_velocity` at node positions ``X`` and
        strain ``strain``, set up for repeated forces (`core.ewald.EwaldOperator`;
        ``write_pairs``: its near-field pairs written out)."""
        sim = self.sim
        X_up = np.einsum("qj,fjc->fqc", self._interp, X)
        t0 = _time.perf_counter()
        op = EwaldOperator(X_up.reshape(-1, 3), box=sim.box, strain=strain,
                           radius=self._radius, viscosity=sim.mobility.viscosity,
                           tol=self.options.tol, groups=self._groups,
                           max_pair_bytes=MAX_PAIR_BYTES if write_pairs else 0)
        self.ewald_seconds += _time.perf_counter() - t0
        return op

    def _apply(self, op, F) -> np.ndarray:
        F_up = np.einsum("qj,fjc->fqc", self._spread, F)
        t0 = _time.perf_counter()
        u = op.apply(F_up.reshape(-1, 3))
        self.ewald_seconds += _time.perf_counter() - t0
        return np.einsum("jq,fqc->fjc", self._fit, u.reshape(F_up.shape))

    def _total_force(self) -> np.ndarray:
        sim = self.sim
        return sim.last_forces.sum(axis=1) + sim.last_external_force

    # ---------------------------------------------------------------- step
    def step(self):
        sim = self.sim
        opts = self.options
        state = sim.get_state()
        min_dist = sim.min_steric_distance
        X_a, t_a = sim.assembly_configuration()
        g_a = sim.flow.strain(t_a)
        shape = self._u.shape

        def local_step(u, trial=True):
            sim.set_state(state)
            sim.min_steric_distance = min_dist
            sim.extra_velocity = np.ascontiguousarray(u.reshape(shape))
            self.local_steps += 1
            t0 = _time.perf_counter()
            # a trial re-solves the system the start's evaluation kept, with
            # only the extra velocity changed (`Simulation.trial_step`)
            if not (trial and self.reuse_system and sim.trial_step(sim.extra_velocity)):
                self._out = sim.local_step(trial=trial)
            self.local_seconds += _time.perf_counter() - t0

        # one Ewald set-up per step (the points and strain are the step's
        # assembly configuration); its near-field pairs are written out when
        # the last step needed two or more GMRES iterations, since writing
        # them costs about two direct sums of the near field
        op = self.operator(X_a, g_a, write_pairs=self._last_iterations >= 2)

        def T(u, trial=True):
            local_step(u, trial)
            return self._apply(op, self._total_force()).ravel()

        x0 = self._u.ravel().copy()
        if self.options.start == "extrapolated" and self._u_prev is not None:
            d = (self._u - self._u_prev).ravel()
            # extrapolate only a smooth history: a velocity that changed by
            # more than its own size in the last step (an event, such as two
            # fibres passing through each other) predicts nothing
            if _dot(d, d) <= _dot(x0, x0):
                x0 += d
                self.extrapolated_starts += 1
        def iterate(x0):
            """GMRES (and, where T is not affine, Newton) from x0: the step,
            or _Unconverged when max_iter iterations do not meet rtol."""
            # GMRES's evaluations are not steps: the divergence guard judges only
            # the step it accepts.  The start is often accepted as it is, so it is
            # evaluated as a step, and again as a trial only if the guard stops it
            sim.keep_step_system = self.reuse_system
            try:
                try:
                    Tx0 = T(x0, trial=False)
                finally:
                    sim.keep_step_system = False
            except FibreBlowUp as stop:
                Tx0 = T(x0)
                if _dot(Tx0 - x0, Tx0 - x0) <= (opts.rtol * math.sqrt(_dot(Tx0, Tx0))) ** 2:
                    # the start is the step, and the guard stops it
                    raise self._diagnosed(stop, local_step, state) from None
            # GMRES solves the step's linear system.  Where the local step is
            # not affine in u (the predicted contacts, re-found at the
            # predictor's solution), that system is the linearisation about the
            # start, and the step is an inexact Newton iteration: the velocity
            # GMRES returns is evaluated, and if its true residual |T(x) - x| is
            # above rtol, GMRES runs again from it, within the same max_iter
            affine = sim.affine_in_extra_velocity
            done = 0
            while True:
                r0 = Tx0 - x0
                scale = max(math.sqrt(_dot(Tx0, Tx0)), 1e-300)
                beta = math.sqrt(_dot(r0, r0))
                self.last_residual = beta / scale
                if beta <= opts.rtol * scale:
                    # the last local step, taken with x0, is the step: keep it
                    return self._finish(x0.reshape(shape), done)
                if done >= opts.max_iter:
                    raise _Unconverged
                # the directions are probed at the velocity's own scale where T
                # is not affine (a finite-difference Jacobian), at unit length
                # where it is (exact, and bitwise the step of the affine code)
                h = 1.0 if affine else _PROBE * max(math.sqrt(_dot(x0, x0)), scale)
                x, k_done, converged, pairs = self._gmres(T, x0, Tx0, r0, beta, scale, h,
                                                          opts.max_iter - done)
                done += k_done
                if not converged:
                    raise _Unconverged
                try:
                    local_step(x, trial=False)
                except FibreBlowUp as stop:
                    raise self._diagnosed(stop, local_step, state) from None
                if pairs is not None:
                    self._rz, self._rw, self._gram = _extend_pairs(
                        self._rz, self._rw, self._gram, *pairs, opts.recycle)
                if affine:
                    return self._finish(x.reshape(shape), done)
                x0, Tx0 = x, self._apply(op, self._total_force()).ravel()
                self.newton_updates += 1
                log.debug("GMRES from the Newton update, %d iterations so far", done)

        try:
            return iterate(x0)
        except _Unconverged:
            if sim.affine_in_extra_velocity:
                self._not_converged(state)
        # With the predicted contacts T is not smooth (a contact entering or
        # leaving between evaluations, the kink of the clipped pair Hessian),
        # and Newton can cycle without meeting rtol.  This step is then taken
        # with the contacts linearised at X^n: affine in u, and first order
        # in dt for this step, as every step with "current"
        self.current_contact_steps += 1
        log.info("step %d (t = %.6g): the predicted contacts' Newton iteration did not meet "
                 "rtol %g in %d GMRES iterations (relative residual %.2e); this step takes the "
                 "contacts at X^n", int(state["step_count"]), float(state["time"]), opts.rtol,
                 opts.max_iter, self.last_residual)
        sterics = sim.sterics
        sim.sterics = replace(sterics, linearise="current")
        try:
            return iterate(x0)
        except _Unconverged:
            self._not_converged(state)
        finally:
            sim.sterics = sterics

    def _gmres(self, T, x0, Tx0, r0, beta, scale, h, m):
        """At most ``m`` GMRES iterations on ``(I - J) v = r0`` with ``J z =
        (T(x0 + h z) - T(x0)) / h``, right-preconditioned by the recycled
        pairs; ``(x0 + v, iterations, converged, pairs)``, ``pairs`` the
        directions and their images for the recycled set (None without)."""
        opts = self.options
        n = x0.size
        recycle = opts.recycle > 0
        if recycle and self._rz.shape[0]:
            order, L = _factor_pairs(self._gram)
        else:
            order, L = np.zeros(0, dtype=np.int64), np.zeros((0, 0))
        Q = np.empty((m + 1, n))
        # with recycling: the preconditioned directions P^-1 Q[k] and A applied
        # to them (the next steps' pairs); without, the directions are Q's
        Zs = np.empty((m, n)) if recycle else Q
        AZ = np.empty((m, n)) if recycle else None
        H = np.zeros((m + 1, m))
        Hraw = np.zeros((m + 1, m))
        cs = np.zeros(m)
        sn = np.zeros(m)
        e = np.zeros(m + 1)
        e[0] = beta
        Q[0] = r0 / beta
        k_done = 0
        converged = False
        for k in range(m):
            # J v = T(x0 + v) - T(x0); the system matrix is I - J, right
            # preconditioned by the recycled P^-1 (the identity without)
            z = _precondition(self._rz, self._rw, order, L, Q[k]) if order.size else Q[k]
            # (at h = 1 the products and quotient by h are exact: the same
            # bits as without them)
            w = z - (T(x0 + h * z) - Tx0) / h
            if recycle:
                Zs[k] = z
                AZ[k] = w
            for i in range(k + 1):                      # modified Gram-Schmidt
                H[i, k] = _dot(Q[i], w)
                w -= H[i, k] * Q[i]
            H[k + 1, k] = math.sqrt(_dot(w, w))
            if H[k + 1, k] > 0.0:
                Q[k + 1] = w / H[k + 1, k]
            Hraw[:k + 2, k] = H[:k + 2, k]
            for i in range(k):                          # earlier Givens rotations
                a, b = H[i, k], H[i + 1, k]
                H[i, k] = cs[i] * a + sn[i] * b
                H[i + 1, k] = -sn[i] * a + cs[i] * b
            a, b = H[k, k], H[k + 1, k]
            r = math.hypot(a, b)
            cs[k], sn[k] = (a / r, b / r) if r > 0.0 else (1.0, 0.0)
            H[k, k] = r
            H[k + 1, k] = 0.0
            e[k + 1] = -sn[k] * e[k]
            e[k] = cs[k] * e[k]
            k_done = k + 1
            self.gmres_iterations += 1
            log.debug("GMRES %d: relative residual %.3e", k_done, abs(e[k + 1]) / scale)
            if abs(e[k + 1]) <= opts.rtol * scale or H[k, k] == 0.0:
                converged = True
                break
        y = np.zeros(k_done)
        for i in range(k_done - 1, -1, -1):              # back substitution
            y[i] = (e[i] - _dot(H[i, i + 1:k_done].copy(), y[i + 1:k_done].copy())) / H[i, i]
        x = x0.copy()
        for i in range(k_done):
            x += y[i] * Zs[i]
        self.last_residual = abs(e[k_done]) / scale
        self.last_hessenberg = Hraw[:k_done + 1, :k_done].copy()
        pairs = (Zs[:k_done], AZ[:k_done]) if recycle else None
        return x, k_done, converged, pairs

    def _not_converged(self, state):
        sim = self.sim
        sim.set_state(state)
        sim.extra_velocity = None
        raise FibreBlowUp(sim.step_count, sim.time, -1,
                          f"the hydrodynamic GMRES did not converge in {self.options.max_iter} "
                          f"iterations (relative residual {self.last_residual:.2e}, rtol "
                          f"{self.options.rtol:g})")

    def _diagnosed(self, exc, local_step, state) -> FibreBlowUp:
        """The guard stopped the step GMRES accepted with ``exc``.  It is
        raised again with a hint that says which model
        diverges: the same step is taken once more without the inter-fibre
        velocity, and if that local step passes the guard, the coupled
        mobility is what diverges (at a close approach of two fibres, where
        smaller time steps do not help), not the time step.  The simulation
        is left in its state before the step."""
        sim = self.sim
        try:
            local_step(np.zeros_like(self._u), trial=False)
            local_passes = True
        except FibreBlowUp:
            local_passes = False
        sim.set_state(state)
        sim.extra_velocity = None
        if not local_passes:
            return exc
        return FibreBlowUp(
            exc.step, exc.time, exc.fibre, exc.reason,
            hint="the same step without the inter-fibre velocity passes, so the coupled "
                 "mobility diverges here (fibres closer than its blobs resolve): larger "
                 "blobs (--hydro-radius) or sterics, not a smaller dt")

    def _finish(self, u, iterations):
        """The last local step was taken with ``u`` after ``iterations`` GMRES
        iterations: it is the step."""
        self._last_iterations = iterations
        # the start of the first step (u_I = 0, not a solution) is no history
        self._u_prev = (self._u if self.options.start == "extrapolated" and np.any(self._u)
                        else None)
        self._u = u.copy()
        self.last_induced = self._u
        self.steps += 1
        return self._out
