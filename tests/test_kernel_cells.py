"""The reference kernel's cell list finds exactly the pairs an all-pairs search finds."""

from __future__ import annotations

import numpy as np
import pytest

from granlab.physics.cells import _ragged_arange, brute_force_pairs, candidate_pairs


def as_set(i, j):
    return set(zip(i.tolist(), j.tolist()))


@pytest.mark.parametrize("seed,n,skin", [(1, 400, 0.0), (2, 800, 0.002), (3, 50, 0.01)])
def test_cell_list_finds_every_near_pair_once(seed, n, skin):
    rng = np.random.default_rng(seed)
    radius = rng.choice([0.0035, 0.0065, 0.011], n) * rng.uniform(0.9, 1.1, n)  # Class 5 sizes
    position = rng.uniform(-0.1, 0.1, (n, 3)) * np.array([1.0, 1.0, 0.5])
    i, j = candidate_pairs(position, radius, skin)
    assert len(i) == len(as_set(i, j))            # each pair once
    assert np.all(i < j)
    assert as_set(i, j) == as_set(*brute_force_pairs(position, radius, skin))
    assert len(i) > 0


def test_ragged_arange_matches_a_loop():
    starts, counts = np.array([4, 5, 0, 9, 2]), np.array([0, 3, 0, 2, 1])
    expected = np.concatenate([np.arange(s, s + c) for s, c in zip(starts, counts)])
    np.testing.assert_array_equal(_ragged_arange(starts, counts), expected)
