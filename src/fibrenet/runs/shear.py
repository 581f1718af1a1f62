"""One oscillatory-shear run of a cross-linked network (``fibrenet shear``).

Network file in, stress time series out (docs/model.md sections 5-8):

* flow along x, y or z is one code path: the network is relabelled
  cyclically so the solver always shears "flow x, gradient y"
  (y: (x,y,z) -> (y,z,x); z: (x,y,z) -> (z,x,y)), and the stress tensor and
  positions are relabelled back on the way out;
* cross-linkers and sterics enter the step explicitly or implicitly
  (`Simulation`, docs/numerics.md);
* the run checkpoints every ``checkpoint_interval`` seconds of wall time
  (atomically) and resumes from the checkpoint when restarted with the same
  configuration; the final dataset is written atomically.
"""

from __future__ import annotations

import json
import logging
import math
import os
import time as _time
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import xarray as xr

from ..dynamics.datasets import (MECHANISMS, STRAIN_ATTRS, STRAIN_RATE_ATTRS, TIME_ATTRS, XYZ,
                                 length_attrs, stress_attrs)
from ..dynamics.flow import NoFlow, OscillatoryShear
from ..dynamics.loop import run_steps
from ..interrupts import Interrupted, catch_interrupts, interrupt_requested, signal_name
from ..io import atomic_write_dataset, prepare_output
from ..networks.network import Network
from ..provenance import code_version, provenance
from ..dynamics.simulation import FibreBlowUp, Mobility, Simulation, Sterics
from .config import ShearConfig
from .checkpoint import checkpoint_run_id, network_digest, read_checkpoint, write_checkpoint
from .frame import AXES, DIRECTION_PERMUTATION, flow_gradient_axes, relabel, unrelabel, unrelabel_tensor

__all__ = ["ShearConfig", "run_shear", "DIRECTION_PERMUTATION", "SHEAR_MECHANISMS"]

log = logging.getLogger(__name__)

#: stress mechanisms of every shear dataset (absent ones are zero)
SHEAR_MECHANISMS = MECHANISMS


#: refuse runs whose sample arrays would take more than this share of memory
_MAX_MEMORY_SHARE = 0.5


def _physical_memory() -> float:
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 16e9


def run_shear(network_path, out_path, cfg: ShearConfig, checkpoint_path=None,
              checkpoint_interval: float = 300.0, progress_interval: float = 30.0,
              stop_after_steps: int | None = None,
              labels: dict | None = None, force_resume: bool = False) -> xr.Dataset | None:
    """Run one oscillatory-shear simulation and write its dataset.

    Parameters
    ----------
    network_path : path
        Network file (``docs/formats.md``).
    out_path : path
        Output netCDF path (written atomically at the end); must not be the
        network file.
    cfg : ShearConfig
        Run parameters.
    checkpoint_path : path, optional
        Checkpoint file (default ``out_path + ".ckpt.npz"``).  Resumed from
        if it exists and matches this run (configuration, network and code:
        a checkpoint of other fibrenet sources is refused unless
        ``force_resume``); removed after success.  A file there that is not a
        fibrenet checkpoint is never overwritten (ValueError).
    checkpoint_interval : float
        Wall-clock seconds between checkpoints (> 0; ``inf``: only on
        interruption, failure or ``stop_after_steps``).
    stop_after_steps : int, optional
        Stop (after writing a checkpoint) once this many steps are done in
        total; for tests of resumption and for splitting long jobs.
    labels : dict, optional
        Extra string attributes for the output (e.g. ``{"variant": ...}``),
        used by ``fibrenet collect`` to index the run.
    force_resume : bool
        Resume a checkpoint written by other fibrenet code (recorded).

    Returns
    -------
    xarray.Dataset or None
        The dataset written, or None if stopped early.

    Raises
    ------
    ValueError
        Bad configuration, network file or paths (nothing is written).
    FibreBlowUp
        A step failed or diverged at the last time step tried (``dt``, then
        each of ``cfg.fallback_dt``); the state before it is in the
        checkpoint.
    Interrupted
        SIGTERM or SIGINT; the checkpoint holds the last completed step, and
        a rerun continues bitwise as if uninterrupted.

    Every resume is recorded in the output's ``resume_history`` attribute
    (step, time, code version).
    """
    cfg.validate()
    if not (isinstance(checkpoint_interval, (int, float)) and checkpoint_interval > 0
            and not math.isnan(checkpoint_interval)):
        raise ValueError(f"checkpoint_interval must be a positive number of seconds (inf: "
                         f"none), got {checkpoint_interval!r}")
    if stop_after_steps is not None and not (isinstance(stop_after_steps, int)
                                             and stop_after_steps >= 1):
        raise ValueError(f"stop_after_steps must be a positive integer, got {stop_after_steps!r}")
    out_path = prepare_output(out_path, "out", inputs=[("network", network_path)])
    ckpt = Path(checkpoint_path) if checkpoint_path else out_path.with_name(out_path.name + ".ckpt.npz")
    prepare_output(ckpt, "checkpoint", inputs=[("network", network_path), ("out", out_path)])
    net = Network.load(network_path)
    if net.n_fibres == 0:
        raise ValueError(f"network: {str(network_path)!r} holds no fibres")
    n_groups_net = int(net.groups.max()) + 1
    ei_by_group = list(cfg.bending_stiffness)
    if len(ei_by_group) == 1:
        ei_by_group = ei_by_group * n_groups_net
    if len(ei_by_group) != n_groups_net:
        raise ValueError(f"bending_stiffness: {len(ei_by_group)} values for the "
                         f"{n_groups_net} subnetworks of the network (give one value for all, "
                         f"or one per subnetwork)")
    ei = np.asarray(ei_by_group, dtype=float)[net.groups]
    groups = net.groups.astype(np.int64)
    if net.strain != 0.0:
        raise ValueError(f"network: positions are at strain {net.strain}; shear runs start "
                         f"from an unstrained network")
    steps_per_sample = int(round(1.0 / (cfg.frequency * cfg.samples_per_cycle * cfg.dt)))
    n_steps = int(round(cfg.cycles / (cfg.frequency * cfg.dt)))
    n_samples = n_steps // steps_per_sample
    if n_samples < 1:
        raise ValueError(f"cycles: {cfg.cycles} cycles at dt = {cfg.dt} give {n_steps} steps, "
                         f"fewer than one stress sample ({steps_per_sample} steps)")
    n_mech = len(SHEAR_MECHANISMS)
    need = 8.0 * n_samples * (1 + n_groups_net * n_mech * 9)
    if need > _MAX_MEMORY_SHARE * _physical_memory():
        raise ValueError(f"cycles: {cfg.cycles} cycles ({n_samples} stress samples) need "
                         f"{need / 1e9:.3g} GB for the stress series, more than half of this "
                         f"machine's memory")
    dt_requested = cfg.dt

    def attempt(cfg, run_id, stops, last):
        """The run at ``cfg.dt`` (its own ``run_id`` and checkpoint identity);
        ``stops``: the guard stops of earlier attempts, recorded in the output;
        ``last``: no smaller time step follows (a stop then keeps a checkpoint)."""
        steps_per_sample = int(round(1.0 / (cfg.frequency * cfg.samples_per_cycle * cfg.dt)))
        n_steps = int(round(cfg.cycles / (cfg.frequency * cfg.dt)))
        n_samples = n_steps // steps_per_sample
        flow = OscillatoryShear(cfg.amplitude, cfg.frequency)
        sterics = (Sterics(cfg.steric_eps0, cfg.steric_delta, cfg.steric_scheme,
                           linearise=cfg.steric_linearise)
                   if cfg.sterics else None)
        links = {"fibres": net.link_fibres, "sites": net.link_sites,
                 "shifts": relabel(net.link_shifts, cfg.direction),
                 "rest_lengths": net.rest_lengths}

        def make_sim(positions, flow_, dt=cfg.dt, hydro=True, substeps=0):
            return Simulation(positions, radius=net.radius,
                              bending_stiffness=ei, dt=dt, flow=flow_,
                              mobility=Mobility(cfg.finite_part, cfg.delta, cfg.viscosity),
                              length=net.length, volume=net.box ** 3, groups=groups,
                              n_uniform=net.n_uniform, links=links,
                              crosslink_stiffness=cfg.crosslink_stiffness, box=net.box,
                              link_scheme=cfg.link_scheme, time_scheme=cfg.time_scheme,
                              theta=cfg.theta, implicit_tension=cfg.implicit_tension,
                              solver_rtol=cfg.solver_rtol, sterics=sterics,
                              hydrodynamics=cfg.hydrodynamics_options() if hydro else None,
                              substeps_on_stop=substeps)

        sim = make_sim(relabel(net.positions, cfg.direction), flow,
                       substeps=cfg.substeps_on_stop)
        min_distance = [np.inf]
        #: relaxation summary: [steps, sigma_fg at its first step, at its last, min distance]
        relax_info = np.array([0.0, np.nan, np.nan, np.nan])
        mech_index = [SHEAR_MECHANISMS.index(m) for m in sim.mechanisms]
        times = np.full(n_samples, np.nan)
        stress = np.full((n_samples, sim.n_groups, n_mech, 3, 3), np.nan)
        #: stress of the resting network at the start of the shear (one step without flow)
        rest_stress = np.full((sim.n_groups, n_mech, 3, 3), np.nan)

        resumes: list[dict] = []
        data = read_checkpoint(ckpt, run_id, force_resume) if ckpt.exists() else None
        if data is not None:
            sim.set_state({k[4:]: v for k, v in data.items() if k.startswith("sim_")})
            times[:] = data["times"]
            stress[:] = data["stress"]
            min_distance[0] = float(data["min_distance"])
            relax_info = np.array(data["relax_info"])
            if "rest_stress" in data:
                rest_stress[:] = data["rest_stress"]
            resumes = json.loads(str(data["resumes"]))
            if "guard_stops" in data:
                stops[:] = json.loads(str(data["guard_stops"]))
            resumes.append({"step": sim.step_count, "time": sim.time, **code_version()})
            log.info("resumed from %s at step %d (t = %.4f)", ckpt, sim.step_count, sim.time)

        def _min_distance():
            return min(min_distance[0], sim.min_steric_distance)

        def save_checkpoint():
            write_checkpoint(ckpt, run_id, resumes, sim.get_state(), times=times, stress=stress,
                             min_distance=np.array(_min_distance()), relax_info=relax_info,
                             rest_stress=rest_stress, guard_stops=np.array(json.dumps(stops)))

        with catch_interrupts():
            if cfg.relax_time > 0 and sim.step_count == 0:
                # zero-strain relaxation of the frozen network (links and sterics on,
                # no flow): construction leaves overlaps and a residual stress.
                # Short and deterministic: an interrupted relaxation starts again.
                relax_dt = cfg.dt if cfg.relax_dt is None else cfg.relax_dt
                relax = make_sim(sim.positions, NoFlow(), relax_dt, hydro=cfg.hydro_relax)
                n_relax = int(round(cfg.relax_time / relax_dt))
                f_ax = 0                                   # solver frame: flow x, gradient y
                sig = []
                n_ramp = int(round(cfg.relax_ramp * n_relax)) if sterics is not None else 0

                def ramp(r):
                    k = r.step_count
                    if k < n_ramp:
                        r.set_steric_strength(sterics.eps0 * (k + 1) / n_ramp)
                    if interrupt_requested():
                        raise Interrupted(interrupt_requested(),
                                          f"{signal_name(interrupt_requested())} during the "
                                          f"zero-strain relaxation; rerun to start again")

                def first_and_last(k, _t, sample):
                    if k == 0 or k == n_relax - 1:
                        sig.append(float(sample.sum(axis=(0, 1))[f_ax, 1]))

                run_steps(relax, n_relax, first_and_last, before_step=ramp,
                          progress_every=progress_interval)
                relax_info = np.array([n_relax, sig[0], sig[-1], relax.min_steric_distance])
                log.info("relaxed %d steps at zero strain: sigma_fg %.4g -> %.4g, closest steric "
                         "approach %.3g", n_relax, sig[0], sig[-1], relax.min_steric_distance)
                sim = make_sim(relax.positions, flow, substeps=cfg.substeps_on_stop)
            if sim.step_count == 0:
                # the prestress: one step of the network as the shear finds it, without
                # flow, in a throwaway simulation (the run itself is unchanged)
                rest = make_sim(sim.positions, NoFlow())
                fs, ext = rest.step()
                rest_stress[:] = 0.0
                rest_stress[:, mech_index] = rest.stress_sample(fs, ext)

            wall0 = _time.perf_counter()
            last_ckpt = [wall0]
            log.info("shear run %s: %d fibres, %d links, %d steps (dt = %g), direction %s, "
                     "gamma_0 = %g, from step %d", run_id, sim.n_fibres, net.n_links, n_steps,
                     cfg.dt, cfg.direction, cfg.amplitude, sim.step_count)

            def honour_interrupt(s_):
                signum = interrupt_requested()
                if signum:
                    save_checkpoint()
                    raise Interrupted(signum, f"{signal_name(signum)} at step {s_.step_count}/"
                                              f"{n_steps}: checkpoint written to {str(ckpt)!r}; "
                                              f"rerun the same command to continue")

            def record(k, tm, sample):
                times[k] = tm
                stress[k] = 0.0
                stress[k][:, mech_index] = sample

            def checkpoint_or_stop(s_, now):
                if now - last_ckpt[0] > checkpoint_interval:
                    last_ckpt[0] = now
                    save_checkpoint()
                if stop_after_steps is not None and stop_after_steps <= s_.step_count < n_steps:
                    save_checkpoint()
                    log.info("stopped after %d steps; checkpoint %s", s_.step_count, ckpt)
                    return True
                return False

            try:
                done = run_steps(sim, n_steps, record, sample_every=steps_per_sample,
                                 before_step=honour_interrupt, after_step=checkpoint_or_stop,
                                 progress_every=progress_interval,
                                 describe=lambda s_: f"cycle {s_.time * cfg.frequency:.2f}/"
                                                     f"{cfg.cycles:g}")
            except FibreBlowUp as exc:
                if last:                 # else the next time step starts again
                    save_checkpoint()
                    exc.args = (f"{exc.args[0]}; the state before this step is in "
                                f"{str(ckpt)!r}",)
                    log.error("blow-up at step %d; the state before it is kept in %s",
                              sim.step_count, ckpt)
                raise
            if not done:
                return None

            ds = _output_dataset(sim, net, cfg, times, stress, _min_distance(), run_id,
                                 network_path, rest_stress)
            ds.attrs.update({"relax_steps": int(relax_info[0]),
                             "relax_shear_stress_start": float(relax_info[1]),
                             "relax_shear_stress_end": float(relax_info[2]),
                             "relax_min_steric_distance": float(relax_info[3])
                             if np.isfinite(relax_info[3]) else -1.0})
            ds.attrs.update({k: str(v) for k, v in (labels or {}).items()})
            ds.attrs["dt_requested"] = dt_requested
            ds.attrs["guard_stops"] = json.dumps(stops)
            ds.attrs["substepped_steps"] = json.dumps(sim.substepped_steps)
            ds.attrs["resumed"] = len(resumes)
            ds.attrs["resume_history"] = json.dumps(resumes)
            ds.attrs["wall_seconds"] = float(_time.perf_counter() - wall0)
            atomic_write_dataset(ds, out_path)
        if ckpt.exists():
            ckpt.unlink()
        log.info("wrote %s (%.1f s wall%s)", out_path, _time.perf_counter() - wall0,
                 f", PCG {sim.mean_solver_iterations:.1f} its/step" if sim.solver_solves else "")
        return ds

    # the time steps to try: each starts again from the network, with its own
    # run identity, so that a checkpoint resumes the attempt that wrote it
    attempts = [cfg.dt, *cfg.fallback_dt]
    net_digest = network_digest(net)
    run_ids = [replace(cfg, dt=d, fallback_dt=()).digest(net_digest) for d in attempts]
    ckpt_id = checkpoint_run_id(ckpt)
    first = run_ids.index(ckpt_id) if ckpt_id in run_ids else 0
    stops: list[dict] = []
    for i in range(first, len(attempts)):
        try:
            return attempt(replace(cfg, dt=attempts[i]), run_ids[i], stops,
                           i + 1 == len(attempts))
        except FibreBlowUp as exc:
            if i + 1 == len(attempts):
                raise
            stops.append({"dt": attempts[i], "step": exc.step, "time": exc.time,
                          "reason": str(exc)})
            log.warning("the divergence guard stopped the run at dt = %g (%s); starting "
                        "again from the network at dt = %g", attempts[i], exc, attempts[i + 1])
    raise AssertionError("unreachable")


def _output_dataset(sim, net, cfg, times, stress_solver, min_distance, run_id, network_path,
                    rest_solver):
    flow = sim.flow
    stress_lab = unrelabel_tensor(stress_solver, cfg.direction)
    total = stress_lab.sum(axis=(1, 2))
    rest_lab = unrelabel_tensor(rest_solver, cfg.direction)
    f_ax, g_ax = flow_gradient_axes(cfg.direction)
    strain = np.array([flow.strain(t) for t in times])
    rate = np.array([flow.strain_rate(t) for t in times])
    ds = xr.Dataset(
        {
            "strain": ("time", strain, dict(STRAIN_ATTRS)),
            "strain_rate": ("time", rate, dict(STRAIN_RATE_ATTRS)),
            "stress": (("time", "group", "mechanism", "row", "col"), stress_lab,
                       stress_attrs("network stress by subnetwork and mechanism, lab frame "
                                    "(-1/V sum X F^T; solvent excluded; links between "
                                    "subnetworks split half and half)")),
            "stress_total": (("time", "row", "col"), total,
                             stress_attrs("total network stress, lab frame")),
            "shear_stress": ("time", total[:, f_ax, g_ax],
                             stress_attrs(f"shear stress sigma_{AXES[f_ax]}{AXES[g_ax]} "
                                          f"(flow, gradient)")),
            "stress_rest": (("group", "mechanism", "row", "col"), rest_lab,
                            stress_attrs("prestress: network stress of the resting network "
                                         "at the start of the shear (one step without flow; "
                                         "after the zero-strain relaxation if any), lab frame")),
            "shear_stress_rest": ((), rest_lab.sum(axis=(0, 1))[f_ax, g_ax],
                                  stress_attrs(f"prestress sigma_{AXES[f_ax]}{AXES[g_ax]} "
                                               f"(flow, gradient) of the resting network")),
            "final_positions": (("fibre", "node", "xyz"), unrelabel(sim.positions, cfg.direction),
                                length_attrs("fibre node positions at the end, lab frame, "
                                             "unwrapped")),
        },
        coords={"time": ("time", times, dict(TIME_ATTRS)),
                "group": np.arange(stress_lab.shape[1]), "mechanism": list(SHEAR_MECHANISMS),
                "row": XYZ, "col": XYZ, "xyz": XYZ},
    )
    cfg_dict = asdict(cfg)
    ds.attrs.update(provenance(config=cfg_dict, seed=net.attrs.get("seed")))
    ds.attrs.update({
        "title": "fibrenet oscillatory shear run", "run_id": run_id,
        "network_file": str(network_path), "amplitude": cfg.amplitude,
        "frequency": cfg.frequency, "direction": cfg.direction,
        "flow_axis": AXES[f_ax], "gradient_axis": AXES[g_ax],
        "n_fibres": sim.n_fibres, "n_links": net.n_links, "box": net.box,
        "min_steric_distance": float(min_distance) if np.isfinite(min_distance) else -1.0,
        "clamped_mobility_eigenvalues": sim.clamped_total,
        "link_scheme": cfg.link_scheme, "time_scheme": cfg.time_scheme,
        "theta": cfg.theta, "implicit_tension": int(cfg.implicit_tension),
        "mean_solver_iterations": sim.mean_solver_iterations,
        "hydrodynamics": int(sim.hydrodynamics is not None),
        "mean_gmres_iterations": (sim.hydrodynamics.gmres_iterations
                                  / max(sim.hydrodynamics.steps, 1)
                                  if sim.hydrodynamics is not None else 0.0),
        "mean_newton_updates": (sim.hydrodynamics.newton_updates
                                / max(sim.hydrodynamics.steps, 1)
                                if sim.hydrodynamics is not None else 0.0),
        "current_contact_steps": (sim.hydrodynamics.current_contact_steps
                                  if sim.hydrodynamics is not None else 0),
        "Conventions": "CF-1.8",
    })
    if ds.attrs.get("seed") is None:
        ds.attrs.pop("seed", None)
    return ds
