"""
A Basic Stamp II emulator: the robot's side of the serial protocol on a pseudo-terminal.

    ros2 run servobot_bridge bs2_emulator --link /tmp/servobot_tty \
        --design results/RUN/best_design.yaml --environment params/environments/open_arena.yaml

It creates a pseudo-terminal, points --link at it (the bridge's `port`), and
plays the PBASIC program's loop with a simulated robot (servobot_sim's model)
standing in for the real one: read the sensors, send a sensor frame, wait for
the gait frame with a timeout, walk the gait or, without a valid frame for
--watchdog-s, stand still. Switches inject line noise, corrupted and dropped
bytes, sensor delays and disconnection, for testing the bridge and rehearsing
on a desk. With --events it writes one JSON line per event.
"""

import argparse
import json
import math
import os
import pathlib
import pty
import select
import signal
import sys
import time
import tty

import numpy as np
from servobot_sim.design import load_design
from servobot_sim.evaluation import load_scenario
from servobot_sim.live import LiveRobot
from servobot_sim.paths import resolve
from servobot_sim.sensor_base import KIND_INFRARED, SENSOR_KINDS

from servobot_bridge.calibration import load_calibration
from servobot_bridge.protocol import (decode_gait_frame, encode_sensor_frame, FrameError,
                                      GAIT_FRAME_LENGTH, SensorFrame, STOP_GAIT)


class Line:
    """A pseudo-terminal whose slave end is reached through a stable symlink."""

    def __init__(self, link):
        self.link = pathlib.Path(link)
        self.master = None

    def plug(self):
        self.master, slave = pty.openpty()
        tty.setraw(slave)
        name = os.ttyname(slave)
        # The slave stays open here too, so the line survives the bridge closing it.
        self.slave = slave
        tmp = self.link.with_name(self.link.name + '.tmp')
        if tmp.is_symlink() or tmp.exists():
            tmp.unlink()
        tmp.symlink_to(name)
        os.replace(tmp, self.link)

    def unplug(self):
        if self.master is not None:
            os.close(self.master)
            os.close(self.slave)
            self.master = None
        if self.link.is_symlink():
            self.link.unlink()

    @property
    def plugged(self):
        return self.master is not None


class Emulator:
    """The robot's loop, with fault injection; each cycle is one step cycle."""

    def __init__(self, args):
        self.args = args
        self.rng = np.random.default_rng(args.seed)
        self.designs = load_design(resolve(args.design))
        self.scenario = load_scenario(args.environment, args.gaits, args.sensor_base,
                                      max_steps=10**9)
        self.calibration = load_calibration(resolve(args.calibration))
        self.robot = LiveRobot(self.designs, self.scenario, args.seed)
        self.line = Line(args.link)
        self.events = open(args.events, 'w') if args.events else None
        self.seq = 0
        self.last_valid_s = -math.inf
        self.last_gait = STOP_GAIT
        self.stats = {'frames_sent': 0, 'frames_corrupted': 0, 'gait_frames_valid': 0,
                      'gait_frames_rejected': 0, 'gait_frames_corrupted': 0, 'steps': 0,
                      'noise_bursts': 0}

    def log(self, event, **fields):
        if self.events:
            self.events.write(json.dumps({'t': time.monotonic(), 'event': event, **fields})
                              + '\n')
            self.events.flush()

    def readings(self):
        """RCTIME readings of the 8 light sensors at the robot's pose (dark if unfitted)."""
        x, y, theta = self.robot.pose
        c, s = math.cos(theta), math.sin(theta)
        base = self.scenario.sensor_base
        out = []
        for k in range(4, 12):
            reading = self.calibration.dark_reading
            if self.designs.enabled[0, k]:
                mx, my = base.mount_xy[k]
                px, py = x + c * mx - s * my, y + s * mx + c * my
                direction = theta + math.radians(self.designs.heading_deg[0, k])
                half = math.radians(base.spread_deg[k]) / 2
                kind = int(SENSOR_KINDS[k])
                lights = self.scenario.arena.ir_lights if kind == KIND_INFRARED \
                    else self.scenario.arena.uv_lights
                for lx, ly in lights:
                    d = math.hypot(lx - px, ly - py)
                    off = math.atan2(ly - py, lx - px) - direction
                    if abs(math.atan2(math.sin(off), math.cos(off))) <= half + 1e-12:
                        reading = min(reading, float(self.calibration.reading_at(kind, d)))
            out.append(int(round(reading)))
        return out

    def send(self, data):
        """Write data to the line, corrupting or dropping bytes as asked; True if corrupted."""
        out = bytearray()
        corrupted = False
        for byte in data:
            if self.rng.random() < self.args.drop_rate:
                corrupted = True
                continue
            if self.rng.random() < self.args.corrupt_rate:
                byte ^= 1 << int(self.rng.integers(0, 8))
                corrupted = True
            out.append(byte)
        if self.line.plugged:
            try:
                os.write(self.line.master, bytes(out))
            except OSError:
                pass
        return corrupted

    def receive(self, timeout_s):
        """Bytes arriving within timeout_s (like SERIN: no buffer before it was called)."""
        if not self.line.plugged:
            time.sleep(timeout_s)
            return b''
        data = b''
        deadline = time.monotonic() + timeout_s
        while len(data) < GAIT_FRAME_LENGTH:
            left = deadline - time.monotonic()
            if left <= 0:
                break
            ready, _, _ = select.select([self.line.master], [], [], left)
            if not ready:
                break
            try:
                data += os.read(self.line.master, 64)
            except OSError:
                break
        return data

    def flush_input(self):
        # The BS2 has no receive buffer: whatever arrived while it was busy is lost.
        if self.line.plugged:
            while select.select([self.line.master], [], [], 0)[0]:
                try:
                    os.read(self.line.master, 1024)
                except OSError:
                    break

    def corrupt_incoming(self, data):
        out = bytearray(data)
        hit = False
        for i in range(len(out)):
            if self.rng.random() < self.args.corrupt_incoming_rate:
                out[i] ^= 1 << int(self.rng.integers(0, 8))
                hit = True
        return bytes(out), hit

    def cycle(self, now):
        time.sleep(self.args.frame_delay_s)  # slow sensors: RCTIME can take ~0.1 s
        tactile = self.robot.sense() & 0x0F
        frame = SensorFrame(self.seq, tactile, tuple(self.readings()))
        self.flush_input()
        corrupted = self.send(encode_sensor_frame(frame))
        self.stats['frames_sent'] += 1
        self.stats['frames_corrupted'] += corrupted
        self.log('sensor_frame', seq=self.seq, tactile=tactile, readings=list(frame.readings),
                 corrupted=corrupted)
        reply = self.receive(self.args.serin_timeout_s)
        reply, hit = self.corrupt_incoming(reply)
        self.stats['gait_frames_corrupted'] += hit
        valid = None
        if reply:
            try:
                gait_frame = decode_gait_frame(reply)
                if gait_frame.seq != self.seq:
                    raise FrameError(f'answers frame {gait_frame.seq}, not {self.seq}')
                valid = gait_frame.gait
            except FrameError as error:
                self.stats['gait_frames_rejected'] += 1
                self.log('gait_rejected', seq=self.seq, reason=str(error), corrupted=hit)
        if valid is not None:
            self.stats['gait_frames_valid'] += 1
            self.last_valid_s = now
            self.last_gait = valid
        # The watchdog: only a valid frame younger than watchdog_s keeps the robot walking.
        walking = now - self.last_valid_s <= self.args.watchdog_s and self.last_gait != STOP_GAIT
        if walking:
            self.robot.step(self.last_gait)
            self.stats['steps'] += 1
        x, y, theta = self.robot.pose
        self.log('cycle', seq=self.seq, walking=bool(walking), gait=int(self.last_gait),
                 valid=valid is not None, x=x, y=y, theta=theta,
                 distance=self.robot.distance_to_target())
        self.seq = (self.seq + 1) & 0xFF
        if self.args.noise_rate and self.rng.random() < self.args.noise_rate:
            self.stats['noise_bursts'] += 1
            self.send(bytes(self.rng.integers(0, 256, int(self.rng.integers(1, 8)),
                                              dtype=np.uint8)))
        time.sleep(self.args.step_time_s if walking else self.args.idle_time_s)

    def run(self):
        self.line.plug()
        self.log('plugged', link=str(self.line.link))
        time.sleep(self.args.start_delay_s)  # the host may open the port first
        started = time.monotonic()
        unplugged_at = None
        try:
            while True:
                now = time.monotonic() - started
                if self.args.duration_s and now > self.args.duration_s:
                    break
                if (self.args.unplug_after_s and unplugged_at is None
                        and now >= self.args.unplug_after_s):
                    self.line.unplug()
                    unplugged_at = now
                    self.log('unplugged')
                if (unplugged_at is not None and not self.line.plugged
                        and now >= unplugged_at + self.args.unplug_for_s):
                    self.line.plug()
                    self.log('plugged', link=str(self.line.link))
                self.cycle(now)
                if self.args.exit_on_target and self.robot.reached_target():
                    self.log('reached_target', steps=self.stats['steps'])
                    break
        finally:
            self.line.unplug()
            self.log('stats', **self.stats, reached=bool(self.robot.reached_target()))
            print(json.dumps({**self.stats, 'reached': bool(self.robot.reached_target())}))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--link', required=True, help='path of the symlink to the pty')
    parser.add_argument('--design', required=True)
    parser.add_argument('--environment', default='params/environments/open_arena.yaml')
    parser.add_argument('--gaits', default='params/gaits.yaml')
    parser.add_argument('--sensor-base', default='params/sensor_base.yaml')
    parser.add_argument('--calibration', default='params/light_calibration.yaml')
    parser.add_argument('--seed', type=int, default=0, help='start pose and gait noise')
    parser.add_argument('--serin-timeout-s', type=float, default=0.15)
    parser.add_argument('--watchdog-s', type=float, default=0.5)
    parser.add_argument('--step-time-s', type=float, default=0.02,
                        help='duration of a step cycle (the real robot: about 1 s)')
    parser.add_argument('--idle-time-s', type=float, default=0.02)
    parser.add_argument('--corrupt-rate', type=float, default=0.0,
                        help='probability that a byte sent is corrupted (one bit flipped)')
    parser.add_argument('--corrupt-incoming-rate', type=float, default=0.0,
                        help='probability that a byte received is corrupted')
    parser.add_argument('--drop-rate', type=float, default=0.0)
    parser.add_argument('--frame-delay-s', type=float, default=0.0,
                        help='extra time to read the sensors before each frame')
    parser.add_argument('--noise-rate', type=float, default=0.0,
                        help='probability per cycle of a burst of random bytes')
    parser.add_argument('--unplug-after-s', type=float, default=0.0)
    parser.add_argument('--unplug-for-s', type=float, default=2.0)
    parser.add_argument('--duration-s', type=float, default=0.0,
                        help='stop after this long (0: run until stopped)')
    parser.add_argument('--start-delay-s', type=float, default=0.0,
                        help='wait this long after creating the line before the first cycle')
    parser.add_argument('--exit-on-target', action='store_true')
    parser.add_argument('--events', help='write one JSON line per event to this file')
    args = parser.parse_args(argv)
    from servobot_sim.config import ConfigError
    try:
        emulator = Emulator(args)
    except ConfigError as error:
        print(f'error: {error}', file=sys.stderr)
        sys.exit(2)
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        emulator.run()
    except KeyboardInterrupt:
        pass


def _interrupt(signum, frame):
    raise KeyboardInterrupt


if __name__ == '__main__':
    main()
