"""GA operators on whole populations (numpy arrays) with an explicit Generator."""

import numpy as np
import numpy.typing as npt


def roulette_select(fitness: npt.ArrayLike, count: int,
                    rng: np.random.Generator) -> np.ndarray:
    """
    Pick `count` parent indices with probability proportional to fitness.

    Fitness below zero is shifted up to zero first; a population whose fitness
    is all zero (or all equal after the shift) is selected uniformly.
    """
    if not roulette_weights_usable(fitness):
        return rng.integers(0, len(np.asarray(fitness)), size=count)
    return roulette_pick(fitness, rng.random(count))


def roulette_weights_usable(fitness: npt.ArrayLike) -> bool:
    """Return whether fitness gives selection weights (else selection is uniform)."""
    fitness = np.asarray(fitness, dtype=np.float64)
    total = (fitness - min(0.0, fitness.min())).sum()
    return bool(np.isfinite(total) and total > 0.0)


def roulette_pick(fitness: npt.ArrayLike, uniforms: np.ndarray) -> np.ndarray:
    """
    Return the parents that uniforms in [0, 1) pick, in proportion to fitness.

    The arithmetic of numpy's Generator.choice(n, p=...) given the same uniforms,
    so that the draws can be made before the fitness is known.
    """
    fitness = np.asarray(fitness, dtype=np.float64)
    weights = fitness - min(0.0, fitness.min())
    cdf = (weights / weights.sum()).cumsum()
    cdf /= cdf[-1]
    return cdf.searchsorted(uniforms, side='right').astype(np.int64)


def segment_crossover(parents_a: np.ndarray, parents_b: np.ndarray,
                      segments: list[tuple[int, int]], rate: float,
                      rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """
    Single-point crossover within every set of bits, for pairs of parents.

    For each pair (with probability `rate`) and each segment (start, stop) a cut
    point c is drawn in [start + 1, stop - 1]; the first child takes a's bits
    before c and b's from c on, the second child the reverse.
    """
    crossing, cuts = crossover_draws(len(parents_a), segments, rng)
    return crossover_apply(parents_a, parents_b, segments, crossing < rate, cuts)


def crossover_draws(pairs: int, segments: list[tuple[int, int]],
                    rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """
    Draw a crossover's random numbers: (one uniform per pair, cuts of shape (pairs, segments)).

    The cuts are drawn segment by segment (the draw order is part of the results).
    """
    crossing = rng.random(pairs)
    cuts = np.empty((pairs, len(segments)), dtype=np.int64)
    for index, (start, stop) in enumerate(segments):
        cuts[:, index] = rng.integers(start + 1, stop, size=pairs) if stop - start > 1 \
            else stop
    return crossing, cuts


def crossover_apply(parents_a: np.ndarray, parents_b: np.ndarray,
                    segments: list[tuple[int, int]], crossing: np.ndarray,
                    cuts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cross the pairs where crossing is true at cuts (from crossover_draws)."""
    positions = np.arange(parents_a.shape[1])
    # The mask is built in one whole-array step: each position compares itself with its
    # own segment's cut. Positions outside every segment are never taken (their column
    # is the genome's length).
    segment_of = np.full(positions.size, len(segments))
    taken_to = 0
    for index in sorted(range(len(segments)), key=lambda k: segments[k]):
        start, stop = segments[index]
        if start < taken_to:
            raise ValueError(f'segments overlap at ({start}, {stop})')
        taken_to = max(taken_to, stop)
        segment_of[start:stop] = index
    all_cuts = np.concatenate([cuts, np.full((len(cuts), 1), positions.size)], axis=1)
    take_b = positions[None, :] >= all_cuts[:, segment_of]
    take_b &= crossing[:, None]
    return np.where(take_b, parents_b, parents_a), np.where(take_b, parents_a, parents_b)


def bit_flip_mutation(genomes: np.ndarray, rates: float | np.ndarray,
                      rng: np.random.Generator) -> np.ndarray:
    """Flip each bit with its own probability; rates broadcasts over the bit axis."""
    return mutation_apply(genomes, rates, rng.random(genomes.shape))


def mutation_apply(genomes: np.ndarray, rates: float | np.ndarray,
                   uniforms: np.ndarray) -> np.ndarray:
    """Flip the bits whose uniform in [0, 1) is below their rate."""
    return genomes ^ (uniforms < rates).astype(genomes.dtype)
