"""
splitmix64 (Steele, Lea and Flood 2014): the project's one 64-bit mixer.

The kernel steps each robot's random state with it (compiled, one value at a
time, from these constants); the GA hashes (run seed, generation, individual,
trial) into trial seeds with `mix64`, over whole arrays.
"""

import numpy as np
import numpy.typing as npt

GAMMA = 0x9E3779B97F4A7C15    # the golden-ratio increment of the state
MULTIPLIER_1 = 0xBF58476D1CE4E5B9
MULTIPLIER_2 = 0x94D049BB133111EB


_MASK64 = (1 << 64) - 1
_GAMMA, _MULTIPLIER_1, _MULTIPLIER_2 = (np.uint64(GAMMA), np.uint64(MULTIPLIER_1),
                                        np.uint64(MULTIPLIER_2))
_27, _30, _31 = np.uint64(27), np.uint64(30), np.uint64(31)


def mix64_int(x: int) -> int:
    """Return mix64 of one value on Python integers (x taken modulo 2**64)."""
    z = (x + GAMMA) & _MASK64
    z = ((z ^ (z >> 30)) * MULTIPLIER_1) & _MASK64
    z = ((z ^ (z >> 27)) * MULTIPLIER_2) & _MASK64
    return z ^ (z >> 31)


def mix64(x: npt.ArrayLike) -> np.ndarray:
    """Return splitmix64's output for states x - GAMMA: finaliser(x + GAMMA), over uint64."""
    z: np.ndarray = np.asarray(x, dtype=np.uint64)
    if z.ndim == 0:  # numpy warns of a scalar's overflow, never of an array's
        with np.errstate(over='ignore'):
            z = z + _GAMMA
            z = (z ^ (z >> _30)) * _MULTIPLIER_1
            z = (z ^ (z >> _27)) * _MULTIPLIER_2
        return z ^ (z >> _31)
    z = z + _GAMMA  # a new array, mixed in place from here on
    z ^= z >> _30
    z *= _MULTIPLIER_1
    z ^= z >> _27
    z *= _MULTIPLIER_2
    z ^= z >> _31
    return z
