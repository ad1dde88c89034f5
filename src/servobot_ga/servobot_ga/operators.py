"""GA operators on whole populations (numpy arrays) with an explicit Generator."""

import functools

import numpy as np
import numpy.typing as npt

_LOW_32 = np.uint64(0xFFFFFFFF)
_SHIFT_32 = np.uint64(32)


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
    return roulette_cdf(fitness) is not None


def roulette_cdf(fitness: npt.ArrayLike) -> np.ndarray | None:
    """
    Return roulette selection's cumulative weights, or None when selection is uniform.

    One pass over the fitness serves both the test of roulette_weights_usable
    and the picks of roulette_pick_from_cdf.
    """
    fitness = np.asarray(fitness, dtype=np.float64)
    weights = fitness - min(0.0, fitness.min())
    total = weights.sum()
    if not (np.isfinite(total) and total > 0.0):
        return None
    cdf = (weights / total).cumsum()
    cdf /= cdf[-1]
    return cdf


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
    return roulette_pick_from_cdf(cdf, uniforms)


def roulette_pick_from_cdf(cdf: np.ndarray, uniforms: np.ndarray) -> np.ndarray:
    """Return the parents that uniforms in [0, 1) pick from roulette_cdf's weights."""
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

    The numbers are those of drawing the cuts segment by segment, rng.integers(start
    + 1, stop, size=pairs) each (crossover_cuts_by_segment; the draw order is part of
    the results), made in one draw: numpy bounds an int64 of a range below 2**32 by
    Lemire's method on the generator's 32-bit outputs, so the block of all those
    outputs, scaled per segment, gives the same cuts and leaves the generator in the
    same state, unless a 32-bit output is rejected (for the paper's layout, once in
    some 2 million breedings); then the cuts are drawn anew segment by segment.
    """
    crossing = rng.random(pairs)
    plan = _cut_plan(tuple(segments))
    if plan.wide:
        return crossing, crossover_cuts_by_segment(pairs, segments, rng)
    if plan.drawn.size == 0:
        return crossing, np.repeat(plan.fixed, pairs, axis=0)
    before = rng.bit_generator.state
    outputs = rng.integers(0, 1 << 32, size=(plan.drawn.size, pairs), dtype=np.uint32)
    # (x * span) mod 2**32, the part Lemire's rejection looks at, in wrapping uint32.
    if (outputs * plan.spans_32 < plan.thresholds_32).any():
        rng.bit_generator.state = before
        return crossing, crossover_cuts_by_segment(pairs, segments, rng)
    scaled = outputs.astype(np.uint64)
    scaled *= plan.spans
    scaled >>= _SHIFT_32
    # Built segment by segment (rows), as drawn; returned pair by pair.
    cuts = np.repeat(plan.fixed.T, pairs, axis=1)
    cuts[plan.drawn] += scaled.view(np.int64)  # each below 2**32: the same numbers
    return crossing, np.ascontiguousarray(cuts.T)


def crossover_cuts_by_segment(pairs: int, segments: list[tuple[int, int]],
                              rng: np.random.Generator) -> np.ndarray:
    """Draw the (pairs, segments) cut points one segment after the other."""
    cuts = np.empty((pairs, len(segments)), dtype=np.int64)
    for index, (start, stop) in enumerate(segments):
        cuts[:, index] = rng.integers(start + 1, stop, size=pairs) if stop - start > 1 \
            else stop
    return cuts


class _CutPlan:
    """What crossover_draws needs of a list of segments, worked out once per list."""

    def __init__(self, segments: tuple[tuple[int, int], ...]) -> None:
        # numpy draws nothing for a one-bit set (its cut is its stop, never reached)
        # nor for a two-bit set (its one cut is its middle).
        self.fixed = np.array([[stop if stop - start <= 1 else start + 1
                                for start, stop in segments]], dtype=np.int64)
        self.drawn = np.array([index for index, (start, stop) in enumerate(segments)
                               if stop - start > 2], dtype=np.intp)
        # Lemire: a 32-bit output x gives (x * span) >> 32, span being the count of
        # cut points; it is rejected when (x * span) mod 2**32 < 2**32 mod span.
        spans = [segments[index][1] - segments[index][0] - 1 for index in self.drawn]
        # numpy takes 64-bit outputs for a span beyond 2**32: drawn segment by segment.
        self.wide = any(span > 1 << 32 for span in spans)
        self.spans = np.array(spans, dtype=np.uint64)[:, None]
        self.spans_32 = (self.spans & _LOW_32).astype(np.uint32)
        self.thresholds_32 = np.array([(1 << 32) % span for span in spans],
                                      dtype=np.uint32)[:, None]


@functools.lru_cache(maxsize=16)
def _cut_plan(segments: tuple[tuple[int, int], ...]) -> _CutPlan:
    return _CutPlan(segments)


def crossover_apply(parents_a: np.ndarray, parents_b: np.ndarray,
                    segments: list[tuple[int, int]], crossing: np.ndarray,
                    cuts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cross the pairs where crossing is true at cuts (from crossover_draws)."""
    positions, segment_of = _segment_map(tuple(segments), parents_a.shape[1])
    # The mask is built in one whole-array step: each position compares itself with its
    # own segment's cut. Positions outside every segment are never taken (their column
    # is the genome's length), nor any position of a pair that does not cross (its cuts
    # are the genome's length too).
    length = positions.size
    all_cuts = np.full((len(cuts), len(segments) + 1), length, dtype=positions.dtype)
    all_cuts[:, :-1] = np.where(crossing[:, None],
                                np.minimum(np.maximum(cuts, 0), length), length)
    take_b = positions >= all_cuts[:, segment_of]
    if parents_a.dtype == np.uint8 and parents_b.dtype == np.uint8:
        # The bits that differ, where b's are taken: flipping them swaps a's for b's.
        swapped = parents_a ^ parents_b
        swapped *= take_b.view(np.uint8)
        return parents_a ^ swapped, parents_b ^ swapped
    return np.where(take_b, parents_b, parents_a), np.where(take_b, parents_a, parents_b)


@functools.lru_cache(maxsize=16)
def _segment_map(segments: tuple[tuple[int, int], ...],
                 length: int) -> tuple[np.ndarray, np.ndarray]:
    """Return (positions, the segment of each position, len(segments) outside all)."""
    # Positions and cuts compared in the smallest integers that hold a genome's length.
    positions = np.arange(length, dtype=np.int16 if length < 1 << 15 else np.int64)
    segment_of = np.full(positions.size, len(segments))
    taken_to = 0
    for index in sorted(range(len(segments)), key=lambda k: segments[k]):
        start, stop = segments[index]
        if start < taken_to:
            raise ValueError(f'segments overlap at ({start}, {stop})')
        taken_to = max(taken_to, stop)
        segment_of[start:stop] = index
    positions.flags.writeable = False
    segment_of.flags.writeable = False
    return positions, segment_of


def bit_flip_mutation(genomes: np.ndarray, rates: float | np.ndarray,
                      rng: np.random.Generator) -> np.ndarray:
    """Flip each bit with its own probability; rates broadcasts over the bit axis."""
    return mutation_apply(genomes, rates, rng.random(genomes.shape))


def mutation_apply(genomes: np.ndarray, rates: float | np.ndarray,
                   uniforms: np.ndarray) -> np.ndarray:
    """Flip the bits whose uniform in [0, 1) is below their rate."""
    return genomes ^ (mutation_flips(rates, uniforms) if genomes.dtype == np.uint8
                      else (uniforms < rates).astype(genomes.dtype))


def mutation_flips(rates: float | np.ndarray, uniforms: np.ndarray) -> np.ndarray:
    """Return 1 (uint8) where a bit's uniform is below its rate, else 0: what to flip."""
    # A bool array read as uint8 is its 0/1 values: no copy.
    return (uniforms < rates).view(np.uint8)
