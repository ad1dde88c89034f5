"""The serial protocol, the light calibration and the bridge's host-side logic."""

import argparse
import pathlib

import numpy as np
import pytest
from servobot_sim.config import ConfigError
from servobot_sim.design import load_design
from servobot_sim.live import LiveRobot
import yaml

from servobot_bridge.calibration import load_calibration
from servobot_bridge.emulator import Emulator
from servobot_bridge.link import BridgeLogic, Command, parse_burst
from servobot_bridge.protocol import (decode_gait_frame, decode_sensor_frame,
                                      encode_gait_frame, encode_sensor_frame, fletcher16,
                                      FrameError, GaitFrame, SensorFrame, STOP_GAIT)

PARAMS = pathlib.Path(__file__).resolve().parents[3] / 'params'
FRAME = SensorFrame(seq=200, tactile_bits=0b1010,
                    readings=(0, 1, 255, 256, 4660, 30000, 65535, 1650))


def test_sensor_frame_round_trip_and_layout():
    data = encode_sensor_frame(FRAME)
    assert len(data) == 22 and data[:4] == bytes([0xA5, ord('S'), 200, 0b1010])
    assert data[12:14] == bytes([0x12, 0x34])  # reading 4 = 4660, high byte first
    assert tuple(data[-2:]) == fletcher16(data[1:-2])
    assert decode_sensor_frame(data) == FRAME


def test_gait_frame_round_trip_and_stop():
    for gait in (0, 7, 15, STOP_GAIT):
        data = encode_gait_frame(GaitFrame(seq=9, gait=gait))
        assert len(data) == 6 and decode_gait_frame(data) == GaitFrame(9, gait)
    with pytest.raises(FrameError):
        encode_gait_frame(GaitFrame(seq=1, gait=16))


def test_every_single_byte_corruption_is_detected():
    for data in (encode_sensor_frame(FRAME), encode_gait_frame(GaitFrame(3, 12))):
        decode = decode_sensor_frame if len(data) == 22 else decode_gait_frame
        for position in range(len(data)):
            for bit in range(8):
                broken = bytearray(data)
                broken[position] ^= 1 << bit
                with pytest.raises(FrameError):
                    decode(bytes(broken))
            with pytest.raises(FrameError):
                decode(data[:position] + data[position + 1:])  # a dropped byte


def test_fletcher16_matches_a_hand_computed_value():
    # 0x01 0x02: sum1 = 1, then 3; sum2 = 1, then 4.
    assert fletcher16(b'\x01\x02') == (3, 4)


def test_bursts_with_noise():
    frame = encode_sensor_frame(FRAME)
    assert parse_burst(frame) == (FRAME, False)
    assert parse_burst(b'\x13\xa5\x00' + frame) == (FRAME, True)  # used, and counted bad
    assert parse_burst(frame[:-1]) == (None, True)
    assert parse_burst(b'\xa5' * 30) == (None, True)


def test_calibration_must_be_monotonic(tmp_path):
    data = yaml.safe_load((PARAMS / 'light_calibration.yaml').read_text())
    data['ultraviolet']['reading'][4] = 100
    path = tmp_path / 'calibration.yaml'
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match='monotonic') as error:
        load_calibration(path)
    assert error.value.field == 'ultraviolet.reading[4]' and str(path) in str(error.value)


def test_cutoffs_and_detection_bits():
    calibration = load_calibration(PARAMS / 'light_calibration.yaml')
    design = load_design(PARAMS / 'designs' / 'example_design.yaml')
    design.range_cm[0, 8] = 100.0  # UV front: the table's 100 cm reading is 1650
    logic = BridgeLogic(design, calibration, watchdog_s=0.5)
    assert logic.cutoffs[8 - 4] == pytest.approx(1650)
    readings = [30000] * 8
    readings[4] = 1650
    bits = logic.detected_bits(SensorFrame(0, 0b0111, tuple(readings)))
    # tactile 0 and 1 are fitted, tactile 2 is not: masked; UV front at its cutoff detects
    assert bits == 0b1 | 0b10 | (1 << 8)
    readings[4] = 1651
    assert logic.detected_bits(SensorFrame(0, 0, tuple(readings))) == 0


def test_watchdog_sends_stop():
    logic = BridgeLogic(load_design(PARAMS / 'designs' / 'example_design.yaml'),
                        load_calibration(PARAMS / 'light_calibration.yaml'), watchdog_s=0.5)
    assert logic.gait_to_send(None, 10.0) == STOP_GAIT
    assert logic.gait_to_send(Command(gait=4, step=1, received_s=9.6), 10.0) == 4
    assert logic.gait_to_send(Command(gait=4, step=1, received_s=9.4), 10.0) == STOP_GAIT


def test_emulated_readings_through_the_bridge_equal_the_simulators_sensing():
    """Emulator readings + bridge cutoffs detect exactly what the simulator senses."""
    design_file = PARAMS / 'designs' / 'evolved_open_arena.yaml'
    args = argparse.Namespace(
        design=str(design_file), environment=str(PARAMS / 'environments' / 'open_arena.yaml'),
        gaits=str(PARAMS / 'gaits.yaml'), sensor_base=str(PARAMS / 'sensor_base.yaml'),
        calibration=str(PARAMS / 'light_calibration.yaml'), seed=0, link='/nonexistent',
        events=None)
    emulator = Emulator(args)
    design = load_design(design_file)
    design.enabled[0, 4:] = True  # every light sensor fitted, to test all eight
    emulator.designs = design
    emulator.robot = LiveRobot(design, emulator.scenario, 0)
    logic = BridgeLogic(design, emulator.calibration, 0.5)
    rng = np.random.default_rng(2)
    compared = 0
    for _ in range(400):
        emulator.robot.pose[:] = (rng.uniform(20, 280), rng.uniform(20, 280),
                                  rng.uniform(0, 2 * np.pi))
        frame = SensorFrame(0, 0, tuple(emulator.readings()))
        sim_bits = emulator.robot.sense() & ~0x0F
        bridge_bits = logic.detected_bits(frame) & ~0x0F
        assert bridge_bits == sim_bits
        compared += sim_bits != 0
    assert compared > 50  # the poses did put lights in view
