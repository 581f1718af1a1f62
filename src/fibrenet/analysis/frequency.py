"""Frequency sweep: first-harmonic moduli of one network against the shear frequency.

Runs of ``fibrenet shear`` at different frequencies ``f`` have different time
axes (a cycle lasts ``1/f`` time units), so ``fibrenet collect`` cannot stack
them.  :func:`frequency_sweep` analyses each run on its own time axis, with
its own frequency, and returns one dataset with dims (frequency, amplitude):
``G1_storage`` and ``G1_loss`` (``G'_1 = b_1``, ``G''_1 = a_1`` of
``sigma/gamma_0`` over the last ``n_cycles`` cycles,
:func:`fibrenet.analysis.rheology.fourier_coefficients`), ``I3_I1``
(:func:`fibrenet.analysis.rheology.laos_metrics`) and ``mean_stress`` (``a_0/2``).
All runs must be of one variant, seed and flow direction.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import xarray as xr

from .rheology import fourier_coefficients, laos_metrics
from ..io import read_dataset
from ..provenance import provenance
from ..units import scaled, to_cf

__all__ = ["frequency_sweep", "RUN_LABELS"]

log = logging.getLogger(__name__)

#: run-file attributes that every run of one sweep must share
RUN_LABELS = ("variant", "seed", "direction")
#: run-file attributes each run must have
REQUIRED = RUN_LABELS + ("amplitude", "frequency")

_NORM = "of sigma/gamma_0"
_VARIABLES = {
    "G1_storage": f"first-harmonic storage modulus G'_1 = b_1 {_NORM}",
    "G1_loss": f"first-harmonic loss modulus G''_1 = a_1 {_NORM}",
    "I3_I1": "third to first harmonic magnitude |G*_3|/|G*_1|",
    "mean_stress": f"cycle mean a_0 / 2 over the analysed cycles {_NORM}",
}


def _read_run(path: Path) -> xr.Dataset:
    ds = read_dataset(path, "runs")
    missing = [k for k in REQUIRED if k not in ds.attrs]
    if missing:
        raise ValueError(f"runs: {path} lacks attribute(s) {', '.join(missing)} "
                         f"(a run file of fibrenet shear --variant on a seeded network)")
    if "shear_stress" not in ds.data_vars or "time" not in ds["shear_stress"].dims:
        raise ValueError(f"runs: {path} has no shear_stress(time) variable")
    return ds


def frequency_sweep(paths, n_cycles: int = 3, n_harmonics: int = 5) -> xr.Dataset:
    """First-harmonic moduli of runs at several frequencies and amplitudes.

    Parameters
    ----------
    paths : sequence of path
        Output files of ``fibrenet shear`` (attributes variant, seed,
        direction, amplitude, frequency), one per (frequency, amplitude), all
        of one variant, seed and direction.
    n_cycles : int, default 3
        Trailing full cycles analysed in every run (each run must hold them).
    n_harmonics : int, default 5
        Odd harmonics of :func:`fibrenet.analysis.rheology.laos_metrics`.

    Returns
    -------
    xarray.Dataset
        ``G1_storage``, ``G1_loss``, ``I3_I1``, ``mean_stress``, ``dt`` and
        ``run_id`` with dims (frequency, amplitude), NaN (empty string) where
        a combination is absent; attributes variant, seed, direction,
        n_cycles, CF conventions and provenance.  Moduli are in the stress
        unit ``mu f_ref`` (``units = "1"``, ``stress_scale = "mu f"``), the
        frequency in units of ``f_ref``.

    Raises
    ------
    ValueError
        No runs, a missing or unreadable file, a missing attribute, runs of
        different variants, seeds or directions, two runs of the same
        (frequency, amplitude), or a run shorter than ``n_cycles`` cycles or
        not sampled a whole number of times per period.
    """
    if isinstance(n_cycles, bool) or not isinstance(n_cycles, (int, np.integer)) \
            or n_cycles < 1:
        raise ValueError(f"cycles must be an integer >= 1, got {n_cycles!r}")
    paths = [Path(p) for p in paths]
    if not paths:
        raise ValueError("runs: no run files given")
    results, labels, first = {}, None, None
    for p in paths:
        ds = _read_run(p)
        these = {k: str(ds.attrs[k]) for k in RUN_LABELS}
        if labels is None:
            labels, first = these, p
        elif these != labels:
            diff = ", ".join(f"{k} {these[k]!r} (not {labels[k]!r})" for k in RUN_LABELS
                             if these[k] != labels[k])
            raise ValueError(f"runs: {p} has {diff} of {first}; a frequency sweep is "
                             f"of one variant, seed and direction")
        freq, amp = float(ds.attrs["frequency"]), float(ds.attrs["amplitude"])
        if not (np.isfinite(freq) and freq > 0 and np.isfinite(amp) and amp > 0):
            raise ValueError(f"runs: {p} has frequency {freq!r} and amplitude {amp!r}; "
                             f"both must be positive")
        key = (freq, amp)
        if key in results:
            raise ValueError(f"runs: {p} duplicates the run at frequency {freq:g}, "
                             f"amplitude {amp:g} of {results[key]['path']}")
        time = np.asarray(ds["time"].values, dtype=float)
        stress = np.asarray(ds["shear_stress"].values, dtype=float)
        try:
            fc = fourier_coefficients(time, stress, amp, freq, n_cycles, n_modes=1)
            laos = laos_metrics(time, stress, amp, freq, n_cycles, n_harmonics)
        except ValueError as exc:
            raise ValueError(f"runs: {p} (frequency {freq:g}): {exc}") from None
        cfg = json.loads(ds.attrs.get("config", "{}"))
        results[key] = {"path": p, "G1_storage": float(fc.b[1]), "G1_loss": float(fc.a[1]),
                        "I3_I1": float(laos.I3_I1), "mean_stress": 0.5 * float(fc.a[0]),
                        "dt": float(cfg.get("dt", np.nan)),
                        "run_id": str(ds.attrs.get("run_id", ""))}
    frequencies = sorted({k[0] for k in results})
    amplitudes = sorted({k[1] for k in results})
    shape = (len(frequencies), len(amplitudes))
    data = {name: np.full(shape, np.nan) for name in (*_VARIABLES, "dt")}
    run_id = np.full(shape, "", dtype=object)
    for (f, a), res in results.items():
        idx = (frequencies.index(f), amplitudes.index(a))
        for name in data:
            data[name][idx] = res[name]
        run_id[idx] = res["run_id"]
    dims = ("frequency", "amplitude")
    out = xr.Dataset(coords={
        "frequency": ("frequency", frequencies,
                      {"long_name": "shear frequency f", **scaled("f")}),
        "amplitude": ("amplitude", amplitudes,
                      {"long_name": "strain amplitude gamma_0", "units": "1"}),
    })
    for name, long_name in _VARIABLES.items():
        units = {"units": "1"} if name == "I3_I1" else scaled("mu f")
        out[name] = (dims, data[name], {"long_name": long_name, **units})
    out["dt"] = (dims, data["dt"], {"long_name": "time step of the run", **scaled("1/f")})
    out["run_id"] = (dims, run_id, {"long_name": "run id (hash of network and shear "
                                                 "configuration)"})
    out = to_cf(out)
    out.attrs.update(provenance(config={"runs": [str(p) for p in paths],
                                        "n_cycles": int(n_cycles),
                                        "n_harmonics": int(n_harmonics)}))
    out.attrs.update({"title": "fibrenet frequency sweep", "n_cycles": int(n_cycles),
                      "variant": labels["variant"], "seed": int(labels["seed"]),
                      "direction": labels["direction"]})
    log.info("frequency sweep of %s, seed %s, flow %s: %d runs (%d frequencies x "
             "%d amplitudes), last %d cycles", labels["variant"], labels["seed"],
             labels["direction"], len(results), len(frequencies), len(amplitudes), n_cycles)
    return out
