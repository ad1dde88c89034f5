"""
A Basic Stamp II emulator: the robot's side of the serial protocol on a pseudo-terminal.

    ros2 run servobot_bridge bs2_emulator --link /tmp/servobot_tty \
        --design params/designs/evolved_open_arena.yaml

It creates a pseudo-terminal, points --link at it (the bridge's `port`), and
runs the PBASIC program's cycle (bs2_model) in real time with a simulated
robot (servobot_sim's model) standing in for the real one: read the sensors
(each RCTIME takes its reading's time), send the sensor frame at 9600 baud,
wait in SERIN (150 ms, restarting on every byte), walk one step cycle (0.75 s)
only after a valid answer to this very frame, else stand still. Like the
chip it has no receive buffer: bytes that arrive while the program is not in
SERIN are lost (and counted). --gaits and --light-calibration give it a
"true" robot that differs from what the simulator assumes; --start-pose puts
it at a known place and heading (e.g. a measured distance from a lamp)
instead of the seeded start in the environment's start region. Switches inject
corrupted, dropped and noise bytes and an unplugged cable. It prints a line
when the robot reaches the target and, when it stops, a JSON summary that
says why the robot stood still when it did; --events writes one JSON line
per event, and --trials-csv each trial's end pose, as a user measures it on
the bench (emulator/tracker.py).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
import fcntl
import json
import os
import pathlib
import pty
import select
import signal
import threading
import time
import tty
from typing import Any, TYPE_CHECKING

import numpy as np
from servobot_sim.cli import cli_error, integer, parse_arguments
from servobot_sim.model import kernel
from servobot_sim.model.config import ConfigError
from servobot_sim.model.design import load_design
from servobot_sim.model.evaluation import load_scenario
from servobot_sim.model.live import LiveRobot
from servobot_sim.model.paths import resolve
from servobot_sim.model.sensor_base import SENSOR_KINDS

from servobot_bridge.robot.calibration import load_calibration
from servobot_bridge.robot.emulator import bs2_model as bs2
from servobot_bridge.robot.emulator.tracker import TrialTracker

if TYPE_CHECKING:
    from servobot_sim.model.arena import Arena

# The light model asks the simulator's own sensing (kernel.sense) at which range a
# sensor starts to detect, by bisection to this precision (cm), up to FAR_CM.
DISTANCE_PRECISION_CM = 1e-4
FAR_CM = 2000.0


class LinkInUse(Exception):
    """The link path is another running emulator's, or something other than a link."""


class Line:
    """
    A pseudo-terminal behind a stable symlink, timed like a 9600-baud wire.

    A thread takes what the host writes the moment it comes and gives each
    byte its start time on the wire (back to back at BYTE_S per byte from when
    it was written); the program picks bytes off the wire, and those whose
    start bit came while it was not listening are lost. send() takes the time
    the bytes take at the baud rate, so the host sees the last one when its stop
    bit would end.
    """

    def __init__(self, link):
        self.link = pathlib.Path(link)
        self.master = None
        self.cond = threading.Condition()
        self.wire = []  # (start_s, byte) not yet taken by the program
        self.line_free_s = 0.0
        self.lost = 0

    def claim(self) -> None:
        """
        Hold the link's path for this emulator, or raise LinkInUse.

        A second emulator on the same path would move the link to its own line and
        remove it when it stops, leaving the first one talking to no host. The lock
        file is held while this process lives, so a link left by a killed emulator is
        not mistaken for a live one.
        """
        self._owner = open(self.link.with_name(self.link.name + '.owner'), 'a+')
        try:
            fcntl.flock(self._owner, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._owner.close()
            target = os.readlink(self.link) if self.link.is_symlink() else 'no line now'
            raise LinkInUse(f'--link {self.link}: another emulator is using it ({target}); '
                            'stop it, or give this one another path') from None
        if self.link.exists() and not self.link.is_symlink():
            # plug() replaces the path and unplug() removes it: never a file or a device.
            self._owner.close()
            raise LinkInUse(f'--link {self.link}: something other than an emulator\'s link is '
                            'there (a file, a device, a folder); '
                            'give a path that does not exist')

    def plug(self) -> None:
        self.master, self.slave = pty.openpty()
        tty.setraw(self.slave)
        # The slave stays open here too, so the line survives the host closing it.
        os.set_blocking(self.master, False)
        name = os.ttyname(self.slave)
        tmp = self.link.with_name(self.link.name + '.tmp')
        if tmp.is_symlink() or tmp.exists():
            tmp.unlink()
        tmp.symlink_to(name)
        os.replace(tmp, self.link)
        self.reader = threading.Thread(target=self._listen, args=(self.master,), daemon=True)
        self.reader.start()

    def unplug(self) -> None:
        if self.master is not None:
            master, self.master = self.master, None
            self.reader.join(timeout=1.0)
            os.close(master)
            os.close(self.slave)
        if self.link.is_symlink():
            self.link.unlink()
        with self.cond:
            self.lost += len(self.wire)
            self.wire.clear()

    @property
    def plugged(self) -> bool:
        return self.master is not None

    def _listen(self, master):
        while self.master == master:
            if not select.select([master], [], [], 0.05)[0]:
                continue
            try:
                data = os.read(master, 4096)
            except OSError:  # no host has the port open
                time.sleep(0.01)
                continue
            now = time.monotonic()
            with self.cond:
                start = max(now, self.line_free_s)
                for byte in data:
                    self.wire.append((start, byte))
                    start += bs2.BYTE_S
                self.line_free_s = start
                self.cond.notify_all()

    def next_byte_after(self, ready_s: float) -> Callable[[float], tuple[float, int] | None]:
        """Return SERIN's next_byte: bytes that started before ready_s are lost."""
        def next_byte(deadline_s):
            with self.cond:
                while True:
                    while self.wire and self.wire[0][0] < ready_s:
                        self.wire.pop(0)
                        self.lost += 1
                    if self.wire and self.wire[0][0] < deadline_s:
                        return self.wire.pop(0)
                    # Listen until the deadline plus one byte: a byte written just before
                    # it must still reach the wire.
                    left = deadline_s + bs2.BYTE_S - time.monotonic()
                    if left <= 0:
                        return None
                    self.cond.wait(left)
        return next_byte

    def drop_until(self, t_s: float) -> None:
        """Bytes that start before t_s, while the program is busy, are lost."""
        with self.cond:
            while self.wire and self.wire[0][0] < t_s:
                self.wire.pop(0)
                self.lost += 1

    def send(self, data: Sequence[int] | bytes) -> float:
        """
        Send data at the baud rate; return when its last stop bit has gone.

        The bytes reach the host together when the last one is complete, as a
        USB-serial adapter hands them over: paced one by one, a pause of this
        process under load would split a frame that the BS2 sends back to back.
        """
        end = time.monotonic() + len(data) * bs2.BYTE_S
        sleep_until(end)
        if self.master is not None and data:
            try:
                os.write(self.master, bytes(data))
            except OSError:
                pass  # nobody reading and the buffer full: the bytes are gone, as on a wire
        return end


def sleep_until(t_s: float) -> None:
    delay = t_s - time.monotonic()
    if delay > 0:
        time.sleep(delay)


class World:
    """The simulated robot in its arena: what its sensors read, and its steps."""

    def __init__(self, designs, scenario, calibration, seed, start_pose=None):
        self.designs = designs
        self.scenario = scenario
        self.calibration = calibration
        self.robot = LiveRobot(designs, scenario, seed)
        if start_pose is not None:
            # Only the pose: the seed still draws the gait noise, as after a seeded start.
            x, y, heading_deg = start_pose
            self.robot.pose[:] = (x, y, np.radians(heading_deg))
        self.lights = [k for k in range(len(SENSOR_KINDS)) if SENSOR_KINDS[k] != 0]

    def tactile_bits(self) -> int:
        return self.robot.sense() & 0x0F

    def light_distance(self, k: int) -> float | None:
        """Distance (cm) at which light sensor k starts to see a light, or None."""
        robot = self.robot
        only = np.zeros_like(robot.enabled)
        only[k] = True
        reach = robot.range_cm.copy()

        def sees(range_cm):
            reach[k] = range_cm
            return kernel.live_sense(robot.pose, only, robot.directions, reach, robot.robot,
                                     robot.arena) != 0
        if not sees(FAR_CM):
            return None
        near, far = 0.0, FAR_CM
        while far - near > DISTANCE_PRECISION_CM:
            middle = (near + far) / 2
            if sees(middle):
                far = middle
            else:
                near = middle
        return far

    def readings(self) -> list[int]:
        """RCTIME readings of the 8 light sensors (an unfitted one reads as dark)."""
        out = []
        for k in self.lights:
            reading = self.calibration.dark_reading
            if self.designs.enabled[0, k]:
                distance = self.light_distance(k)
                if distance is not None:
                    reading = float(self.calibration.reading_at(int(SENSOR_KINDS[k]), distance))
            out.append(min(int(round(reading)), bs2.RCTIME_MAX))
        return out

    def walk(self, gait: int) -> None:
        self.robot.step(gait)


class Emulator:
    """The program's cycle in real time, with fault injection and a summary."""

    def __init__(self, args):
        self.args = args
        self.rng = np.random.default_rng(args.seed)
        scenario = load_scenario(args.environment, args.gaits, args.sensor_base,
                                 max_steps=10**9)
        start_pose = None
        if args.start_pose is not None:
            start_pose = parse_start_pose(args.start_pose)
            check_start_pose(start_pose, scenario.arena)
        self.world = World(load_design(resolve(args.design)), scenario,
                           load_calibration(resolve(args.light_calibration)), args.seed,
                           start_pose)
        self.line = Line(args.link)
        self.line.claim()
        self.events = open(args.events, 'w') if args.events else None
        self.tracker = TrialTracker(args.trials_csv) if args.trials_csv else None
        self.seq = 0
        self.reached = False
        self.started = threading.Event()
        self.stats = {'cycles': 0, 'frames_sent': 0, 'frames_corrupted': 0,
                      'gait_frames_valid': 0, 'gait_frames_rejected': 0,
                      'gait_frames_corrupted': 0, 'steps': 0, 'stood_still': 0,
                      'missed': dict.fromkeys(bs2.MISS_REASONS, 0),
                      'bytes_lost_outside_serin': 0, 'noise_bursts': 0}

    def program_s(self, seconds: float) -> float:
        """Time the program itself takes; --time-scale shortens it (never the line's)."""
        return seconds * self.args.time_scale

    def log(self, event: str, **fields: Any) -> None:
        if self.events:
            self.events.write(json.dumps({'t': time.monotonic(), 'event': event, **fields})
                              + '\n')
            self.events.flush()

    def faulty(self, data: bytes, drop_rate: float, corrupt_rate: float) -> tuple[bytes, bool]:
        """Return data with bytes dropped and bits flipped at the given rates, and whether."""
        out = bytearray()
        for byte in data:
            if self.rng.random() < drop_rate:
                continue
            if self.rng.random() < corrupt_rate:
                byte ^= 1 << int(self.rng.integers(0, 8))
            out.append(byte)
        return bytes(out), bytes(out) != bytes(data)

    def cycle(self) -> None:
        """One turn of the program's DO ... LOOP."""
        t = time.monotonic() + self.program_s(bs2.MAIN_LOOP_INSTRUCTIONS * bs2.INSTRUCTION_S)
        tactile = self.world.tactile_bits()
        readings = self.world.readings()
        t += self.program_s(bs2.read_sensors_s(readings) + bs2.sensor_crc_s())
        sleep_until(t)
        frame, corrupted = self.faulty(bs2.sensor_frame_bytes(self.seq, tactile, readings),
                                       self.args.drop_rate, self.args.corrupt_rate)
        self.line.drop_until(time.monotonic())
        sent = self.line.send(frame)
        self.stats['frames_sent'] += 1
        self.stats['frames_corrupted'] += corrupted
        self.log('sensor_frame', seq=self.seq, tactile=tactile, readings=readings,
                 corrupted=corrupted)
        if self.args.noise_rate and self.rng.random() < self.args.noise_rate:
            # line noise right after the frame, heard by the host (and by SERIN, if echoed)
            self.stats['noise_bursts'] += 1
            self.line.send(bytes(self.rng.integers(0, 256, int(self.rng.integers(1, 8)),
                                                   dtype=np.uint8)))
        ready = sent + self.program_s(bs2.SERIN_SETUP_INSTRUCTIONS * bs2.INSTRUCTION_S)
        sleep_until(ready)
        result = bs2.serin(self.line.next_byte_after(ready), ready)
        body, hit = self.faulty(result.body, 0.0, self.args.corrupt_incoming_rate)
        self.stats['gait_frames_corrupted'] += hit
        if result.got_start:
            gait, reason = bs2.check_reply(body, self.seq)
            t = result.end_s + self.program_s(bs2.GAIT_CHECK_INSTRUCTIONS * bs2.INSTRUCTION_S)
        else:
            gait, reason = None, 'no_reply'
            t = result.end_s + self.program_s(bs2.NO_REPLY_INSTRUCTIONS * bs2.INSTRUCTION_S)
        if gait is not None:
            self.stats['gait_frames_valid'] += 1
        else:
            self.stats['missed'][reason] += 1
            self.stats['gait_frames_rejected'] += reason != 'no_reply'
            self.log('miss', seq=self.seq, reason=reason, body=list(body), corrupted=hit)
        walking = gait is not None and gait != bs2.STOP_GAIT
        before = tuple(self.world.robot.pose)  # an array the step changes in place
        if walking:
            t += self.program_s(bs2.walk_s())
            sleep_until(t)
            self.world.walk(gait)
            self.stats['steps'] += 1
        else:
            self.stats['stood_still'] += 1
            sleep_until(t)
        self.line.drop_until(time.monotonic())  # what came after SERIN: lost
        self.stats['bytes_lost_outside_serin'] = self.line.lost
        x, y, theta = self.world.robot.pose
        if self.tracker is not None:
            self.tracker.cycle(walking, -1 if gait is None else gait, before, (x, y, theta))
        self.log('cycle', seq=self.seq, walking=walking, gait=-1 if gait is None else gait,
                 valid=gait is not None, x=x, y=y, theta=theta,
                 distance=self.world.robot.distance_to_target())
        self.stats['cycles'] += 1
        self.seq = (self.seq + 1) & 0xFF

    def run(self) -> None:
        self.line.plug()
        self.log('plugged', link=str(self.line.link))
        print(f'line ready: {self.line.link} -> {os.readlink(self.line.link)} (9600 baud, '
              f'protocol 2)', flush=True)
        # A test may let the host open the port first; SIGUSR1 ends the wait early.
        signal.signal(signal.SIGUSR1, lambda number, frame: self.started.set())
        self.started.wait(self.args.start_delay_s)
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
                self.cycle()
                if not self.reached and self.world.robot.reached_target():
                    self.reached = True
                    self.log('reached_target', steps=self.stats['steps'])
                    print(f'reached the target after {self.stats["steps"]} steps '
                          f'({self.stats["cycles"]} cycles, {now:.1f} s)', flush=True)
                    if self.args.exit_on_target:
                        break
        finally:
            self.line.unplug()
            if self.tracker is not None:
                self.tracker.close()
            summary = {**self.stats, 'reached': self.reached}
            self.log('stats', **summary)
            print(json.dumps(summary), flush=True)


class StartPoseError(ValueError):
    """--start-pose is not three numbers or lies outside the arena."""


def parse_start_pose(text: str) -> tuple:
    """Return (x_cm, y_cm, heading_deg) from 'X,Y,HEADING_DEG'; StartPoseError if not."""
    try:
        pose = tuple(float(part) for part in text.split(','))
    except ValueError:
        pose = ()
    if len(pose) != 3 or not all(np.isfinite(pose)):
        raise StartPoseError(f'--start-pose {text!r}: must be X,Y,HEADING_DEG (three finite '
                             'numbers: cm, cm, degrees)')
    return pose


def check_start_pose(pose: tuple, arena: Arena) -> None:
    """Raise StartPoseError when the pose's centre is not strictly inside the arena's walls."""
    x, y, _ = pose
    if not (0.0 < x < arena.width_cm and 0.0 < y < arena.height_cm):
        raise StartPoseError(f'--start-pose {x:g},{y:g}: outside the arena {arena.name!r} '
                             f'(0-{arena.width_cm:g} x 0-{arena.height_cm:g} cm)')


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--link', required=True, help='path of the symlink to the pty')
    parser.add_argument('--design', required=True, help='design YAML fitted on the robot')
    parser.add_argument('--environment', default='params/environments/open_arena.yaml',
                        help='the floor the robot walks on (environment YAML)')
    parser.add_argument('--gaits', default='params/gaits.yaml',
                        help="the robot's true gait table (params/gaits.yaml format)")
    parser.add_argument('--light-calibration', default='params/light_calibration.yaml',
                        help="the robot's true light sensors: RCTIME reading against "
                             'distance (params/light_calibration.yaml format)')
    parser.add_argument('--sensor-base', default='params/sensor_base.yaml',
                        help="the robot's sensor mounts (params/sensor_base.yaml format)")
    parser.add_argument('--seed', type=integer(0), default=0, help='start pose and gait noise')
    parser.add_argument('--start-pose', metavar='X,Y,HEADING_DEG',
                        help='start here instead of the seeded start: x and y in cm in the '
                             "environment's frame, heading in degrees counter-clockwise from "
                             'the x axis (the seed still draws the gait noise)')
    parser.add_argument('--time-scale', type=float, default=1.0,
                        help="multiply the program's own time (sensors, CRC, walking) by "
                             'this; the line (9600 baud, SERIN 150 ms) keeps its speed')
    parser.add_argument('--corrupt-rate', type=float, default=0.0,
                        help='probability that a byte sent is corrupted (one bit flipped)')
    parser.add_argument('--corrupt-incoming-rate', type=float, default=0.0,
                        help='probability that a byte received is corrupted')
    parser.add_argument('--drop-rate', type=float, default=0.0,
                        help='probability that a byte sent is lost')
    parser.add_argument('--noise-rate', type=float, default=0.0,
                        help='probability per cycle of a burst of random bytes to the host')
    parser.add_argument('--unplug-after-s', type=float, default=0.0,
                        help='unplug the cable after this long (0: never)')
    parser.add_argument('--unplug-for-s', type=float, default=2.0,
                        help='for this long, then plug it in again')
    parser.add_argument('--duration-s', type=float, default=0.0,
                        help='stop after this long (0: run until stopped)')
    parser.add_argument('--start-delay-s', type=float, default=0.0,
                        help='wait this long (or until SIGUSR1) after creating the line '
                             'before the first cycle')
    parser.add_argument('--exit-on-target', action='store_true',
                        help='stop once the robot reaches the target')
    parser.add_argument('--events', help='write one JSON line per event to this file')
    parser.add_argument('--trials-csv', help='a tracker: write each trial\'s end pose in its '
                        'start\'s frame to this CSV, as gait_trial\'s poses_csv and '
                        'fit_gaits --trials read it (a trial: a run of walking cycles of one '
                        'gait)')
    args = parse_arguments(parser, argv)
    if not 0 < args.time_scale <= 1:
        parser.error(f'--time-scale {args.time_scale}: must be in (0, 1]')
    if not pathlib.Path(args.link).parent.is_dir():
        parser.error(f'--link {args.link}: its folder does not exist')
    return args


def main(argv: Sequence[str] | None = None) -> None:
    args = parse_args(argv)
    try:
        emulator = Emulator(args)
    except (ConfigError, StartPoseError, LinkInUse) as error:
        cli_error(error)
    except OSError as error:  # --events or --trials-csv
        cli_error(f'{error.filename}: cannot be created ({error.strerror})')
    # Both explicitly: a shell's background job inherits SIGINT ignored.
    signal.signal(signal.SIGINT, _interrupt)
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        emulator.run()
    except KeyboardInterrupt:
        pass


def _interrupt(signum, frame):
    raise KeyboardInterrupt


if __name__ == '__main__':
    main()
