"""
The paper's generational GA as an ask/tell loop, with a DEAP-style logbook.

    ga = GeneticAlgorithm(settings, seed)
    while not ga.done:
        genomes = ga.ask()
        ga.tell(fitness, successes, robot_steps)     # one generation

A checkpoint (state_dict) holds the population, the best design so far, the
logbook and the generator's state, so a resumed run continues exactly.
"""

from collections.abc import Mapping
import dataclasses
import json
from typing import Any

import numpy as np
import numpy.typing as npt
from servobot_sim.model.sensor_base import NUM_SENSORS, SENSOR_NAMES
from servobot_sim.model.splitmix import mix64, mix64_int

from servobot_ga.genome import GenomeLayout
from servobot_ga.operators import (crossover_apply, crossover_draws, mutation_flips,
                                   roulette_cdf, roulette_pick_from_cdf)

_MASK64 = (1 << 64) - 1


@dataclasses.dataclass(frozen=True)
class GASettings:
    """Sizes and rates, with the paper's values as defaults."""

    population_size: int = 256
    generations: int = 512
    elitism: int = 1
    crossover_rate: float = 1.0
    rule_mutation_rate: float = 0.01
    mutation_rate_after_success: float = 0.01
    mutation_rate_before_success: float = 0.06

    def validate(self, source: str = 'GA settings') -> None:
        from servobot_sim.model.config import ConfigError
        if self.population_size < 2:
            raise ConfigError(source, 'population_size', self.population_size, 'must be >= 2')
        if self.generations < 1:
            raise ConfigError(source, 'generations', self.generations, 'must be >= 1')
        if not 0 <= self.elitism < self.population_size:
            raise ConfigError(source, 'elitism', self.elitism,
                              f'must be in 0..{self.population_size - 1}')
        for name in ('crossover_rate', 'rule_mutation_rate', 'mutation_rate_after_success',
                     'mutation_rate_before_success'):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ConfigError(source, name, value, 'must be within 0-1')


def trial_seeds(run_seed: int, generation: int, individuals: npt.ArrayLike,
                trials: int) -> np.ndarray:
    """
    Return the (len(individuals), trials) seeds of one generation's trials.

    Each seed is a hash of (run seed, generation, individual, trial) alone, so a
    result never depends on which worker ran it, in what order, or on a resume.
    """
    ind = np.asarray(individuals, dtype=np.uint64)[:, None]
    trial = np.arange(trials, dtype=np.uint64)[None, :]
    # The scalar steps on Python integers: the same 64-bit arithmetic, far cheaper.
    run_generation = mix64_int(mix64_int(run_seed & _MASK64) ^ (generation & _MASK64))
    return mix64(mix64(np.uint64(run_generation) ^ ind) ^ trial)


def generation_rng(run_seed: int, generation: int) -> np.random.Generator:
    """Return the generator of a generation's obstacle jitter."""
    return np.random.default_rng([run_seed & _MASK64, generation, 0x6A177E12])


@dataclasses.dataclass
class BreedingDraws:
    """The random numbers of one breeding, in the order they are drawn."""

    selection: np.ndarray  # uniforms of roulette selection (or uniform parent indices)
    crossing: np.ndarray   # one uniform per pair: it crosses when below crossover_rate
    cuts: np.ndarray       # (pairs, segments) cut points
    mutation: np.ndarray   # (children, genome length) uniforms: a bit flips below its rate


def logbook_text(saved: np.ndarray) -> str:
    """Return the JSON text of a checkpoint's logbook: UTF-8 bytes (a string before 2026-12-24)."""
    return saved.tobytes().decode() if saved.dtype == np.uint8 else str(saved)


class GeneticAlgorithm:
    """Roulette selection, per-set single-point crossover, adaptive bit-flip mutation."""

    def __init__(self, settings: GASettings, seed: int,
                 layout: GenomeLayout = GenomeLayout()) -> None:
        settings.validate()
        self.settings = settings
        self.layout = layout
        self.seed = int(seed)
        self.rng = np.random.default_rng(np.random.SeedSequence(self.seed))
        self.generation = 0
        self.population = self.rng.integers(
            0, 2, size=(settings.population_size, layout.length), dtype=np.uint8)
        if layout.pair_rules:
            # Pair rules start switched off: evolution turns them on where they pay.
            on_bits = layout.pair_slice.start + layout.pair_rule_bits * np.arange(
                layout.pair_rules)
            self.population[:, on_bits] = 0
        self.logbook: list[dict[str, Any]] = []
        # The logbook's records as JSON, the last one left out (the caller may still add
        # to it): a checkpoint encodes only the records that came since the last one.
        self._logbook_json: list[str] = []
        # The last evaluated generation and its fitness (validation ranks by it).
        self.evaluated_population: np.ndarray | None = None
        self.evaluated_fitness: np.ndarray | None = None
        self.segments = layout.segments()
        self.rule_mask = layout.rule_mask()
        # Each bit's mutation rates, by (rule rate, other rate): made once, not each breeding.
        self._rates: dict[tuple[float, float], np.ndarray] = {}
        # The generator prepare_breeding draws ahead from; it and self.rng change
        # places at each breeding that uses the draws (one made once, not each time).
        self._spare_rng = np.random.Generator(np.random.PCG64(0))
        # The next breeding's random numbers, drawn ahead by prepare_breeding (while the
        # workers compute) from a copy of the generator: (draws, the copy after them).
        self._prepared: tuple[BreedingDraws, np.random.Generator] | None = None

    @property
    def done(self) -> bool:
        return self.generation >= self.settings.generations

    def ask(self) -> np.ndarray:
        """Return the genomes of the current generation, to be evaluated."""
        return self.population

    def tell(self, fitness: npt.ArrayLike, successes: npt.ArrayLike, robot_steps: int = 0,
             wall_time_s: float = 0.0, max_fitness: float = 1.0) -> dict[str, Any]:
        """
        Record the current generation's fitness and breed the next generation.

        successes[i] is the number of trials of individual i that reached the
        target. Returns the generation's logbook record.
        """
        fitness = np.asarray(fitness, dtype=np.float64)
        successes = np.asarray(successes)
        n = self.settings.population_size
        if fitness.shape != (n,) or successes.shape != (n,):
            raise ValueError(f'tell needs {n} fitness values and successes')
        order = np.argsort(-fitness, kind='stable')
        best = int(order[0])
        # The elite's sensors straight from its on/off bits: the caller holds the
        # generation's decoded designs, so the elite is not decoded again here.
        best_enabled = self.population[best, self.layout.enabled_slice].astype(bool).tolist()
        top, mean = float(fitness[best]), float(fitness.mean())
        std, low = float(fitness.std()), float(fitness.min())
        succeeded = successes > 0
        record = {
            'generation': self.generation,
            'best': top,
            'mean': mean,
            'std': std,
            'min': low,
            'best_pct': 100.0 * top / max_fitness,
            'mean_pct': 100.0 * mean / max_fitness,
            'std_pct': 100.0 * std / max_fitness,
            'min_pct': 100.0 * low / max_fitness,
            'successes': int(succeeded.sum()),
            'best_successes': int(successes[best]),
            'best_sensors': sum(best_enabled),
            'best_sensor_names': '+'.join(
                SENSOR_NAMES[k] for k in range(NUM_SENSORS) if best_enabled[k]),
            'robot_steps': int(robot_steps),
            'wall_time_s': float(wall_time_s),
        }
        self.logbook.append(record)
        self.current_best_index = best  # the elite's index in the generation just told
        self.evaluated_population, self.evaluated_fitness = self.population, fitness.copy()
        self.population = self._breed(fitness, order, any_success=bool(succeeded.any()))
        self.generation += 1
        return record

    def prepare_breeding(self) -> None:
        """
        Draw the next breeding's random numbers now, before the fitness is known.

        Nothing the GA reports changes (state_dict still holds the generator as it
        was): tell uses these draws when selection is by fitness, as it nearly always
        is; when it is uniform (all fitness equal) they are dropped and drawn anew.
        The results are those of drawing in tell.
        """
        if self._prepared is None:
            ahead = self._spare_rng
            if type(ahead.bit_generator) is not type(self.rng.bit_generator):
                ahead = np.random.Generator(type(self.rng.bit_generator)())
            ahead.bit_generator.state = self.rng.bit_generator.state
            self._prepared = (self._draw(ahead, by_fitness=True), ahead)

    def _draw(self, rng, by_fitness):
        """Draw a breeding's random numbers from rng, in the order breeding uses them."""
        n = self.settings.population_size
        children = n - self.settings.elitism
        pairs = (children + 1) // 2
        selection = rng.random(2 * pairs) if by_fitness \
            else rng.integers(0, n, size=2 * pairs)
        crossing, cuts = crossover_draws(pairs, self.segments, rng)
        mutation = rng.random((children, self.layout.length))
        return BreedingDraws(selection, crossing, cuts, mutation)

    def _breed(self, fitness, order, any_success):
        s = self.settings
        cdf = roulette_cdf(fitness)
        prepared, self._prepared = self._prepared, None
        if prepared is not None and cdf is not None:
            draws, ahead = prepared
            self.rng, self._spare_rng = ahead, self.rng
        else:
            draws = self._draw(self.rng, cdf is not None)
        parents = roulette_pick_from_cdf(cdf, draws.selection) if cdf is not None \
            else draws.selection
        pairs = len(draws.crossing)
        parent_genomes = self.population[parents]
        child_a, child_b = crossover_apply(parent_genomes[:pairs], parent_genomes[pairs:],
                                           self.segments, draws.crossing < s.crossover_rate,
                                           draws.cuts)
        other_rate = s.mutation_rate_after_success if any_success \
            else s.mutation_rate_before_success
        rates = self._rates.get((s.rule_mutation_rate, other_rate))
        if rates is None:
            rates = np.where(self.rule_mask, s.rule_mutation_rate, other_rate)
            self._rates[(s.rule_mutation_rate, other_rate)] = rates
        # The elite, then the children (a's, then b's up to the count), mutated in place.
        bred = np.empty_like(self.population)
        bred[:s.elitism] = self.population[order[:s.elitism]]
        children = bred[s.elitism:]
        children[:pairs] = child_a[:len(children)]
        children[pairs:] = child_b[:len(children) - pairs]
        children ^= mutation_flips(rates, draws.mutation)
        return bred

    def state_dict(self) -> dict[str, np.ndarray]:
        """Return everything needed to resume: population, logbook, RNG state."""
        return {
            'generation': np.array(self.generation),
            'seed': np.array(self.seed),
            'population': self.population,
            'evaluated_population': (self.evaluated_population
                                     if self.evaluated_population is not None
                                     else np.zeros((0, self.layout.length), dtype=np.uint8)),
            'evaluated_fitness': (self.evaluated_fitness if self.evaluated_fitness is not None
                                  else np.zeros(0)),
            'logbook': np.frombuffer(self._logbook_text().encode(), dtype=np.uint8),
            'rng_state': np.array(json.dumps(self.rng.bit_generator.state)),
            'settings': np.array(json.dumps(dataclasses.asdict(self.settings))),
        }

    def _logbook_text(self) -> str:
        """
        Return json.dumps(self.logbook), each record encoded once over the checkpoints.

        The whole logbook as one numpy string (4 bytes a character), encoded anew at
        every checkpoint, made a checkpoint of a 2000-generation run take about 45 ms
        (every 10 generations, on the generation's time), growing with the run.
        """
        final = max(len(self.logbook) - 1, 0)
        if len(self._logbook_json) > final:  # the logbook was cut or replaced
            self._logbook_json = []
        self._logbook_json += map(json.dumps, self.logbook[len(self._logbook_json):final])
        return '[' + ', '.join(self._logbook_json + [json.dumps(record) for record in
                                                     self.logbook[final:]]) + ']'

    def load_state_dict(self, state: Mapping[str, np.ndarray]) -> None:
        if int(state['seed']) != self.seed:
            raise ValueError(f'checkpoint is of seed {int(state["seed"])}, not {self.seed}')
        saved = json.loads(str(state['settings']))
        # A resumed run may be given more (or fewer) generations; nothing else may change.
        changed = {k: (saved.get(k), v) for k, v in dataclasses.asdict(self.settings).items()
                   if k != 'generations' and saved.get(k) != v}
        if changed:
            raise ValueError(f'checkpoint was made with other GA settings (saved, now): {changed}')
        self.generation = int(state['generation'])
        self.population = np.array(state['population'], dtype=np.uint8)
        if 'evaluated_population' in state and len(state['evaluated_fitness']):
            self.evaluated_population = np.array(state['evaluated_population'], dtype=np.uint8)
            self.evaluated_fitness = np.array(state['evaluated_fitness'], dtype=np.float64)
        self.logbook = json.loads(logbook_text(state['logbook']))
        self._logbook_json = []
        self.rng.bit_generator.state = json.loads(str(state['rng_state']))
        self._prepared = None
