"""The bridge over a real pseudo-terminal, against the BS2 emulator, with the controller."""

import fcntl
import json
import os
import re
import shlex
import signal
import subprocess
import threading
import time
import tty

import numpy as np
from rclpy.qos import QoSProfile, qos_profile_sensor_data, ReliabilityPolicy

from harness import executable, log_text, PARAMS, ROOT, spin_until, wait_for

DESIGN = PARAMS / 'designs' / 'evolved_open_arena.yaml'
OPEN = PARAMS / 'environments' / 'open_arena.yaml'


def readme_rehearsal():
    """The README's commands for trying the bridge without the robot, as written there."""
    text = (ROOT / 'README.md').read_text()
    section = text.split('\n## Deploying on the real ServoBot\n', 1)[1].split('\n## ', 1)[0]
    blocks, block = [], []
    for line in section.splitlines() + ['']:
        if line.startswith('    '):
            block.append(line.strip())
        elif block:
            blocks.append(block)
            block = []
    block = next(b for b in blocks if any('bs2_emulator --link' in line for line in b))
    lines = '\n'.join(block).replace('\\\n', ' ').splitlines()
    return [shlex.split(line) for line in lines if line and not line.startswith('#')]


def test_the_readmes_rehearsal_reaches_the_target(procs, ros_node):
    """The README's three commands, verbatim: every bridge parameter at its default."""
    from diagnostic_msgs.msg import DiagnosticArray
    commands = readme_rehearsal()
    assert [c[0].rsplit('/', 1)[1] for c in commands] == ['bs2_emulator', 'bridge', 'controller']
    levels = []
    ros_node.create_subscription(DiagnosticArray, '/diagnostics',
                                 lambda m: levels.append(m.status[0].message),
                                 QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    # The README's link path is one for the whole machine: one such test at a time.
    with open('/tmp/servobot_tty.lock', 'w') as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        emulator = procs.start('emulator', commands[0])
        wait_for(lambda: 'line ready' in log_text(emulator), 60, "the emulator's line")
        # A second emulator on the same path is refused, and leaves the first one's line.
        second = procs.start('second_emulator', commands[0])
        assert second.wait(timeout=60) == 2, log_text(second)
        assert 'another emulator is using it' in log_text(second), log_text(second)
        bridge = procs.start('bridge', commands[1])
        controller = procs.start('controller', commands[2])
        # ~34 steps of ~1.3 s each, the BS2 program's own time
        assert spin_until(ros_node, lambda: 'reached the target' in log_text(emulator)
                          or emulator.poll() is not None, 150), 'the robot reached no target'
        walked_log = log_text(bridge)  # before the emulator's end takes the line down
        emulator.send_signal(signal.SIGINT)
        assert emulator.wait(timeout=20) == 0, log_text(emulator)
    stats = json.loads(log_text(emulator).strip().splitlines()[-1])
    assert stats['reached'], stats
    assert stats['gait_frames_rejected'] == 0, stats
    assert bridge.poll() is None and controller.poll() is None
    # While the robot walked, the link was up: the default link_timeout_s is longer than a
    # walking cycle (1.2-1.4 s), in the diagnostics and in the bridge's log.
    assert 'link up' in levels, levels
    walking = levels[levels.index('link up'):]
    assert len(walking) >= 40 and all(m == 'link up' for m in walking), walking
    assert 'link up: valid frames from /tmp/servobot_tty' in walked_log
    assert 'link down' not in walked_log, walked_log
    # The simulator, from the same seed (the emulator's default, 0), takes the same path.
    from servobot_sim.model.design import load_design
    from servobot_sim.model.evaluation import evaluate_designs, load_scenario
    scenario = load_scenario(OPEN, PARAMS / 'gaits.yaml', PARAMS / 'sensor_base.yaml')
    result = evaluate_designs(load_design(DESIGN), np.array([[0]], dtype=np.uint64), scenario)
    steps = int(re.search(r'reached the target after (\d+) steps', log_text(emulator)).group(1))
    assert result.trial_success[0, 0]
    assert abs(steps - int(result.trial_steps[0, 0])) <= 5, (steps, result.trial_steps[0, 0])


def start_bridge(procs, link, *params):
    return procs.start('bridge', [
        executable('servobot_bridge', 'bridge'), '--ros-args', '-p', f'port:={link}',
        '-p', f'design_file:={DESIGN}', *params])


def start_controller(procs):
    return procs.start('controller', [executable('servobot_sim', 'controller'), '--ros-args',
                                      '-p', f'design_file:={DESIGN}'])


def start_emulator(procs, tmp_path, link, *options):
    emulator = procs.start('emulator', [
        executable('servobot_bridge', 'bs2_emulator'), '--link', str(link),
        '--design', str(DESIGN), '--environment', str(OPEN), '--events',
        str(tmp_path / 'events.jsonl'), *options])
    wait_for(lambda: 'line ready' in log_text(emulator) or emulator.poll() is not None, 60,
             "the emulator's line")
    return emulator


def peers(bridge):
    """The bridge's last 'peers:' line as (gait_command publishers, sensor_state subscribers)."""
    lines = [line for line in log_text(bridge).splitlines() if 'peers: ' in line]
    if not lines:
        return 0, 0
    found = re.search(r'peers: (\d+) publisher.* (\d+) subscriber', lines[-1])
    return int(found[1]), int(found[2])


def start_when_ready(emulator, controller, bridge, state_subscribers=1):
    """End the emulator's start delay once the bridge has opened the line and sees the
    controller (and any of the test's own subscriptions) on both topics: before that
    the robot stands, and on a loaded machine discovery took seconds."""
    wait_for(lambda: 'ready' in log_text(controller) and 'opened' in log_text(bridge)
             and all(seen >= least for seen, least in zip(peers(bridge), (1, state_subscribers))),
             60,
             'the controller and the bridge')
    emulator.send_signal(signal.SIGUSR1)


def events(tmp_path):
    lines = (tmp_path / 'events.jsonl').read_text().splitlines()
    return [json.loads(line) for line in lines if line.strip()]


def summary(emulator):
    return json.loads(log_text(emulator).strip().splitlines()[-1])


class Host(threading.Thread):
    """A host of the test's own on the emulator's line: answers every frame after delay_s."""

    def __init__(self, link, delay_s, gait=7):
        super().__init__(daemon=True)
        from servobot_bridge.robot.protocol import (decode_sensor_frame, encode_gait_frame,
                                                    FrameError, GaitFrame)
        self.decode, self.encode = decode_sensor_frame, encode_gait_frame
        self.FrameError, self.GaitFrame = FrameError, GaitFrame
        self.fd = os.open(link, os.O_RDWR | os.O_NOCTTY)
        tty.setraw(self.fd)
        self.delay_s, self.gait = delay_s, gait
        self.answered = 0
        self.running = True

    def run(self):
        import select
        buffer = b''
        while self.running:
            if not select.select([self.fd], [], [], 0.05)[0]:
                continue
            try:
                buffer += os.read(self.fd, 1024)
            except OSError:
                return
            while len(buffer) >= 22:
                try:
                    frame = self.decode(buffer[:22])
                except self.FrameError:
                    buffer = buffer[1:]
                    continue
                buffer = buffer[22:]
                time.sleep(self.delay_s)
                try:
                    os.write(self.fd, self.encode(self.GaitFrame(frame.seq, self.gait)))
                except OSError:  # the emulator has ended
                    return
                self.answered += 1

    def close(self):
        self.running = False
        self.join(timeout=2)
        os.close(self.fd)


def test_a_host_that_answers_after_200_ms_walks_no_step(procs, tmp_path):
    """SERIN waits 150 ms and has no buffer: a late answer is lost and the robot stands."""
    link = tmp_path / 'tty'
    results = {}
    for delay_s in (0.2, 0.01):  # late; then in time, as the bridge answers
        emulator = start_emulator(procs, tmp_path, link, '--duration-s', '8')
        host = Host(link, delay_s)
        host.start()
        assert emulator.wait(timeout=60) == 0, log_text(emulator)
        host.close()
        results[delay_s] = summary(emulator), host.answered
    late, answered = results[0.2]
    assert answered >= 5 and late['steps'] == 0 and late['gait_frames_valid'] == 0, late
    # Why: every cycle missed its answer; the late bytes came while the BS2 was busy.
    assert sum(late['missed'].values()) == late['cycles'], late
    assert late['missed']['no_reply'] >= late['cycles'] - 1, late
    assert late['bytes_lost_outside_serin'] >= 6 * (answered - 2), late
    prompt, answered = results[0.01]
    assert prompt['steps'] >= prompt['cycles'] - 2 and prompt['steps'] >= 4, prompt


def test_corrupted_bytes_never_reach_the_topics_or_the_robot(procs, ros_node, tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray
    from servobot_bridge.robot.calibration import load_calibration
    from servobot_bridge.robot.link import BridgeLogic
    from servobot_bridge.robot.protocol import SensorFrame
    from servobot_msgs.msg import SensorState
    from servobot_sim.model.design import load_design
    link = tmp_path / 'tty'
    states, diagnostics = [], []
    ros_node.create_subscription(SensorState, 'sensor_state', states.append,
                                 QoSProfile(depth=1000, reliability=qos_profile_sensor_data
                                            .reliability))
    ros_node.create_subscription(DiagnosticArray, '/diagnostics', diagnostics.append,
                                 QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    # --start-delay-s: the first frame waits for the bridge and the controller (SIGUSR1),
    # so every frame sent is one the bridge saw. --time-scale 0.1: the program (sensors,
    # walking) runs 10x faster so that ~90 frames fit in 15 s; the line and SERIN keep
    # their timing.
    emulator = start_emulator(procs, tmp_path, link, '--corrupt-rate', '0.01',
                              '--corrupt-incoming-rate', '0.01', '--duration-s', '15',
                              '--seed', '9', '--start-delay-s', '120', '--time-scale', '0.1')
    # state_subscribers=2: the controller and this test's subscription.
    start_when_ready(emulator, start_controller(procs), start_bridge(procs, link), 2)
    assert spin_until(ros_node, lambda: emulator.poll() is not None, 90)
    assert emulator.returncode == 0, log_text(emulator)
    spin_until(ros_node, lambda: False, 1.5)
    stats = summary(emulator)
    assert stats['frames_corrupted'] >= 5 and stats['gait_frames_corrupted'] >= 1, stats

    # Diagnostics: the bad-frame count is exactly the number of corrupted frames sent.
    last = {kv.key: kv.value for kv in diagnostics[-1].status[0].values}
    assert int(last['frames_bad']) == stats['frames_corrupted'], (last, stats)
    assert int(last['frames_good']) == stats['frames_sent'] - stats['frames_corrupted']

    # Every published state is the bridge's reading of a clean frame, in order.
    logic = BridgeLogic(load_design(DESIGN), load_calibration(PARAMS /
                                                              'light_calibration.yaml'), 0.5)
    clean = [logic.detected_bits(SensorFrame(e['seq'], e['tactile'], tuple(e['readings'])))
             for e in events(tmp_path) if e['event'] == 'sensor_frame' and not e['corrupted']]
    published = [s.detected for s in states]
    # In order, and each one a clean frame's reading: the published states are a
    # subsequence of the clean frames' readings. The subscription is best effort
    # (sensor-data QoS, as the robot's consumers use), so a loaded machine may drop a
    # few on the way to this test; the bridge itself drops none (frames_good above).
    remaining = iter(clean)
    assert all(any(bits == c for c in remaining) for bits in published), (published, clean)
    assert len(published) >= 0.8 * len(clean), (len(published), len(clean))

    # The robot walked only on valid frames: every corrupted gait frame was rejected.
    assert stats['gait_frames_rejected'] == stats['gait_frames_corrupted'], stats
    walked = [e for e in events(tmp_path) if e['event'] == 'cycle' and e['walking']]
    assert walked and all(0 <= e['gait'] <= 15 for e in walked)


def test_unplugging_stops_the_robot_and_the_bridge_resumes(procs, ros_node, tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray
    link = tmp_path / 'tty'
    messages, counters = [], []
    ros_node.create_subscription(
        DiagnosticArray, '/diagnostics',
        lambda m: (messages.append(m.status[0].message),
                   counters.append({kv.key: kv.value for kv in m.status[0].values})),
        QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    # --time-scale 0.1: ten times as many cycles in the test's 8 s (the line keeps its
    # timing); --start-delay-s: the first cycle waits for the bridge and the controller.
    emulator = start_emulator(procs, tmp_path, link, '--unplug-after-s', '3',
                              '--unplug-for-s', '2', '--duration-s', '8', '--seed', '3',
                              '--time-scale', '0.1', '--start-delay-s', '120')
    bridge = start_bridge(procs, link)
    start_when_ready(emulator, start_controller(procs), bridge)
    assert spin_until(ros_node, lambda: emulator.poll() is not None, 60)
    spin_until(ros_node, lambda: False, 1.0)
    log = events(tmp_path)
    unplugged = next(e['t'] for e in log if e['event'] == 'unplugged')
    replugged = [e['t'] for e in log if e['event'] == 'plugged'][-1]
    walking = [e['t'] for e in log if e['event'] == 'cycle' and e['walking']]
    assert any(t < unplugged for t in walking)
    # Stopped at once (no answer, no step), and walking again after the line came back.
    assert not any(unplugged + 0.5 <= t < replugged for t in walking)
    assert any(t > replugged for t in walking)
    assert 'link up' in messages and any(m.startswith('link down') for m in messages)
    first_down = next(i for i, m in enumerate(messages) if m.startswith('link down'))
    assert 'link up' in messages[first_down:], 'the bridge did not resume'
    assert bridge.poll() is None
    assert 'lost' in log_text(bridge) and log_text(bridge).count('opened') == 2
    # One outage: one reconnection, after failed attempts every 0.5 s for ~2 s (the
    # counters before the emulator's end, which is the next outage).
    last = [c for c in counters if c['port_open'] == 'True'][-1]
    assert int(last['reconnections']) == 1, last
    assert last['command_publishers'] == '1' and last['state_subscribers'] == '1', last
    failed = int(last['open_attempts']) - 2  # the first opening and the reconnection
    assert 2 <= failed <= 6, last


def test_the_bridge_log_says_what_is_missing(procs, tmp_path):
    """A silent line, no controller, a controller that dies: each is a line of the log."""
    link = tmp_path / 'tty'
    # --start-delay-s: the robot sends nothing until SIGUSR1 (switched off, as it were).
    emulator = start_emulator(procs, tmp_path, link, '--start-delay-s', '120')
    bridge = start_bridge(procs, link)  # link_timeout_s and watchdog_s at their defaults
    wait_for(lambda: 'is the robot on' in log_text(bridge), 30, 'the silent line to be logged')
    text = log_text(bridge)
    assert f'link down: no valid frame from {link} for 3.0 s' in text, text
    assert 'none sends gait commands: the robot stands' in text, text
    # A second bridge on the same port is refused: it would take the robot's frames away.
    second = start_bridge(procs, link)
    assert second.wait(timeout=30) == 2, log_text(second)
    assert 'cannot open it: another process holds it' in log_text(second), log_text(second)
    controller = start_controller(procs)
    wait_for(lambda: peers(bridge)[0] == 1, 30, 'the bridge to see the controller')
    emulator.send_signal(signal.SIGUSR1)
    wait_for(lambda: 'link up: valid frames from' in log_text(bridge), 30, 'the link')
    wait_for(lambda: '"walking": true' in (tmp_path / 'events.jsonl').read_text(), 30,
             'a step')
    controller.send_signal(signal.SIGKILL)  # gone without a word: DDS notices much later
    wait_for(lambda: 'no GaitCommand for' in log_text(bridge), 10, 'the watchdog to be logged')
    assert 'the robot stands until commands come again' in log_text(bridge)
    assert bridge.poll() is None


def test_clear_errors(procs, tmp_path):
    missing = procs.start('missing', [executable('servobot_bridge', 'bridge'), '--ros-args',
                                      '-p', f'port:={tmp_path}/no_such_tty',
                                      '-p', f'design_file:={DESIGN}'])
    assert missing.wait(timeout=30) == 2
    assert f'{tmp_path}/no_such_tty' in log_text(missing)
    assert 'no such port (set wait_for_port:=true' in log_text(missing)
    for not_a_port in ('/dev/null', str(tmp_path)):  # a device that is no tty; a folder
        process = procs.start('not_a_port', [executable('servobot_bridge', 'bridge'),
                                             '--ros-args', '-p', f'port:={not_a_port}',
                                             '-p', f'design_file:={DESIGN}'])
        assert process.wait(timeout=30) == 2
        assert f"'port' = '{not_a_port}': cannot open it: not a serial port" in \
            log_text(process), log_text(process)

    bad_design = tmp_path / 'design.yaml'
    bad_design.write_text(DESIGN.read_text().replace('rule_gait: 10', 'rule_gait: 22', 1))
    process = procs.start('design', [executable('servobot_bridge', 'bridge'), '--ros-args',
                                     '-p', f'design_file:={bad_design}'])
    assert process.wait(timeout=30) == 2
    assert str(bad_design) in log_text(process) and 'rule_gait' in log_text(process)

    calibration = tmp_path / 'calibration.yaml'
    calibration.write_text((PARAMS / 'light_calibration.yaml').read_text().replace(
        '[40, 110, 260,', '[40, 300, 260,'))
    process = procs.start('calibration', [executable('servobot_bridge', 'bridge'),
                                          '--ros-args', '-p', f'calibration_file:={calibration}',
                                          '-p', f'design_file:={DESIGN}'])
    assert process.wait(timeout=30) == 2
    assert 'infrared.reading[2]' in log_text(process) and 'monotonic' in log_text(process)

    # The emulator replaces and then removes its link: never over a file that is there.
    precious = tmp_path / 'precious'
    precious.write_text('mine')
    process = procs.start('emulator_on_a_file', [
        executable('servobot_bridge', 'bs2_emulator'), '--link', str(precious),
        '--design', str(DESIGN)])
    assert process.wait(timeout=30) == 2
    assert 'something other than an emulator' in log_text(process), log_text(process)
    assert precious.read_text() == 'mine'

    process = procs.start('emulator', [executable('servobot_bridge', 'bs2_emulator'),
                                       '--link', str(tmp_path / 'tty'), '--design', str(DESIGN),
                                       '--light-calibration', str(calibration)])
    assert process.wait(timeout=30) == 2
    assert 'infrared.reading[2]' in log_text(process) and 'Traceback' not in log_text(process)


def test_mounting_sheet(tmp_path):
    run = subprocess.run([executable('servobot_bridge', 'mounting_sheet'), '--design',
                          str(DESIGN), '--out', str(tmp_path / 'sheet')],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / 'sheet.png').stat().st_size > 10000
    sheet = (tmp_path / 'sheet.md').read_text()
    assert '| uv_rear | yes | 336.8 | 244.1 |' in sheet and 'Default gait' in sheet
    unwritable = subprocess.run([executable('servobot_bridge', 'mounting_sheet'), '--design',
                                 str(DESIGN), '--out', '/proc/x/sheet'],
                                capture_output=True, text=True, timeout=60)
    assert unwritable.returncode == 2 and unwritable.stderr.count('\n') == 1
    assert "'--out' = '/proc/x'" in unwritable.stderr
