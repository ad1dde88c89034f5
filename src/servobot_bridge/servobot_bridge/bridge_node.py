"""
The bridge node: SensorState and GaitCommand topics <-> the robot's Basic Stamp II.

    ros2 run servobot_bridge bridge --ros-args -p port:=/dev/ttyUSB0 \
        -p design_file:=results/RUN/best_design.yaml

A thread owns the serial port. For every valid sensor frame from the robot it
publishes a SensorState, waits up to reply_wait_s for the controller's
GaitCommand answering it, and replies with that gait, the latest one, or the
stop gait when no command is newer than watchdog_s. Bad frames are counted and
dropped; a port that disappears is reopened until it is back (the robot
stops by its own watchdog meanwhile). The port is opened with DTR held low and
no hardware flow control: the BS2 resets on DTR.
"""

import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, qos_profile_sensor_data, ReliabilityPolicy
import serial
from servobot_msgs.msg import GaitCommand, SensorState
from servobot_sim.config import ConfigError
from servobot_sim.design import load_design
from servobot_sim.paths import resolve
from servobot_sim.ros_params import declare, spin_node

from servobot_bridge.calibration import load_calibration
from servobot_bridge.link import BridgeLogic, Command, parse_burst
from servobot_bridge.protocol import encode_gait_frame, GaitFrame, STOP_GAIT

RELIABLE = QoSProfile(depth=100, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE)


def open_port(port, baud, timeout_s, gap_s):
    """Open the serial port with DTR low (no reset of the BS2) and no flow control."""
    link = serial.Serial()
    link.port = port
    link.baudrate = baud
    link.bytesize = serial.EIGHTBITS
    link.parity = serial.PARITY_NONE
    link.stopbits = serial.STOPBITS_ONE
    link.timeout = timeout_s
    link.inter_byte_timeout = gap_s
    link.rtscts = False
    link.dsrdtr = False
    link.xonxoff = False
    link.dtr = False  # applied when the port opens: the BS2 is not reset
    link.open()
    return link


class Bridge(Node):
    """Serial thread plus diagnostics; ROS callbacks only record the latest command."""

    def __init__(self):
        super().__init__('bridge')
        self.port = declare(self, 'port', '/dev/ttyUSB0', 'Serial port of the BS2.',
                            read_only=True)
        self.baud = declare(self, 'baud', 9600, 'Baud rate (8N1).', lo=300, hi=115200,
                            read_only=True)
        design_file = declare(self, 'design_file', 'params/designs/example_design.yaml',
                              'Design YAML fitted on the robot (best_design.yaml).')
        calibration_file = declare(self, 'calibration_file', 'params/light_calibration.yaml',
                                   'Light calibration table (reading vs distance).')
        watchdog_s = declare(self, 'watchdog_s', 0.5, 'Send the stop gait when no GaitCommand '
                             'is newer than this (s).', lo=0.01, hi=60.0)
        self.reply_wait_s = declare(self, 'reply_wait_s', 0.06, 'Wait this long for the '
                                    "controller's answer to a frame; the BS2 waits longer "
                                    '(s).', lo=0.0, hi=5.0)
        self.gap_s = declare(self, 'inter_byte_gap_s', 0.005, 'Silence that ends a frame (s).',
                             lo=0.0005, hi=1.0)
        self.reconnect_period_s = declare(self, 'reconnect_period_s', 0.5, 'Retry a lost port '
                                          'this often (s).', lo=0.01, hi=60.0)
        self.link_timeout_s = declare(self, 'link_timeout_s', 1.0, 'No valid frame for this '
                                      'long: the link is reported down (s).', lo=0.01,
                                      hi=60.0)
        diagnostics_s = declare(self, 'diagnostics_period_s', 0.5, 'Diagnostics period (s).',
                                lo=0.01, hi=60.0)
        wait_for_port = declare(self, 'wait_for_port', False, 'Start even when the port is '
                                'missing and wait for it; false: a missing port is an error.')
        try:
            self.logic = BridgeLogic(load_design(resolve(design_file)),
                                     load_calibration(resolve(calibration_file)), watchdog_s)
        except ConfigError as error:
            raise ValueError(f'node bridge: {error}') from None
        self.state_pub = self.create_publisher(SensorState, 'sensor_state',
                                               qos_profile_sensor_data)
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', RELIABLE)
        self.create_subscription(GaitCommand, 'gait_command', self.on_command, RELIABLE)
        self.lock = threading.Condition()
        self.command = None
        self.step = 0
        self.counts = {'frames_good': 0, 'frames_bad': 0, 'commands_rejected': 0,
                       'reconnects': 0}
        self.last_gait = STOP_GAIT
        self.last_valid_s = None
        self.port_open = False
        self.running = True
        link = None
        if not wait_for_port:
            try:
                link = open_port(self.port, self.baud, self.reconnect_period_s, self.gap_s)
            except (serial.SerialException, OSError) as error:
                raise ValueError(f'node bridge: cannot open port {self.port!r}: {error} (set '
                                 'wait_for_port:=true to wait for it)') from None
            self.port_open = True
            self.get_logger().info(f'opened {self.port} at {self.baud} baud')
        self.create_timer(diagnostics_s, self.publish_diagnostics)
        self.thread = threading.Thread(target=self.serial_loop, args=(link,), daemon=True)
        self.thread.start()

    def on_command(self, command):
        if command.gait > 15:
            self.counts['commands_rejected'] += 1
            self.get_logger().warning(f'rejected GaitCommand with gait {command.gait} '
                                      '(gaits are 0-15)')
            return
        with self.lock:
            self.command = Command(command.gait, command.step, time.monotonic())
            self.lock.notify_all()

    def serial_loop(self, link):
        while self.running:
            if link is None:
                try:
                    link = open_port(self.port, self.baud, self.reconnect_period_s, self.gap_s)
                    self.port_open = True
                    self.get_logger().info(f'opened {self.port} at {self.baud} baud')
                except (serial.SerialException, OSError) as error:
                    if self.port_open or self.counts['reconnects'] == 0:
                        self.get_logger().error(f'cannot open {self.port}: {error}; '
                                                'retrying')
                    self.port_open = False
                    self.counts['reconnects'] += 1
                    time.sleep(self.reconnect_period_s)
                    continue
            try:
                burst = link.read(256)
                if burst:
                    self.handle_burst(link, burst)
            except (serial.SerialException, OSError) as error:
                self.get_logger().error(f'lost {self.port}: {error}')
                try:
                    link.close()
                except (serial.SerialException, OSError):
                    pass
                link = None
                self.port_open = False
        if link is not None:
            link.close()

    def handle_burst(self, link, burst):
        frame, bad = parse_burst(burst)
        if bad:
            self.counts['frames_bad'] += 1
        if frame is None:
            return
        self.counts['frames_good'] += 1
        self.last_valid_s = time.monotonic()
        step = self.step
        self.step += 1
        state = SensorState()
        state.header.stamp = self.get_clock().now().to_msg()
        state.header.frame_id = 'base_link'
        state.detected = self.logic.detected_bits(frame)
        state.enabled = self.logic.enabled_bits
        state.step = step
        self.state_pub.publish(state)
        with self.lock:
            self.lock.wait_for(lambda: self.command is not None and self.command.step == step,
                               timeout=self.reply_wait_s)
            command = self.command
        gait = self.logic.gait_to_send(command, time.monotonic())
        link.write(encode_gait_frame(GaitFrame(frame.seq, gait)))
        self.last_gait = gait

    def publish_diagnostics(self):
        now = time.monotonic()
        up = self.port_open and self.last_valid_s is not None and \
            now - self.last_valid_s <= self.link_timeout_s
        status = DiagnosticStatus()
        status.name = 'servobot_bridge: link'
        status.hardware_id = self.port
        status.level = DiagnosticStatus.OK if up else DiagnosticStatus.ERROR
        status.message = 'link up' if up else ('link down: port closed' if not self.port_open
                                               else 'link down: no valid frame')
        values = dict(self.counts, port_open=self.port_open,
                      last_gait='stop' if self.last_gait == STOP_GAIT else self.last_gait)
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        array = DiagnosticArray()
        array.header.stamp = self.get_clock().now().to_msg()
        array.status = [status]
        self.diag_pub.publish(array)

    def destroy_node(self):
        self.running = False
        if getattr(self, 'thread', None) is not None:
            self.thread.join(timeout=2.0)
        return super().destroy_node()


def main(args=None):
    spin_node(Bridge, args)


if __name__ == '__main__':
    main()
