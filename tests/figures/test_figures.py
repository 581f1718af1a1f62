"""The paper's figures render from synthetic runs.nc / analysis.nc files."""

import numpy as np
import pytest
import xarray as xr

from fibrenet.figures import FIGURES, make_figure

VARIANTS = ["single_lp10", "single_lp5", "single_lp2", "double_10_2", "double_10_5"]
EI = {"single_lp10": [6.557, 6.557], "single_lp5": [3.279, 3.279], "single_lp2": [1.311, 1.311],
      "double_10_2": [6.557, 1.311], "double_10_5": [6.557, 3.279],
      "hypothesised_10_2": [6.557, 1.311], "hypothesised_10_5": [6.557, 3.279]}
MECHANISMS = ["constraint", "bending", "crosslink", "steric"]
FRAME = ["f", "g", "v"]
METRICS = ["G1_storage", "G1_loss", "G_M", "G_L", "eta_M", "eta_L", "S", "T", "I3_I1",
           "dissipated_energy", "N1", "N2", "N1_harmonic2", "N2_harmonic2"]


def synthetic_runs(variants=VARIANTS, amplitudes=(0.05, 1.0), directions=("x", "y", "z"),
                   seeds=(1, 2), cycles=2, per_cycle=50, n_fibres=3, n_nodes=5, rng=None):
    """runs.nc layout of `fibrenet collect`, with a mildly nonlinear stress."""
    rng = np.random.default_rng(0) if rng is None else rng
    amplitudes = np.asarray(amplitudes, float)
    time = np.arange(cycles * per_cycle) / per_cycle
    wt = 2 * np.pi * time
    strain = amplitudes[:, None] * np.sin(wt)
    shape = (len(variants), len(amplitudes), len(directions), len(seeds), time.size,
             2, len(MECHANISMS), 3, 3)
    weights = rng.uniform(0.2, 1.0, size=shape[:4] + (1,) + shape[5:])
    g = amplitudes[None, :, None, None, None, None, None, None, None]
    base = (np.sin(wt) + 0.3 * np.cos(wt))[None, None, None, None, :, None, None, None, None]
    cubic = (np.sin(wt) ** 3)[None, None, None, None, :, None, None, None, None]
    stress = weights * g * (base + g**2 * cubic)
    dims = ("variant", "amplitude", "direction", "seed", "time", "group", "mechanism", "i", "j")
    stress = xr.DataArray(stress, dims=dims)
    shear = stress.isel(i=0, j=1).sum(("group", "mechanism"))
    positions = rng.uniform(0, 1.5, (len(seeds), n_fibres, 1, 3)) + \
        np.linspace(0, 0.4, n_nodes)[None, None, :, None] * rng.normal(size=(1, n_fibres, 1, 3))
    groups = np.tile(np.arange(n_fibres) % 2, (len(seeds), 1))
    return xr.Dataset(
        {
            "shear_stress": (dims[:5], shear.values),
            "strain": (("amplitude", "time"), strain),
            "stress": (dims, stress.values),
            "network_positions": (("seed", "fibre", "node", "xyz"), positions),
            "network_groups": (("seed", "fibre"), groups),
            "ei": (("variant", "group"), np.array([EI[v] for v in variants])),
        },
        coords={
            "variant": list(variants), "amplitude": amplitudes,
            "direction": list(directions), "seed": list(seeds), "time": time,
            "group": [0, 1], "mechanism": MECHANISMS, "i": FRAME, "j": FRAME,
            "fibre": np.arange(n_fibres), "node": np.arange(n_nodes), "xyz": ["x", "y", "z"],
        },
        attrs={"frequency": 1.0, "box": 1.5, "cycles": cycles},
    )


def synthetic_analysis(runs, rng=None):
    """analysis.nc layout of `fibrenet analyse` (values random, shapes exact)."""
    rng = np.random.default_rng(1) if rng is None else rng
    variants = list(runs.variant.values)
    if {"single_lp10", "single_lp2"} <= set(variants):
        variants.append("hypothesised_10_2")
    if {"single_lp10", "single_lp5"} <= set(variants):
        variants.append("hypothesised_10_5")
    coords = {"variant": variants, "amplitude": runs.amplitude.values,
              "direction": runs.direction.values, "seed": runs.seed.values,
              "mode": np.arange(11)}
    run_dims = ("variant", "amplitude", "direction", "seed")
    run_shape = tuple(len(coords[d]) for d in run_dims)
    a = rng.normal(size=run_shape + (11,)) / (1 + np.arange(11))
    b = rng.normal(size=run_shape + (11,)) / (1 + np.arange(11))
    data = {"a_n": (run_dims + ("mode",), a), "b_n": (run_dims + ("mode",), b),
            "magnitude": (run_dims + ("mode",), np.hypot(a, b))}
    data.update({m: (run_dims, rng.uniform(0.1, 2.0, run_shape)) for m in METRICS})
    data["ei"] = (("variant", "group"), np.array([EI[v] for v in variants]))
    data["kind"] = (("variant",), np.array(["hypothesised" if v.startswith("hyp") else "run"
                                            for v in variants], dtype=object))
    return xr.Dataset(data, coords=coords)


def write(tmp_path, runs, analysis, stem=""):
    runs_path, analysis_path = tmp_path / f"{stem}runs.nc", tmp_path / f"{stem}analysis.nc"
    runs.to_netcdf(runs_path)
    analysis.to_netcdf(analysis_path)
    return str(runs_path), str(analysis_path)


def assert_png(path):
    data = path.read_bytes()
    assert data.startswith(b"\x89PNG\r\n\x1a\n"), path
    assert len(data) > 5000, (path, len(data))


@pytest.fixture(scope="module")
def matrix_files(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("matrix")
    runs = synthetic_runs()
    return write(tmp, runs, synthetic_analysis(runs))


@pytest.mark.parametrize("name", FIGURES)
def test_every_figure_renders_png(name, matrix_files, tmp_path):
    out = tmp_path / f"fig{name}.png"
    make_figure(name, *matrix_files, str(out))
    assert_png(out)
    assert [p.name for p in tmp_path.iterdir()] == [out.name]  # no temp file left behind


def test_pdf_output(matrix_files, tmp_path):
    out = tmp_path / "fig3.pdf"
    make_figure("3", *matrix_files, str(out))
    assert out.read_bytes().startswith(b"%PDF")


def test_sweep_subset(tmp_path):
    runs = synthetic_runs(variants=["single_lp10"], amplitudes=(0.01, 0.05, 0.1, 0.3, 1.0, 3.0),
                          directions=["x"], seeds=[1])
    files = write(tmp_path, runs, synthetic_analysis(runs))
    for name in ("sweep", "3", "5", "6", "10"):  # the matrix figures find (almost) nothing
        out = tmp_path / f"fig{name}.png"
        make_figure(name, *files, str(out))
        assert_png(out)


def test_missing_amplitude_and_nan_runs(tmp_path):
    runs = synthetic_runs(amplitudes=(1.0,), seeds=[2, 3], cycles=1, per_cycle=50)
    runs["shear_stress"].loc[{"seed": 3}] = np.nan  # a run that failed
    files = write(tmp_path, runs, synthetic_analysis(runs))
    for name in ("2", "3", "4", "6", "lissajous_mechanism", "9"):
        out = tmp_path / f"fig{name}.png"
        make_figure(name, *files, str(out))
        assert_png(out)


def test_normal_stress_points_are_divided_by_gamma0_squared(matrix_files, monkeypatch, tmp_path):
    """fignormal: in the panel of each variable and amplitude, one point per
    variant and seed for each direction, at the analysis value / gamma_0^2."""
    import matplotlib.pyplot as plt

    from fibrenet.figures import _style, fignormal

    drawn = {}
    monkeypatch.setattr(_style, "save", lambda fig, out, **kw: drawn.setdefault("fig", fig))
    _, analysis_path = matrix_files
    analysis = xr.open_dataset(analysis_path).load()
    fignormal.plot(None, analysis, str(tmp_path / "unused.png"))
    axes = np.asarray(drawn["fig"].axes).reshape(len(fignormal.PANELS), -1)
    for row, (var, *_) in zip(axes, fignormal.PANELS):
        for ax, amp in zip(row, analysis.amplitude.values):
            lines = [line for line in ax.get_lines() if line.get_label().startswith("flow")]
            assert [line.get_label() for line in lines] == [
                f"flow {d}" for d in analysis.direction.values]
            for line, d in zip(lines, analysis.direction.values):
                expected = analysis[var].sel(amplitude=amp, direction=d) / amp**2
                np.testing.assert_allclose(line.get_ydata(), expected.values.ravel(),
                                           rtol=1e-15)
    plt.close(drawn["fig"])


def test_missing_folder_raises(matrix_files, tmp_path):
    out = tmp_path / "nowhere" / "fig3.png"
    with pytest.raises(ValueError, match="nowhere"):
        make_figure("3", *matrix_files, str(out))


def test_bad_name_and_suffix(matrix_files, tmp_path):
    with pytest.raises(ValueError, match="unknown figure"):
        make_figure("1", *matrix_files, str(tmp_path / "fig1.png"))
    with pytest.raises(ValueError, match="suffix|end in"):
        make_figure("3", *matrix_files, str(tmp_path / "fig3.svg"))
