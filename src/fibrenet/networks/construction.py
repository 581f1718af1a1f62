"""One step of a network construction: the explicit link and steric forces,
a Brownian step of the fibres (`fibrenet.dynamics.brownian`), the linker
kinetics over dt, the history sample and the steady-state test
(docs/model.md section 9; `fibrenet.networks.generate.generate_network`
drives it through the time loop and writes the network).
"""

from __future__ import annotations

import numpy as np

from ..core.link_kernels import link_forces_into
from ..core.sterics import steric_forces
from .percolation import percolation

__all__ = ["Construction", "steady"]


def steady(times, doubles, ree, cfg) -> bool:
    """The steady-state criterion of the construction at the last sample
    (docs/decisions.md D6): from ``cfg.t_min`` on, over the last ``cfg.window``
    of time (at least 4 samples, the window fully sampled), the means of the
    doubly bound links and of the end-to-end distance in the two halves of the
    window differ by at most ``cfg.tolerance`` of their mean (links: at least
    1)."""
    t = times[-1]
    if t < cfg.t_min - 1e-12:
        return False
    sel = times > t - cfg.window - 1e-12
    n = int(np.count_nonzero(sel))
    if n < 4 or times[0] > t - cfg.window + 1e-12:
        return False
    d = np.asarray(doubles)[sel]
    r = np.asarray(ree)[sel]
    h = n // 2
    d1, d2 = d[:h].mean(), d[h:].mean()
    r1, r2 = r[:h].mean(), r[h:].mean()
    links_ok = abs(d2 - d1) <= max(1.0, cfg.tolerance * 0.5 * (d1 + d2))
    ree_ok = abs(r2 - r1) <= cfg.tolerance * 0.5 * (r1 + r2)
    return bool(links_ok and ree_ok)


class Construction:
    """The stepped state of a construction, in the shape `fibrenet.dynamics.loop.run_steps` steps:
    one `step` is the explicit link and steric forces at X^n, a Brownian step
    of the fibres, and the linker kinetics over dt at the new positions;
    every ``sample_every`` steps (and at the last) the history gets a sample,
    and the construction is `steady` once it percolates and the steady-state
    criterion holds."""

    #: no coupled solve (for the progress line of `run_steps`)
    solver_solves = 0
    mean_solver_iterations = 0.0

    def __init__(self, bf, kin, disc, cfg, sample_every, n_max, *, hist=None, step=0,
                 closest=np.inf, closest_all=np.inf):
        self.bf, self.kin, self.cfg = bf, kin, cfg
        self.Ru = disc.R_uniform
        self.disc = disc
        self.sample_every, self.n_max = sample_every, n_max
        self.hist = hist if hist is not None else {
            k: [] for k in ("time", "empty_sites", "single", "double", "end_to_end", "wraps_x",
                            "wraps_y", "wraps_z", "spanning_cluster_size", "min_distance")}
        self.step_count = step
        self.closest = closest          # closest approach of two fibres since the last sample
        self.closest_all = closest_all
        self.links = kin.links()
        self.steady = False
        self._stress = np.zeros((1, 3, 3))
        self._groups = np.zeros(bf.n_fibres, dtype=np.int64)

    @property
    def time(self) -> float:
        return self.bf.time

    def checkpoint_state(self) -> dict:
        return {"bf": self.bf, "kin": self.kin, "hist": self.hist, "step": self.step_count,
                "closest": self.closest, "closest_all": self.closest_all}

    def step(self):
        cfg, bf, kin, Ru, links = self.cfg, self.bf, self.kin, self.Ru, self.links
        L = cfg.box
        Xn = bf.positions
        forces = None
        if len(links[0]):
            forces = np.zeros_like(Xn)
            link_forces_into(Xn, Ru, links[0], links[1], links[2], links[3],
                             cfg.crosslink_stiffness, L, 0.0, forces, self._stress, self._groups)
        if cfg.steric_eps0 > 0.0:
            st = steric_forces(Xn, self.disc, L, 0.0, cfg.radius, cfg.steric_eps0,
                               cfg.steric_delta or cfg.radius, energy=False)
            forces = st.forces if forces is None else forces + st.forces
            self.closest = min(self.closest, st.min_distance)
        bf.step(forces)
        self.step_count += 1
        step = self.step_count
        Xn = bf.positions
        if step % cfg.rebuild_every == 0:
            kin.update_sites(np.matmul(Ru, Xn))      # exact candidates (Verlet list)
        else:
            kin.move_sites(np.matmul(Ru, Xn))
        kin.advance(cfg.dt)
        links = self.links = kin.links()
        if len(links[0]):
            _check_link_lengths(Xn, Ru, links, L, step, bf.time)
        if step % self.sample_every == 0 or step == self.n_max:
            self._sample(Xn, links)
        return None, None

    def _sample(self, Xn, links):
        hist, cfg = self.hist, self.cfg
        c = self.kin.counts()
        ree = np.linalg.norm(Xn[:, -1] - Xn[:, 0], axis=1).mean()
        p = percolation(self.bf.n_fibres, links[0], links[2])
        for k, v in (("time", self.bf.time), ("empty_sites", c["empty_sites"]),
                     ("single", c["single"]), ("double", c["double"]), ("end_to_end", ree),
                     ("wraps_x", p.wraps[0]), ("wraps_y", p.wraps[1]), ("wraps_z", p.wraps[2]),
                     ("spanning_cluster_size", p.spanning_cluster_size),
                     ("min_distance", self.closest)):
            hist[k].append(v)
        self.closest_all = min(self.closest_all, self.closest)
        self.closest = np.inf
        if bool(np.all(p.wraps)) and steady(np.array(hist["time"]), hist["double"],
                                             hist["end_to_end"], cfg):
            self.steady = True


def _check_link_lengths(X, Ru, links, box, step, time):
    fib, sit = links[0], links[1]
    a = np.einsum("lj,lja->la", Ru[sit[:, 0]], X[fib[:, 0]])
    b = np.einsum("lj,lja->la", Ru[sit[:, 1]], X[fib[:, 1]])
    r = np.linalg.norm(a - b - box * links[2], axis=1)
    if not r.max() < 0.5 * box:
        from ..dynamics.simulation import FibreBlowUp

        k = int(np.argmax(np.where(np.isfinite(r), r, np.inf)))
        raise FibreBlowUp(step, time, int(fib[k, 0]), f"link {k} stretched to {r[k]:.3g} >= "
                                                      "box/2", hint="reduce dt")
