"""Merging the steric records into contacts against the numpy reference."""

import numpy as np
import pytest

from fibrenet.core.sterics.contacts import merge_contact_records

from naive import merge_contact_records as naive_merge


def _records(n, seed):
    """n coarse-pair records over 6 fibres, images in {-1, 0, 1}, coarse
    positions 0-11, each pair met in both orientations and repeated."""
    rng = np.random.default_rng(seed)
    ri = np.empty((n, 7), dtype=np.int64)
    ri[:, 0] = rng.integers(0, 6, n)
    ri[:, 1] = (ri[:, 0] + rng.integers(1, 6, n)) % 6
    ri[:, 2:5] = rng.integers(-1, 2, (n, 3))
    ri[:, 5:7] = rng.integers(0, 12, (n, 2))
    rr = rng.standard_normal((n, 15))
    rr[:, 6] = rng.uniform(0.5, 2.0, n)          # positive weights
    # spare rows past n_rec are ignored
    pad_i = np.full((5, 7), 99, dtype=np.int64)
    pad_r = np.full((5, 15), np.nan)
    return np.vstack([ri, pad_i]), np.vstack([rr, pad_r])


@pytest.mark.parametrize("n, bin_size", [(0, 4), (1, 4), (400, 4), (400, 1), (2000, 3)])
def test_merged_contacts_match_the_numpy_reference(n, bin_size):
    """The same contacts in the same order, the same fibres, images and
    offsets exactly; the summed fields agree to round-off (sums of at most a
    few tens of O(1) terms: 1e-13 absolute)."""
    ri, rr = _records(n, seed=n + bin_size)
    got = merge_contact_records(ri, rr, n, bin_size)
    ref = naive_merge(ri, rr, n, bin_size)
    assert len(got.fibres) == len(ref[0])
    if n > 1:
        assert len(got.fibres) < n                  # some records merged
    assert np.array_equal(got.fibres, ref[0])
    assert np.array_equal(got.image_y, ref[4])
    assert np.array_equal(got.offset, ref[3])
    for a, b in ((got.s, ref[1]), (got.hess, ref[2]), (got.force, ref[5])):
        assert a.shape == b.shape and np.abs(a - b).max(initial=0.0) <= 1e-13 * max(
            1.0, np.abs(b).max(initial=0.0))
    assert np.all(got.fibres[:, 0] <= got.fibres[:, 1])
