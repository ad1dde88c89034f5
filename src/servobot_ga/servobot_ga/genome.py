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


class _PackedFields:
    """
    Where decode finds its numbers in a genome packed 8 bits a byte, for one layout.

    Numbers in the order decode reads them: the headings, the ranges, the rule
    gaits, then each pair rule's three 4-bit fields. Each is read from the 3
    bytes that hold it: (b0 << 16 | b1 << 8 | b2) >> shift, masked to its width.
    """

    def __init__(self, layout: GenomeLayout) -> None:
        groups = [(layout.heading_slice.start, layout.heading_bits, NUM_SENSORS),
                  (layout.range_slice.start, layout.range_bits, len(LIGHT_SENSORS)),
                  (layout.gait_slice.start, layout.gait_bits, NUM_RULES)]
        groups += [(layout.pair_slice.start + rule * layout.pair_rule_bits + 1, 4, 3)
                   for rule in range(layout.pair_rules)]
        starts, widths = [], []
        for start, width, count in groups:
            starts += [start + k * width for k in range(count)]
            widths += [width] * count
        # Only numbers of at most 17 bits lie within 3 bytes wherever they start.
        self.usable = max(widths) <= 17 and min(widths) >= 1 \
            and (layout.pair_rules == 0 or layout.pair_rule_bits == 13)
        first = np.array(starts) // 8
        self.windows = first[None, :] + np.arange(3)[:, None]  # (3, numbers) byte indices
        self.shifts = 24 - np.array(widths) - np.array(starts) % 8
        self.masks = (1 << np.array(widths, dtype=np.int64)) - 1
        self.packed_bytes = (layout.length + 7) // 8 + 2  # two bytes past the last read
        self.splits = np.cumsum([NUM_SENSORS, len(LIGHT_SENSORS), NUM_RULES])

    def read(self, genomes: np.ndarray) -> list[np.ndarray]:
        """Return [headings, ranges, gaits, pair fields] of 0/1 genomes, as int64."""
        packed = np.zeros((len(genomes), self.packed_bytes), dtype=np.uint8)
        packed[:, :-2] = np.packbits(genomes, axis=1)
        window = packed[:, self.windows].astype(np.int64)  # (n, 3, numbers)
        codes = window[:, 0] << 16
        codes |= window[:, 1] << 8
        codes |= window[:, 2]
        codes >>= self.shifts
        codes &= self.masks
        # Each part in its own C-ordered array, as _to_int gives it.
        return [np.ascontiguousarray(part) for part in np.split(codes, self.splits, axis=1)]


@functools.lru_cache(maxsize=16)
def _packed_fields(layout: GenomeLayout) -> _PackedFields:
    return _PackedFields(layout)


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
    packed = _packed_fields(layout)
    if n and packed.usable and (genomes.dtype == np.bool_ or (
            genomes.dtype == np.uint8 and genomes.max() <= 1)):
        # 0/1 genomes (the GA's): every number read at once from the packed bits, the
        # same integers _to_int makes field by field.
        heading, ranged, gait, paired = packed.read(genomes)
    else:
        heading = _to_int(genomes[:, layout.heading_slice], layout.heading_bits)
        ranged = _to_int(genomes[:, layout.range_slice], layout.range_bits)
        gait = _to_int(genomes[:, layout.gait_slice], layout.gait_bits)
        paired = None
    ranges = np.zeros((n, NUM_SENSORS))
    ranges[:, LIGHT_SENSORS] = layout.range_cm(ranged)
    if layout.pair_rules:
        pairs = genomes[:, layout.pair_slice].reshape(
            n, layout.pair_rules, layout.pair_rule_bits)
        on = pairs[:, :, 0].astype(bool)
        fields = (_to_int(pairs[:, :, 1:].reshape(n, -1), 4) if paired is None
                  else paired).reshape(n, layout.pair_rules, 3)
        pair_rules = np.stack([np.where(on, fields[:, :, 0] % NUM_SENSORS, -1),
                               fields[:, :, 1] % NUM_SENSORS, fields[:, :, 2]], axis=2)
    else:  # what the lines above make of no pair rules
        pair_rules = np.zeros((n, 0, 3), dtype=np.int64)
    return DesignBatch(
        enabled=genomes[:, layout.enabled_slice].astype(bool),
        heading_deg=layout.heading_deg(heading),
        range_cm=ranges,
        rule_gait=gait,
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
