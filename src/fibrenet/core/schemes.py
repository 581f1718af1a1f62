"""Time schemes of the fibre step: a registry, one class per scheme.

Every scheme is one constrained solve "from a base state X_b over an
implicit step h" (`fibrenet.core.timestep`): bending (and implicit links)
act at ``X_b + theta h U``, the new state is the base moved by ``h U``
(tangents rotated), and the mobility, the constraint operator and the
explicit forces are evaluated at an *assembly* configuration X_a at time
t_a.  A scheme says, for the step t_n -> t_{n+1}:

- the base X_b and the assembly X_a, each either X^n or a combination
  ``(c_n X^n + c_p X^{n-1}) / c`` of the present and the previous state
  (`fibrenet.core.timestep.combine_states`);
- h, theta, t_a and the time t_t of the implicit link force;
- the shear rate of the step from the imposed strain g(t);
- its order, whether it needs X^{n-1}, and when its stress applies.

A scheme with history takes its first step (no X^{n-1} yet) as its
``first_step`` says.  The registry :data:`SCHEMES` is what `Simulation`
accepts as ``time_scheme``; the tests run every registered scheme against an
analytic solution at its stated order (as Dedalus's ``test_ivp`` runs every
timestepper).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Literal

__all__ = ["TimeScheme", "StepPlan", "Scheme", "BackwardEuler", "CrankNicolson", "BDF2",
           "SCHEMES", "TIME_SCHEMES"]

#: the names of the registered schemes
TimeScheme = Literal["backward_euler", "crank_nicolson", "bdf2"]


@dataclass(frozen=True)
class StepPlan:
    """One step t0 -> t1 of a scheme.

    ``assembly`` and ``base`` are ``None`` for X^n, else the coefficients
    ``(c_n, c_p, c)`` of ``(c_n X^n + c_p X^{n-1}) / c``.
    """

    h: float
    theta: float
    t_assembly: float
    t_target: float
    assembly: tuple[float, float, float] | None
    base: tuple[float, float, float] | None


class Scheme:
    """A time scheme (subclasses fill in the class attributes and :meth:`plan`)."""

    #: registry name
    name: str = ""
    #: order of accuracy in dt
    order: int = 1
    #: needs the previous state X^{n-1}
    history: bool = False
    #: the step's stress applies at t_n + stress_offset * dt
    stress_offset: float = 0.5

    def plan(self, dt: float, theta: float, t0: float, t1: float,
             have_history: bool) -> StepPlan:
        raise NotImplementedError

    def rate(self, strain: Callable[[float], float], t0: float, t1: float, dt: float,
             have_history: bool) -> float:
        """The step's shear rate: the mean rate ``(g(t1) - g(t0)) / dt``."""
        return (strain(t1) - strain(t0)) / dt


class BackwardEuler(Scheme):
    """First order, L-stable: everything at X^n, bending and implicit links at
    t^{n+1}."""

    name, order, history, stress_offset = "backward_euler", 1, False, 0.5

    def plan(self, dt, theta, t0, t1, have_history):
        return StepPlan(h=dt, theta=1.0, t_assembly=t0, t_target=t1, assembly=None, base=None)


class CrankNicolson(Scheme):
    """The theta-method (theta = 1/2: Crank-Nicolson, second order): assembly
    at the extrapolated ``(1 + theta) X^n - theta X^{n-1}``, bending and
    implicit links at ``X^n + theta dt U``, both at ``t_n + theta dt``.  The
    first step assembles at X^n."""

    name, order, history, stress_offset = "crank_nicolson", 2, True, 0.5

    def plan(self, dt, theta, t0, t1, have_history):
        t_mid = t0 + theta * dt
        return StepPlan(h=dt, theta=theta, t_assembly=t_mid, t_target=t_mid,
                        assembly=(1.0 + theta, -theta, 1.0) if have_history else None,
                        base=None)


class BDF2(Scheme):
    """Second-order backward differentiation, L-stable: assembly at the
    extrapolated ``2 X^n - X^{n-1}`` at t_{n+1}, base ``(4 X^n - X^{n-1}) / 3``,
    ``h = 2 dt / 3``, and the BDF2 difference of the strain as the rate (a
    material line sheared affinely stays affine).  The first step is
    backward Euler; the stress applies at the end of the step."""

    name, order, history, stress_offset = "bdf2", 2, True, 1.0

    def plan(self, dt, theta, t0, t1, have_history):
        if not have_history:
            return BackwardEuler().plan(dt, theta, t0, t1, False)
        return StepPlan(h=2.0 * dt / 3.0, theta=1.0, t_assembly=t1, t_target=t1,
                        assembly=(2.0, -1.0, 1.0), base=(4.0, -1.0, 3.0))

    def rate(self, strain, t0, t1, dt, have_history):
        if not have_history:
            return super().rate(strain, t0, t1, dt, have_history)
        return (3.0 * strain(t1) - 4.0 * strain(t0) + strain(t0 - dt)) / (2.0 * dt)


#: the registry: name -> scheme
SCHEMES: dict[str, Scheme] = {s.name: s for s in (BackwardEuler(), CrankNicolson(), BDF2())}
#: the registered names, in order
TIME_SCHEMES: tuple[str, ...] = tuple(SCHEMES)
