"""How large are the inter-fibre hydrodynamic interactions the model leaves
out?  A first-order estimate on a sheared network (prints a table).

The shear runs keep only each fibre's own slender-body mobility.  This script
runs a network at the workflow's settings (BDF2, dt = 2e-3, implicit links,
K_c = 800, finite part, l_p/l = 10, flow x) and, at evenly spaced steps of
the last cycle, takes each node's total force on the fluid (constraint +
bending + links, `Simulation.last_forces` and `last_external_force`) and
evaluates the velocity those forces would induce on the *other* fibres and
through the periodic images, `u_I = M_I F` (`fibrenet.core.ewald`, RPY blobs
of the fibre radius on each fibre's upsampled grid, the periodic Lees-Edwards
sum minus each fibre's own free-space sum).  It compares u_I with what the
local model gives, the non-affine velocity ``V = U - u_0`` of the fibres:

* ``|u_I| / |V|``: ratio of root-mean-square velocities over all points;
* ``|u_I| / (gamma_0 omega l)``: against the imposed shear velocity across
  one fibre length at the peak rate;
* ``F.u_I / F.V``: the inter-fibre part of the dissipation ``F^T M F`` at
  these forces relative to the local part ``F^T M_local F``.

This is an estimate at fixed forces, not a coupled solution: it says
whether the interactions are small against the local mobility, not how much
they would change G' or G''.  The forces are spread from the nodes to the
upsampled grid as a density (``f = W^-1 F``), so the total force is kept.

    NUMBA_NUM_THREADS=1 python benchmarks/hydro_estimate.py NETWORK.nc \\
        [--amplitudes 0.05 1] [--cycles 2] [--samples 20] [--tol 1e-4]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fibrenet.core.ewald import ewald_rpy_velocities
from fibrenet.dynamics.flow import OscillatoryShear
from fibrenet.dynamics.simulation import Mobility, Simulation
from fibrenet.networks.network import Network
from fibrenet.runs.frame import relabel


def add_network_arguments(ap, local_steps=250):
    """The options of the scripts that shear one network with the local model
    first: the network file, ``--amplitude``, ``--ei``, ``--local-steps``."""
    ap.add_argument("network")
    ap.add_argument("--amplitude", type=float, required=True)
    ap.add_argument("--ei", type=float, nargs="+", default=[6.557])
    ap.add_argument("--local-steps", type=int, default=local_steps)


def local_then_coupled(args, hydrodynamics):
    """(local, coupled): the network ``args.network`` sheared with the local
    model for ``args.local_steps``, and a simulation with ``hydrodynamics``
    started from that state (options of `add_network_arguments`)."""
    net = Network.load(args.network)
    local = build(net, args.amplitude, ei=args.ei)
    for _ in range(args.local_steps):
        local.step()
    coupled = build(net, args.amplitude, ei=args.ei, hydrodynamics=hydrodynamics)
    coupled.set_state(local.get_state())
    return local, coupled


def machine_line() -> str:
    """A comment line naming the machine, numba, its threads and the time."""
    import platform

    import numba

    return (f"# {platform.machine()} {platform.processor()}, numba {numba.__version__}, "
            f"{numba.get_num_threads()} thread(s), "
            f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")


def build(net, amplitude, ei=6.557, dt=2e-3, hydrodynamics=None, direction="x"):
    """The workflow's shear of ``net`` (BDF2, implicit links, K_c = 800, finite
    part, EI ``ei``: one value, or one per subnetwork label), optionally with
    inter-fibre hydrodynamics; flow along ``direction``, in the solver frame
    (`fibrenet.runs.frame.relabel`: the solver always shears flow x,
    gradient y)."""
    links = {"fibres": net.link_fibres, "sites": net.link_sites,
             "shifts": relabel(net.link_shifts, direction), "rest_lengths": net.rest_lengths}
    ei = np.atleast_1d(np.asarray(ei, dtype=float))
    ei_fibres = np.full(net.n_fibres, ei[0]) if ei.size == 1 else ei[net.groups]
    return Simulation(relabel(net.positions, direction), radius=net.radius,
                      bending_stiffness=ei_fibres, dt=dt,
                      flow=OscillatoryShear(amplitude), mobility=Mobility(True, 0.1, 1.0),
                      length=net.length, volume=net.box ** 3, n_uniform=net.n_uniform,
                      links=links, crosslink_stiffness=800.0, box=net.box,
                      link_scheme="implicit", time_scheme="bdf2", hydrodynamics=hydrodynamics)


def estimate(sim, net, tol):
    """(|u_I|/|V|, |u_I|/(gamma_0 omega l), F.u_I/F.V, seconds of the Ewald sum)
    at the current step."""
    d = sim.disc
    X = sim.positions
    F = sim.last_forces.sum(axis=1) + sim.last_external_force
    V = sim.last_velocity.copy()
    V[..., 0] -= sim.flow.strain_rate(sim.time) * X[..., 1]
    f = np.einsum("ij,fjc->fic", np.linalg.inv(d.W), F)            # force density
    F_up = d.w_up[None, :, None] * np.einsum("qj,fjc->fqc", d.E_up, f)
    X_up = np.einsum("qj,fjc->fqc", d.E_up, X)
    V_up = np.einsum("qj,fjc->fqc", d.E_up, V)
    # the spreading keeps each fibre's total force (E_up^T w_up = W 1)
    scale = np.abs(F).sum(axis=1).max()
    if not np.abs(F_up.sum(axis=1) - F.sum(axis=1)).max() <= 1e-10 * scale:
        raise RuntimeError("force spreading does not keep the total force")
    n_up = X_up.shape[1]
    t0 = time.perf_counter()
    u = ewald_rpy_velocities(X_up.reshape(-1, 3), F_up.reshape(-1, 3), box=net.box,
                             strain=sim.strain, radius=net.radius, viscosity=1.0, tol=tol,
                             groups=np.repeat(np.arange(sim.n_fibres), n_up))
    seconds = time.perf_counter() - t0
    u = u.reshape(X_up.shape)
    rms = lambda a: np.sqrt(np.mean(np.einsum("fqc,fqc->fq", a, a)))
    power_local = np.einsum("fqc,fqc->", F_up, V_up)
    shear_velocity = sim.flow.amplitude * 2.0 * np.pi * sim.flow.frequency * d.length
    return (rms(u) / rms(V_up), rms(u) / shear_velocity,
            np.einsum("fqc,fqc->", F_up, u) / power_local, seconds)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("network")
    ap.add_argument("--amplitudes", type=float, nargs="+", default=[0.05, 1.0])
    ap.add_argument("--cycles", type=float, default=2.0)
    ap.add_argument("--samples", type=int, default=20)
    ap.add_argument("--tol", type=float, default=1e-4)
    args = ap.parse_args()
    net = Network.load(args.network)
    print(f"# {args.network}: {net.n_fibres} fibres, {net.n_links} links, box {net.box}, "
          f"N = {net.positions.shape[1] - 1}, radius {net.radius}; Ewald tol {args.tol}")
    print("| gamma_0 | samples | \\|u_I\\|/\\|V\\| mean (min..max) | \\|u_I\\|/(gamma_0 omega l) "
          "| F.u_I/F.V mean (min..max) | Ewald s/eval |")
    print("|---:|---:|---|---|---|---:|")
    for amp in args.amplitudes:
        sim = build(net, amp)
        n_steps = int(round(args.cycles / sim.dt))
        per_cycle = int(round(1.0 / sim.dt))
        first = max(1, n_steps - per_cycle)            # the last cycle (or all of a shorter run)
        at = set(np.linspace(first, n_steps, args.samples, endpoint=False).astype(int).tolist())
        rows = []
        for k in range(n_steps):
            sim.step()
            if k + 1 in at:
                rows.append(estimate(sim, net, args.tol))
        r = np.array(rows)
        fmt = lambda c: f"{r[:, c].mean():.3g} ({r[:, c].min():.3g}..{r[:, c].max():.3g})"
        print(f"| {amp:g} | {len(r)} | {fmt(0)} | {fmt(1)} | {fmt(2)} | {np.median(r[:, 3]):.2f} |")


if __name__ == "__main__":
    main()
