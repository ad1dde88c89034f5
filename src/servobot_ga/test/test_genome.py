"""The 212-bit chromosome: every field's bit position, decoding, and the round trip."""

import numpy as np
import pytest

from servobot_ga.genome import decode, encode, GenomeLayout

LAYOUT = GenomeLayout()


def test_layout_adds_up_to_the_papers_212_bits():
    assert LAYOUT.length == 212
    assert (LAYOUT.enabled_slice.start, LAYOUT.enabled_slice.stop) == (0, 12)
    assert (LAYOUT.heading_slice.start, LAYOUT.heading_slice.stop) == (12, 120)
    assert (LAYOUT.range_slice.start, LAYOUT.range_slice.stop) == (120, 160)
    assert (LAYOUT.gait_slice.start, LAYOUT.gait_slice.stop) == (160, 212)
    segments = LAYOUT.segments()
    assert len(segments) == 1 + 12 + 8 + 13
    assert segments[0] == (0, 12) and segments[1] == (12, 21) and segments[-1] == (208, 212)
    assert sum(b - a for a, b in segments) == 212


@pytest.mark.parametrize('sensor', range(12))
def test_on_off_bit_of_each_sensor(sensor):
    genome = np.zeros((1, 212), dtype=np.uint8)
    genome[0, sensor] = 1
    enabled = decode(genome).enabled[0]
    assert enabled[sensor] and enabled.sum() == 1


@pytest.mark.parametrize('sensor', range(12))
def test_heading_bits_of_each_sensor(sensor):
    genome = np.zeros((1, 212), dtype=np.uint8)
    start = 12 + 9 * sensor
    genome[0, start] = 1          # most significant bit: 256 / 512 of a turn
    genome[0, start + 8] = 1      # least significant bit: 1 / 512 of a turn
    heading = decode(genome).heading_deg[0]
    assert heading[sensor] == pytest.approx((256 + 1) * 360 / 512)
    assert np.count_nonzero(heading) == 1


@pytest.mark.parametrize('light', range(8))
def test_range_bits_of_each_light_sensor(light):
    genome = np.zeros((1, 212), dtype=np.uint8)
    genome[0, 120 + 5 * light:120 + 5 * light + 5] = [1, 0, 0, 1, 1]  # code 19
    ranges = decode(genome).range_cm[0]
    assert ranges[4 + light] == pytest.approx(20 * 434 / 32)
    others = np.delete(ranges[4:], light)
    assert np.allclose(others, 434 / 32)  # code 0 = the shortest of 32 choices
    assert np.all(ranges[:4] == 0)  # tactile sensors have no range


@pytest.mark.parametrize('rule', range(13))
def test_gait_bits_of_each_rule(rule):
    genome = np.zeros((1, 212), dtype=np.uint8)
    genome[0, 160 + 4 * rule:160 + 4 * rule + 4] = [1, 1, 0, 1]  # gait 13
    gaits = decode(genome).rule_gait[0]
    assert gaits[rule] == 13 and np.count_nonzero(gaits) == 1


def test_range_and_heading_extremes():
    genome = np.ones((1, 212), dtype=np.uint8)
    design = decode(genome)
    assert design.range_cm[0, 4:].max() == pytest.approx(434.0)
    assert design.heading_deg[0].max() == pytest.approx(511 * 360 / 512)
    assert design.rule_gait[0].max() == 15


def test_round_trip(rng=np.random.default_rng(4)):
    genomes = rng.integers(0, 2, (200, 212), dtype=np.uint8)
    np.testing.assert_array_equal(encode(decode(genomes)), genomes)
    designs = decode(genomes)
    again = decode(encode(designs))
    np.testing.assert_allclose(again.heading_deg, designs.heading_deg)
    np.testing.assert_allclose(again.range_cm, designs.range_cm)


def test_decode_rejects_a_wrong_length():
    with pytest.raises(ValueError, match='212'):
        decode(np.zeros((3, 232), dtype=np.uint8))


def test_pair_rules_extend_the_genome():
    layout = GenomeLayout(pair_rules=3)
    assert layout.length == 212 + 3 * 13 and len(layout.segments()) == 34 + 3
    genome = np.zeros((1, layout.length), dtype=np.uint8)
    start = 212 + 13  # the second pair rule: on, sensor a = 8, sensor b = 13 -> 1, gait 5
    genome[0, start:start + 13] = [1, 1, 0, 0, 0, 1, 1, 0, 1, 0, 1, 0, 1]
    pairs = decode(genome, layout).pair_rules[0]
    assert pairs.tolist() == [[-1, 0, 0], [8, 1, 5], [-1, 0, 0]]
    rng = np.random.default_rng(8)
    genomes = rng.integers(0, 2, (50, layout.length), dtype=np.uint8)
    designs = decode(genomes, layout)
    np.testing.assert_array_equal(decode(encode(designs, layout), layout).pair_rules,
                                  designs.pair_rules)
    assert layout.rule_mask()[212:].all()


@pytest.mark.parametrize('pair_rules', [0, 3])
def test_decode_reads_0_1_genomes_at_once_as_it_reads_any_genome_field_by_field(pair_rules):
    # uint8 or bool 0/1 genomes are read from their packed bits; other genomes (int64
    # here) field by field: both must give the same designs, array for array.
    layout = GenomeLayout(pair_rules=pair_rules)
    genomes = np.random.default_rng(9).integers(0, 2, (70, layout.length), dtype=np.uint8)
    by_field = decode(genomes.astype(np.int64), layout)
    for packed in (decode(genomes, layout), decode(genomes.astype(bool), layout)):
        for name in ('enabled', 'heading_deg', 'range_cm', 'rule_gait', 'pair_rules'):
            got, want = getattr(packed, name), getattr(by_field, name)
            assert got.dtype == want.dtype and got.flags.c_contiguous == want.flags.c_contiguous
            np.testing.assert_array_equal(got, want)


def test_encode_clips_ranges_to_the_32_choices_and_gives_bits():
    genome = np.zeros((2, 212), dtype=np.uint8)
    designs = decode(genome)
    designs.range_cm[0, 4:] = 0.0       # shorter than the shortest choice: code 0
    designs.range_cm[1, 4:] = 10000.0   # longer than the longest: code 31
    designs.heading_deg[1, :] = 360.0 + 3 * 360 / 512  # a full turn more than code 3
    encoded = encode(designs)
    assert encoded.dtype == np.uint8 and set(np.unique(encoded)) <= {0, 1}
    np.testing.assert_allclose(decode(encoded).range_cm[:, 4:], [[434 / 32] * 8, [434] * 8])
    np.testing.assert_allclose(decode(encoded).heading_deg[1], 3 * 360 / 512)
