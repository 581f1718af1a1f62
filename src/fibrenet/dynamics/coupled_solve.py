"""The coupled implicit solve of a network step: `CoupledSolver`.

Implicit cross-links and implicit steric contacts couple the fibres' step
unknowns alpha.  `CoupledSolver` solves that symmetric positive-definite
system by preconditioned conjugate gradients (`fibrenet.core.coupled.pcg`)
and owns everything the solve keeps between steps: the preconditioner choice,
the kept two-level coarse operator and its factor, and the iteration counts.
`Simulation` assembles the per-fibre blocks, calls `CoupledSolver.solve` once
per step, and checkpoints the solver's state with its own.

Preconditioners (``preconditioner``): ``"block_jacobi"``, one exact solve per
fibre of its block plus the links' and contacts' own Hessian terms;
``"additive"`` and ``"deflated"``, the same plus a coarse space of per-fibre
rigid modes (3 translations, or 3 translations and 3 rotations), its operator
factorised by a sparse direct solver (`fibrenet.core.coarse`).  With
``coarse_refresh = 0`` the coarse operator is rebuilt every step; with
``coarse_refresh = k > 0`` it is kept until a solve takes more than ``k``
iterations, and a solve with a kept factor that needs more than ``2 k`` is
repeated from the same start with a fresh one.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from ..core.coarse import CoarseFactor, coarse_operator, rigid_modes
from ..core.coupled import PRECONDITIONER_MODES, build_preconditioner, pcg
from .options import FibreBlowUp

__all__ = ["CoupledSolver", "COARSE_REFRESH", "default_rtol"]

#: default ``coarse_refresh`` (PCG iterations; 0 = a fresh coarse operator every step)
COARSE_REFRESH = 0


def default_rtol(dt: float) -> float:
    """The default relative residual of the coupled solve at time step ``dt``.

    Measured (docs/decisions.md D11): at dt = 2e-3, rtol 1e-4 moves G''_1 by
    7e-6 against a BDF2 time error of 3e-3; 25 dt^2 keeps that ratio."""
    return min(1e-4, max(1e-12, 25.0 * dt ** 2))


class CoupledSolver:
    """PCG for the coupled step unknowns of all fibres, with its kept state.

    Parameters
    ----------
    rtol : float
        Relative residual at which PCG stops (> 0).
    max_iter : int
        Iteration cap of a solve (>= 1).
    preconditioner : {"block_jacobi", "additive", "deflated"}
    coarse_modes : {3, 6}
        Rigid modes per fibre in the coarse space of the two-level modes.
    coarse_refresh : int
        See the module docstring (>= 0).
    """

    def __init__(self, rtol: float, max_iter: int = 1000, preconditioner: str = "block_jacobi",
                 coarse_modes: int = 6, coarse_refresh: int = COARSE_REFRESH):
        if preconditioner not in PRECONDITIONER_MODES:
            raise ValueError(f"preconditioner must be one of {sorted(PRECONDITIONER_MODES)}, "
                             f"got {preconditioner!r}")
        if coarse_modes not in (3, 6):
            raise ValueError(f"coarse_modes must be 3 or 6, got {coarse_modes!r}")
        if int(coarse_refresh) != coarse_refresh or coarse_refresh < 0:
            raise ValueError(f"coarse_refresh must be an integer >= 0, got {coarse_refresh!r}")
        if not (math.isfinite(rtol) and rtol > 0):
            raise ValueError(f"solver_rtol must be > 0, got {rtol!r}")
        self.preconditioner = preconditioner
        self.coarse_modes = int(coarse_modes)
        self.coarse_refresh = int(coarse_refresh)
        self.rtol = float(rtol)
        self.max_iter = int(max_iter)
        #: PCG iterations and solves so far
        self.iterations = 0
        self.solves = 0
        #: how often the coarse operator was factorised
        self.factorisations = 0
        # the kept coarse operator (CSC) and its factor, and the iterations of
        # the last two-level solve
        self._coarse = None
        self._coarse_its = 0
        self._P = None

    @property
    def mean_iterations(self) -> float:
        """Mean PCG iterations per solve (0 before the first)."""
        return self.iterations / self.solves if self.solves else 0.0

    def solve(self, A, rhs, V, alpha, fibres, rank, hess, J, end_start, ends, coupling_dt,
              step: int, t0: float) -> None:
        """Solve the coupled system for ``alpha`` (in place; its content is the
        warm start unless ``step == 0`` or it is not finite).

        ``A``, ``rhs``, ``V``: the per-fibre blocks, right-hand sides and
        velocity maps of the step; ``fibres``, ``rank``, ``hess``, ``J``: the
        coupled point pairs (fibre pairs, rank 3 for a link and 1 for a
        contact in its normal frame, 3x3 Hessian blocks, point Jacobians);
        ``end_start``, ``ends``: the pairs by fibre
        (`fibrenet.core.coupled.link_ends_by_fibre`); ``coupling_dt``: the
        implicit time weight of the pair forces.  Raises `FibreBlowUp` (at
        ``step``, ``t0``) if a preconditioner block is not positive definite or
        PCG does not converge."""
        if self._P is None or self._P.shape != A.shape:
            self._P = np.zeros(A.shape)
        bad = build_preconditioner(A, rank, hess, J, coupling_dt, end_start, ends, self._P)
        if bad >= 0:
            raise FibreBlowUp(step, t0, bad, "preconditioner block not positive definite")
        mode = PRECONDITIONER_MODES[self.preconditioner]
        # warm start: the previous step's alpha (the first step: block-Jacobi)
        if step == 0 or not np.all(np.isfinite(alpha)):
            alpha[:] = 0.0
        if not mode:
            its = self._block_jacobi(A, rhs, alpha, fibres, rank, hess, J, end_start, ends,
                                     coupling_dt, step, t0)
        else:
            its, res = self._two_level(A, rhs, V, alpha, fibres, rank, hess, J, end_start,
                                       ends, coupling_dt, mode)
            self._check(its, res, step, t0)
        self.iterations += its
        self.solves += 1

    def resolve(self, A, rhs, alpha, fibres, rank, hess, J, end_start, ends, coupling_dt,
                step: int, t0: float) -> None:
        """`solve` again with the block-Jacobi preconditioner of the last
        call (the same blocks and pairs, another right-hand side), without
        counting the iterations: for the trial steps of an outer solve."""
        if step == 0 or not np.all(np.isfinite(alpha)):
            alpha[:] = 0.0
        self._block_jacobi(A, rhs, alpha, fibres, rank, hess, J, end_start, ends, coupling_dt,
                           step, t0)

    def _block_jacobi(self, A, rhs, alpha, fibres, rank, hess, J, end_start, ends,
                      coupling_dt, step, t0) -> int:
        """PCG with the block-Jacobi blocks ``_P`` from ``alpha``; its iterations."""
        its, res = pcg(A, fibres, rank, hess, J, end_start, ends, rhs, coupling_dt, self._P,
                       np.zeros(A.shape[:2] + (0,)), CoarseFactor.empty().arrays, 0, alpha,
                       self.rtol, self.max_iter)
        self._check(its, res, step, t0)
        return its

    def _check(self, its, res, step, t0) -> None:
        if its < 0:
            raise FibreBlowUp(step, t0, -1,
                              f"coupled link solve did not converge: relative residual "
                              f"{res:.3e} after {-its} iterations (rtol {self.rtol:.1e})")

    def _two_level(self, A, rhs, V, alpha, fibres, rank, hess, J, end_start, ends, coupling_dt,
                   mode):
        Z = np.empty(A.shape[:2] + (self.coarse_modes,))
        rigid_modes(V, self.coarse_modes, Z)
        fresh = (self.coarse_refresh == 0 or self._coarse is None
                 or self._coarse_its > self.coarse_refresh
                 or self._coarse[0].shape[0] != Z.shape[0] * Z.shape[2])
        start = None if fresh else alpha.copy()
        while True:
            if fresh:
                E = coarse_operator(A, Z, fibres, hess, J, coupling_dt)
                self._coarse = (E, CoarseFactor.factorise(E))
                self.factorisations += 1
            # with a kept factor: at most 2 coarse_refresh iterations
            cap = self.max_iter if fresh else 2 * self.coarse_refresh
            its, res = pcg(A, fibres, rank, hess, J, end_start, ends, rhs, coupling_dt, self._P, Z,
                           self._coarse[1].arrays, mode, alpha, self.rtol, cap)
            if its >= 0 or fresh:
                break
            # the kept factor did not do: again from the same start, fresh
            alpha[:] = start
            fresh = True
        self._coarse_its = abs(its)
        return its, res

    # ---------------------------------------------------------- checkpoints
    def get_state(self) -> dict:
        """The counters and the kept coarse operator, as arrays: a solver
        restored with `set_state` preconditions alike (bit for bit)."""
        state = {"solver_iterations": np.array(self.iterations),
                 "solver_solves": np.array(self.solves)}
        if self._coarse is not None:
            E = self._coarse[0]
            state.update(coarse_data=E.data.copy(), coarse_indices=E.indices.copy(),
                         coarse_indptr=E.indptr.copy(), coarse_its=np.array(self._coarse_its))
        return state

    def set_state(self, state) -> None:
        """Restore `get_state` (a dict or an open ``.npz``)."""
        self.iterations = int(state["solver_iterations"])
        self.solves = int(state["solver_solves"])
        if "coarse_data" in state:
            n = len(state["coarse_indptr"]) - 1
            E = sp.csc_matrix((np.array(state["coarse_data"]), np.array(state["coarse_indices"]),
                               np.array(state["coarse_indptr"])), shape=(n, n))
            self._coarse = (E, CoarseFactor.factorise(E))
            self._coarse_its = int(state["coarse_its"])
        else:
            self._coarse = None

    def counters(self) -> tuple:
        """(iterations, solves): to undo a failed step with `restore_counters`."""
        return self.iterations, self.solves

    def restore_counters(self, counters: tuple) -> None:
        self.iterations, self.solves = counters
