"""
Benchmark: how fast the bridge answers the robot, with the controller answering at once.

    ros2 run servobot_bridge bench_bridge [--frames 1000]

It starts a bridge and a controller (every parameter at its default but the
port) on a ROS domain of their own, plays the robot on a pseudo-terminal --
sensor frames sent at 9600 baud, byte by byte, from the BS2 model -- and
times each answer from the sensor frame's last byte to the gait frame's first
byte. Warm-up frames (until the controller answers) are not counted. The last
line is `p50_ms=<x> p99_ms=<y>`.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence
import os
import pty
import select
import subprocess
import sys
import threading
import time
import tty

import numpy as np
from servobot_sim.cli import integer, parse_arguments

from servobot_bridge.robot.emulator import bs2_model as bs2


class PtyRobot:
    """The robot's end of a pseudo-terminal: sends frames, timestamps what comes back."""

    def __init__(self):
        self.master, self.slave = pty.openpty()
        tty.setraw(self.slave)
        self.port = os.ttyname(self.slave)
        self.cond = threading.Condition()
        self.received = []  # (monotonic time, byte) of every byte from the host
        self.running = True
        self.last_pause_s = 0.0
        self.thread = threading.Thread(target=self._listen, daemon=True)
        self.thread.start()

    def _listen(self):
        while self.running:
            if not select.select([self.master], [], [], 0.05)[0]:
                continue
            try:
                data = os.read(self.master, 4096)
            except OSError:
                time.sleep(0.01)
                continue
            now = time.monotonic()
            with self.cond:
                self.received.extend((now, byte) for byte in data)
                self.cond.notify_all()

    def send(self, data: bytes, paced: bool = True) -> float:
        """
        Write data, byte by byte at 9600 baud when paced; return when the last byte went.

        last_pause_s is then the longest pause between two bytes beyond the byte time.
        """
        self.last_pause_s = 0.0
        if not paced:
            os.write(self.master, data)
            return time.monotonic()
        started = last = time.monotonic()
        for i, byte in enumerate(data):
            delay = started + i * bs2.BYTE_S - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            os.write(self.master, bytes([byte]))
            now = time.monotonic()
            self.last_pause_s = max(self.last_pause_s, now - last - bs2.BYTE_S)
            last = now
        return last

    def answers(self) -> list[tuple[float, int, int, bool]]:
        """Every gait frame received: (time of its first byte, seq, gait, valid CRC)."""
        with self.cond:
            received = list(self.received)
        out = []
        i = 0
        while i + 6 <= len(received):
            if received[i][1] != bs2.START:
                i += 1
                continue
            body = bytes(b for _, b in received[i + 1:i + 6])
            valid = body[0] == bs2.TYPE_GAIT and \
                (body[3] << 8 | body[4]) == bs2.crc_ccitt(body[:3])
            out.append((received[i][0], body[1], body[2], valid))
            i += 6
        return out

    def wait_for_answers(self, count: int, timeout_s: float) -> list[tuple[float, int, int, bool]]:
        """Wait until count gait frames have come in all; return all answers so far."""
        deadline = time.monotonic() + timeout_s
        with self.cond:
            while len(self.received) < 6 * count and time.monotonic() < deadline:
                self.cond.wait(max(0.0, deadline - time.monotonic()))
        return self.answers()

    def wait_for_answer_to(self, seq: int, known: int, sent: float,
                           timeout_s: float) -> float | None:
        """
        Wait for the gait frame that answers seq; return its latency, or None on timeout.

        Only frames after the first `known` count; the latency is from `sent` to the
        answer's first byte.
        """
        deadline = sent + timeout_s
        while True:
            answers = self.wait_for_answers(known + 1, deadline - time.monotonic())
            mine = [a for a in answers[known:] if a[1] == seq]
            if mine:
                return mine[0][0] - sent
            if time.monotonic() >= deadline:
                return None
            known = len(answers)  # a late answer to an earlier frame: wait on

    def close(self) -> None:
        self.running = False
        self.thread.join(timeout=1.0)
        os.close(self.master)
        os.close(self.slave)


def start_node(module: str, port: str | None, env: Mapping[str, str]) -> subprocess.Popen:
    command = [sys.executable, '-m', module, '--ros-args']
    if port:
        command += ['-p', f'port:={port}']
    return subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--frames', type=integer(1), default=1000, help='frames timed (>= 1)')
    parser.add_argument('--gap-s', type=float, default=0.02,
                        help='pause after each answer before the next frame (s)')
    parser.add_argument('--max-pause-s', type=float, default=0.01,
                        help='a frame this process sent with a longer pause between two '
                             'bytes is sent again, not timed (s)')
    parser.add_argument('--domain-id', type=integer(0, 232), default=100 + os.getpid() % 100,
                        help='ROS_DOMAIN_ID of the bridge and controller started here')
    args = parse_arguments(parser, argv)
    env = dict(os.environ, ROS_DOMAIN_ID=str(args.domain_id),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    robot = PtyRobot()
    nodes = [start_node('servobot_bridge.robot.bridge_node', robot.port, env),
             start_node('servobot_sim.controller_node', None, env)]
    latencies: list[float] = []
    try:
        seq = 0
        sender_stalls = 0
        fast_in_a_row = 0  # warm-up: until 5 answers in a row came before reply_wait_s
        warmup_deadline = time.monotonic() + 60
        while len(latencies) < args.frames:
            known = len(robot.answers())
            sent = robot.send(bs2.sensor_frame_bytes(seq, seq & 0x0F, [30000] * 8))
            latency = robot.wait_for_answer_to(seq, known, sent, timeout_s=1.0)
            if robot.last_pause_s > args.max_pause_s:
                # This process, not the bridge, was late: the frame did not go at line rate
                # (a BS2 sends its frame back to back), so its answer times nothing.
                sender_stalls += 1
            elif fast_in_a_row >= 5:
                # an unanswered frame counts as the 1 s waited for it
                latencies.append(1.0 if latency is None else latency)
            elif latency is not None and latency < 0.05:
                fast_in_a_row += 1
            else:
                fast_in_a_row = 0
                if time.monotonic() > warmup_deadline:
                    sys.exit('error: the bridge and the controller did not answer within 60 s')
            seq = (seq + 1) & 0xFF
            time.sleep(args.gap_s)
    finally:
        for node in nodes:
            node.terminate()
        for node in nodes:
            try:
                node.wait(timeout=10)
            except subprocess.TimeoutExpired:
                node.kill()
        robot.close()
    ms = np.array(latencies) * 1000
    print(f'frames={len(ms)} unanswered={int((ms >= 1000).sum())} mean_ms={ms.mean():.2f} '
          f'max_ms={ms.max():.2f} over_20_ms={int((ms > 20).sum())} '
          f'not_timed_sender_stalled={sender_stalls}')
    print(f'p50_ms={np.percentile(ms, 50):.2f} p99_ms={np.percentile(ms, 99):.2f}')


if __name__ == '__main__':
    main()
