"""
Benchmark: the highest SensorState rate the recorder sustains without losing a message.

    ros2 run servobot_bridge bench_recorder [--seconds 3] [--rates 1000,2000,...]

For each rate a fresh recorder process records /sensor_state (sensor-data QoS,
as the simulator and the bridge publish it) while this process publishes
numbered messages for --seconds; the bag is then read back and counted. The
recorder's CPU use is read from /proc. The last line is
`max_lossless_rate_hz=<n> cpu_pct=<n>` (the CPU use at that rate).
"""

from __future__ import annotations

import argparse
import os
import pathlib
import signal
import subprocess
import sys
import tempfile
import time
from typing import Any, TYPE_CHECKING

import rclpy
from rclpy.qos import qos_profile_sensor_data
from servobot_msgs.msg import SensorState
from servobot_sim.cli import parse_arguments

from servobot_bridge.bags.bag_files import open_bag, project_typestore, read_messages

if TYPE_CHECKING:
    from rclpy.node import Node
    from rclpy.publisher import Publisher


def cpu_seconds(pid: int) -> float:
    fields = pathlib.Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def run_rate(node: Node, publisher: Publisher, rate: float, seconds: float,
             workdir: str | pathlib.Path) -> tuple[int, int, float, float]:
    bag = pathlib.Path(workdir) / f'bag_{rate}'
    recorder = subprocess.Popen(
        [sys.executable, '-m', 'servobot_bridge.bags.recorder_node', '--ros-args',
         '-p', f'bag_path:={bag}', '-p', 'topics:=[/sensor_state]'],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 30
        while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        time.sleep(0.5)
        cpu_before = cpu_seconds(recorder.pid)
        count = int(rate * seconds)
        message = SensorState()
        message.enabled = 0xFFF
        started = time.monotonic()
        for i in range(count):
            due = started + i / rate
            while time.monotonic() < due:
                pass
            message.step = i
            message.detected = i & 0xFFF
            publisher.publish(message)
        elapsed = time.monotonic() - started
        time.sleep(1.0)  # let the recorder drain what is in flight
        cpu = cpu_seconds(recorder.pid) - cpu_before
    finally:
        recorder.send_signal(signal.SIGINT)
        recorder.wait(timeout=30)
    store: Any = project_typestore()  # messages are built at run time: untyped
    steps = {store.deserialize_cdr(data, c.msgtype).step
             for c, _, data in read_messages(open_bag(bag))}
    return len(steps), count, 100.0 * cpu / (elapsed + 1.0), count / elapsed


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--seconds', type=float, default=3.0, help='seconds at each rate')
    parser.add_argument('--rates', default='1000,2000,3000,4000,5000,6000,8000,10000',
                        help='SensorState rates tried, in Hz, comma-separated')
    args = parse_arguments(parser, (argv or sys.argv)[1:])
    rclpy.init(args=argv)
    node = rclpy.create_node('bench_recorder_publisher')
    publisher = node.create_publisher(SensorState, 'sensor_state', qos_profile_sensor_data)
    best_rate, best_cpu = 0, 0.0
    with tempfile.TemporaryDirectory(prefix='bench_recorder_') as workdir:
        try:
            for rate in (int(r) for r in args.rates.split(',')):
                got, sent, cpu_pct, achieved = run_rate(node, publisher, rate, args.seconds,
                                                        workdir)
                lossless = got == sent
                print(f'rate {rate} Hz (published at {achieved:.0f} Hz): recorded {got}/{sent}'
                      f'{"" if lossless else " LOST " + str(sent - got)}, '
                      f'recorder CPU {cpu_pct:.0f}%')
                if not lossless:
                    break
                best_rate, best_cpu = rate, cpu_pct
        finally:
            node.destroy_node()
            rclpy.try_shutdown()
    print(f'max_lossless_rate_hz={best_rate} cpu_pct={best_cpu:.0f}')


if __name__ == '__main__':
    main()
