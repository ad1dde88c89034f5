"""
The paper's 212-bit chromosome and its decoding into robot designs.

Layout (bit 0 first; every number is stored most significant bit first):

    bits   0- 11   12 x 1  sensor i on/off, in the fixed sensor order
    bits  12-119   12 x 9  sensor i heading, v * 360/512 degrees (full circle)
    bits 120-159    8 x 5  light range of sensors 4-11, (v + 1) * 434/32 cm
    bits 160-211   13 x 4  gait of rule i, rule 12 being the default gait

Beyond the paper, `pair_rules` > 0 appends P pair rules of 13 bits each (an
on bit, sensor a and sensor b as 4 bits each taken mod 12, a 4-bit gait): a
more expressive controller whose rule fires when two sensors detect at once.

The paper says both "212 bits" and "12 sets of 5 bits" for the ranges; 12 sets
of 5 would make 232 bits. Only the 8 light sensors have a range (the tactile
reach is fixed), and 8 x 5 = 40 is the number of range bits the paper itself
states, so this layout is the one that adds up to 212.
"""

import dataclasses
import functools

import numpy as np
import numpy.typing as npt
from servobot_sim.model.design import DesignBatch
from servobot_sim.model.sensor_base import LIGHT_SENSORS, NUM_RULES, NUM_SENSORS


@dataclasses.dataclass(frozen=True)
class GenomeLayout:
    """Bit widths of the chromosome's fields and how they decode."""

    heading_bits: int = 9
    range_bits: int = 5
    gait_bits: int = 4
    max_light_range_cm: float = 434.0
    pair_rules: int = 0
    pair_rule_bits: int = 13  # on bit, sensor a (4), sensor b (4), gait (4)

    @property
    def enabled_slice(self) -> slice:
        return slice(0, NUM_SENSORS)

    @property
    def heading_slice(self) -> slice:
        start = NUM_SENSORS
        return slice(start, start + NUM_SENSORS * self.heading_bits)

    @property
    def range_slice(self) -> slice:
        start = self.heading_slice.stop
        return slice(start, start + len(LIGHT_SENSORS) * self.range_bits)

    @property
    def gait_slice(self) -> slice:
        start = self.range_slice.stop
        return slice(start, start + NUM_RULES * self.gait_bits)

    @property
    def pair_slice(self) -> slice:
        start = self.gait_slice.stop
        return slice(start, start + self.pair_rules * self.pair_rule_bits)

    @property
    def length(self) -> int:
        return self.pair_slice.stop

    def segments(self) -> list[tuple[int, int]]:
        """
        Return the (start, stop) of each "set of bits", the unit of crossover.

        1 set of 12 on/off bits, 12 sets of heading bits, 8 of range bits and 13 of
        gait bits: 34 sets.
        """
        out = [(0, NUM_SENSORS)]
        for field, count, width in ((self.heading_slice, NUM_SENSORS, self.heading_bits),
                                    (self.range_slice, len(LIGHT_SENSORS), self.range_bits),
                                    (self.gait_slice, NUM_RULES, self.gait_bits)):
            out += [(field.start + i * width, field.start + (i + 1) * width)
                    for i in range(count)]
        start = self.pair_slice.start
        out += [(start + i * self.pair_rule_bits, start + (i + 1) * self.pair_rule_bits)
                for i in range(self.pair_rules)]
        return out

    def rule_mask(self) -> np.ndarray:
        """Return a bool mask of the rule (gait) bits, which mutate at their own rate."""
        mask = np.zeros(self.length, dtype=bool)
        mask[self.gait_slice] = True
        mask[self.pair_slice] = True
        return mask

    def range_cm(self, code: npt.ArrayLike) -> np.ndarray:
        return (np.asarray(code) + 1) * (self.max_light_range_cm / 2 ** self.range_bits)

    def heading_deg(self, code: npt.ArrayLike) -> np.ndarray:
        return np.asarray(code) * (360.0 / 2 ** self.heading_bits)


def _to_int(bits, width):
    """Read the last axis of bits (..., k * width) as k big-endian integers."""
    shaped = bits.reshape(bits.shape[:-1] + (-1, width)).astype(np.int64)
    return shaped @ _place_values(width)


@functools.lru_cache(maxsize=None)
def _place_values(width):
    """Return the place value of each of a width-bit number's bits, most significant first."""
    values = 1 << np.arange(width - 1, -1, -1, dtype=np.int64)
    values.flags.writeable = False
    return values


def _to_bits(values, width):
    values = np.asarray(values, dtype=np.int64)
    bits = (values[..., None] >> np.arange(width - 1, -1, -1)) & 1
    return bits.reshape(values.shape[:-1] + (-1,)).astype(np.uint8)


def decode(genomes: npt.ArrayLike, layout: GenomeLayout = GenomeLayout()) -> DesignBatch:
    """Decode genomes (P, 212) of 0/1 into a DesignBatch of P designs."""
    genomes = np.asarray(genomes)
    if genomes.ndim != 2 or genomes.shape[1] != layout.length:
        raise ValueError(f'genomes must have shape (P, {layout.length}), not {genomes.shape}')
    n = len(genomes)
    ranges = np.zeros((n, NUM_SENSORS))
    ranges[:, LIGHT_SENSORS] = layout.range_cm(
        _to_int(genomes[:, layout.range_slice], layout.range_bits))
    if layout.pair_rules:
        pairs = genomes[:, layout.pair_slice].reshape(n, layout.pair_rules,
                                                       layout.pair_rule_bits)
        on = pairs[:, :, 0].astype(bool)
        fields = _to_int(pairs[:, :, 1:].reshape(n, -1), 4).reshape(n, layout.pair_rules, 3)
        pair_rules = np.stack([np.where(on, fields[:, :, 0] % NUM_SENSORS, -1),
                               fields[:, :, 1] % NUM_SENSORS, fields[:, :, 2]], axis=2)
    else:  # what the lines above make of no pair rules
        pair_rules = np.zeros((n, 0, 3), dtype=np.int64)
    return DesignBatch(
        enabled=genomes[:, layout.enabled_slice].astype(bool),
        heading_deg=layout.heading_deg(_to_int(genomes[:, layout.heading_slice],
                                               layout.heading_bits)),
        range_cm=ranges,
        rule_gait=_to_int(genomes[:, layout.gait_slice], layout.gait_bits),
        pair_rules=pair_rules)


def encode(designs: DesignBatch, layout: GenomeLayout = GenomeLayout()) -> np.ndarray:
    """
    Encode a DesignBatch into genomes; headings and ranges round to the nearest code.

    decode(encode(d)) == d for every design that decode can produce.
    """
    heading_code = np.rint(np.mod(designs.heading_deg, 360.0) / 360.0
                           * 2 ** layout.heading_bits).astype(np.int64) % 2 ** layout.heading_bits
    step = layout.max_light_range_cm / 2 ** layout.range_bits
    range_code = np.clip(np.rint(designs.range_cm[:, LIGHT_SENSORS] / step) - 1, 0,
                         2 ** layout.range_bits - 1).astype(np.int64)
    pairs = designs.pair_rules.reshape(len(designs), -1, 3)
    if pairs.shape[1] != layout.pair_rules:
        raise ValueError(f'designs have {pairs.shape[1]} pair rules, the layout '
                         f'{layout.pair_rules}')
    on = (pairs[:, :, 0] >= 0).astype(np.uint8)[:, :, None]
    codes = np.where(pairs < 0, 0, pairs)
    pair_bits = np.concatenate([on, _to_bits(codes.reshape(len(designs), -1), 4).reshape(
        len(designs), layout.pair_rules, 12)], axis=2).reshape(len(designs), -1)
    return np.concatenate([
        designs.enabled.astype(np.uint8),
        _to_bits(heading_code, layout.heading_bits),
        _to_bits(range_code, layout.range_bits),
        _to_bits(designs.rule_gait, layout.gait_bits),
        pair_bits,
    ], axis=1)
