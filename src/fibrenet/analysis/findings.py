"""The paper's findings as tests on an analysis dataset (``fibrenet findings``).

The paper prints no result values, only qualitative findings (docs/model.md
section 11).  Each finding is turned here into a criterion with a fixed
threshold, stated before any calibration run was looked at, and evaluated on
the output of ``fibrenet analyse`` (dims variant, amplitude, direction, seed).
A criterion is evaluated over every run it concerns, so one analysis file
gives one verdict per finding: reproduced (``True``), not reproduced
(``False``) or not evaluable with these runs (``None``, e.g. the seed-versus-
direction finding with one seed).

Variants are classified from the data, not from their names: a *single*
network has one bending stiffness for all subnetworks, a *double* network
several; a *hypothesised* variant (``kind`` "hypothesised") is paired with
the double network of the same EI per subnetwork on the same seed and
direction.  The smallest amplitude is the paper's 5% if it is below
`LARGE_AMPLITUDE`, the largest its 100% if it is at or above it; a finding
at an amplitude the analysis lacks is not evaluated (so an analysis of runs
at 100% only never reports a finding "at 5%").
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import pandas as pd
import xarray as xr

from .design import measured_variants, single_and_double

log = logging.getLogger(__name__)

__all__ = ["FINDINGS", "Finding", "evaluate", "findings_table", "per_run", "per_run_summary"]

#: I3/I1 below this at the small amplitude: linear (ellipses)
LINEAR_I3_I1 = 0.01
#: I3/I1 above this at the large amplitude: nonlinear
NONLINEAR_I3_I1 = 0.05
#: a mode n >= 2 below this fraction of |c_1| does not matter
MINOR_MODE = 0.05
#: a mode at or above this fraction of |c_1| is considerable
CONSIDERABLE_MODE = 0.02
#: mean stress |a_0/2| at or above this fraction of |c_1| is a large zero mode
LARGE_ZERO_MODE = 0.1
#: relative first-harmonic difference, double vs hypothesised, that counts as failure
SUPERPOSITION_FAILS = 0.02
#: transients at least this many cycles long count as the paper's long transients
LONG_TRANSIENT = 3
#: amplitudes below this stand for the paper's 5%, at or above it for its 100%
LARGE_AMPLITUDE = 0.5


def _amplitudes(analysis):
    """(small, large): the smallest amplitude if below `LARGE_AMPLITUDE`, the
    largest if at or above it; None where the analysis has no such amplitude."""
    amps = np.sort(analysis.amplitude.values.astype(float))
    small = amps[0] if amps.size and amps[0] < LARGE_AMPLITUDE else None
    large = amps[-1] if amps.size and amps[-1] >= LARGE_AMPLITUDE else None
    return small, large


@dataclass(frozen=True)
class Finding:
    """One finding of the paper and the criterion it is tested by."""

    key: str
    paper: str
    criterion: str


FINDINGS = (
    Finding("linear_at_5pc", "at 5% the Lissajous loops are ellipses (linear response)",
            f"every run at the smallest amplitude has I3/I1 < {LINEAR_I3_I1}; value: the "
            f"largest I3/I1"),
    Finding("mode1_at_5pc", "at 5% only mode 1 matters (Figs. 7, 10)",
            f"every run at the smallest amplitude has |c_n| < {MINOR_MODE} |c_1| for n = 2..5; "
            f"value: the largest max_n |c_n|/|c_1|"),
    Finding("viscous_single_at_5pc",
            "at 5% the single network's loop is a 'horizontal' ellipse: the first cosine "
            "(viscous) coefficient is the only large one (Figs. 3, 7)",
            "median over the runs of the stiffest single network of G''_1/G'_1 > 1; value: "
            "that median"),
    Finding("zero_mode_doubles_only", "the zero mode is large only for double networks "
            "(Figs. 7, 10; conclusions)",
            f"at the smallest amplitude the median |a_0/2| / |c_1| is >= {LARGE_ZERO_MODE} over "
            f"the double-network runs and < {LARGE_ZERO_MODE} over the single-network runs; "
            f"value: the two medians"),
    Finding("nonlinear_at_100pc", "at 100% the response is nonlinear",
            f"every run at the largest amplitude has I3/I1 > {NONLINEAR_I3_I1}; value: the "
            f"smallest I3/I1"),
    Finding("modes_0_to_5_at_100pc", "at 100% modes 0 to 5 are all considerable (Fig. 8)",
            f"median over the runs at the largest amplitude of min over n = 0..5 of "
            f"|c_n|/|c_1| (|a_0/2| for n = 0) >= {CONSIDERABLE_MODE}; value: that median"),
    Finding("double_peaks_at_100pc", "double peaks appear at 100%, also in a single "
             "network (Figs. 3, 5, 6)",
            "at the largest amplitude at least one single-network run and one double-network "
            "run have two or more prominent maxima or minima per half cycle in the last "
            "cycle; value: the fractions of single and double runs that do"),
    Finding("superposition_fails_at_5pc", "at 5% the double network is not the "
            "superposition of its two single networks (Fig. 5)",
            f"median over pairs (direction, seed) of |c_1(double) - c_1(hyp.)| / |c_1(hyp.)| "
            f">= {SUPERPOSITION_FAILS} at the smallest amplitude; value: that median"),
    Finding("superposition_holds_at_100pc", "at 100% the superposition nearly holds (Fig. 5)",
            f"the same median < {SUPERPOSITION_FAILS} at the largest amplitude and below half "
            f"of its value at the smallest; value: that median"),
    Finding("long_transients", "transients last about 10 cycles",
            f"median over the runs at the largest amplitude of the transient length (cycles "
            f"until per-cycle G'_1 stays within 1% of its last value) >= {LONG_TRANSIENT}; "
            f"value: that median (needs runs of at least {LONG_TRANSIENT + 1} cycles)"),
    Finding("seed_over_direction", "the curves vary with the seed more than with the flow "
            "direction (Figs. 8, 9)",
            "at the largest amplitude, for G'_1 of the stiffest single network, the variance "
            "over seeds (mean over directions) exceeds the variance over directions (mean "
            "over seeds); needs 2 or more seeds and directions; value: the two variances"),
)


def _classify(analysis: xr.Dataset):
    """Names of the single, double and hypothesised variants, the pairs
    (double, hypothesised) of equal EI per subnetwork, and the stiffest
    single network (`fibrenet.analysis.design`)."""
    names = [str(v) for v in analysis.variant.values]
    kind = (analysis["kind"].values.astype(str) if "kind" in analysis
            else np.full(len(names), "run"))
    hyps = [v for v, k in zip(names, kind) if k == "hypothesised"]
    if "ei" not in analysis:
        measured = [v for v, k in zip(names, kind) if k != "hypothesised"]
        return measured, [], [], (measured[0] if measured else None)
    singles, doubles = single_and_double(*measured_variants(analysis))
    ei = analysis["ei"].transpose("variant", ...).values
    index = {v: i for i, v in enumerate(names)}
    pairs = [(d, h) for d in doubles for h in hyps if np.allclose(ei[index[d]], ei[index[h]])]
    stiffest = max(singles, key=lambda v: float(np.max(ei[index[v]]))) if singles else None
    return singles, doubles, pairs, stiffest


def _values(da) -> np.ndarray:
    v = np.asarray(da.values, dtype=float).ravel()
    return v[np.isfinite(v)]


def _first_harmonic(analysis, variant, amp):
    a = analysis["a_n"].sel(variant=variant, amplitude=amp, mode=1)
    b = analysis["b_n"].sel(variant=variant, amplitude=amp, mode=1)
    return a + 1j * b


def _mode_ratios(analysis, variants, amp, modes):
    """|c_n| / |c_1| over the runs of ``variants`` at ``amp`` (|a_0/2| for n = 0):
    an array (runs, modes)."""
    sub = analysis.sel(variant=variants, amplitude=amp)
    c1 = sub["magnitude"].sel(mode=1)
    cols = []
    for n in modes:
        cn = abs(0.5 * sub["a_n"].sel(mode=0)) if n == 0 else sub["magnitude"].sel(mode=n)
        cols.append(np.asarray((cn / c1).values, dtype=float).ravel())
    out = np.column_stack(cols)
    return out[np.all(np.isfinite(out), axis=1)]


def _superposition_error(analysis, pairs, amp):
    errs = []
    for d, h in pairs:
        cd, ch = _first_harmonic(analysis, d, amp), _first_harmonic(analysis, h, amp)
        errs.append(_values(abs(cd - ch) / abs(ch)))
    errs = np.concatenate(errs) if errs else np.zeros(0)
    return float(np.median(errs)) if errs.size else np.nan


def evaluate(analysis: xr.Dataset) -> pd.DataFrame:
    """Every finding of :data:`FINDINGS` on one analysis dataset.

    Returns
    -------
    pandas.DataFrame
        One row per finding: ``finding``, ``reproduced`` (True, False or
        None), ``value`` (the number the verdict rests on, as text),
        ``paper`` and ``criterion``.
    """
    for name in ("I3_I1", "a_n", "b_n", "magnitude", "G1_storage", "G1_loss"):
        if name not in analysis:
            raise ValueError(f"analysis dataset lacks {name!r} (is it the output of "
                             f"fibrenet analyse?)")
    singles, doubles, pairs, stiffest = _classify(analysis)
    runs = singles + doubles
    small, large = _amplitudes(analysis)
    res = {}

    if small is not None:
        i31 = _values(analysis["I3_I1"].sel(variant=runs, amplitude=small))
        res["linear_at_5pc"] = ((bool(np.all(i31 < LINEAR_I3_I1)), f"{i31.max():.4f}")
                                if i31.size else (None, "no runs"))
        r = _mode_ratios(analysis, runs, small, range(2, 6))
        res["mode1_at_5pc"] = ((bool(np.all(r < MINOR_MODE)), f"{r.max():.4f}")
                               if r.size else (None, "no runs"))
        if stiffest is not None and "loss_ratio" in analysis:
            lr = _values(analysis["loss_ratio"].sel(variant=stiffest, amplitude=small))
            med = float(np.median(lr)) if lr.size else np.nan
            res["viscous_single_at_5pc"] = (bool(med > 1) if lr.size else None, f"{med:.3f}")
        else:
            res["viscous_single_at_5pc"] = (None, "no single network")
        if singles and doubles:
            zs = float(np.median(_mode_ratios(analysis, singles, small, [0])))
            zd = float(np.median(_mode_ratios(analysis, doubles, small, [0])))
            res["zero_mode_doubles_only"] = (
                bool(zd >= LARGE_ZERO_MODE and zs < LARGE_ZERO_MODE),
                f"doubles {zd:.3f}, singles {zs:.3f}")
        else:
            res["zero_mode_doubles_only"] = (None, "needs single and double networks")
    else:
        for key in ("linear_at_5pc", "mode1_at_5pc", "viscous_single_at_5pc",
                    "zero_mode_doubles_only"):
            res[key] = (None, f"no amplitude below {LARGE_AMPLITUDE:g}")
    if large is not None:
        i31 = _values(analysis["I3_I1"].sel(variant=runs, amplitude=large))
        res["nonlinear_at_100pc"] = (bool(np.all(i31 > NONLINEAR_I3_I1)), f"{i31.min():.4f}")
        r = _mode_ratios(analysis, runs, large, range(0, 6))
        med = float(np.median(r.min(axis=1))) if r.size else np.nan
        res["modes_0_to_5_at_100pc"] = (bool(med >= CONSIDERABLE_MODE), f"{med:.4f}")
        if "double_peak" in analysis and singles and doubles:
            fs = _values(analysis["double_peak"].sel(variant=singles, amplitude=large))
            fd = _values(analysis["double_peak"].sel(variant=doubles, amplitude=large))
            fs, fd = fs[fs >= 0], fd[fd >= 0]
            res["double_peaks_at_100pc"] = (bool(np.any(fs == 1) and np.any(fd == 1)),
                                            f"singles {np.mean(fs == 1):.2f}, doubles "
                                            f"{np.mean(fd == 1):.2f}")
        else:
            res["double_peaks_at_100pc"] = (None, "needs single and double networks")
    else:
        for key in ("nonlinear_at_100pc", "modes_0_to_5_at_100pc", "double_peaks_at_100pc"):
            res[key] = (None, f"no amplitude of {LARGE_AMPLITUDE:g} or more")
    if not pairs:
        res["superposition_fails_at_5pc"] = (None, "no double network with its superposition")
        res["superposition_holds_at_100pc"] = (None, "no double network with its superposition")
    else:
        e_small = _superposition_error(analysis, pairs, small) if small is not None else None
        res["superposition_fails_at_5pc"] = (
            (bool(e_small >= SUPERPOSITION_FAILS), f"{e_small:.4f}") if e_small is not None
            else (None, f"no amplitude below {LARGE_AMPLITUDE:g}"))
        if small is not None and large is not None:
            e_large = _superposition_error(analysis, pairs, large)
            res["superposition_holds_at_100pc"] = (
                bool(e_large < SUPERPOSITION_FAILS and e_large < 0.5 * e_small),
                f"{e_large:.4f}")
        else:
            res["superposition_holds_at_100pc"] = (None, "needs both amplitudes")
    cycles = float(np.nanmax(analysis["cycles"].values)) if "cycles" in analysis else np.nan
    if large is None:
        res["long_transients"] = (None, f"no amplitude of {LARGE_AMPLITUDE:g} or more")
    elif "transient_cycles" in analysis and runs and not cycles < LONG_TRANSIENT + 1:
        tc = _values(analysis["transient_cycles"].sel(variant=runs, amplitude=large))
        tc = tc[tc >= 0]
        med = float(np.median(tc)) if tc.size else np.nan
        res["long_transients"] = (bool(med >= LONG_TRANSIENT) if tc.size else None,
                                  f"{med:g} cycles")
    else:
        res["long_transients"] = (None, f"runs of {cycles:g} cycles")
    if (large is not None and stiffest is not None and analysis.sizes["seed"] >= 2
            and analysis.sizes["direction"] >= 2):
        g = analysis["G1_storage"].sel(variant=stiffest, amplitude=large)
        v_seed = float(g.var("seed", ddof=1).mean("direction"))
        v_dir = float(g.var("direction", ddof=1).mean("seed"))
        res["seed_over_direction"] = (
            bool(v_seed > v_dir) if np.isfinite(v_seed) and np.isfinite(v_dir) else None,
            f"seeds {v_seed:.4g}, directions {v_dir:.4g}")
    else:
        res["seed_over_direction"] = (None, "needs 2 or more seeds and directions")
    rows = [{"finding": f.key, "reproduced": res[f.key][0], "value": res[f.key][1],
             "paper": f.paper, "criterion": f.criterion} for f in FINDINGS]
    return pd.DataFrame(rows)


def findings_table(analyses: dict) -> pd.DataFrame:
    """:func:`evaluate` over several analyses: one row per label.

    Parameters
    ----------
    analyses : dict
        label -> analysis dataset (e.g. one per calibration point).

    Returns
    -------
    pandas.DataFrame
        Index the labels; per finding a column ``<key>`` (True, False or
        None) and ``<key>_value``; ``reproduced`` (the count of True) and
        ``evaluated`` (the count of True or False); ``links_per_fibre``
        and ``coordination`` (means over seeds) when the analysis carries
        the network's connectivity.
    """
    rows = {}
    for label, ds in analyses.items():
        ev = evaluate(ds)
        row = {}
        for _, r in ev.iterrows():
            row[r.finding] = r.reproduced
            row[f"{r.finding}_value"] = r.value
        row["reproduced"] = int(sum(v is True for v in ev.reproduced))
        row["evaluated"] = int(sum(v is not None for v in ev.reproduced))
        for name in ("network_links_per_fibre", "network_coordination"):
            if name in ds:
                row[name.removeprefix("network_")] = float(ds[name].mean())
        rows[label] = row
        log.info("%s: %d of %d evaluable findings reproduced (%s)", label, row["reproduced"],
                 row["evaluated"], ", ".join(f"{k} {'yes' if v else 'no'}"
                                             for k, v in zip(ev.finding, ev.reproduced)
                                             if v is not None))
    return pd.DataFrame.from_dict(rows, orient="index")


def per_run(analysis: xr.Dataset) -> pd.DataFrame:
    """The per-run part of each finding: for every run a criterion concerns,
    the run's value and whether that run alone meets the threshold.

    :func:`evaluate` gives one verdict per finding over all runs (every run,
    or a median); this table shows how many runs carry it.  Findings that
    compare groups of runs (the zero mode of doubles against singles, seed
    against direction) have no per-run form and are left out; the
    superposition findings appear per pair (direction, seed).

    Returns
    -------
    pandas.DataFrame
        One row per (finding, run): ``finding``, ``variant``, ``amplitude``,
        ``direction``, ``seed``, ``value`` and ``meets`` (bool).
    """
    singles, doubles, pairs, stiffest = _classify(analysis)
    runs = singles + doubles
    small, large = _amplitudes(analysis)
    rows = []

    def add(key, da, test):
        da = da.transpose("variant", "direction", "seed") if "variant" in da.dims else da
        for v in da.variant.values:
            for d in da.direction.values:
                for sd in da.seed.values:
                    x = float(da.sel(variant=v, direction=d, seed=sd))
                    if np.isfinite(x):
                        rows.append({"finding": key, "variant": str(v),
                                     "amplitude": float(da.amplitude), "direction": str(d),
                                     "seed": int(sd), "value": x, "meets": bool(test(x))})

    if small is not None:
        sub = analysis.sel(amplitude=small, variant=runs)
        add("linear_at_5pc", sub["I3_I1"], lambda x: x < LINEAR_I3_I1)
        higher = xr.concat([sub["magnitude"].sel(mode=n) for n in range(2, 6)], "n").max("n")
        add("mode1_at_5pc", higher / sub["magnitude"].sel(mode=1), lambda x: x < MINOR_MODE)
        if stiffest is not None and "loss_ratio" in analysis:
            add("viscous_single_at_5pc",
                analysis["loss_ratio"].sel(amplitude=small, variant=[stiffest]),
                lambda x: x > 1)
    if large is not None:
        big = analysis.sel(amplitude=large, variant=runs)
        add("nonlinear_at_100pc", big["I3_I1"], lambda x: x > NONLINEAR_I3_I1)
        c1 = big["magnitude"].sel(mode=1)
        ratios = [abs(0.5 * big["a_n"].sel(mode=0)) / c1] + [
            big["magnitude"].sel(mode=n) / c1 for n in range(2, 6)]
        add("modes_0_to_5_at_100pc", xr.concat(ratios, "n").min("n"),
            lambda x: x >= CONSIDERABLE_MODE)
        if "double_peak" in analysis:
            dp = big["double_peak"].where(big["double_peak"] >= 0)
            add("double_peaks_at_100pc", dp, lambda x: x == 1)
        cycles = (float(np.nanmax(analysis["cycles"].values)) if "cycles" in analysis
                  else np.nan)
        if "transient_cycles" in analysis and not cycles < LONG_TRANSIENT + 1:
            tc = big["transient_cycles"].where(big["transient_cycles"] >= 0)
            add("long_transients", tc, lambda x: x >= LONG_TRANSIENT)
    for d, h in pairs:
        for amp, key, test in ((small, "superposition_fails_at_5pc",
                                lambda x: x >= SUPERPOSITION_FAILS),
                               (large, "superposition_holds_at_100pc",
                                lambda x: x < SUPERPOSITION_FAILS)):
            if amp is None:
                continue
            cd, ch = _first_harmonic(analysis, d, amp), _first_harmonic(analysis, h, amp)
            err = (abs(cd - ch) / abs(ch)).drop_vars("variant", errors="ignore")
            add(key, err.expand_dims(variant=[d]), test)
    out = pd.DataFrame(rows, columns=["finding", "variant", "amplitude", "direction", "seed",
                                      "value", "meets"])
    for key, g in out.groupby("finding", sort=False):
        log.info("%s: %d of %d runs meet the threshold", key, int(g.meets.sum()), len(g))
    return out


def per_run_summary(table: pd.DataFrame) -> pd.DataFrame:
    """:func:`per_run` counted: per finding the runs that meet its threshold,
    of how many, and the smallest, median and largest value."""
    g = table.groupby("finding", sort=False)
    out = pd.DataFrame({"runs_meeting": g["meets"].sum().astype(int), "runs": g.size(),
                        "min": g["value"].min(), "median": g["value"].median(),
                        "max": g["value"].max()})
    return out.reindex([f.key for f in FINDINGS if f.key in out.index])
