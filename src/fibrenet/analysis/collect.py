"""Stack shear runs into one dataset and analyse it (``fibrenet collect``/``analyse``).

``collect_runs`` reads the per-run files of ``fibrenet shear`` and returns one
dataset with dims (variant, amplitude, direction, seed, time, ...), the
stress rotated into the flow / gradient / vorticity frame of each run so
that runs in x, y and z are directly comparable, and the initial networks.
``analyse_collection`` adds the paper's "hypothesised" double networks and
applies ``fibrenet.analysis.analyse.analyse_run`` to every run.  Both datasets carry, per run,
what it came from (run id, code revision, EI per subnetwork, dt, time and
link schemes, N, sterics) and a ``kind`` per variant (``run`` or
``hypothesised``); ``metrics_table`` turns them into one row per run.
"""

from __future__ import annotations

import json
import logging
import time as _time
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from .design import superpositions
from .analyse import analyse_run, hypothesised_double
from .signatures import normal_stress_harmonics, signature_metrics, subnetwork_signatures
from ..networks.connectivity import connectivity
from ..provenance import provenance
from ..dynamics.datasets import MECHANISMS
from ..io import read_dataset, require
from ..runs.frame import relabel_tensor
from ..units import scaled, to_cf, unit_label
from .variance import variance_decomposition

__all__ = ["collect_runs", "analyse_collection", "metrics_table", "RUN_FIELDS"]

log = logging.getLogger(__name__)

FRAME = ["f", "g", "v"]
RUN_DIMS = ("variant", "amplitude", "direction", "seed")

#: per-run description: name -> (ShearConfig field or run attribute, fill value, attrs)
RUN_FIELDS = {
    "run_id": ("run_id", "", {"long_name": "run id (hash of network and shear configuration)"}),
    "run_git_revision": ("git_revision", "", {"long_name": "fibrenet git revision of the run"}),
    "dt": ("dt", np.nan, {"long_name": "time step", **scaled("1/f")}),
    "time_scheme": ("time_scheme", "", {"long_name": "time-integration scheme"}),
    "link_scheme": ("link_scheme", "", {"long_name": "cross-linker scheme"}),
    "sterics": ("sterics", -1, {"long_name": "steric repulsion on (1) or off (0)",
                                "units": "1"}),
    "crosslink_stiffness": ("crosslink_stiffness", np.nan,
                            {"long_name": "cross-linker stiffness K_c (model units)"}),
    "cycles": ("cycles", np.nan, {"long_name": "oscillation cycles run", "units": "1"}),
    "n_tangent": ("n_tangent", -1, {"long_name": "N, tangent Chebyshev points per fibre",
                                    "units": "1"}),
    "n_fibres": ("n_fibres", -1, {"long_name": "fibres in the network", "units": "1"}),
    "n_links": ("n_links", -1, {"long_name": "cross-links in the network", "units": "1"}),
}


def _run_description(ds: xr.Dataset) -> dict:
    """The RUN_FIELDS values and EI per subnetwork of one run file."""
    cfg = json.loads(ds.attrs.get("config", "{}"))
    values = {}
    for name, (key, fill, _) in RUN_FIELDS.items():
        value = cfg.get(key, ds.attrs.get(key, fill))
        if name == "n_tangent" and "final_positions" in ds:
            value = ds.sizes["node"] - 1
        values[name] = int(value) if isinstance(value, bool) else value
    ei = cfg.get("bending_stiffness", [])
    values["ei"] = [float(e) for e in (ei if isinstance(ei, (list, tuple)) else [ei])]
    return values


def _run_key(ds: xr.Dataset, path) -> tuple:
    missing = [k for k in ("variant", "amplitude", "direction", "seed") if k not in ds.attrs]
    if missing:
        raise ValueError(f"{path}: run file lacks attribute(s) {', '.join(missing)} "
                         f"(run fibrenet shear with --variant, on a seeded network)")
    return (str(ds.attrs["variant"]), float(ds.attrs["amplitude"]), str(ds.attrs["direction"]),
            int(ds.attrs["seed"]))


def collect_runs(paths, workflow_config: dict | None = None) -> xr.Dataset:
    """Stack shear-run files into one dataset.

    Parameters
    ----------
    paths : sequence of path
        Output files of ``fibrenet shear`` (each with attributes variant,
        amplitude, direction, seed); all must share one time axis.
    workflow_config : dict, optional
        The workflow configuration, recorded (as JSON) in the ``config``
        attribute beside the list of run files.

    Returns
    -------
    xarray.Dataset
        ``shear_stress`` (variant, amplitude, direction, seed, time);
        ``stress`` (..., time, group, mechanism, i, j) in the flow (f),
        gradient (g), vorticity (v) frame; ``strain`` (amplitude, time);
        ``network_positions`` (seed, fibre, node, xyz) and
        ``network_groups`` (seed, fibre); per run (variant, amplitude,
        direction, seed) the ``RUN_FIELDS`` (run id, code revision, dt, ...;
        empty string, NaN or -1 where a run is absent), ``ei`` (variant,
        group) and ``kind`` (variant) = "run".  Absent combinations are NaN.
    """
    wall0 = _time.perf_counter()
    paths = [Path(p) for p in paths]
    if not paths:
        raise ValueError("runs: no run files given")
    runs = {}
    time = None
    for p in paths:
        ds = read_dataset(p, "runs")
        key = _run_key(ds, p)
        if key in runs:
            raise ValueError(f"runs: {p} duplicates run {key}")
        if time is None:
            time, first = ds.time.values, p
        elif ds.sizes["time"] != time.size or not np.allclose(ds.time.values, time):
            raise ValueError(f"runs: {p} has a different time axis from {first}")
        runs[key] = ds
    variants = sorted({k[0] for k in runs})
    amplitudes = sorted({k[1] for k in runs})
    directions = sorted({k[2] for k in runs})
    seeds = sorted({k[3] for k in runs})
    n_groups = max(r.sizes["group"] for r in runs.values())
    shape = (len(variants), len(amplitudes), len(directions), len(seeds), time.size)
    shear = np.full(shape, np.nan)
    rest = np.full(shape[:4], np.nan)
    stress = np.full(shape + (n_groups, len(MECHANISMS), 3, 3), np.nan)
    networks = {}
    described = {k: _run_description(ds) for k, ds in runs.items()}
    table = {name: np.full(shape[:4], fill, dtype=object if isinstance(fill, str) else
                           (float if isinstance(fill, float) else np.int64))
             for name, (_, fill, _) in RUN_FIELDS.items()}
    ei = np.full((len(variants), n_groups), np.nan)
    for (v, a, d, s), ds in runs.items():
        idx = (variants.index(v), amplitudes.index(a), directions.index(d), seeds.index(s))
        desc = described[(v, a, d, s)]
        for name in RUN_FIELDS:
            table[name][idx] = desc[name]
        e = np.resize(np.asarray(desc["ei"], float), n_groups) if desc["ei"] else np.nan
        row = ei[variants.index(v)]
        if np.isnan(row).all():
            row[:] = e
        elif not np.allclose(row, e, rtol=0, atol=0, equal_nan=True):
            raise ValueError(f"runs: variant {v!r} has EI {row.tolist()} in one run and "
                             f"{np.atleast_1d(e).tolist()} in another")
        shear[idx] = ds.shear_stress.values
        if "shear_stress_rest" in ds:
            rest[idx] = float(ds.shear_stress_rest)
        lab = ds.stress.transpose("time", "group", "mechanism", "row", "col").values
        stress[idx][:, :lab.shape[1]] = relabel_tensor(lab, d)     # flow frame
        networks.setdefault(s, ds.attrs.get("network_file"))
    strain = np.stack([a * np.sin(2 * np.pi * float(next(iter(runs.values())).attrs["frequency"])
                                  * time) for a in amplitudes])
    out = xr.Dataset(
        {
            "shear_stress": (("variant", "amplitude", "direction", "seed", "time"), shear,
                             {"long_name": "shear stress sigma[flow, gradient]",
                              **scaled("mu f")}),
            "stress": (("variant", "amplitude", "direction", "seed", "time", "group",
                        "mechanism", "i", "j"), stress,
                       {"long_name": "network stress by subnetwork and mechanism in the "
                                     "flow (f), gradient (g), vorticity (v) frame",
                        **scaled("mu f")}),
            "strain": (("amplitude", "time"), strain,
                       {"long_name": "shear strain g(t)", "units": "1"}),
            "shear_stress_rest": (RUN_DIMS, rest,
                                  {"long_name": "prestress sigma[flow, gradient] of the resting "
                                                "network at the start of the shear (NaN: not "
                                                "recorded)", **scaled("mu f")}),
        },
        coords={"variant": np.array(variants, dtype=object), "amplitude": ("amplitude", amplitudes,
                                                   {"long_name": "strain amplitude gamma_0",
                                                    "units": "1"}),
                "direction": directions, "seed": seeds,
                "time": ("time", time, {"long_name": "time", **scaled("1/f")}),
                "group": np.arange(n_groups), "mechanism": list(MECHANISMS),
                "i": FRAME, "j": FRAME},
    )
    for name, (_, _, attrs) in RUN_FIELDS.items():
        out[name] = (RUN_DIMS, table[name], dict(attrs))
    out["ei"] = (("variant", "group"), ei,
                 {"long_name": "bending stiffness EI of each subnetwork (model units)"})
    out["kind"] = ("variant", np.array(["run"] * len(variants), dtype=object),
                   {"long_name": "run (simulated) or hypothesised (superposition of runs)"})
    out = out.merge(_network_arrays(networks, seeds))
    some = next(iter(runs.values()))
    revisions = sorted({str(r.attrs.get("git_revision", "unknown")) for r in runs.values()})
    config = {"runs": [str(p) for p in paths]}
    if workflow_config is not None:
        config["workflow"] = workflow_config
    out.attrs.update(provenance(config=config))
    out.attrs.update({"title": "fibrenet shear runs", "frequency": float(some.attrs["frequency"]),
                      "box": float(some.attrs.get("box", np.nan)),
                      "run_git_revision": ", ".join(revisions)})
    log.info("collected %d runs (%d variants x %d amplitudes x %d directions x %d seeds, "
             "%d of %d combinations present), %d samples each, in %.1f s",
             len(runs), len(variants), len(amplitudes), len(directions), len(seeds),
             len(runs), int(np.prod(shape[:4])), time.size, _time.perf_counter() - wall0)
    return out


def _network_arrays(networks: dict, seeds: list) -> xr.Dataset:
    """Initial network positions and labels per seed (NaN where the file is gone)."""
    from ..networks.network import Network

    loaded = {}
    for s in seeds:
        path = networks.get(s)
        if path and Path(path).exists():
            loaded[s] = Network.load(path)
        else:
            log.warning("network file for seed %s not found (%s); figure 2 will lack it", s, path)
    if not loaded:
        return xr.Dataset()
    nf = max(n.n_fibres for n in loaded.values())
    nn = max(n.n_tangent + 1 for n in loaded.values())
    pos = np.full((len(seeds), nf, nn, 3), np.nan)
    grp = np.full((len(seeds), nf), -1, dtype=np.int64)
    conn = {}
    for s, net in loaded.items():
        k = seeds.index(s)
        pos[k, :net.n_fibres, :net.n_tangent + 1] = net.positions
        grp[k, :net.n_fibres] = net.groups
        for name, v in connectivity(net.link_fibres, net.n_fibres, net.groups).items():
            conn.setdefault(name, np.full(len(seeds), np.nan))[k] = v
    return xr.Dataset({
        **{f"network_{name}": ("seed", v, {"long_name": f"{name.replace('_', ' ')} of the "
                                                        "network (fibrenet.networks.connectivity)",
                                            "units": "1"}) for name, v in conn.items()},
        "network_positions": (("seed", "fibre", "node", "xyz"), pos,
                              {"long_name": "initial network node positions (unwrapped)",
                               **scaled("l")}),
        "network_groups": (("seed", "fibre"), grp,
                           {"long_name": "subnetwork label (-1: no fibre)", "units": "1"}),
    }, coords={"seed": seeds, "xyz": ["x", "y", "z"]})


#: what every dataset of `collect_runs` holds and its readers need
COLLECTION_VARIABLES = ("time", "shear_stress", "stress")


def check_collection(runs: xr.Dataset) -> None:
    """ValueError naming what ``runs`` lacks of a `collect_runs` dataset."""
    require(runs, COLLECTION_VARIABLES, "runs", "fibrenet collect")


def analyse_collection(runs: xr.Dataset, n_cycles: int = 5, n_modes: int = 10) -> xr.Dataset:
    """Fourier and LAOS analysis of every run, plus the hypothesised doubles.

    Uses the last ``n_cycles`` full cycles (fewer if the runs are shorter,
    recorded in the ``n_cycles`` attribute).  Adds variants
    ``hypothesised_10_2`` and ``hypothesised_10_5`` =
    (sigma_single_a + sigma_single_b) / 2 on the same seed, direction and
    amplitude, when both singles are present.  N1 and N2 are the means of
    sigma_ff - sigma_gg and sigma_gg - sigma_vv over the analysed cycles.

    The per-run description of ``runs`` (``RUN_FIELDS``, ``ei``, ``kind``)
    is carried over; a hypothesised variant has ``kind`` "hypothesised",
    ``ei`` = (EI of single a, EI of single b) (the double network it stands
    for), ``run_id`` "<id a>+<id b>" and the other fields of single a.
    """
    wall0 = _time.perf_counter()
    if isinstance(n_cycles, bool) or not isinstance(n_cycles, (int, np.integer)) or n_cycles < 1:
        raise ValueError(f"n_cycles must be an integer >= 1, got {n_cycles!r}")
    check_collection(runs)
    freq = float(runs.attrs.get("frequency", 1.0))
    t = runs.time.values
    dt = t[1] - t[0]
    per_cycle = int(round(1.0 / (freq * dt)))
    # the closed last-cycle loop (dissipated energy) needs one sample more
    available = (t.size - 1) // per_cycle
    use = min(n_cycles, available)
    if use < 1:
        raise ValueError(f"runs: {t.size} samples hold no closed cycle of {per_cycle} + 1 "
                         f"samples; run at least a little more than one cycle")
    if use < n_cycles:
        log.warning("the runs hold %d closed cycle(s) of %d + 1 samples: analysing the last "
                    "%d, not the %d asked for (recorded in the n_cycles attribute)",
                    available, per_cycle, use, n_cycles)
    # object dtype: concatenating fixed-width '<U11' labels would truncate
    # 'hypothesised_10_2' (seen in a test)
    runs = runs.assign_coords(variant=np.array(runs.variant.values, dtype=object))
    shear = runs.shear_stress
    total = runs.stress.sum(("group", "mechanism"), skipna=False)
    described = [n for n in (*RUN_FIELDS, "ei", "kind") if n in runs]
    info = runs[described]
    # labels read back from netCDF are fixed-width ('<U3' for "run"): concatenating
    # "hypothesised" onto them would truncate it to "hyp"
    for name in ("kind", "run_id", "run_git_revision", "time_scheme", "link_scheme"):
        if name in info and info[name].dtype.kind in "SU":
            info[name] = info[name].astype(object)
    by_group = runs.stress.sel(i="f", j="g", drop=True).sum("mechanism", skipna=False)
    extra_s, extra_t, extra_i, extra_g = [], [], [], []
    # the superpositions, from the EI of each variant (analysis.design)
    hyp = ({sp.name: sp.parts for sp in superpositions(runs.variant.values, runs.ei.values)}
           if "ei" in runs else {})
    for name, (a, b) in hyp.items():
        extra_s.append(hypothesised_double(shear.sel(variant=a), shear.sel(variant=b))
                       .expand_dims(variant=[name]))
        extra_t.append(hypothesised_double(total.sel(variant=a), total.sel(variant=b))
                       .expand_dims(variant=[name]))
        extra_i.append(_hypothesised_description(info, a, b).expand_dims(variant=[name]))
        extra_g.append(hypothesised_double(by_group.sel(variant=a),
                                           by_group.sel(variant=b))
                       .expand_dims(variant=[name]))
    if extra_s:
        shear = xr.concat([shear] + extra_s, dim="variant")
        total = xr.concat([total] + extra_t, dim="variant")
        by_group = xr.concat([by_group] + extra_g, dim="variant")
        info = xr.concat([info] + extra_i, dim="variant", data_vars="all")
    parts = []
    for amp in shear.amplitude.values:
        sub = xr.Dataset({"shear_stress": shear.sel(amplitude=amp, drop=True)},
                         attrs={"amplitude": float(amp), "frequency": freq})
        res = analyse_run(sub, n_cycles=use, n_modes=n_modes)
        parts.append(res.expand_dims(amplitude=[float(amp)]))
    out = xr.concat(parts, dim="amplitude", combine_attrs="drop_conflicts")
    # the paper's signatures, total and per subnetwork; the network's connectivity
    out = out.merge(signature_metrics(shear, freq, use), combine_attrs="override")
    out = out.merge(subnetwork_signatures(by_group, freq, use), combine_attrs="override")
    out = out.merge(runs[[v for v in runs.data_vars if v.startswith("network_")
                          and runs[v].dims == ("seed",)]])
    last = t > t[-1] - use / freq + 0.5 * dt
    n1 = (total.sel(i="f", j="f") - total.sel(i="g", j="g")).isel(time=last).mean("time")
    n2 = (total.sel(i="g", j="g") - total.sel(i="v", j="v")).isel(time=last).mean("time")
    out["N1"] = n1.drop_vars(["i", "j"], errors="ignore").assign_attrs(
        long_name="first normal stress difference sigma_ff - sigma_gg, cycle mean",
        **scaled("mu f"))
    out["N2"] = n2.drop_vars(["i", "j"], errors="ignore").assign_attrs(
        long_name="second normal stress difference sigma_gg - sigma_vv, cycle mean",
        **scaled("mu f"))
    tensor = total.transpose(..., "time", "i", "j")
    for name, fc in zip(("N1", "N2"), normal_stress_harmonics(None, tensor, freq, use, 2)):
        out[f"{name}_harmonic2"] = (tensor.dims[:-3], fc.magnitude[..., 2], {
            "long_name": f"{name}: amplitude of its second harmonic (not normalised)",
            **scaled("mu f")})
    prestress = runs["shear_stress_rest"] if "shear_stress_rest" in runs else None
    if prestress is not None:
        extra = [hypothesised_double(prestress.sel(variant=a), prestress.sel(variant=b))
                 .expand_dims(variant=[name]) for name, (a, b) in hyp.items()]
        prestress = xr.concat([prestress] + extra, dim="variant") if extra else prestress
        out["prestress"] = prestress.reindex_like(out["G1_storage"]).assign_attrs(
            long_name="prestress: shear stress of the resting network at the start of the "
                      "shear (not normalised)", **scaled("mu f"))
    out = out.merge(variance_decomposition(out))
    out = out.transpose("variant", "amplitude", "direction", "seed", ...)
    for name in described:
        out[name] = info[name].reindex_like(out[name] if name in out else info[name])
    out = to_cf(out)
    source = json.loads(runs.attrs.get("config", "{}"))
    out.attrs.update(provenance(config={"n_cycles": use, "n_modes": n_modes,
                                        "runs_config": source}))
    out.attrs.update({"title": "fibrenet analysis", "n_cycles": use, "frequency": freq,
                      "run_git_revision": runs.attrs.get("run_git_revision", "unknown")})
    log.info("analysed %d variants (%d hypothesised) x %d amplitudes x %d directions x "
             "%d seeds over the last %d cycle(s), %d modes, in %.1f s",
             out.sizes["variant"], len(extra_s), out.sizes["amplitude"],
             out.sizes["direction"], out.sizes["seed"], use, n_modes,
             _time.perf_counter() - wall0)
    return out


def _hypothesised_description(info: xr.Dataset, a: str, b: str) -> xr.Dataset:
    """Per-run description of the superposition of singles ``a`` and ``b``."""
    ia, ib = info.sel(variant=a, drop=True), info.sel(variant=b, drop=True)
    out = ia.copy(deep=True)
    if "run_id" in out:
        ids = np.char.add(np.char.add(ia.run_id.values.astype(str), "+"),
                          ib.run_id.values.astype(str))
        ids[(ia.run_id.values == "") | (ib.run_id.values == "")] = ""
        out["run_id"] = (ia.run_id.dims, ids.astype(object), ia.run_id.attrs)
    if "ei" in out:
        out["ei"] = ("group", np.array([float(ia.ei[0]), float(ib.ei[0])])[
            np.minimum(np.arange(ia.sizes["group"]), 1)], ia.ei.attrs)
    if "kind" in out:
        out["kind"] = ((), "hypothesised", ia.kind.attrs)
    return out


#: per-run columns of the metrics table, in order, before the metrics
_ID_COLUMNS = ("kind", "run_id", "variant", "amplitude", "direction", "seed")


def metrics_table(analysis: xr.Dataset) -> pd.DataFrame:
    """One row per run (variant, amplitude, direction, seed), simulated or hypothesised.

    Columns: ``kind`` (run / hypothesised), ``run_id``, the run's
    coordinates, ``ei_<group>`` (EI per subnetwork), the other ``RUN_FIELDS``
    (dt, schemes, N, ...), then every scalar metric.  A column measured in a
    model unit names it in brackets (``G1_storage [mu f]``, ``dt [1/f]``); the
    others are dimensionless or labels.  Rows of absent runs are dropped.
    """
    metrics = [n for n, v in analysis.data_vars.items()
               if "mode" not in v.dims and n not in RUN_FIELDS and n not in ("ei", "kind")
               and set(v.dims) == set(RUN_DIMS)]
    ref = analysis[metrics[0]]
    per_run = [n for n in (*RUN_FIELDS, "kind") if n in analysis]
    table = xr.Dataset({n: analysis[n] for n in metrics}
                       | {n: analysis[n].broadcast_like(ref) for n in per_run})
    for g in range(analysis.sizes.get("group", 0) if "ei" in analysis else 0):
        table[f"ei_{g}"] = analysis.ei.isel(group=g, drop=True).broadcast_like(ref)
    df = table.transpose(*RUN_DIMS).to_dataframe().reset_index()
    df = df.dropna(how="all", subset=metrics)
    first = [c for c in _ID_COLUMNS if c in df]
    ei_cols = [c for c in df if c.startswith("ei_")]
    fields = [c for c in RUN_FIELDS if c in df and c != "run_id"]
    df = df[first + ei_cols + fields + metrics]
    units = {n: unit_label(analysis[n].attrs) for n in fields + metrics}
    return df.rename(columns={n: f"{n} [{u}]" for n, u in units.items() if u})
