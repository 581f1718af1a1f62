"""The event loop of the site models whose events a numba kernel fires
(:class:`KernelKinetics`, the base of the one-link-per-site,
one-link-per-pair and site-capacity models), the number of uniforms each
event consumes (``U_PER_EVENT``) and the kernels those models share
(:func:`pick_dangling`, :func:`exchange_dangling`).

The reactions, rates and candidate search are those of
:class:`fibrenet.networks.kinetics.base.LinkerKinetics`, which
:class:`KernelKinetics` extends.
"""

from __future__ import annotations

from numba import njit

from .base import LinkerKinetics, nonneg

__all__ = ["U_PER_EVENT", "KernelKinetics", "pick_dangling", "exchange_dangling"]

#: uniforms consumed per event (waiting time, channel, which, which end)
U_PER_EVENT = 4


@njit(cache=True, error_model="numpy", inline="always")
def pick_dangling(n_single, target):
    """Site of the dangling linker number ``target`` (cumulative over sites).

    Shared kernel (the exchange of dangling linkers and the site-capacity model).
    """
    ns = n_single.shape[0]
    acc = 0.0
    s = ns - 1
    for q in range(ns):
        acc += n_single[q]
        if acc > target:
            s = q
            break
    while n_single[s] == 0:                               # round-off guard
        s -= 1
    return s


@njit(cache=True, error_model="numpy")
def exchange_dangling(n_single, birth, v, total_single):
    """A reservoir linker binds the site ``v`` picks (``birth``), or the dangling
    linker ``v`` picks leaves; returns the new number of dangling linkers.

    Shared kernel (the one-link-per-site and one-link-per-pair models).
    """
    ns = n_single.shape[0]
    if birth:
        n_single[min(int(v * ns), ns - 1)] += 1
        return total_single + 1
    n_single[pick_dangling(n_single, v * total_single)] -= 1
    return total_single - 1


class KernelKinetics(LinkerKinetics):
    """Base of the models whose events a numba kernel fires, with their one event loop.

    A subclass implements :meth:`_run` (its kernel) and, for blocks of other
    than :attr:`EVENTS_PER_BLOCK` events, :meth:`_events_per_block`.
    Parameters and attributes as :class:`LinkerKinetics`.
    """

    #: events per block of uniforms, unless :meth:`_events_per_block` says otherwise
    EVENTS_PER_BLOCK = 4096

    #: appended to the error message when :meth:`advance` is given ``observe``
    _observe_hint = ""

    def _events_per_block(self, dt: float) -> int:
        """Events per block of uniforms in a step of ``dt`` (called once per step,
        before any uniform of the step is drawn)."""
        return self.EVENTS_PER_BLOCK

    def _run(self, t, t_end, u):
        """Fire events from ``t`` until ``t_end`` or until the uniforms ``u``
        (``U_PER_EVENT`` per event) run out; returns ``(t, fired, done)``."""
        raise NotImplementedError

    def advance(self, dt, observe=None) -> int:
        """Simulate the kinetics exactly over ``dt`` (``observe`` is not supported).

        Random numbers: uniforms from the one generator, ``U_PER_EVENT`` (4)
        per event, drawn in blocks of ``U_PER_EVENT * _events_per_block(dt)``
        (``4 * 4096`` unless the model says otherwise) in order, block after
        block until the step is done; a block running out mid-step restarts
        the event loop from the current time (exact: waiting times are
        memoryless).  Returns the number of events fired during this step.
        """
        if observe is not None:
            raise ValueError(f"observe is not supported by {type(self).__name__}"
                             f"{self._observe_hint}")
        dt = nonneg(dt, "dt")
        n_block = self._events_per_block(dt)
        t, fired = 0.0, 0
        while True:
            t, n, done = self._run(t, dt, self.rng.random(U_PER_EVENT * n_block))
            fired += n
            if done:
                break
        self.time += dt
        self.n_events += fired
        return fired
