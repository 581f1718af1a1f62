"""Network construction: Brownian fibres, dynamic cross-linking (docs/model.md sections 1, 5, 9).

Procedure (``generate_network``)
--------------------------------
1. Straight fibres, midpoints uniform in the box, isotropic directions
   (seeded).
2. Time loop, step dt:

   * link forces of the current doubly bound links (explicit springs,
     ``core.link_kernels.link_forces_into``, zero strain);
   * one Brownian step of all fibres (:class:`fibrenet.dynamics.brownian.BrownianFibres`)
     with those forces;
   * the linker kinetics advanced exactly over dt
     (:class:`fibrenet.networks.kinetics.LinkerKinetics`, Gillespie) on the site
     positions of the new configuration.  The kinetics object is built once;
     its site positions are updated every step and its candidate pairs
     (periodic k-d tree, the binding window of the site model: see ``docs/kinetics.md``)
     rebuilt every ``rebuild_every`` steps (default 1: exact pairs at every
     step).  Existing links and singly bound linkers are kept across
     rebuilds (the site states are not touched).  A link's image shift is the
     minimum image of its two (unwrapped) sites, which is continuous in time
     as long as every link stays shorter than ``box/2`` (checked every step:
     an error otherwise).
3. Every ``sample_interval`` the history is recorded: time, empty sites,
   singly and doubly bound linkers, mean end-to-end distance, percolation
   flags (x, y, z) and the spanning-cluster size.

Steady state (documented criterion)
-----------------------------------
At a sample time t >= ``t_min``, take the samples in the window
``(t - window, t]`` and split them into halves.  The network is steady when

* the mean number of doubly bound links of the two halves differ by less
  than ``tolerance`` times their mean (and by less than 1 link, whichever is
  larger), and
* the mean end-to-end distance of the two halves differ by less than
  ``tolerance`` times their mean, and
* the link graph percolates in x, y and z at t.

Otherwise the run stops at ``t_max`` with a warning (logged and recorded in
the file: ``steady = 0``).

Output: one netCDF file, written atomically: the network (:meth:`Network.save`)
with provenance and the summary in its attributes, and the history in its
group ``history`` (:func:`read_history`).  Long constructions checkpoint
(every ``checkpoint_interval`` wall seconds and on SIGTERM/SIGINT) and resume
bitwise (the checkpoint files: :mod:`fibrenet.networks.checkpoint`).  The
placement of step 1 with ``initial_clearance > 0`` is
:func:`fibrenet.networks.placement.clear_placement`.
"""

from __future__ import annotations

import logging
import math
import numbers
import os
import time as _time
from dataclasses import asdict, dataclass

import numpy as np

from ..dynamics.brownian import BrownianFibres
from ..dynamics.loop import run_steps
from ..core.chebyshev import discretisation
from .kinetics import (WINDOW_RULES, LinkerKinetics, OneLinkPerPairKinetics,
                       OneLinkPerSiteKinetics, SiteCapacityKinetics)

#: linker site models (see fibrenet.networks.kinetics)
SITE_MODELS = {"one_link_per_site": OneLinkPerSiteKinetics,
               "one_link_per_pair": OneLinkPerPairKinetics, "exclusive": LinkerKinetics,
               "site_capacity": SiteCapacityKinetics}
from ..interrupts import Interrupted, catch_interrupts, interrupt_requested, signal_name
from ..io import prepare_output
from .network import Network
from .checkpoint import construction_id, read_checkpoint, write_checkpoint
from .construction import Construction
from .placement import clear_placement, segment_distances
from ..units import scaled
from ..dynamics.simulation import Mobility, straight_fibres

__all__ = ["GenerateConfig", "generate_network", "read_history", "clear_placement",
           "segment_distances"]

log = logging.getLogger(__name__)


@dataclass
class GenerateConfig:
    """Parameters of the construction (defaults: docs/model.md section 1, paper size).

    Length of the construction: the run ends at the first sample time
    ``t >= t_min`` at which the network is steady and percolates, and at
    ``t_max`` otherwise (with a warning and ``steady = 0``).  ``t_min = t_max
    = T`` builds for exactly ``T`` (the paper's ``T_f = 7.5``), the steady-state
    test then made once, at ``T``, and recorded.
    """

    n_fibres: int = 300
    box: float = 1.5
    n_tangent: int = 9
    n_uniform: int = 3
    length: float = 1.0
    radius: float = 0.008
    kT: float = 0.328
    bending_stiffness: float = 1.311
    k_on: float = 50.0
    k_off: float = 0.1
    k_on_s: float = 50.0
    k_off_s: float = 0.1
    crosslink_stiffness: float = 800.0
    rest_length: float = 0.02
    dt: float = 1e-4
    t_min: float = 2.0
    t_max: float = 10.0
    window: float = 0.5
    tolerance: float = 0.03
    sample_interval: float = 0.005
    rebuild_every: int = 1
    finite_part: bool = False
    delta: float = 0.1
    mobility_model: str = "tangent_local"
    # docs/decisions.md D5: one link per site pair, at most 3 per site.
    # One link per site leaves ~1.5 links per fibre and a floppy network (G'_1 = 0.5
    # at 5% strain, I3/I1 = 0.23); caps of 2 and 3 give G'_1 = 506 and 1092, periodic
    # and linear at 5% as in the paper; no cap runs away (bundling) and breaks
    # the explicit links of the construction.
    site_model: str = "one_link_per_pair"
    #: with site_model one_link_per_pair: cap on links per site (0: unlimited)
    max_links_per_site: int = 3
    #: with site_model site_capacity: binding-site width w, capacity
    #: ceil(ds / w) bound ends per site, ds = length / (n_uniform - 1) (0: 2^10);
    #: k_on and k_on_s are then rates per unit length
    binding_site_width: float = 0.0
    #: with site_model site_capacity: binding window when 2 sqrt(kT/K_c) > ell
    #: ("two_ell": [0, 2 ell]; "ell_plus_d": [0, ell + 2 sqrt(kT/K_c)])
    window_rule: str = "two_ell"
    #: steric strength eps0 during construction (0: off, the default; docs/model.md
    #: section 6, `core.sterics`, resolved grid); delta = steric_delta or the radius
    steric_eps0: float = 0.0
    steric_delta: float = 0.0
    #: initial placement: no two straight fibres closer than this (0: plain
    #: uniform placement, the default; > 0: random sequential addition)
    initial_clearance: float = 0.0

    def validate(self) -> None:
        """Raise ValueError naming the first bad field."""
        def real(name, low=None, strict=False):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
                raise ValueError(f"{name} must be a finite number, got {v!r}")
            if low is not None and (v <= low if strict else v < low):
                raise ValueError(f"{name} must be {'>' if strict else '>='} {low}, got {v!r}")
            setattr(self, name, float(v))

        for name, low in (("n_fibres", 1), ("n_tangent", 4), ("n_uniform", 2),
                          ("rebuild_every", 1), ("max_links_per_site", 0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < low:
                raise ValueError(f"{name} must be an integer >= {low}, got {v!r}")
        for name in ("k_on", "k_off", "k_on_s", "k_off_s", "kT", "bending_stiffness",
                     "rest_length"):
            real(name, 0.0)
        for name in ("box", "length", "radius", "crosslink_stiffness", "dt", "window",
                     "tolerance", "sample_interval"):
            real(name, 0.0, strict=True)
        real("t_min", 0.0)
        for name in ("steric_eps0", "steric_delta", "initial_clearance", "binding_site_width"):
            real(name, 0.0)
        if self.initial_clearance >= 0.5 * self.box:
            raise ValueError(f"initial_clearance ({self.initial_clearance}) must be below box/2")
        real("t_max", 0.0, strict=True)
        real("delta", 0.0)
        from ..dynamics.brownian import MOBILITY_MODELS
        if self.site_model not in SITE_MODELS:
            raise ValueError(f"site_model must be one of {sorted(SITE_MODELS)}, got "
                             f"{self.site_model!r}")
        if self.window_rule not in WINDOW_RULES:
            raise ValueError(f"window_rule must be one of {WINDOW_RULES}, got "
                             f"{self.window_rule!r}")
        if self.mobility_model not in MOBILITY_MODELS:
            raise ValueError(f"mobility_model must be one of {MOBILITY_MODELS}, got "
                             f"{self.mobility_model!r}")
        if self.box <= self.length:
            raise ValueError(f"box ({self.box}) must be larger than a fibre (length "
                             f"{self.length})")
        if self.t_max < self.t_min:
            raise ValueError(f"t_max ({self.t_max}) must be >= t_min ({self.t_min})")
        if self.sample_interval < self.dt:
            raise ValueError(f"sample_interval ({self.sample_interval}) must be >= dt "
                             f"({self.dt})")
        window = 2.0 * math.sqrt(self.kT / self.crosslink_stiffness)
        if self.rest_length + window >= 0.5 * self.box:
            raise ValueError(f"rest_length + binding window ({self.rest_length + window}) must "
                             f"be below box/2")


#: netCDF group of the network file that holds the construction history
HISTORY_GROUP = "history"


def read_history(path):
    """The construction history stored in a generated network file (group
    ``history``), as an xarray.Dataset."""
    import xarray as xr

    with xr.open_dataset(path, group=HISTORY_GROUP, engine="netcdf4") as ds:
        return ds.load()


def generate_network(cfg: GenerateConfig, seed: int, out=None, progress_every: float = 30.0,
                     provenance_attrs: dict | None = None, checkpoint_path=None,
                     checkpoint_interval: float = 300.0, stop_after_steps: int | None = None,
                     force_resume: bool = False):
    """Build a network by Brownian dynamics with dynamic cross-linking.

    Parameters
    ----------
    cfg : GenerateConfig
    seed : int
        One seed for everything (initial fibres, noise, kinetics), split with
        ``numpy.random.SeedSequence``.
    out : path, optional
        Write the network here, with its history in the same file (netCDF
        group ``history``, :func:`read_history`): one atomic write, so a
        network never appears without its history.  The folder must exist
        (checked first: nothing is computed or written otherwise).
    provenance_attrs : dict, optional
        Extra attributes for the network file.
    checkpoint_path : path, optional
        Checkpoint file (default ``out + ".ckpt"``; none without ``out``),
        written every ``checkpoint_interval`` wall seconds, on SIGTERM/SIGINT
        and at ``stop_after_steps``; a rerun resumes from it bitwise and it is
        removed once the network is written.
    stop_after_steps : int, optional
        Stop after this many steps with a checkpoint (returns None).
    force_resume : bool
        Resume a checkpoint of other fibrenet code.

    Returns
    -------
    (Network, xarray.Dataset) or None
        The network (links permanent, rest length ``ell``) and the history;
        None if stopped by ``stop_after_steps``.
    """
    import xarray as xr

    cfg.validate()
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    if not (isinstance(checkpoint_interval, (int, float)) and checkpoint_interval > 0
            and not math.isnan(checkpoint_interval)):
        raise ValueError(f"checkpoint_interval must be a positive number of seconds (inf: "
                         f"none), got {checkpoint_interval!r}")
    ckpt = None
    if out is not None:
        try:
            out = os.fspath(prepare_output(out, "out"))
        except ValueError as exc:
            raise FileNotFoundError(str(exc)) from None
        ckpt = os.fspath(checkpoint_path) if checkpoint_path else out + ".ckpt"
        prepare_output(ckpt, "checkpoint", inputs=[("out", out)])
    elif checkpoint_path is not None:
        ckpt = os.fspath(prepare_output(checkpoint_path, "checkpoint"))
    run_id = construction_id(cfg, seed)
    saved = (read_checkpoint(ckpt, run_id, force_resume)
             if ckpt is not None and os.path.exists(ckpt) else None)
    ss = np.random.SeedSequence(int(seed))
    s_init, s_noise, s_kin = ss.spawn(3)
    rng = np.random.default_rng(s_init)
    nf, L = cfg.n_fibres, cfg.box
    if cfg.initial_clearance > 0.0:
        mid, dirs = clear_placement(nf, L, cfg.length, cfg.initial_clearance, rng)
    else:
        mid = rng.uniform(0.0, L, size=(nf, 3))
        dirs = rng.standard_normal(size=(nf, 3))
    X = straight_fibres(mid, dirs, cfg.n_tangent, cfg.length)
    disc = discretisation(cfg.n_tangent, cfg.n_uniform, cfg.length)
    bf = BrownianFibres(X, kT=cfg.kT, radius=cfg.radius, bending_stiffness=cfg.bending_stiffness,
                        dt=cfg.dt, mobility=Mobility(finite_part=cfg.finite_part,
                                                     delta=cfg.delta),
                        length=cfg.length, seed=s_noise, n_uniform=cfg.n_uniform,
                        mobility_model=cfg.mobility_model)
    Ru = disc.R_uniform
    extra = {}
    if cfg.site_model == "one_link_per_pair":
        extra["max_links_per_site"] = cfg.max_links_per_site or None
    elif cfg.site_model == "site_capacity":
        extra.update(site_spacing=cfg.length / (cfg.n_uniform - 1),
                     binding_site_width=cfg.binding_site_width, window_rule=cfg.window_rule)
    kin = SITE_MODELS[cfg.site_model](np.matmul(Ru, X), L, cfg.k_on, cfg.k_off, cfg.k_on_s,
                                      cfg.k_off_s, cfg.kT, cfg.crosslink_stiffness,
                                      cfg.rest_length, seed=s_kin, **extra)
    sample_every = max(1, int(round(cfg.sample_interval / cfg.dt)))
    n_max = int(math.ceil(cfg.t_max / cfg.dt - 1e-9))
    if saved is not None:
        run = Construction(saved["bf"], saved["kin"], disc, cfg, sample_every, n_max,
                            hist=saved["hist"], step=saved["step"], closest=saved["closest"],
                            closest_all=saved["closest_all"])
        log.info("resumed from %s at step %d (t = %.4f)", ckpt, run.step_count, run.time)
    else:
        run = Construction(bf, kin, disc, cfg, sample_every, n_max)

    def save_checkpoint():
        if ckpt is not None:
            write_checkpoint(ckpt, run_id, run.checkpoint_state())

    last_ckpt = [_time.perf_counter()]

    def before_step(_run):
        signum = interrupt_requested()
        step = run.step_count
        if signum:
            save_checkpoint()
            raise Interrupted(signum, f"{signal_name(signum)} at construction step {step}: "
                                      f"checkpoint written to {ckpt!r}; rerun the same "
                                      f"command to continue" if ckpt else
                                      f"{signal_name(signum)} at construction step {step}")
        if stop_after_steps is not None and step >= stop_after_steps:
            raise _StopAfter
        now = _time.perf_counter()
        if now - last_ckpt[0] > checkpoint_interval:
            last_ckpt[0] = now
            save_checkpoint()

    wall0 = _time.perf_counter()
    log.info("construction %s: %d fibres, up to %d steps (dt = %g), from step %d", run_id, nf,
             n_max, cfg.dt, run.step_count)
    with catch_interrupts():
        try:
            run_steps(run, n_max, before_step=before_step,
                      after_step=lambda _run, _now: run.steady, progress_every=progress_every,
                      describe=lambda _run: f"t={run.time:.4f}  links={len(run.links[0])}")
        except _StopAfter:
            save_checkpoint()
            log.info("stopped after %d steps; checkpoint %s", run.step_count, ckpt)
            return None
    bf, kin, hist, links = run.bf, run.kin, run.hist, run.links
    steady, step = run.steady, run.step_count
    closest, closest_all = run.closest, run.closest_all
    steric_delta = cfg.steric_delta or cfg.radius
    wall = _time.perf_counter() - wall0
    if not steady:
        log.warning("generate: no steady percolating state by t_max = %g (links %d, wraps %s);"
                    " writing the network at t = %g anyway", cfg.t_max, len(links[0]),
                    hist["wraps_x"][-1:] + hist["wraps_y"][-1:] + hist["wraps_z"][-1:],
                    bf.time)
    Xn = bf.positions
    attrs = dict(provenance_attrs or {})
    attrs.update({
        "generator": "fibrenet.networks.generate.generate_network",
        "seed": int(seed), "steady": int(steady), "t_end": float(bf.time),
        "construction_steps": int(step), "construction_wall_seconds": float(wall),
        "brownian_kT": cfg.kT, "construction_bending_stiffness": cfg.bending_stiffness,
        "k_on": cfg.k_on, "k_off": cfg.k_off, "k_on_s": cfg.k_on_s, "k_off_s": cfg.k_off_s,
        "crosslink_stiffness": cfg.crosslink_stiffness, "construction_dt": cfg.dt,
        "brownian_mobility_model": cfg.mobility_model, "linker_site_model": cfg.site_model,
        # the site-capacity model binds parallel linkers between two sites
        # (Network.check_physical refuses repeated links otherwise)
        "repeated_links": int(cfg.site_model == "site_capacity"),
        "max_links_per_site": int(cfg.max_links_per_site),
        "binding_site_width": cfg.binding_site_width, "window_rule": cfg.window_rule,
        "linker_site_capacity": int(getattr(kin, "capacity", 0)),
        "construction_steric_eps0": cfg.steric_eps0,
        "construction_steric_delta": steric_delta if cfg.steric_eps0 > 0 else 0.0,
        "initial_clearance": cfg.initial_clearance,
        # closest approach of two fibres seen by the steric search during the
        # construction (inf: sterics off, or no pair within the cut-off)
        "construction_min_distance": float(min(closest_all, closest)),
        "percolates_xyz": int(bool(hist["wraps_x"][-1] and hist["wraps_y"][-1]
                                   and hist["wraps_z"][-1])) if hist["time"] else 0,
    })
    # subnetwork labels for the double networks (docs/model.md section 11: half the fibres in
    # each): fibres are i.i.d. at the start, so the index split is a random split
    labels = (np.arange(nf) >= nf // 2).astype(np.int64)
    net = Network(positions=Xn, groups=labels, link_fibres=links[0], link_sites=links[1],
                  link_shifts=links[2], rest_lengths=links[3], box=L, length=cfg.length,
                  radius=cfg.radius, n_tangent=cfg.n_tangent, n_uniform=cfg.n_uniform,
                  attrs=attrs)
    ds = xr.Dataset(
        {k: ("time", np.asarray(v, dtype=float if k in ("time", "end_to_end", "min_distance")
                                else np.int64))
         for k, v in hist.items() if k != "time"},
        coords={"time": ("time", np.asarray(hist["time"], dtype=float),
                         {"long_name": "construction time", **scaled("1/f")})})
    ds["end_to_end"].attrs["long_name"] = "mean fibre end-to-end distance"
    ds["double"].attrs["long_name"] = "doubly bound links"
    ds["single"].attrs["long_name"] = "singly bound linkers"
    ds["min_distance"].attrs["long_name"] = ("closest approach of two fibres since the last "
                                             "sample (steric search; inf if sterics off)")
    ds.attrs.update({k: (int(v) if isinstance(v, bool) else v) for k, v in asdict(cfg).items()})
    ds.attrs.update({"Conventions": "CF-1.8", "seed": int(seed), "steady": int(steady),
                     "steady_criterion": "window halves: |d links| <= max(1, tol*mean), "
                                         "|d R_ee| <= tol*mean, percolates x y z"})
    if out is not None:
        net.save(out, groups={HISTORY_GROUP: ds})
        if os.path.exists(ckpt):
            os.unlink(ckpt)
        log.info("wrote %s: %d fibres, %d links, t = %.4g, steady %s (%.1f s wall)", out, nf,
                 len(links[0]), bf.time, bool(steady), wall)
    return net, ds


class _StopAfter(Exception):
    """``stop_after_steps`` reached (the construction checkpoints and returns)."""
