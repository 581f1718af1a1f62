"""The paper's signatures (fibrenet.analysis.rheology) on synthetic signals with known answers.

Sampling as in the runs: M = 100 samples per cycle at t = j / M, j = 1 .. K M
(the first sample at the end of the first interval).  Fourier projections
over whole periods are exact for trigonometric polynomials of order < M/2,
so the moduli come out to round-off (1e-12 absolute on O(1) values).
"""

import math

import numpy as np
import pytest
import xarray as xr

from fibrenet.analysis.signatures import (cycle_moduli, initial_stress, lissajous_extrema,
                               signature_metrics, transient_cycles)

M = 100
W = 2 * np.pi


def times(k_cycles=6):
    return np.arange(1, k_cycles * M + 1) / M


def test_single_peaked_loop_one_maximum_while_loading_one_minimum_while_unloading():
    t = times()
    for delta in (0.1, 0.7, 1.4):               # viscoelastic phase in (0, pi/2)
        s = np.sin(W * t + delta)
        e = lissajous_extrema(t, s)
        assert (e.maxima_loading, e.maxima_unloading, e.minima_loading,
                e.minima_unloading) == (1, 0, 0, 1)
        assert not e.double_peak


def twin_peaks(t, c=0.3, shift=0.0):
    """sin(p) + c sin(3 p), p = omega t + shift: for c > 1/9 two equal maxima at
    p = pi/2 +- x, sin^2 x = (3 - 1/(3c)) / 4, with the dip 1 - c between them."""
    p = W * t + shift
    return np.sin(p) + c * np.sin(3 * p)


def test_double_peak_counted_with_its_prominence():
    t = times()
    c = 0.3
    x = math.asin(math.sqrt((3 - 1 / (3 * c)) / 4))
    peak = math.cos(x) - c * math.cos(3 * x)
    rel = (peak - (1 - c)) / (2 * peak)            # 0.1196: prominence / peak-to-peak
    assert 0.11 < rel < 0.13
    # symmetric about gamma_0: one maximum each side of the turning point
    e = lissajous_extrema(t, twin_peaks(t, c))
    assert (int(e.maxima), int(e.minima)) == (2, 2) and e.double_peak
    assert (e.maxima_loading, e.maxima_unloading) == (1, 1)
    # shifted by pi/2: both maxima while loading (omega t = +-0.758, inside
    # (-pi/2, pi/2)), both minima while unloading (omega t = pi +- 0.758)
    e = lissajous_extrema(t, twin_peaks(t, c, shift=np.pi / 2))
    assert (e.maxima_loading, e.maxima_unloading, e.minima_loading,
            e.minima_unloading) == (2, 0, 0, 2)
    # below / above the relative prominence of the lower twin (sampled: a little
    # under rel, as the dip at p = pi/2 falls between samples)
    assert int(lissajous_extrema(t, twin_peaks(t, c), prominence=0.10).maxima) == 2
    assert int(lissajous_extrema(t, twin_peaks(t, c), prominence=0.13).maxima) == 1
    # c < 1/9: a single flat-topped peak
    assert int(lissajous_extrema(t, twin_peaks(t, 0.1)).maxima) == 1


def test_extrema_stacked_constant_and_nan():
    t = times(2)
    s = np.stack([np.sin(W * t), twin_peaks(t), np.ones_like(t), np.full_like(t, np.nan)])
    e = lissajous_extrema(t, s)
    np.testing.assert_array_equal(e.maxima, [1, 2, 0, -2])
    np.testing.assert_array_equal(e.maxima_loading, [1, 1, 0, -1])
    with pytest.raises(ValueError, match="prominence"):
        lissajous_extrema(t, s, prominence=1.5)


def piecewise_modulus(t, moduli):
    """s = G_k sin(omega t) on cycle k = (k - 1, k]: per-cycle G'_1 = G_k exactly."""
    k = np.ceil(t - 1e-9).astype(int) - 1
    return np.asarray(moduli)[k] * np.sin(W * t)


@pytest.mark.parametrize("moduli, expect", [
    ([2.0, 1.5, 1.2, 1.02, 1.011, 1.009, 1.0, 1.0], 5),    # 1.011 outside 1 %, 1.009 inside
    ([1.0, 1.0, 1.02, 1.0, 1.0], 3),                       # a late excursion counts
    ([1.0] * 4, 0),                                        # periodic from the first cycle
    ([3.0, 1.0], 1),
])
def test_transient_length_in_cycles(moduli, expect):
    t = times(len(moduli))
    s = piecewise_modulus(t, moduli)
    storage, loss = cycle_moduli(t, 0.5 * s, 0.5)
    np.testing.assert_allclose(storage, moduli, atol=1e-12)
    np.testing.assert_allclose(loss, 0.0, atol=1e-12)
    assert transient_cycles(storage) == expect


def test_transient_counts_back_from_the_last_sample_and_flags_nan():
    # a leading half cycle is skipped; blocks end at the last sample
    t = np.arange(1, 3 * M + M // 2 + 1) / M
    s = np.sin(W * t) * np.where(t > 0.5 + 1e-9, 1.0, 5.0)
    storage, _ = cycle_moduli(t, s, 1.0)
    assert storage.shape == (3,)
    np.testing.assert_allclose(storage, 1.0, atol=1e-12)
    np.testing.assert_array_equal(transient_cycles(np.array([[1.0, np.nan], [2.0, 1.0]])),
                                  [-1, 1])


def test_initial_stress_extrapolates_a_line_exactly():
    t = times(1)
    assert initial_stress(t, 3.0 - 2.0 * t) == pytest.approx(3.0, abs=1e-13)
    t0 = np.arange(M) / M
    assert initial_stress(t0, 3.0 - 2.0 * t0) == 3.0


def test_signature_metrics_dataset():
    t = times(6)
    amp = xr.DataArray([0.05, 1.0], dims="amplitude")
    g1p, g1pp, offset = 2.0, 0.5, 0.3
    base = g1p * np.sin(W * t) + g1pp * np.cos(W * t) + offset
    stress = xr.DataArray(np.stack([0.05 * base, 1.0 * twin_peaks(t)]), dims=("amplitude", "time"),
                          coords={"amplitude": amp.values, "time": t})
    ds = signature_metrics(stress, n_cycles=5)
    np.testing.assert_allclose(ds.loss_ratio.values, [g1pp / g1p, 0.0], atol=1e-12)
    np.testing.assert_allclose(ds.mean_stress.values, [offset, 0.0], atol=1e-12)
    np.testing.assert_array_equal(ds.double_peak.values, [0, 1])
    np.testing.assert_array_equal(ds.transient_cycles.values, [0, 0])
    # sigma(0+) of the first run: 0.05 (g1pp + offset), to O(dt^2) of the line fit
    assert ds.stress_t0.values[0] == pytest.approx(0.05 * (g1pp + offset), abs=0.05 * 3 * W**2 / M**2)
    assert ds.loss_ratio.attrs["units"] == "1" and ds.attrs["prominence"] == 0.05
    assert ds.double_peak.attrs["prominence"] == 0.05 and ds.transient_cycles.attrs["band"] == 0.01


def test_normal_stress_harmonics_recover_mean_and_second_harmonic():
    from fibrenet.analysis.rheology import normal_stress_differences
    from fibrenet.analysis.signatures import normal_stress_harmonics

    t = times(6)
    p = W * t
    sig = np.zeros(t.shape + (3, 3))
    # N1 = 0.3 + 0.2 cos 2p - 0.1 sin 2p, N2 = -0.05 + 0.04 cos 2p (plus odd shear terms)
    sig[:, 0, 0] = 1.0 + 0.3 + 0.2 * np.cos(2 * p) - 0.1 * np.sin(2 * p)
    sig[:, 1, 1] = 1.0
    sig[:, 2, 2] = 1.0 + 0.05 - 0.04 * np.cos(2 * p)
    sig[:, 0, 1] = sig[:, 1, 0] = np.sin(p)
    n1, n2 = normal_stress_harmonics(t, sig)
    np.testing.assert_allclose(n1.a[:3], [0.6, 0.0, 0.2], atol=1e-12)
    np.testing.assert_allclose(n1.b[:3], [0.0, 0.0, -0.1], atol=1e-12)
    np.testing.assert_allclose(n2.a[:3], [-0.1, 0.0, 0.04], atol=1e-12)
    assert n1.magnitude[2] == pytest.approx(math.hypot(0.2, 0.1), abs=1e-12)
    m1, m2 = normal_stress_differences(t, sig)
    assert m1 == pytest.approx(n1.a[0] / 2, abs=1e-12) and m2 == pytest.approx(n2.a[0] / 2,
                                                                                abs=1e-12)
    # flow z, gradient x (vorticity y): the axes pick the components
    n1z, _ = normal_stress_harmonics(t, sig, flow_axis=2, gradient_axis=0)
    np.testing.assert_allclose(n1z.a[2], -0.04 - 0.2, atol=1e-12)
