"""The paper's findings as criteria (fibrenet.analysis.findings) on synthetic analyses
with known verdicts."""

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from fibrenet.analysis import findings
from fibrenet.cli import main

VARIANTS = ["single_lp10", "single_lp2", "double_10_2", "hypothesised_10_2"]
EI = {"single_lp10": [6.557, 6.557], "single_lp2": [1.311, 1.311],
      "double_10_2": [6.557, 1.311], "hypothesised_10_2": [6.557, 1.311]}
KIND = {"hypothesised_10_2": "hypothesised"}


def paper_like(n_seeds=2, n_dirs=2, names=None):
    """An analysis in which every finding of the paper holds by construction."""
    names = names or VARIANTS
    amps = [0.05, 1.0]
    dirs = ["x", "y", "z"][:n_dirs]
    seeds = list(range(1, n_seeds + 1))
    shape = (4, 2, n_dirs, n_seeds)
    modes = np.arange(6)
    rng = np.random.default_rng(0)
    # c_1 = a_1 + i b_1: viscous single at 5% (a_1 > b_1); at 100% every mode 3% of c_1
    a = np.zeros(shape + (6,))
    b = np.zeros(shape + (6,))
    a[..., 1] = 10.0
    b[..., 1] = 5.0
    a[:, 0, ..., 2:] = 0.01        # small amplitude: modes 2..5 at 0.1% of |c_1|
    a[:, 1, ..., :] = 0.4          # large: |c_n| = 0.4 (a_0/2 = 0.2 -> 1.8% ... set below)
    a[:, 1, ..., 0] = 0.8          # a_0 / 2 = 0.4, 3.6% of |c_1|
    a[:, 1, ..., 1] = 10.0
    # zero mode at 5%: large for the double and its superposition, small for singles
    a[:, 0, ..., 0] = 0.1
    a[2:, 0, ..., 0] = 4.0
    # superposition: double differs by 10% at 5% strain, by 0.5% at 100%
    a[2, 0, ..., 1] *= 1.1
    a[2, 1, ..., 1] *= 1.005
    mag = np.hypot(a, b)
    mag[..., 0] = np.abs(a[..., 0])
    g1 = b[..., 1].copy()
    # seed spread larger than direction spread (stiffest single, large amplitude)
    g1[0, 1] = 5.0 + 2.0 * np.arange(n_seeds)[None, :] + 0.01 * np.arange(n_dirs)[:, None]
    i31 = np.where(np.arange(2)[None, :, None, None] == 0, 0.002, 0.2) * np.ones(shape)
    ds = xr.Dataset(
        {"a_n": (("variant", "amplitude", "direction", "seed", "mode"), a),
         "b_n": (("variant", "amplitude", "direction", "seed", "mode"), b),
         "magnitude": (("variant", "amplitude", "direction", "seed", "mode"), mag),
         "G1_storage": (("variant", "amplitude", "direction", "seed"), g1),
         "G1_loss": (("variant", "amplitude", "direction", "seed"), a[..., 1]),
         "loss_ratio": (("variant", "amplitude", "direction", "seed"), a[..., 1] / b[..., 1]),
         "I3_I1": (("variant", "amplitude", "direction", "seed"), i31),
         "double_peak": (("variant", "amplitude", "direction", "seed"),
                         np.where(np.arange(2)[None, :, None, None] == 1, 1, 0)
                         * np.ones(shape, dtype=np.int64)),
         "transient_cycles": (("variant", "amplitude", "direction", "seed"),
                              np.full(shape, 4)),
         "cycles": (("variant",), np.full(4, 6.0)),
         "ei": (("variant", "group"), np.array([EI[v] for v in VARIANTS])),
         "kind": (("variant",), np.array([KIND.get(v, "run") for v in VARIANTS], dtype=object)),
         "network_links_per_fibre": (("seed",), rng.uniform(1, 2, n_seeds))},
        coords={"variant": names, "amplitude": amps, "direction": dirs, "seed": seeds,
                "mode": modes})
    return ds


def verdicts(ds):
    ev = findings.evaluate(ds)
    return dict(zip(ev.finding, ev.reproduced))


def test_every_finding_holds_on_a_paper_like_analysis():
    v = verdicts(paper_like())
    assert v == {f.key: True for f in findings.FINDINGS}


def test_variants_are_classified_from_the_data_not_their_names():
    v = verdicts(paper_like(names=["a", "b", "c", "d"]))
    assert all(v.values())


def _set(name, index, value):
    """Change one variable of the paper-like analysis in place, by position:
    variant (0 single l_p 10, 1 single l_p 2, 2 double, 3 hypothesised),
    amplitude (0: 5%, 1: 100%), direction, seed[, mode]."""
    def change(ds):
        ds[name].values[index] = value
    return change


@pytest.mark.parametrize("change, key", [
    (_set("I3_I1", (1, 0, 0, 0), 0.011), "linear_at_5pc"),
    (_set("magnitude", (2, 0, 0, 0, 3), 0.06 * np.hypot(11, 5)), "mode1_at_5pc"),
    (_set("loss_ratio", (0, 0), 0.99), "viscous_single_at_5pc"),
    (_set("a_n", (slice(0, 2), 0, slice(None), slice(None), 0), 2.3), "zero_mode_doubles_only"),
    (_set("a_n", (slice(2, 4), 0, slice(None), slice(None), 0), 2.2), "zero_mode_doubles_only"),
    (_set("I3_I1", (2, 1, 1, 1), 0.049), "nonlinear_at_100pc"),
    (_set("magnitude", (slice(None), 1, slice(None), slice(None), 4), 0.19),
     "modes_0_to_5_at_100pc"),
    (_set("double_peak", (slice(0, 2), 1), 0), "double_peaks_at_100pc"),
    (_set("double_peak", (2, 1), 0), "double_peaks_at_100pc"),
    (_set("a_n", (2, 0, slice(None), slice(None), 1), 10.2), "superposition_fails_at_5pc"),
    (_set("a_n", (2, 1, slice(None), slice(None), 1), 10.3), "superposition_holds_at_100pc"),
    (_set("transient_cycles", (slice(None), 1), 2), "long_transients"),
    (_set("G1_storage", (0, 1), np.array([[5.0, 5.0], [9.0, 9.0]])), "seed_over_direction"),
])
def test_each_criterion_fails_just_past_its_threshold(change, key):
    ds = paper_like()
    change(ds)
    v = verdicts(ds)
    assert v[key] is False
    assert all(v[k] for k in v if k != key), {k: x for k, x in v.items() if not x}


def test_findings_that_need_more_runs_are_not_evaluated():
    v = verdicts(paper_like(n_seeds=1, n_dirs=1))
    assert v["seed_over_direction"] is None
    short = paper_like()
    short["cycles"][:] = 3.0
    assert verdicts(short)["long_transients"] is None
    one_amp = paper_like().sel(amplitude=[0.05])
    v = verdicts(one_amp)
    assert v["nonlinear_at_100pc"] is None and v["superposition_holds_at_100pc"] is None
    # runs at 100% only: the findings at 5% are not evaluated on them
    large_only = paper_like().sel(amplitude=[1.0])
    v = verdicts(large_only)
    for key in ("linear_at_5pc", "mode1_at_5pc", "viscous_single_at_5pc",
                "zero_mode_doubles_only", "superposition_fails_at_5pc",
                "superposition_holds_at_100pc"):
        assert v[key] is None, key
    assert v["nonlinear_at_100pc"] is True and v["long_transients"] is True
    assert v["seed_over_direction"] is True
    t = findings.per_run(large_only)
    assert set(t.amplitude) == {1.0}
    assert not {"linear_at_5pc", "superposition_fails_at_5pc"} & set(t.finding)
    assert "superposition_holds_at_100pc" in set(t.finding)
    no_double = paper_like().sel(variant=["single_lp10", "single_lp2"])
    v = verdicts(no_double)
    assert v["superposition_fails_at_5pc"] is None and v["zero_mode_doubles_only"] is None


def test_table_counts_and_cli(tmp_path):
    good, bad = paper_like(), paper_like()
    bad["I3_I1"][:] = 0.02
    table = findings.findings_table({"good": good, "bad": bad})
    assert table.loc["good", "reproduced"] == 11 and table.loc["good", "evaluated"] == 11
    assert table.loc["bad", "linear_at_5pc"] is False or table.loc["bad", "linear_at_5pc"] == False  # noqa: E712
    assert table.loc["bad", "nonlinear_at_100pc"] == False  # noqa: E712
    assert table.loc["bad", "reproduced"] == 9
    paths = []
    for name, ds in (("good", good), ("bad", bad)):
        paths.append(tmp_path / f"{name}.nc")
        ds.to_netcdf(paths[-1])
    out = tmp_path / "findings.csv"
    png = tmp_path / "findings.png"
    assert main(["findings", *map(str, paths), "--labels", "good", "bad", "--out", str(out),
                 "--figure", str(png)]) == 0
    back = pd.read_csv(out, index_col="label")
    assert list(back.index) == ["good", "bad"] and back.loc["bad", "reproduced"] == 9
    assert png.stat().st_size > 1000
    runs = tmp_path / "per_run.csv"
    assert main(["findings", *map(str, paths), "--labels", "good", "bad", "--out", str(out),
                 "--per-run", str(runs)]) == 0
    per = pd.read_csv(runs)
    assert set(per.label) == {"good", "bad"}
    assert not per[(per.label == "bad") & (per.finding == "linear_at_5pc")].meets.any()
    assert per[per.label == "good"].meets.all()
    # never over an input
    before = paths[0].read_bytes()
    assert main(["findings", str(paths[0]), "--out", str(paths[0])]) == 2
    assert paths[0].read_bytes() == before
    assert main(["findings", *map(str, paths), "--labels", "x", "--out", str(out)]) == 2


def test_per_run_table_shows_which_runs_carry_a_finding():
    """Every run of the paper-like analysis meets each per-run threshold; one run
    moved just past a threshold is the one row that does not, and the summary
    counts it (12 runs: 3 networks x 2 directions x 2 seeds; the superposition
    per pair: 4)."""
    table = findings.per_run(paper_like())
    assert table.meets.all()
    summary = findings.per_run_summary(table)
    assert list(summary.index) == [
        "linear_at_5pc", "mode1_at_5pc", "viscous_single_at_5pc", "nonlinear_at_100pc",
        "modes_0_to_5_at_100pc", "double_peaks_at_100pc", "superposition_fails_at_5pc",
        "superposition_holds_at_100pc", "long_transients"]
    assert summary.loc["linear_at_5pc", "runs"] == 12
    assert summary.loc["viscous_single_at_5pc", "runs"] == 4
    assert summary.loc["superposition_fails_at_5pc", "runs"] == 4
    ds = paper_like()
    _set("I3_I1", (1, 0, 1, 0), 0.011)(ds)              # single l_p 2, 5%, direction y, seed 1
    _set("transient_cycles", (2, 1, 0, 1), 2)(ds)       # double, 100%, direction x, seed 2
    table = findings.per_run(ds)
    bad = table[~table.meets]
    assert sorted(map(tuple, bad[["finding", "variant", "direction", "seed"]].values)) == [
        ("linear_at_5pc", "single_lp2", "y", 1), ("long_transients", "double_10_2", "x", 2)]
    assert bad.set_index("finding").loc["linear_at_5pc", "value"] == 0.011
    summary = findings.per_run_summary(table)
    assert summary.loc["linear_at_5pc", "runs_meeting"] == 11
    assert summary.loc["long_transients", "runs_meeting"] == 11
