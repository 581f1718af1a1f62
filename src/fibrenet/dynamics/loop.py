"""The time loop: a `Simulation` stepped to a step count, its stress sampled,
its progress logged.

`run_steps` is the one time loop of the package: every caller of
`Simulation.step` uses it (`Simulation.advance`, the zero-strain relaxation
and the shear run of `fibrenet.runs.shear`), and so does the network
construction (`fibrenet.networks.generate`, whose stepped object is a
Brownian step plus linker kinetics with the same ``step``, ``step_count``
and ``time``).  What differs between them (where samples go,
interruptions, checkpoints, early stops, a ramp) comes in as callbacks, so
the order of operations within a step is written once:

1. ``before_step(sim)`` (may raise, e.g. on SIGTERM; may change settings
   for the coming step);
2. ``sim.step()`` (raises `FibreBlowUp` with the state unchanged);
3. every ``sample_every``-th step, ``on_sample(k, time, stress)`` with the
   sample index k = step_count / sample_every - 1, the time at which the
   step's stress applies (``t_n + sim.stress_time_offset``) and the stress
   by (group, mechanism) of `Simulation.stress_sample`;
4. a progress line (steps per second, ETA, mean PCG iterations) at most
   every ``progress_every`` wall-clock seconds;
5. ``after_step(sim, now)``: True stops the loop (the caller checkpoints).
"""

from __future__ import annotations

import logging
import time as _time
from typing import Callable

__all__ = ["run_steps"]

log = logging.getLogger(__name__)


def run_steps(sim, n_steps: int, on_sample: Callable | None = None, *, sample_every: int = 1,
              before_step: Callable | None = None, after_step: Callable | None = None,
              progress_every: float = 30.0, describe: Callable | None = None) -> bool:
    """Step ``sim`` until ``sim.step_count == n_steps`` (a total, not an increment).

    Parameters
    ----------
    sim : Simulation, or any object with ``step() -> (fibre_stress, other)``,
        ``step_count``, ``time``, ``solver_solves`` and
        ``mean_solver_iterations`` (and ``stress_sample`` and
        ``stress_time_offset`` when ``on_sample`` is given)
    n_steps : int
        Step count to reach; nothing happens if ``sim.step_count`` is there.
    on_sample : callable, optional
        ``on_sample(k, time, stress)``, see the module docstring.
    sample_every : int
        Steps between samples (>= 1).
    before_step, after_step : callable, optional
        ``before_step(sim)``; ``after_step(sim, now) -> bool`` (True: stop).
    progress_every : float
        Wall-clock seconds between progress lines (log level INFO).
    describe : callable, optional
        ``describe(sim) -> str``: where the run is, for the progress line
        (default ``"t=<time>"``).

    Returns
    -------
    bool
        True if ``n_steps`` was reached, False if ``after_step`` stopped it.
    """
    if sample_every < 1:
        raise ValueError(f"sample_every must be >= 1, got {sample_every!r}")
    wall0 = last = _time.perf_counter()
    start = sim.step_count
    while sim.step_count < n_steps:
        if before_step is not None:
            before_step(sim)
        t0 = sim.time
        fibre_stress, other = sim.step()
        if on_sample is not None and sim.step_count % sample_every == 0:
            on_sample(sim.step_count // sample_every - 1, t0 + sim.stress_time_offset,
                      sim.stress_sample(fibre_stress, other))
        now = _time.perf_counter()
        if now - last > progress_every:
            last = now
            rate = (sim.step_count - start) / (now - wall0)
            where = describe(sim) if describe is not None else f"t={sim.time:.4f}"
            log.info("step %d/%d  %s  %.1f steps/s  ETA %.0f s%s", sim.step_count, n_steps,
                     where, rate, (n_steps - sim.step_count) / rate,
                     f"  PCG {sim.mean_solver_iterations:.1f} its/step"
                     if sim.solver_solves else "")
        if after_step is not None and after_step(sim, now):
            return False
    return True
