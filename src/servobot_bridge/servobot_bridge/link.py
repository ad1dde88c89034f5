"""
Host-side protocol logic of the bridge, free of rclpy and of the serial port.

FrameReader cuts the byte stream into bursts (the BS2 sends a frame, then is
silent while it waits for the reply) and decodes them; BridgeLogic turns a
sensor frame into SensorState bits and picks the gait to send back.
"""

import dataclasses

import numpy as np
from servobot_sim.sensor_base import NUM_SENSORS

from servobot_bridge.protocol import (decode_sensor_frame, FrameError, SENSOR_FRAME_LENGTH,
                                      START, STOP_GAIT)


def parse_burst(burst):
    """
    Return (frame or None, bad) for one burst of bytes from the robot.

    A burst that is exactly a valid sensor frame is good. Otherwise the burst is
    bad (counted once), and any valid frame found inside it (noise before or
    after a frame) is still used.
    """
    try:
        return decode_sensor_frame(burst), False
    except FrameError:
        pass
    for offset in range(len(burst) - SENSOR_FRAME_LENGTH + 1):
        if burst[offset] == START:
            try:
                return decode_sensor_frame(burst[offset:offset + SENSOR_FRAME_LENGTH]), True
            except FrameError:
                continue
    return None, True


@dataclasses.dataclass
class Command:
    """The latest GaitCommand: its gait, the step it answers, and when it arrived."""

    gait: int
    step: int
    received_s: float


class BridgeLogic:
    """Detection bits from raw readings, and the gait (or stop) to send the robot."""

    def __init__(self, designs, calibration, watchdog_s):
        enabled = designs.enabled[0].astype(bool)
        self.enabled_bits = int(np.dot(enabled.astype(np.int64), 1 << np.arange(NUM_SENSORS)))
        self.cutoffs = calibration.cutoffs(designs)
        self.watchdog_s = watchdog_s

    def detected_bits(self, frame):
        """Tactile bits 0-3 as read; light bit 4 + i when reading i is within its cutoff."""
        bits = frame.tactile_bits & 0x0F
        for i, reading in enumerate(frame.readings):
            if reading <= self.cutoffs[i]:
                bits |= 1 << (4 + i)
        return bits & self.enabled_bits

    def gait_to_send(self, command, now_s):
        """Return the latest command's gait, or STOP_GAIT when none is newer than the watchdog."""
        if command is None or now_s - command.received_s > self.watchdog_s:
            return STOP_GAIT
        return command.gait
