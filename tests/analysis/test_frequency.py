"""The frequency sweep: fibrenet frequency on synthetic run files with known
moduli, its refusals of bad input, its figure, and a real (tiny) run file."""

import json

import numpy as np
import pytest
import xarray as xr

from fibrenet.cli import main
from fibrenet.analysis.frequency import frequency_sweep

FREQUENCIES = (0.1, 0.5, 1.0, 2.0, 10.0)
AMPLITUDES = (0.05, 1.0)
CYCLES, ANALYSED, SAMPLES, STEPS = 5, 3, 100, 500
# a Maxwell element (modulus G, relaxation time tau) in parallel with a
# dashpot eta, in the model's units (stress mu f_ref, time 1/f_ref)
G, TAU, ETA = 800.0, 0.3, 2.0
MEAN = {0.05: 40.0, 1.0: -3.0}   # prestress a_0/2 of sigma/gamma_0
THIRD = {0.05: 0.0, 1.0: 0.2}    # b_3 / |G*_1|


def moduli(f):
    """Exact G'(f), G''(f) of the Maxwell element plus dashpot."""
    wt = 2 * np.pi * f * TAU
    return G * wt**2 / (1 + wt**2), G * wt / (1 + wt**2) + ETA * 2 * np.pi * f


def fake_run(path, frequency, amplitude, variant="single_lp10", seed=1, direction="x",
             cycles=CYCLES, drop=(), transient=True):
    """A run file in the layout of `fibrenet shear` (variables, coordinates and
    attributes it writes) with sigma/gamma_0 = G' sin + G'' cos + mean + b_3 sin 3,
    sampled at the end of each sampling interval minus half a step (the times
    of a midpoint scheme), plus, if ``transient``, a large start-up stress that
    vanishes before the analysed cycles."""
    dt = 1.0 / (frequency * STEPS)
    n = int(round(cycles * SAMPLES))
    time = (np.arange(1, n + 1) / SAMPLES - 0.5 / STEPS) / frequency
    wt = 2 * np.pi * frequency * time
    g1, g2 = moduli(frequency)
    s = g1 * np.sin(wt) + g2 * np.cos(wt) + MEAN[amplitude] \
        + THIRD[amplitude] * np.hypot(g1, g2) * np.sin(3 * wt)
    if transient:
        early = time * frequency < cycles - ANALYSED - 0.5
        s = s + np.where(early, 5e3 * np.exp(-time * frequency), 0.0)
    shear = amplitude * s
    tensor = np.zeros((n, 3, 3))
    tensor[:, 0, 1] = tensor[:, 1, 0] = shear
    tensor[:, 0, 0] = 0.1 * amplitude**2 * (1 - np.cos(2 * wt))
    stress = np.zeros((n, 1, 4, 3, 3))
    stress[:, 0, 0] = tensor
    cfg = {"amplitude": amplitude, "frequency": frequency, "direction": direction,
           "cycles": cycles, "dt": dt, "samples_per_cycle": SAMPLES,
           "bending_stiffness": [6.557]}
    attrs = {"title": "fibrenet oscillatory shear run", "run_id": f"r{frequency}_{amplitude}",
             "network_file": "net.nc", "amplitude": amplitude, "frequency": frequency,
             "direction": direction, "flow_axis": direction, "gradient_axis": "y",
             "seed": seed, "variant": variant, "config": json.dumps(cfg),
             "Conventions": "CF-1.8"}
    for key in drop:
        attrs.pop(key)
    xyz = ["x", "y", "z"]
    ds = xr.Dataset(
        {"strain": ("time", amplitude * np.sin(wt), {"units": "1"}),
         "stress": (("time", "group", "mechanism", "row", "col"), stress,
                    {"units": "1", "stress_scale": "mu f"}),
         "stress_total": (("time", "row", "col"), tensor, {"units": "1", "stress_scale": "mu f"}),
         "shear_stress": ("time", shear, {"units": "1", "stress_scale": "mu f"})},
        coords={"time": ("time", time, {"units": "1", "time_scale": "1/f"}),
                "group": [0], "mechanism": ["constraint", "bending", "crosslink", "steric"],
                "row": xyz, "col": xyz},
        attrs=attrs)
    ds.to_netcdf(path)
    return path


@pytest.fixture(scope="module")
def sweep_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("frequency")
    return [fake_run(d / f"f{f}_g{a}.nc", f, a) for f in FREQUENCIES for a in AMPLITUDES]


def test_moduli_of_a_linear_viscoelastic_signal(sweep_files):
    """G'_1, G''_1, I3/I1 and the mean of sigma/gamma_0 = G' sin + G'' cos + m
    + b_3 sin 3wt at five frequencies, each on its own time axis (dt = 1/(500 f)).
    The rectangle rule over whole periods is exact for these harmonics (order 3
    < M/2 = 50), so the error is round-off: 300 samples of magnitude
    <= 1.2 |G*| summed, bound 300 * 2.2e-16 * 1.2 |G*| < 1e-13 |G*|; we allow
    1e-12 |G*|. The start-up transient (5e3 in the first 1.5 cycles) lies
    outside the last 3 cycles and must not leak in."""
    out = frequency_sweep(sweep_files, n_cycles=ANALYSED)
    assert out.G1_storage.dims == ("frequency", "amplitude")
    np.testing.assert_array_equal(out.frequency.values, FREQUENCIES)
    np.testing.assert_array_equal(out.amplitude.values, AMPLITUDES)
    for f in FREQUENCIES:
        g1, g2 = moduli(f)
        tol = 1e-12 * np.hypot(g1, g2)
        for a in AMPLITUDES:
            r = out.sel(frequency=f, amplitude=a)
            assert abs(float(r.G1_storage) - g1) < tol, (f, a)
            assert abs(float(r.G1_loss) - g2) < tol, (f, a)
            assert abs(float(r.mean_stress) - MEAN[a]) < tol + 1e-12 * abs(MEAN[a])
            assert abs(float(r.I3_I1) - THIRD[a]) < 1e-12
            assert float(r.dt) == pytest.approx(1.0 / (f * STEPS), rel=1e-15)
    # the physics is in the data: G' rises and G'' - eta omega falls past f = 1/(2 pi tau)
    assert np.all(np.diff(out.G1_storage.sel(amplitude=0.05).values) > 0)


def test_dataset_is_cf_and_carries_provenance(sweep_files, tmp_path):
    out_path = tmp_path / "frequency.nc"
    assert main(["frequency", *map(str, sweep_files), "--cycles", "3",
                 "--out", str(out_path)]) == 0
    with xr.open_dataset(out_path) as ds:
        assert ds.attrs["Conventions"] == "CF-1.8"
        assert ds.attrs["variant"] == "single_lp10" and int(ds.attrs["seed"]) == 1
        assert ds.attrs["direction"] == "x" and int(ds.attrs["n_cycles"]) == 3
        assert "git_revision" in ds.attrs and len(json.loads(ds.attrs["config"])["runs"]) == 10
        for name in ("G1_storage", "G1_loss", "mean_stress"):
            assert ds[name].attrs["units"] == "1" and ds[name].attrs["stress_scale"] == "mu f"
        assert ds.I3_I1.attrs["units"] == "1"
        assert ds.frequency.attrs["rate_scale"] == "f"
        assert ds.dt.attrs["time_scale"] == "1/f"
        assert ds.run_id.sel(frequency=2.0, amplitude=1.0).item() == "r2.0_1.0"
        cf_units = pytest.importorskip("cf_units")
        for var in ds.variables.values():   # every units attribute is UDUNITS
            if "units" in var.attrs:
                cf_units.Unit(var.attrs["units"])
    # nothing left beside the output (atomic write)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frequency.nc"]


def test_absent_combination_is_nan(tmp_path):
    paths = [fake_run(tmp_path / "a.nc", 0.1, 0.05), fake_run(tmp_path / "b.nc", 2.0, 1.0)]
    out = frequency_sweep(paths)
    assert np.isnan(float(out.G1_storage.sel(frequency=0.1, amplitude=1.0)))
    assert out.run_id.sel(frequency=0.1, amplitude=1.0).item() == ""


@pytest.mark.parametrize("kwargs, message", [
    (dict(variant="double_10_2"), "variant 'double_10_2'"),
    (dict(seed=2), "seed '2'"),
    (dict(direction="y"), "direction 'y'"),
    (dict(drop=("frequency",)), "lacks attribute.*frequency"),
    (dict(drop=("variant", "seed")), "lacks attribute.*variant, seed"),
    (dict(cycles=2.5), "fewer than n_cycles=3"),
    (dict(frequency=1.0), "duplicates the run at frequency 1"),
])
def test_bad_runs_are_refused(kwargs, message, tmp_path):
    good = fake_run(tmp_path / "good.nc", 1.0, 0.05)
    bad = fake_run(tmp_path / "bad.nc", **{"frequency": 2.0, "amplitude": 0.05, **kwargs})
    with pytest.raises(ValueError, match=message):
        frequency_sweep([good, bad], n_cycles=3)


@pytest.mark.parametrize("argv, message", [
    (["{d}/good.nc", "{d}/mixed.nc", "--out", "{d}/o.nc"], "a frequency sweep is of one variant"),
    (["{d}/good.nc", "{d}/missing.nc", "--out", "{d}/o.nc"], "does not exist"),
    (["{d}/good.nc", "--cycles", "0", "--out", "{d}/o.nc"], "cycles must be an integer >= 1"),
    (["{d}/good.nc", "--out", "{d}/no/o.nc"], "does not exist"),
    (["{d}/good.nc", "--out", "{d}/good.nc"], "same file"),
    (["{d}/notes.txt", "--out", "{d}/o.nc"], "not a readable netCDF"),
])
def test_cli_refuses_bad_input_in_one_line(argv, message, tmp_path, capsys):
    fake_run(tmp_path / "good.nc", 1.0, 0.05)
    fake_run(tmp_path / "mixed.nc", 2.0, 0.05, seed=3)
    (tmp_path / "notes.txt").write_text("not netCDF\n")
    before = sorted(p.name for p in tmp_path.iterdir())
    code = main(["frequency", *[a.format(d=tmp_path) for a in argv]])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and err[0].startswith("fibrenet frequency: error: "), err
    assert message in err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_figure_from_a_sweep(sweep_files, tmp_path):
    sweep = tmp_path / "frequency.nc"
    assert main(["frequency", *map(str, sweep_files), "--out", str(sweep)]) == 0
    for suffix, magic in ((".png", b"\x89PNG\r\n\x1a\n"), (".pdf", b"%PDF")):
        out = tmp_path / f"figfrequency{suffix}"
        assert main(["frequency-figure", str(sweep), "--out", str(out)]) == 0
        data = out.read_bytes()
        assert data.startswith(magic) and len(data) > 5000
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "figfrequency.pdf", "figfrequency.png", "frequency.nc"]


def test_figure_refuses_bad_output_and_input(sweep_files, tmp_path, capsys):
    from fibrenet.figures.figfrequency import make_frequency_figure

    sweep = tmp_path / "frequency.nc"
    frequency_sweep(sweep_files).to_netcdf(sweep)
    with pytest.raises(ValueError, match="must end in one of"):
        make_frequency_figure(sweep, tmp_path / "fig.svg")
    with pytest.raises(ValueError, match="does not exist"):
        make_frequency_figure(sweep, tmp_path / "no" / "fig.png")
    xr.Dataset({"x": ("t", [1.0])}).to_netcdf(tmp_path / "other.nc")
    assert main(["frequency-figure", str(tmp_path / "other.nc"),
                 "--out", str(tmp_path / "fig.png")]) == 2
    assert "not a frequency sweep" in capsys.readouterr().err
    assert not (tmp_path / "fig.png").exists()


def test_figure_draws_negative_and_missing_values(tmp_path):
    """A negative G'_1 (not drawable on a log axis) and an all-NaN amplitude
    still give a figure."""
    from fibrenet.figures.figfrequency import plot

    f = np.array([0.1, 1.0, 10.0])
    sweep = xr.Dataset(
        {"G1_storage": (("frequency", "amplitude"), [[-1.0, np.nan], [5.0, np.nan],
                                                    [50.0, np.nan]]),
         "G1_loss": (("frequency", "amplitude"), [[1.0, np.nan], [2.0, np.nan],
                                                 [3.0, np.nan]])},
        coords={"frequency": f, "amplitude": [0.05, 1.0]},
        attrs={"variant": "single_lp10", "seed": 1, "direction": "x"})
    plot(sweep, str(tmp_path / "fig.png"))
    assert (tmp_path / "fig.png").read_bytes().startswith(b"\x89PNG")


def test_real_run_files_at_two_frequencies(tmp_path):
    """Runs of `fibrenet shear --frequency` (a tiny network, 1.2 cycles) are
    read as they are written: one sample per 1/(f M), labels from the file."""
    from fibrenet.networks.random import random_network

    net = random_network(4, n_tangent=6, seed=2, link_cutoff=0.3)
    net.attrs["seed"] = 5
    net.save(tmp_path / "net.nc")
    paths = []
    for f in (0.5, 2.0):
        p = tmp_path / f"f{f}.nc"
        assert main(["shear", str(tmp_path / "net.nc"), "--out", str(p), "--ei", "6.557",
                     "--amplitude", "0.05", "--frequency", str(f), "--cycles", "1.2",
                     "--dt", str(1.0 / (f * 20)), "--samples-per-cycle", "20",
                     "--link-scheme", "implicit", "--variant", "single_lp10"]) == 0
        paths.append(p)
    out = frequency_sweep(paths, n_cycles=1)
    assert out.attrs["seed"] == 5 and out.sizes == {"frequency": 2, "amplitude": 1}
    assert np.isfinite(out.G1_storage).all() and np.isfinite(out.G1_loss).all()
    np.testing.assert_allclose(out.dt.values[:, 0], [0.1, 0.025], rtol=1e-15)
