"""
Ctrl-C and SIGTERM end every long-running node cleanly: exit code 0, no traceback.

Each try starts the six nodes together on one domain, busy (the bridge answers a
robot on a pty, the simulator and the controller drive each other, the recorder
records them, the player loops a bag, the coordinator waits for workers: its
stops mid-evolution are test_coordinator's), waits until each is under way, then
signals each at a random moment.
"""

import os
import pty
import random
import signal
import threading
import time
import tty

import pytest

from harness import coordinator_command, executable, log_text, PARAMS, wait_for

# Tries per signal and node: 10 Ctrl-C and 10 SIGTERM, 20 stops of each node. A try
# starts the six nodes together (~3 s of wall time on 2 quiet cores, several times that
# under load), so 20 of each signal would double the test's ~1-2 minutes; the issue's
# 20-of-20 per signal was run once by setting this to 20 (see the branch's report).
TRIES_PER_SIGNAL = 10
DESIGN = PARAMS / 'designs' / 'evolved_open_arena.yaml'
# What a node prints once it is doing its job; the signal comes after it.
READY = {
    'bridge': 'opened',
    'recorder': 'recording /sensor_state',
    'player': 'playing',
    'simulator': 'lockstep simulator',
    'controller': 'ready',
    'coordinator': 'evolving',
}
FORBIDDEN = ('Traceback', 'Failed to publish', 'RCLError', 'rcl_shutdown', 'Segmentation')


class FakeRobot(threading.Thread):
    """Send a valid sensor frame every 20 ms on a pty and drain the answers."""

    def __init__(self):
        super().__init__(daemon=True)
        from servobot_bridge.robot.emulator.bs2_model import sensor_frame_bytes
        self.frames = [sensor_frame_bytes(seq, 0, [30000] * 8) for seq in range(256)]
        self.master, slave = pty.openpty()
        tty.setraw(slave)
        self.slave = slave
        self.path = os.ttyname(slave)
        self.running = True

    def run(self):
        import select
        seq = 0
        while self.running:
            try:
                os.write(self.master, self.frames[seq])
                while select.select([self.master], [], [], 0.02)[0]:
                    os.read(self.master, 1024)
            except OSError:
                time.sleep(0.02)
            seq = (seq + 1) & 0xFF

    def close(self):
        self.running = False
        self.join(timeout=2)
        os.close(self.master)
        os.close(self.slave)


@pytest.fixture(scope='module')
def recorded_bag(tmp_path_factory):
    """A short bag of numbered SensorState messages for the player."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from servobot_bridge.bags.bag_files import project_typestore
    store = project_typestore()
    bag = tmp_path_factory.mktemp('bag') / 'states'
    state_type = store.types['servobot_msgs/msg/SensorState']
    header = store.types['std_msgs/msg/Header']
    stamp = store.types['builtin_interfaces/msg/Time']
    with Writer(bag, version=8, storage_plugin=StoragePlugin.MCAP) as writer:
        connection = writer.add_connection('/replayed_state', 'servobot_msgs/msg/SensorState',
                                           typestore=store)
        for i in range(200):
            message = state_type(header=header(stamp=stamp(sec=0, nanosec=0), frame_id=''),
                                 detected=0, enabled=0, step=i)
            writer.write(connection, i * 10_000_000,
                         store.serialize_cdr(message, 'servobot_msgs/msg/SensorState'))
    return bag


def commands(tmp_path, robot_tty, bag, attempt):
    return {
        'bridge': [executable('servobot_bridge', 'bridge'), '--ros-args',
                   '-p', f'port:={robot_tty}', '-p', f'design_file:={DESIGN}'],
        'recorder': [executable('servobot_bridge', 'recorder'), '--ros-args',
                     '-p', f'bag_path:={tmp_path / f"bag_{attempt}"}'],
        'player': [executable('servobot_bridge', 'player'), '--ros-args',
                   '-p', f'bag_paths:=[{bag}]', '-p', 'loop:=true'],
        'simulator': [executable('servobot_sim', 'simulator'), '--ros-args',
                      '-p', f'design_file:={DESIGN}'],
        'controller': [executable('servobot_sim', 'controller'), '--ros-args',
                       '-p', f'design_file:={DESIGN}'],
        'coordinator': coordinator_command(tmp_path / 'runs', f'stop_{attempt}',
                                           local_workers=0),
    }


@pytest.mark.parametrize('stop', [signal.SIGINT, signal.SIGTERM], ids=['sigint', 'sigterm'])
def test_every_node_stops_cleanly(procs, tmp_path, recorded_bag, stop):
    robot = FakeRobot()
    robot.start()
    rng = random.Random(stop)
    failures = []
    try:
        for attempt in range(TRIES_PER_SIGNAL):
            started = {name: procs.start(f'{name}_{attempt}', command)
                       for name, command in commands(tmp_path, robot.path, recorded_bag,
                                                     attempt).items()}
            for name, process in started.items():
                wait_for(lambda: READY[name] in log_text(process) or process.poll() is not None,
                         60, f'{name} to start')
            for name, process in rng.sample(sorted(started.items()), len(started)):
                time.sleep(rng.uniform(0.0, 0.1))
                process.send_signal(stop)
            for name, process in started.items():
                code = process.wait(timeout=20)
                text = log_text(process)
                bad = [word for word in FORBIDDEN if word in text]
                if code != 0 or bad:
                    failures.append(f'try {attempt}: {name} exited {code}'
                                    f'{", printed " + ", ".join(bad) if bad else ""}: '
                                    f'{process.log_path}')
    finally:
        robot.close()
    assert not failures, '\n'.join(failures)


def test_a_signal_while_a_node_starts_ends_it_quietly(procs, tmp_path, recorded_bag):
    # A node's imports take a second or two: Ctrl-C in them was a KeyboardInterrupt
    # traceback and exit code -2, SIGTERM -15 (now servobot_sim.cli.start_node). One node
    # at a time, so that the first delay is past the interpreter's own start-up (about
    # 0.15 s here, before any of the project's code runs); the delays then cover the
    # imports, the node's construction and the first moments of its work.
    robot = FakeRobot()
    robot.start()
    failures = []
    try:
        for attempt, delay_s in enumerate((0.5, 1.0, 1.6)):
            stop = (signal.SIGINT, signal.SIGTERM)[attempt % 2]
            for name, command in commands(tmp_path, robot.path, recorded_bag,
                                          f'early_{attempt}').items():
                process = procs.start(f'{name}_early_{attempt}', command)
                time.sleep(delay_s)
                process.send_signal(stop)
                code = process.wait(timeout=20)
                text = log_text(process)
                bad = [word for word in FORBIDDEN + ('KeyboardInterrupt',) if word in text]
                if code != 0 or bad:
                    failures.append(f'{stop.name} after {delay_s} s: {name} exited {code}'
                                    f'{", printed " + ", ".join(bad) if bad else ""}: '
                                    f'{process.log_path}')
    finally:
        robot.close()
    assert not failures, '\n'.join(failures)
