"""Stack shear runs into one dataset and analyse it (``fibrenet collect``/``analyse``).

``collect_runs`` reads the per-run files of ``fibrenet shear`` and returns one
dataset with dims (variant, amplitude, direction, seed, time, ...), the
stress rotated into the flow / gradient / vorticity frame of each run so
that runs in x, y and z are directly comparable, and the initial networks.
``analyse_collection`` adds the paper's "hypothesised" double networks and
applies ``fibrenet.analysis`` to every run.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from .analysis import (analyse_run, hypothesised_double, normal_stress_harmonics,
                       signature_metrics, subnetwork_signatures)
from .connectivity import connectivity
from .provenance import provenance
from .shear import DIRECTION_PERMUTATION, SHEAR_MECHANISMS
from .variance import variance_decomposition

__all__ = ["collect_runs", "analyse_collection", "metrics_table", "HYPOTHESISED"]

log = logging.getLogger(__name__)

#: the paper's superpositions: name -> (single variant a, single variant b)
HYPOTHESISED = {"hypothesised_10_2": ("single_lp10", "single_lp2"),
                "hypothesised_10_5": ("single_lp10", "single_lp5")}
FRAME = ["f", "g", "v"]


def _run_key(ds: xr.Dataset, path) -> tuple:
    missing = [k for k in ("variant", "amplitude", "direction", "seed") if k not in ds.attrs]
    if missing:
        raise ValueError(f"{path}: run file lacks attribute(s) {', '.join(missing)} "
                         f"(run fibrenet shear with --variant, on a seeded network)")
    return (str(ds.attrs["variant"]), float(ds.attrs["amplitude"]), str(ds.attrs["direction"]),
            int(ds.attrs["seed"]))


def collect_runs(paths) -> xr.Dataset:
    """Stack shear-run files into one dataset.

    Parameters
    ----------
    paths : sequence of path
        Output files of ``fibrenet shear`` (each with attributes variant,
        amplitude, direction, seed); all must share one time axis.

    Returns
    -------
    xarray.Dataset
        ``shear_stress`` (variant, amplitude, direction, seed, time);
        ``stress`` (..., time, group, mechanism, i, j) in the flow (f),
        gradient (g), vorticity (v) frame; ``strain`` (amplitude, time);
        ``network_positions`` (seed, fibre, node, xyz) and
        ``network_groups`` (seed, fibre).  Absent combinations are NaN.
    """
    paths = [Path(p) for p in paths]
    if not paths:
        raise ValueError("runs: no run files given")
    runs = {}
    time = None
    for p in paths:
        if not p.exists():
            raise ValueError(f"runs: {p} does not exist")
        with xr.open_dataset(p) as ds:
            ds = ds.load()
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
    stress = np.full(shape + (n_groups, len(SHEAR_MECHANISMS), 3, 3), np.nan)
    networks = {}
    for (v, a, d, s), ds in runs.items():
        idx = (variants.index(v), amplitudes.index(a), directions.index(d), seeds.index(s))
        shear[idx] = ds.shear_stress.values
        perm = list(DIRECTION_PERMUTATION[d])
        lab = ds.stress.transpose("time", "group", "mechanism", "row", "col").values
        # flow frame: fgv[a, b] = lab[P[a], P[b]]
        stress[idx][:, :lab.shape[1]] = lab[..., perm, :][..., perm]
        networks.setdefault(s, ds.attrs.get("network_file"))
    strain = np.stack([a * np.sin(2 * np.pi * float(next(iter(runs.values())).attrs["frequency"])
                                  * time) for a in amplitudes])
    out = xr.Dataset(
        {
            "shear_stress": (("variant", "amplitude", "direction", "seed", "time"), shear,
                             {"long_name": "shear stress sigma[flow, gradient]",
                              "units": "mu f"}),
            "stress": (("variant", "amplitude", "direction", "seed", "time", "group",
                        "mechanism", "i", "j"), stress,
                       {"long_name": "network stress by subnetwork and mechanism in the "
                                     "flow (f), gradient (g), vorticity (v) frame",
                        "units": "mu f"}),
            "strain": (("amplitude", "time"), strain,
                       {"long_name": "shear strain g(t)", "units": "1"}),
        },
        coords={"variant": np.array(variants, dtype=object), "amplitude": ("amplitude", amplitudes,
                                                   {"long_name": "strain amplitude gamma_0",
                                                    "units": "1"}),
                "direction": directions, "seed": seeds,
                "time": ("time", time, {"long_name": "time", "units": "1/f"}),
                "group": np.arange(n_groups), "mechanism": list(SHEAR_MECHANISMS),
                "i": FRAME, "j": FRAME},
    )
    out = out.merge(_network_arrays(networks, seeds))
    some = next(iter(runs.values()))
    out.attrs.update(provenance(config={"runs": [str(p) for p in paths]}))
    out.attrs.update({"title": "fibrenet shear runs", "frequency": float(some.attrs["frequency"]),
                      "box": float(some.attrs.get("box", np.nan)),
                      "run_git_revision": str(some.attrs.get("git_revision", "unknown"))})
    return out


def _network_arrays(networks: dict, seeds: list) -> xr.Dataset:
    """Initial network positions and labels per seed (NaN where the file is gone)."""
    from .network import Network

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
                                                        "network (fibrenet.connectivity)",
                                            "units": "1"}) for name, v in conn.items()},
        "network_positions": (("seed", "fibre", "node", "xyz"), pos,
                              {"long_name": "initial network node positions (unwrapped)",
                               "units": "l"}),
        "network_groups": (("seed", "fibre"), grp,
                           {"long_name": "subnetwork label (-1: no fibre)", "units": "1"}),
    }, coords={"seed": seeds, "xyz": ["x", "y", "z"]})


def analyse_collection(runs: xr.Dataset, n_cycles: int = 5, n_modes: int = 10) -> xr.Dataset:
    """Fourier and LAOS analysis of every run, plus the hypothesised doubles.

    Uses the last ``n_cycles`` full cycles (fewer if the runs are shorter,
    recorded in the ``n_cycles`` attribute).  Adds variants
    ``hypothesised_10_2`` and ``hypothesised_10_5`` =
    (sigma_single_a + sigma_single_b) / 2 on the same seed, direction and
    amplitude, when both singles are present.  N1 and N2 are the means of
    sigma_ff - sigma_gg and sigma_gg - sigma_vv over the analysed cycles.
    """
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
    # object dtype: concatenating fixed-width '<U11' labels would truncate
    # 'hypothesised_10_2' (seen in a test)
    runs = runs.assign_coords(variant=np.array(runs.variant.values, dtype=object))
    shear = runs.shear_stress
    total = runs.stress.sum(("group", "mechanism"), skipna=False)
    by_group = runs.stress.sel(i="f", j="g", drop=True).sum("mechanism", skipna=False)
    extra_s, extra_t, extra_g = [], [], []
    for name, (a, b) in HYPOTHESISED.items():
        if a in runs.variant.values and b in runs.variant.values:
            extra_s.append(hypothesised_double(shear.sel(variant=a), shear.sel(variant=b))
                           .expand_dims(variant=[name]))
            extra_t.append(hypothesised_double(total.sel(variant=a), total.sel(variant=b))
                           .expand_dims(variant=[name]))
            extra_g.append(hypothesised_double(by_group.sel(variant=a),
                                               by_group.sel(variant=b))
                           .expand_dims(variant=[name]))
    if extra_s:
        shear = xr.concat([shear] + extra_s, dim="variant")
        total = xr.concat([total] + extra_t, dim="variant")
        by_group = xr.concat([by_group] + extra_g, dim="variant")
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
        units="mu f")
    out["N2"] = n2.drop_vars(["i", "j"], errors="ignore").assign_attrs(
        long_name="second normal stress difference sigma_gg - sigma_vv, cycle mean",
        units="mu f")
    tensor = total.transpose(..., "time", "i", "j")
    for name, fc in zip(("N1", "N2"), normal_stress_harmonics(None, tensor, freq, use, 2)):
        out[f"{name}_harmonic2"] = (tensor.dims[:-3], fc.magnitude[..., 2], {
            "long_name": f"{name}: amplitude of its second harmonic (not normalised)",
            "units": "mu f"})
    out = out.merge(variance_decomposition(out))
    out = out.transpose("variant", "amplitude", "direction", "seed", ...)
    out.attrs.update(provenance(config={"n_cycles": use, "n_modes": n_modes}))
    out.attrs.update({"title": "fibrenet analysis", "n_cycles": use, "frequency": freq})
    return out


def metrics_table(analysis: xr.Dataset) -> pd.DataFrame:
    """Tidy table of the scalar metrics: one row per (variant, amplitude, direction, seed)."""
    scalars = [n for n, v in analysis.data_vars.items()
               if set(v.dims) <= {"variant", "amplitude", "direction", "seed"}]
    df = analysis[scalars].to_dataframe().reset_index()
    return df.dropna(how="all", subset=scalars)
