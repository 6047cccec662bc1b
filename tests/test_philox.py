"""Counter-based random numbers: the Random123 known answers and the distributions drawn from them."""

import numpy as np
import pytest
from scipy import stats

from openmm_mpc.physics.philox import gamma_variates, philox4x32_10, seed_key, uniforms

# Random123 tests/kat_vectors, "philox4x32 10" lines: counter (4 words), key (2 words), result (4 words).
KNOWN_ANSWERS = [
    ((0, 0, 0, 0), (0, 0), (0x6627E8D5, 0xE169C58D, 0xBC57AC4C, 0x9B00DBD8)),
    ((0xFFFFFFFF,) * 4, (0xFFFFFFFF, 0xFFFFFFFF), (0x408F276D, 0x41C83B0E, 0xA20BC7C6, 0x6D5451FD)),
    ((0x243F6A88, 0x85A308D3, 0x13198A2E, 0x03707344), (0xA4093822, 0x299F31D0),
     (0xD16CFE09, 0x94FDCCEB, 0x5001E420, 0x24126EA1)),
]


@pytest.mark.parametrize("counter, key, expected", KNOWN_ANSWERS)
def test_known_answers(counter, key, expected):
    assert tuple(int(word) for word in philox4x32_10(counter, key)) == expected


def test_vectorised_equals_scalar():
    index = np.arange(50, dtype=np.uint64)
    batch = philox4x32_10((index, 7, 0, 1), seed_key(99))
    for i in (0, 17, 49):
        single = philox4x32_10((i, 7, 0, 1), seed_key(99))
        assert [int(word[i]) for word in batch] == [int(word) for word in single]


def test_uniforms_are_open_unit_interval_and_uniform():
    u = uniforms(5, np.arange(20000, dtype=np.uint64), 3, 0, 1).ravel()
    assert u.min() > 0.0 and u.max() < 1.0
    # KS test at false-alarm rate 1e-3 (the seed is fixed, so this is a fixed check of quality).
    assert stats.kstest(u, "uniform").pvalue > 1e-3


def test_streams_depend_on_every_counter_word_and_seed():
    base = uniforms(5, 10, 3, 0, 1)
    for other in (uniforms(6, 10, 3, 0, 1), uniforms(5, 11, 3, 0, 1), uniforms(5, 10, 4, 0, 1),
                  uniforms(5, 10, 3, 1, 1), uniforms(5, 10, 3, 0, 2)):
        assert not np.any(other == base)


@pytest.mark.parametrize("shape", [1.5, 3.0, 13.5])
def test_gamma_variates_mean_and_variance(shape):
    n = 40000
    draws = gamma_variates(3, np.arange(n, dtype=np.uint64), 2, 1, np.full(n, shape))
    # Gamma(k, 1): mean k, variance k. Sample-mean tolerance: 5 standard errors (false alarm ~6e-7).
    assert abs(draws.mean() - shape) < 5 * np.sqrt(shape / n)
    # Variance estimate has standard error ≈ sqrt((μ4 − σ⁴)/n) with μ4 = 3k² + 6k for Gamma.
    assert abs(draws.var() - shape) < 5 * np.sqrt((3 * shape**2 + 6 * shape - shape**2) / n)
    assert stats.kstest(draws, "gamma", args=(shape,)).pvalue > 1e-3
