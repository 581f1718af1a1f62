"""Tests of fibrenet.analysis.rheology and fibrenet.analysis.analyse on synthetic
signals with known harmonics."""

import numpy as np
import pytest
import xarray as xr

from fibrenet.analysis.analyse import analyse_run, hypothesised_double
from fibrenet.analysis.rheology import (
    fourier_coefficients,
    laos_metrics,
    lissajous,
    normal_stress_differences,
)

GAMMA0 = 0.3
PER_CYCLE = 100
OMEGA = 2.0 * np.pi

# normalised harmonic content: s = sigma / gamma_0
G1P, G1PP, G3P, G3PP, OFFSET = 2.0, 0.7, 0.25, -0.1, 0.4


def sample_times(n_cycles=6, per_cycle=PER_CYCLE, frequency=1.0, endpoint=True):
    n = n_cycles * per_cycle + (1 if endpoint else 0)
    return np.arange(n) / (per_cycle * frequency)


def synthetic_stress(t, omega=OMEGA, gamma0=GAMMA0):
    """sigma = gamma_0 [G'_1 sin + G''_1 cos + G'_3 sin3 + G''_3 cos3 + offset]."""
    w = omega * t
    s = (
        G1P * np.sin(w)
        + G1PP * np.cos(w)
        + G3P * np.sin(3 * w)
        + G3PP * np.cos(3 * w)
        + OFFSET
    )
    return gamma0 * s


def expected_ab(n_modes=10):
    a = np.zeros(n_modes + 1)
    b = np.zeros(n_modes + 1)
    a[0], a[1], a[3] = 2 * OFFSET, G1PP, G3PP
    b[1], b[3] = G1P, G3P
    return a, b


# --------------------------------------------------------------------------
# Fourier coefficients
# --------------------------------------------------------------------------


@pytest.mark.parametrize("endpoint", [True, False])
def test_fourier_recovers_known_harmonics(endpoint):
    t = sample_times(endpoint=endpoint)
    fc = fourier_coefficients(t, synthetic_stress(t), GAMMA0)
    a, b = expected_ab()
    np.testing.assert_allclose(fc.a, a, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fc.b, b, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fc.magnitude, np.hypot(a, b), rtol=0, atol=1e-12)
    assert fc.storage_modulus == pytest.approx(G1P, abs=1e-12)
    assert fc.loss_modulus == pytest.approx(G1PP, abs=1e-12)


def test_fourier_non_unit_frequency():
    frequency = 2.5
    t = sample_times(frequency=frequency)
    stress = synthetic_stress(t, omega=2 * np.pi * frequency)
    fc = fourier_coefficients(t, stress, GAMMA0, frequency=frequency, n_modes=4)
    a, b = expected_ab(n_modes=4)
    np.testing.assert_allclose(fc.a, a, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fc.b, b, rtol=0, atol=1e-12)


def test_purely_viscous_signal():
    eta = 1.7
    t = sample_times()
    strain_rate = GAMMA0 * OMEGA * np.cos(OMEGA * t)
    fc = fourier_coefficients(t, eta * strain_rate, GAMMA0)
    np.testing.assert_allclose(fc.b, 0.0, rtol=0, atol=1e-12)
    assert fc.a[1] == pytest.approx(eta * OMEGA, abs=1e-12)
    np.testing.assert_allclose(np.delete(fc.a, 1), 0.0, rtol=0, atol=1e-12)

    m = laos_metrics(t, eta * strain_rate, GAMMA0)
    assert m.eta_M == pytest.approx(eta, abs=1e-12)
    assert m.eta_L == pytest.approx(eta, abs=1e-12)
    assert m.T == pytest.approx(0.0, abs=1e-12)
    assert np.isnan(m.S)  # no elastic part: S undefined, not round-off noise


def test_last_cycles_ignore_transient():
    t = sample_times(n_cycles=8)
    stress = synthetic_stress(t)
    rng = np.random.default_rng(0)
    transient = t < 3.0  # garbage in the first 3 of 8 cycles
    stress[transient] = rng.normal(scale=10.0, size=transient.sum())
    fc = fourier_coefficients(t, stress, GAMMA0, n_cycles=5)
    a, b = expected_ab()
    np.testing.assert_allclose(fc.a, a, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fc.b, b, rtol=0, atol=1e-12)
    # the garbage does matter if the window reaches into it
    polluted = fourier_coefficients(t, stress, GAMMA0, n_cycles=7)
    assert abs(polluted.b[1] - G1P) > 1e-3


def test_fourier_stacked_numpy_and_dataarray():
    t = sample_times()
    stress = np.stack([synthetic_stress(t), 2.0 * synthetic_stress(t)])  # (2, n_time)
    fc = fourier_coefficients(t, stress, GAMMA0)
    assert fc.a.shape == (2, 11)
    a, b = expected_ab()
    np.testing.assert_allclose(fc.b, np.stack([b, 2 * b]), rtol=0, atol=1e-12)

    da = xr.DataArray(stress.T, dims=("time", "seed"), coords={"time": t})
    fc_da = fourier_coefficients(None, da, GAMMA0)
    np.testing.assert_allclose(fc_da.a, fc.a, rtol=0, atol=1e-14)


# --------------------------------------------------------------------------
# LAOS measures
# --------------------------------------------------------------------------


def test_laos_metrics_known_harmonics():
    t = sample_times()
    m = laos_metrics(t, synthetic_stress(t), GAMMA0)
    assert m.G1_storage == pytest.approx(G1P, abs=1e-12)
    assert m.G1_loss == pytest.approx(G1PP, abs=1e-12)
    G_M, G_L = G1P + 3 * G3P, G1P - G3P
    eta_M, eta_L = (G1PP - 3 * G3PP) / OMEGA, (G1PP + G3PP) / OMEGA
    assert m.G_M == pytest.approx(G_M, abs=1e-12)
    assert m.G_L == pytest.approx(G_L, abs=1e-12)
    assert m.eta_M == pytest.approx(eta_M, abs=1e-12)
    assert m.eta_L == pytest.approx(eta_L, abs=1e-12)
    assert m.S == pytest.approx((G_L - G_M) / G_L, abs=1e-12)
    assert m.T == pytest.approx((eta_L - eta_M) / eta_L, abs=1e-12)
    assert m.S == pytest.approx(-1.0 / 1.75, abs=1e-12)
    assert m.T == pytest.approx(-0.4 / 0.6, abs=1e-12)
    assert m.I3_I1 == pytest.approx(np.hypot(G3P, G3PP) / np.hypot(G1P, G1PP), abs=1e-12)
    np.testing.assert_array_equal(m.harmonics, [1, 3, 5, 7, 9])
    np.testing.assert_allclose(m.elastic_chebyshev, [G1P, -G3P, 0, 0, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        m.viscous_chebyshev, np.array([G1PP, G3PP, 0, 0, 0]) / OMEGA, rtol=0, atol=1e-12
    )


def test_dissipated_energy_matches_identity():
    t = sample_times()
    m = laos_metrics(t, synthetic_stress(t), GAMMA0)
    identity = np.pi * GAMMA0**2 * G1PP
    assert m.dissipated_energy == pytest.approx(identity, rel=1e-3)
    # trapezoid error is (M/2pi) sin(2pi/M) - 1 ~ -(2pi/M)^2/6 ~ -6.6e-4
    assert abs(m.dissipated_energy / identity - 1.0) > 1e-4


def test_normal_stress_differences():
    t = sample_times()
    w = OMEGA * t
    tensor = np.zeros((t.size, 3, 3))
    tensor[:, 0, 0] = 5.0 + np.cos(2 * w)  # oscillating parts average out
    tensor[:, 1, 1] = 2.0 + np.sin(2 * w)
    tensor[:, 2, 2] = 1.5
    tensor[:, 0, 1] = tensor[:, 1, 0] = np.sin(w)
    N1, N2 = normal_stress_differences(t, tensor)
    assert N1 == pytest.approx(3.0, abs=1e-12)
    assert N2 == pytest.approx(0.5, abs=1e-12)
    # flow along z, gradient along x: vorticity is y
    N1, N2 = normal_stress_differences(t, tensor, flow_axis=2, gradient_axis=0)
    assert N1 == pytest.approx(-3.5, abs=1e-12)
    assert N2 == pytest.approx(3.0, abs=1e-12)
    stacked = np.stack([tensor, 2 * tensor])
    N1, N2 = normal_stress_differences(t, stacked)
    np.testing.assert_allclose(N1, [3.0, 6.0], rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="gradient_axis"):
        normal_stress_differences(t, tensor, flow_axis=1, gradient_axis=1)


# --------------------------------------------------------------------------
# Lissajous, hypothesised double network
# --------------------------------------------------------------------------


def test_lissajous_last_closed_cycle():
    t = sample_times()
    strain = GAMMA0 * np.sin(OMEGA * t)
    stress = synthetic_stress(t)
    x, y = lissajous(t, strain, stress, GAMMA0)
    assert x.shape == y.shape == (PER_CYCLE + 1,)
    np.testing.assert_allclose(x, np.sin(OMEGA * t[-PER_CYCLE - 1 :]), rtol=0, atol=1e-15)
    np.testing.assert_allclose(y, stress[-PER_CYCLE - 1 :] / GAMMA0, rtol=0, atol=1e-15)
    assert x[0] == pytest.approx(x[-1], abs=1e-12)
    assert y[0] == pytest.approx(y[-1], abs=1e-12)


def test_hypothesised_double_numpy_and_xarray():
    a = np.array([1.0, 2.0, 3.0])
    b = np.array([3.0, 4.0, 7.0])
    np.testing.assert_array_equal(hypothesised_double(a, b), [2.0, 3.0, 5.0])
    with pytest.raises(ValueError, match="stress_b"):
        hypothesised_double(a, b[:2])

    t = np.arange(3.0)
    da = xr.DataArray(a, dims="time", coords={"time": t}, attrs={"units": "mu f"})
    db = xr.DataArray(b, dims="time", coords={"time": t})
    out = hypothesised_double(da, db)
    np.testing.assert_array_equal(out.values, [2.0, 3.0, 5.0])
    assert out.attrs["units"] == "mu f"
    shifted = db.assign_coords(time=t + 0.5)
    with pytest.raises(ValueError, match="coordinates"):
        hypothesised_double(da, shifted)
    with pytest.raises(ValueError, match="sizes"):
        hypothesised_double(da, db.isel(time=slice(0, 2)))


# --------------------------------------------------------------------------
# input validation
# --------------------------------------------------------------------------


def test_bad_inputs_raise_naming_argument():
    t = sample_times()
    stress = synthetic_stress(t)
    for amplitude in (0.0, -1.0, np.nan):
        with pytest.raises(ValueError, match="amplitude"):
            fourier_coefficients(t, stress, amplitude)
        with pytest.raises(ValueError, match="amplitude"):
            laos_metrics(t, stress, amplitude)
    with pytest.raises(ValueError, match="frequency"):
        fourier_coefficients(t, stress, GAMMA0, frequency=0.0)

    jittered = t.copy()
    jittered[250] += 1e-3
    with pytest.raises(ValueError, match="time"):
        fourier_coefficients(jittered, stress, GAMMA0)
    with pytest.raises(ValueError, match="time"):
        fourier_coefficients(np.arange(t.size) * 0.0101, stress, GAMMA0)  # no whole period

    short = sample_times(n_cycles=3)
    with pytest.raises(ValueError, match="n_cycles"):
        fourier_coefficients(short, synthetic_stress(short), GAMMA0, n_cycles=5)
    with pytest.raises(ValueError, match="n_cycles"):
        laos_metrics(short, synthetic_stress(short), GAMMA0, n_cycles=5)
    with pytest.raises(ValueError, match="n_modes"):
        fourier_coefficients(t, stress, GAMMA0, n_modes=PER_CYCLE // 2)
    with pytest.raises(ValueError, match="stress"):
        fourier_coefficients(t, stress[:-1], GAMMA0)


# --------------------------------------------------------------------------
# xarray convenience
# --------------------------------------------------------------------------


def test_analyse_run_stacked_seeds():
    t = sample_times(n_cycles=7)
    sigma = synthetic_stress(t)
    stress = np.stack([sigma, 3.0 * sigma], axis=-1)  # (time, seed)
    stress[: 2 * PER_CYCLE] = 99.0  # transient outside the analysed window
    ds = xr.Dataset(
        {"shear_stress": (("time", "seed"), stress)},
        coords={"time": t, "seed": [11, 12]},
        attrs={"amplitude": GAMMA0, "frequency": 1.0},
    )
    out = analyse_run(ds)

    assert out["a_n"].dims == ("seed", "mode")
    assert out["a_n"].shape == (2, 11)
    np.testing.assert_array_equal(out["mode"], np.arange(11))
    np.testing.assert_array_equal(out["seed"], [11, 12])
    a, b = expected_ab()
    np.testing.assert_allclose(out["a_n"].values, np.stack([a, 3 * a]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(out["b_n"].values, np.stack([b, 3 * b]), rtol=0, atol=1e-12)

    scale = np.array([1.0, 3.0])
    expected = {
        "G1_storage": G1P * scale,
        "G1_loss": G1PP * scale,
        "G_M": (G1P + 3 * G3P) * scale,
        "G_L": (G1P - G3P) * scale,
        "eta_M": (G1PP - 3 * G3PP) / OMEGA * scale,
        "eta_L": (G1PP + G3PP) / OMEGA * scale,
        "S": np.full(2, -1.0 / 1.75),
        "T": np.full(2, -0.4 / 0.6),
        "I3_I1": np.full(2, np.hypot(G3P, G3PP) / np.hypot(G1P, G1PP)),
    }
    for name, value in expected.items():
        assert out[name].dims == ("seed",)
        np.testing.assert_allclose(out[name].values, value, rtol=0, atol=1e-12, err_msg=name)
    np.testing.assert_allclose(
        out["dissipated_energy"].values, np.pi * GAMMA0**2 * G1PP * scale, rtol=1e-3
    )
    for name in out.data_vars:
        assert {"long_name", "units"} <= set(out[name].attrs), name
    assert out["G_M"].attrs["units"] == "mu f"
    assert "normalised" in out["G_M"].attrs["long_name"]
    assert out["eta_M"].attrs["units"] == "mu"
    assert out["S"].attrs["units"] == "1"

    single = analyse_run(ds.isel(seed=0))
    assert single["G_M"].shape == ()
    assert float(single["G_M"]) == pytest.approx(G1P + 3 * G3P, abs=1e-12)


def test_analyse_run_missing_attrs():
    t = sample_times()
    ds = xr.Dataset({"shear_stress": ("time", synthetic_stress(t))}, coords={"time": t})
    with pytest.raises(ValueError, match="amplitude"):
        analyse_run(ds)
    with pytest.raises(ValueError, match="amplitude"):
        analyse_run(ds.assign_attrs(amplitude=-0.1, frequency=1.0))
