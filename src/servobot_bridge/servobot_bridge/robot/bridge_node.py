"""
The bridge node: SensorState and GaitCommand topics <-> the robot's Basic Stamp II.

    ros2 run servobot_bridge bridge --ros-args -p port:=/dev/ttyUSB0 \
        -p design_file:=results/RUN/validated_design.yaml

One thread owns the serial port and waits in select() on it and on a wake-up
pipe, so it takes the robot's bytes as they come (no read timeout, no
inter-byte timeout: pyserial's is termios VTIME, in tenths of a second). For
the newest valid sensor frame it publishes a SensorState (and the raw
readings on ~/raw_light), then answers as soon as the controller's
GaitCommand for that step arrives, or after reply_wait_s with the latest
command, or with the stop gait when no command is newer than watchdog_s. A
frame that a newer one overtakes before it is answered is never answered: the
robot has given up on it. Bad bytes are counted and skipped; a port that
disappears is reopened until it is back (the robot stands still meanwhile).
The port is opened with DTR held low and no hardware flow control: the BS2
resets on DTR.
"""

from __future__ import annotations

from collections.abc import Sequence
import fcntl
import os
import select
import stat
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
import serial
from servobot_msgs.msg import GaitCommand, LightReadings, SensorState
from servobot_sim.model.config import ConfigError
from servobot_sim.model.design import load_design
from servobot_sim.model.paths import resolve
from servobot_sim.ros_util import declare, reject_unknown_parameters, RELIABLE, spin_node

from servobot_bridge.robot.calibration import load_calibration
from servobot_bridge.robot.link import BridgeLogic, Command, SensorFrameParser
from servobot_bridge.robot.protocol import (encode_gait_frame, GaitFrame, PROTOCOL_VERSION,
                                            SensorFrame, STOP_GAIT)


def open_port(port: str, baud: int) -> serial.Serial:
    """Open the serial port non-blocking, alone, with DTR low (no BS2 reset), no flow control."""
    link = serial.Serial()
    link.port = port
    link.baudrate = baud
    link.bytesize = serial.EIGHTBITS
    link.parity = serial.PARITY_NONE
    link.stopbits = serial.STOPBITS_ONE
    link.timeout = 0  # reads return what is there; select() does the waiting
    link.rtscts = False
    link.dsrdtr = False
    link.xonxoff = False
    link.dtr = False  # applied when the port opens: the BS2 is not reset
    link.exclusive = True  # flock: a second bridge on this port is refused, not let fight
    link.open()
    link.reset_input_buffer()  # bytes from before we listened answer nothing
    return link


NO_SUCH_PORT = 'no such port'


def port_problem(port: str, error: Exception) -> str:
    """Say why a port did not open, in the user's terms, and what to do about it."""
    if not os.path.exists(port):
        return NO_SUCH_PORT
    if not stat.S_ISCHR(os.stat(port).st_mode):  # a folder, a plain file
        return 'not a serial port'
    if not os.access(port, os.R_OK | os.W_OK):
        return 'permission denied (on Linux, join the dialout group and log in again)'
    try:
        fd = os.open(port, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    except OSError:
        return str(error)
    try:
        if not os.isatty(fd):
            return 'not a serial port'
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            fcntl.flock(fd, fcntl.LOCK_UN)
        except BlockingIOError:
            return 'another process holds it (a second bridge?)'
    finally:
        os.close(fd)
    return str(error)


# The standard rates of the BS2's SERIN and SEROUT (baud modes of the PBASIC manual).
BS2_BAUDS = (300, 600, 1200, 2400, 4800, 9600, 19200, 38400)


class Bridge(Node):
    """The serial thread plus diagnostics; ROS callbacks only record the latest command."""

    def __init__(self):
        super().__init__('bridge')
        node = f'node {self.get_fully_qualified_name()}'  # as the parameter errors name it
        self.port = declare(self, 'port', '/dev/ttyUSB0', 'Serial port of the BS2.',
                            read_only=True)
        self.baud = declare(self, 'baud', 9600, 'Baud rate (8N1): one the BS2\'s SERIN and '
                            f'SEROUT support, {", ".join(map(str, BS2_BAUDS))}; the '
                            'program (firmware/servobot.bs2) uses 9600.', lo=300, hi=38400,
                            read_only=True)
        if self.baud not in BS2_BAUDS:
            raise ValueError(f'{node}: parameter \'baud\' = {self.baud}: not a rate '
                             f'the BS2 supports ({", ".join(map(str, BS2_BAUDS))})')
        design_file = declare(self, 'design_file', 'params/designs/example_design.yaml',
                              'Design YAML fitted on the robot (validated_design.yaml).')
        calibration_file = declare(self, 'calibration_file', 'params/light_calibration.yaml',
                                   'Light calibration table (reading vs distance).')
        watchdog_s = declare(self, 'watchdog_s', 0.5, 'Send the stop gait when no GaitCommand '
                             'is newer than this (s).', lo=0.01, hi=60.0)
        self.reply_wait_s = declare(self, 'reply_wait_s', 0.06, "Wait at most this long for "
                                    "the controller's answer to a frame before answering "
                                    'with the latest command; the BS2 waits 150 ms, and '
                                    'the 6-byte answer takes 6.25 ms to send (s).',
                                    lo=0.0, hi=0.14)
        burst_gap_s = declare(self, 'burst_gap_s', 0.05, 'Silence that ends a burst of bytes '
                              'from the robot, for counting bad bursts and dropping an '
                              'unfinished frame; frames are read as their bytes come (s).',
                              lo=0.002, hi=1.0)
        self.reconnect_period_s = declare(self, 'reconnect_period_s', 0.5, 'Retry a lost port '
                                          'this often (s).', lo=0.01, hi=60.0)
        self.link_timeout_s = declare(self, 'link_timeout_s', 3.0, 'No valid frame for this '
                                      'long: the link is reported (and logged) down; above '
                                      'the slowest cycle, about 1.6 s walking with every '
                                      'light sensor dark (docs/protocol.md) (s).', lo=0.01,
                                      hi=60.0)
        diagnostics_s = declare(self, 'diagnostics_period_s', 0.5, 'Diagnostics period (s).',
                                lo=0.01, hi=60.0)
        wait_for_port = declare(self, 'wait_for_port', False, 'Start even when the port is '
                                'missing and wait for it; false: a missing port is an error.')
        reject_unknown_parameters(self)  # before the port is opened: it may be the robot's
        try:
            self.logic = BridgeLogic(load_design(resolve(design_file)),
                                     load_calibration(resolve(calibration_file)), watchdog_s)
        except ConfigError as error:
            raise ValueError(f'{node}: {error}') from None
        self.parser = SensorFrameParser(burst_gap_s)
        self.state_pub = self.create_publisher(SensorState, 'sensor_state',
                                               qos_profile_sensor_data)
        self.light_pub = self.create_publisher(LightReadings, '~/raw_light',
                                               qos_profile_sensor_data)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', RELIABLE)
        self.create_subscription(GaitCommand, 'gait_command', self.on_command, RELIABLE)
        self.lock = threading.Lock()
        self.command = None
        self.step = 0
        self.pending = None  # (frame, step, answer-by time) of the frame being answered
        # What each counter counts: see docs/protocol.md, "Diagnostics".
        self.counts = {'frames_good': 0, 'frames_bad': 0, 'frames_superseded': 0,
                       'answers_sent': 0, 'commands_rejected': 0, 'open_attempts': 0,
                       'reconnections': 0}
        self.last_gait = STOP_GAIT
        self.peers = None  # (GaitCommand publishers, SensorState subscribers) last logged
        self.peers_seen = None  # the same, at the last diagnostics tick
        self.link_logged_up = None  # the link state last logged (None: none yet)
        self.opened_s = None
        self.commands_stale = False  # the watchdog is sending the stop gait
        self.last_valid_s = None
        self.port_open = False
        self.running = True
        self.wake_read, self.wake_write = os.pipe()
        os.set_blocking(self.wake_read, False)
        link = None
        if not wait_for_port:
            try:
                link = self.open()
            except (serial.SerialException, OSError) as error:
                problem = port_problem(self.port, error)
                if problem == NO_SUCH_PORT:  # it may be a USB cable not yet plugged in
                    problem += ' (set wait_for_port:=true to wait for it)'
                raise ValueError(f'{node}: parameter \'port\' = {self.port!r}: cannot '
                                 f'open it: {problem}') from None
        self.create_timer(diagnostics_s, self.publish_diagnostics)
        self.thread = threading.Thread(target=self.serial_loop, args=(link,), daemon=True)
        self.thread.start()

    def on_command(self, command: GaitCommand) -> None:
        if command.gait > 15:
            self.counts['commands_rejected'] += 1
            self.get_logger().warning(f'rejected GaitCommand with gait {command.gait} '
                                      '(gaits are 0-15)')
            return
        with self.lock:
            self.command = Command(command.gait, command.step, time.monotonic())
        os.write(self.wake_write, b'c')

    def open(self) -> serial.Serial:
        self.counts['open_attempts'] += 1
        link = open_port(self.port, self.baud)
        self.parser.reset()
        self.port_open = True
        self.opened_s = time.monotonic()
        self.get_logger().info(f'opened {self.port} at {self.baud} baud '
                               f'(protocol {PROTOCOL_VERSION})')
        return link

    def serial_loop(self, link: serial.Serial | None) -> None:
        ever_open = link is not None
        failing = False  # log the first failed attempt of each outage only
        while self.running:
            if link is None:
                try:
                    link = self.open()
                    self.counts['reconnections'] += ever_open
                    ever_open = True
                    failing = False
                except (serial.SerialException, OSError) as error:
                    if not failing:
                        # A warning: the wait may be the one wait_for_port asked for.
                        self.get_logger().warning(f'cannot open {self.port}: '
                                                  f'{port_problem(self.port, error)}; retrying '
                                                  f'every {self.reconnect_period_s} s')
                        failing = True
                    self.port_open = False
                    self.wait_readable([], self.reconnect_period_s)
                    continue
            try:
                self.serve(link)
            except (serial.SerialException, OSError) as error:
                if self.running:
                    self.get_logger().error(f'lost {self.port}: {error}')
                try:
                    link.close()
                except (serial.SerialException, OSError):
                    pass
                link = None
                self.port_open = False
                self.pending = None
        if link is not None:
            link.close()

    def wait_readable(self, fds: list[int], timeout_s: float | None) -> list[int]:
        """Wait for fds or a wake-up (command, shutdown); return the readable fds."""
        ready = select.select(fds + [self.wake_read], [], [],
                              None if timeout_s is None else max(0.0, timeout_s))[0]
        if self.wake_read in ready:
            while True:
                try:
                    if not os.read(self.wake_read, 4096):
                        break
                except BlockingIOError:
                    break
        return ready

    def serve(self, link: serial.Serial) -> None:
        """Read, parse and answer until the port fails (raises) or the node stops."""
        fd = link.fileno()
        while self.running:
            deadlines = [t for t in (self.parser.burst_end_s(),
                                     self.pending[2] if self.pending else None) if t]
            timeout = min(deadlines) - time.monotonic() if deadlines else None
            ready = self.wait_readable([fd], timeout)
            now = time.monotonic()
            if fd in ready:
                data = os.read(fd, 4096)
                if not data:
                    raise OSError('the port reports data but gives none (unplugged?)')
                frames = self.parser.feed(data, now)
                if frames:
                    self.take_frames(frames, now)
            else:
                self.parser.idle(now)
            self.counts['frames_bad'] = self.parser.bad_bursts
            if self.pending is not None:
                self.answer_if_due(link, time.monotonic())

    def take_frames(self, frames: Sequence[SensorFrame], now: float) -> None:
        """Publish the newest frame; every older one, and an unanswered one, is superseded."""
        self.counts['frames_good'] += len(frames)
        self.counts['frames_superseded'] += len(frames) - 1 + (self.pending is not None)
        frame = frames[-1]
        self.last_valid_s = now
        step = self.step
        self.step += 1
        stamp = self.get_clock().now().to_msg()
        state = SensorState()
        state.header.stamp = stamp
        state.header.frame_id = 'base_link'
        state.detected = self.logic.detected_bits(frame)
        state.enabled = self.logic.enabled_bits
        state.step = step
        self.state_pub.publish(state)
        light = LightReadings()
        light.header = state.header
        light.step = step
        light.frame_seq = frame.seq
        light.tactile = frame.tactile_bits
        light.readings = list(frame.readings)
        self.light_pub.publish(light)
        self.pending = (frame, step, now + self.reply_wait_s)

    def answer_if_due(self, link: serial.Serial, now: float) -> None:
        frame, step, answer_by = self.pending
        with self.lock:
            command = self.command
        if now < answer_by and (command is None or command.step != step):
            return
        gait = self.logic.gait_to_send(command, now)
        if command is not None:  # no command at all is the peers line's to say
            self.log_watchdog(gait == STOP_GAIT and command.gait != STOP_GAIT, command, now)
        link.write(encode_gait_frame(GaitFrame(frame.seq, gait)))
        self.pending = None
        self.counts['answers_sent'] += 1
        self.last_gait = gait

    def log_watchdog(self, stale: bool, command: Command, now: float) -> None:
        """Log when the watchdog starts and stops standing the robot for want of commands."""
        if stale and not self.commands_stale:
            self.get_logger().warning(
                'no GaitCommand for this frame, the latest '
                f'{now - command.received_s:.1f} s old (over watchdog_s '
                f'{self.logic.watchdog_s} s): the robot stands until commands come again')
        elif not stale and self.commands_stale:
            self.get_logger().info('GaitCommands again: the robot walks')
        self.commands_stale = stale

    def log_link(self, up: bool, message: str, now: float) -> None:
        """
        Log the link going up or down.

        A link that never came up is logged once link_timeout_s has passed since the
        port opened: the robot off, the wrong port, the wrong baud.
        """
        if up == self.link_logged_up:
            return
        if up:
            self.get_logger().info(f'link up: valid frames from {self.port}')
        elif self.link_logged_up or (self.port_open and self.link_logged_up is None
                                     and now - self.opened_s > self.link_timeout_s):
            self.get_logger().warning(
                f'{message} from {self.port} for {self.link_timeout_s} s' if self.port_open
                else message)
            if self.link_logged_up is None:
                self.get_logger().warning('is the robot on, its program running, and is '
                                          f'{self.port} its cable at {self.baud} baud?')
        else:
            return  # starting: the robot's first frame may be on its way
        self.link_logged_up = up

    def publish_diagnostics(self) -> None:
        now = time.monotonic()
        up = self.port_open and self.last_valid_s is not None and \
            now - self.last_valid_s <= self.link_timeout_s
        status = DiagnosticStatus()
        status.name = 'servobot_bridge: link'
        status.hardware_id = self.port
        status.level = DiagnosticStatus.OK if up else DiagnosticStatus.ERROR
        status.message = 'link up' if up else ('link down: port closed' if not self.port_open
                                               else 'link down: no valid frame')
        self.log_link(up, status.message, now)
        peers = self.log_peers()
        values = dict(self.counts, port_open=self.port_open,
                      last_gait='stop' if self.last_gait == STOP_GAIT else self.last_gait,
                      command_publishers=peers[0], state_subscribers=peers[1])
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        array = DiagnosticArray()
        array.header.stamp = self.get_clock().now().to_msg()
        array.status = [status]
        self.diag_pub.publish(array)

    def log_peers(self) -> tuple[int, int]:
        """
        Log when the nodes at the other end of the topics come or go; return their counts.

        With no node publishing gait_command the robot stands (the watchdog sends the stop
        gait), which on the robot looks like a fault of the link; this line tells them apart.
        """
        peers = (self.count_publishers('gait_command'), self.state_pub.get_subscription_count())
        seen, self.peers_seen = self.peers_seen, peers
        # Logged once two ticks agree: discovery finds a new node's two ends apart.
        if peers != self.peers and peers == seen:
            self.peers = peers
            self.get_logger().info(
                f'peers: {peers[0]} publisher(s) of gait_command, {peers[1]} subscriber(s) of '
                'sensor_state' + (' (none sends gait commands: the robot stands)'
                                  if peers[0] == 0 else ''))
        return peers

    def destroy_node(self) -> None:
        self.running = False
        if getattr(self, 'thread', None) is not None:
            os.write(self.wake_write, b'q')
            self.thread.join(timeout=2.0)
            os.close(self.wake_read)
            os.close(self.wake_write)
            self.thread = None
        return super().destroy_node()


def main(args: list[str] | None = None) -> None:
    spin_node(Bridge, args)


if __name__ == '__main__':
    main()
