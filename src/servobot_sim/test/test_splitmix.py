"""splitmix64's mixer over arrays, numpy scalars and Python integers."""

import warnings

import numpy as np

from servobot_sim.model.splitmix import mix64, mix64_int


def _finaliser(x):
    """Return splitmix64's output of x - GAMMA, written out on Python integers."""
    mask = (1 << 64) - 1
    z = (x + 0x9E3779B97F4A7C15) & mask
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & mask
    return z ^ (z >> 31)


def test_mix64_of_arrays_scalars_and_integers_agree_without_overflow_warnings():
    values = [0, 1, 2**63, 2**64 - 1, 0x123456789ABCDEF0] + list(range(2**64 - 300, 2**64))
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        mixed = mix64(np.array(values, dtype=np.uint64).reshape(-1, 5))
        scalars = [mix64(np.uint64(value)) for value in values[:5]]
    assert mixed.dtype == np.uint64 and mixed.shape == (61, 5)
    assert mixed.ravel().tolist() == [_finaliser(value) for value in values]
    assert [int(s) for s in scalars] == [mix64_int(v) for v in values[:5]] \
        == [_finaliser(value) for value in values[:5]]
    assert all(isinstance(s, np.uint64) for s in scalars)


def test_mix64_gives_the_published_splitmix64_sequence_of_seed_0():
    # The first three outputs of Vigna's splitmix64.c seeded with 0: the generator
    # adds GAMMA to its state, then mixes (so output k is mix64 of k x GAMMA).
    gamma = 0x9E3779B97F4A7C15
    published = [0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4, 0x06C45D188009454F]
    assert [mix64_int(k * gamma % 2**64) for k in range(3)] == published
    assert [_finaliser(k * gamma % 2**64) for k in range(3)] == published
