"""Recording topics into real rosbag2 bags, replaying them, and reading them independently."""

import signal
import subprocess
import time

import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, qos_profile_sensor_data, ReliabilityPolicy

from harness import executable, log_text, PARAMS, python, ROOT, spin_until, wait_for

RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
DESIGN = PARAMS / 'designs' / 'example_design.yaml'
ENVIRONMENT = PARAMS / 'environments' / 'open_arena.yaml'


def recorder(procs, name, bag, *params):
    command = [executable('servobot_bridge', 'recorder'), '--ros-args',
               '-p', f'bag_path:={bag}', *params]
    return procs.start(name, command)


def mcap_contents(bag):
    """Read a bag's MCAP file with the mcap library: {topic: [bytes]}, {topic: schema}."""
    from mcap.reader import make_reader
    messages, schemas = {}, {}
    for path in sorted(bag.glob('*.mcap')):
        with open(path, 'rb') as handle:
            for schema, channel, message in make_reader(handle).iter_messages():
                messages.setdefault(channel.topic, []).append(bytes(message.data))
                schemas[channel.topic] = schema
    return messages, schemas


def sim_session(procs, seed, delay_s):
    """
    Start a lock-step simulator + controller that waits delay_s before its first step.

    Processes that start together may take one DDS announcement period (about 3 s)
    to match; the tests wait for the matches within that delay.
    """
    common = ['-p', f'design_file:={DESIGN}']
    procs.start('controller', [executable('servobot_sim', 'controller'), '--ros-args',
                               *common])
    return procs.start('simulator', [
        executable('servobot_sim', 'simulator'), '--ros-args', *common,
        '-p', f'environment_file:={ENVIRONMENT}', '-p', f'seed:={seed}',
        '-p', f'start_delay_s:={delay_s}'])


def test_record_a_lockstep_session_and_replay_it(procs, ros_node, tmp_path):
    from nav_msgs.msg import Path
    from servobot_msgs.msg import GaitCommand
    bag = tmp_path / 'session'
    rec = recorder(procs, 'recorder', bag, '-p',
                   'topics:=[/sensor_state, /gait_command, /pose, /path]')
    live_commands, paths = [], []
    live = ros_node.create_subscription(GaitCommand, 'gait_command', live_commands.append,
                                        RELIABLE, raw=True)
    ros_node.create_subscription(Path, 'path', paths.append, LATCHED)
    started = time.monotonic()
    simulator = sim_session(procs, seed=11, delay_s=8.0)
    wait_for(lambda: all(f'recording {t} (' in log_text(rec) for t in
                         ('/sensor_state', '/gait_command', '/pose', '/path')), 30,
             'the recorder to subscribe')
    assert spin_until(ros_node, lambda: live.get_publisher_count() > 0, 8)
    assert time.monotonic() - started < 7.5, 'matching took longer than the start delay'
    assert spin_until(ros_node, lambda: 'trial finished' in log_text(simulator), 60)
    spin_until(ros_node, lambda: False, 1.0)  # the last messages reach the recorder
    rec.send_signal(signal.SIGINT)
    assert rec.wait(timeout=20) == 0, log_text(rec)
    assert 'closed' in log_text(rec)

    # An independent reader: the mcap library sees every message and the definitions.
    messages, schemas = mcap_contents(bag)
    assert schemas['/sensor_state'].name == 'servobot_msgs/msg/SensorState'
    assert b'uint16 detected' in schemas['/sensor_state'].data
    assert schemas['/gait_command'].name == 'servobot_msgs/msg/GaitCommand'
    assert schemas['/pose'].name == 'geometry_msgs/msg/PoseStamped'
    # During the start delay the controller answers every resent state; the recorder and
    # this probe may have matched at different moments of it, so compare what both saw.
    live_commands = [bytes(m) for m in live_commands]
    common = min(len(live_commands), len(messages['/gait_command']))
    assert messages['/gait_command'][-common:] == live_commands[-common:]
    steps = len(paths[-1].poses) - 1
    # Every pose of the trial, the start among them: the simulator publishes its start pose
    # again at the first step (its first one goes out before any subscriber can have
    # matched, so /pose lacked it; found by a new-user pass). The bag's last steps + 1
    # poses are the path's, in order.
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import deserialize_message
    recorded = [deserialize_message(data, PoseStamped) for data in messages['/pose']]
    assert len(recorded) >= steps + 1
    assert [(p.pose.position.x, p.pose.position.y) for p in recorded[-(steps + 1):]] == \
        [(p.pose.position.x, p.pose.position.y) for p in paths[-1].poses]
    # Stamped as the path's, and the start pose when the trial starts, not 8 s earlier when
    # the simulator did (start_delay_s): a plot by stamp showed the start delay.
    stamps = [p.header.stamp.sec + 1e-9 * p.header.stamp.nanosec for p in paths[-1].poses]
    assert [p.header.stamp for p in recorded[-(steps + 1):]] == \
        [p.header.stamp for p in paths[-1].poses]
    assert stamps == sorted(stamps) and stamps[1] - stamps[0] < 1.0, stamps[:3]
    assert common >= steps
    from rosbags.rosbag2 import Reader
    with Reader(bag) as reader:
        assert reader.message_count == sum(len(v) for v in messages.values())
        assert {c.topic: c.msgtype for c in reader.connections}['/gait_command'] == \
            'servobot_msgs/msg/GaitCommand'

    # Replay into fresh subscribers on renamed topics: everything arrives, equal, in order.
    replayed = {'/sensor_state': [], '/gait_command': [], '/pose': []}
    for topic, qos in (('/sensor_state', qos_profile_sensor_data),
                       ('/gait_command', RELIABLE), ('/pose', RELIABLE)):
        msg_type = {'/sensor_state': 'servobot_msgs.msg.SensorState',
                    '/gait_command': 'servobot_msgs.msg.GaitCommand',
                    '/pose': 'geometry_msgs.msg.PoseStamped'}[topic]
        module, name = msg_type.rsplit('.', 1)
        cls = getattr(__import__(module, fromlist=[name]), name)
        ros_node.create_subscription(cls, '/replay' + topic, replayed[topic].append,
                                     QoSProfile(depth=1000, reliability=qos.reliability),
                                     raw=True)
    player = procs.start('player', [
        executable('servobot_bridge', 'player'), '--ros-args', '-p', f'bag_paths:=[{bag}]',
        '-p', 'topics:=[/sensor_state, /gait_command, /pose]', '-p', 'start_delay_s:=10.0',
        '-p', 'min_subscribers:=1',
        '-p', 'remap:=[/sensor_state=/replay/sensor_state, '
              '/gait_command=/replay/gait_command, /pose=/replay/pose]'])
    assert spin_until(ros_node, lambda: all(len(replayed[t]) == len(messages[t])
                                            for t in replayed), 60), \
        {t: (len(replayed[t]), len(messages[t])) for t in replayed}
    for topic in replayed:
        assert [bytes(m) for m in replayed[topic]] == messages[topic], topic
    assert player.wait(timeout=20) == 0, log_text(player)

    # Pictures from the bag: the path over the arena.
    from subprocess import run
    plots = run([executable('servobot_ga', 'bag_plots'), str(bag), '--out',
                 str(tmp_path / 'plots'), '--environment', str(ENVIRONMENT), '--design',
                 str(DESIGN)], capture_output=True, text=True, timeout=60)
    assert plots.returncode == 0, plots.stderr
    assert (tmp_path / 'plots' / 'path.png').stat().st_size > 10000
    plots = run([executable('servobot_ga', 'bag_plots'), str(bag), '--out', '/proc/x'],
                capture_output=True, text=True, timeout=60)
    assert plots.returncode == 2 and "'--out' = '/proc/x'" in plots.stderr
    assert plots.stderr.count('\n') == 1


def publisher(procs):
    helper = ROOT / 'test' / 'helpers' / 'publish_sensor_state.py'
    return procs.start('publisher', [python(), str(helper), '100000000'])


def recorded_steps_and_times(bag):
    """Return (step, receive time in s) of every recorded SensorState."""
    from servobot_bridge.bags.bag_files import open_bag, project_typestore, read_messages
    store = project_typestore()
    return [(store.deserialize_cdr(d, c.msgtype).step, t / 1e9)
            for c, t, d in read_messages(open_bag(bag))]


def record_numbered_states(procs, bag, seconds, stop=signal.SIGINT, *params):
    """Record /sensor_state from the numbering publisher for `seconds`, then stop the recorder."""
    rec = recorder(procs, 'recorder', bag, '-p', 'topics:=[/sensor_state]', *params)
    publisher(procs)
    wait_for(lambda: 'recording /sensor_state (' in log_text(rec), 30, 'recording')
    time.sleep(seconds)
    rec.stopped_at = time.time()
    rec.send_signal(stop)
    rec.wait(timeout=20)
    return rec


def chunk_end_times(mcap_file):
    """Return the last message time (s) of each chunk of an MCAP file, footer or none."""
    from mcap.exceptions import EndOfFile
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader
    ends = []
    with open(mcap_file, 'rb') as handle:
        try:
            for record in StreamReader(handle, emit_chunks=True).records:
                if isinstance(record, Chunk):
                    ends.append(record.message_end_time / 1e9)
        except EndOfFile:  # a file cut short by SIGKILL: its last record is incomplete
            pass
    return ends


def contiguous(steps):
    return steps == list(range(steps[0], steps[0] + len(steps)))


def assert_recorded_until(bags, until_s, rec):
    """The bags' messages came in until until_s and none is missing; return the steps."""
    steps, times = zip(*[m for bag in bags for m in recorded_steps_and_times(bag)])
    assert contiguous(list(steps)), steps
    assert times[-1] > until_s, (times[-1], until_s, rec.stopped_at)
    return list(steps)


def test_sigint_mid_session_leaves_a_complete_bag(procs, tmp_path):
    bag = tmp_path / 'interrupted'
    rec = record_numbered_states(procs, bag, 1.5)
    assert rec.returncode == 0, log_text(rec)
    # Ctrl-C loses nothing: the publisher's messages (about 100 a second) of the last
    # moments before it are in the bag (0.4 s leaves room for a loaded machine).
    steps = assert_recorded_until([bag], rec.stopped_at - 0.4, rec)
    messages, _ = mcap_contents(bag)
    assert len(messages['/sensor_state']) == len(steps)
    # A bag of neither /pose nor /generation_stats (this one, or the bridge's) has nothing
    # to draw: one line, not its SensorState messages read as GenerationStats.
    plots = subprocess.run([executable('servobot_ga', 'bag_plots'), str(bag), '--out',
                            str(tmp_path / 'plots')], capture_output=True, text=True,
                           timeout=60)
    assert plots.returncode == 2, plots.stderr
    assert plots.stderr == (f'error: bag {bag} has neither /pose nor /generation_stats '
                            'messages: nothing to draw\n')
    # A topic to play that the bag does not hold (a typo) is refused, naming what it holds.
    play = procs.start('player', [executable('servobot_bridge', 'player'), '--ros-args',
                                  '-p', f'bag_paths:=[{bag}]', '-p', 'topics:=[/sensor_sate]',
                                  '-p', 'loop:=true'])
    assert play.wait(timeout=30) == 2
    errors = [line for line in log_text(play).splitlines() if line.startswith('error:')]
    assert errors == ["error: node player: parameter 'topics': /sensor_sate in none of the "
                      'bags (they hold /sensor_state)'], log_text(play)


def test_sigkill_loses_only_the_last_moments_and_recovers(procs, tmp_path):
    bag = tmp_path / 'killed'
    # flush_period_s 0.2 instead of 0.5: a SIGKILL then loses at most the last 0.2 s.
    rec = record_numbered_states(procs, bag, 1.5, signal.SIGKILL, '-p', 'flush_period_s:=0.2')
    from servobot_bridge.bags.bag_files import BagError, open_bag
    with pytest.raises(BagError, match='bag_recover'):
        open_bag(bag)
    # The README's command: bag_recover BAG writes BAG_recovered.
    recover = subprocess.run([executable('servobot_bridge', 'bag_recover'), str(bag)],
                             capture_output=True, text=True, timeout=60)
    assert recover.returncode == 0, recover.stderr
    recovered = tmp_path / 'killed_recovered'
    steps = assert_recorded_until([recovered], rec.stopped_at - 0.2 - 0.3, rec)
    assert recover.stdout.splitlines()[-1] == \
        f'recovered {len(steps)} messages into {recovered}', recover.stdout
    # The same command again would overwrite: refused, naming what to change.
    again = subprocess.run([executable('servobot_bridge', 'bag_recover'), str(bag)],
                           capture_output=True, text=True, timeout=60)
    assert again.returncode == 2 and again.stderr == (
        f'error: bag path {recovered} exists already (nothing was overwritten); name another '
        'OUTPUT (bag_recover BAG OUTPUT)\n'), again.stderr
    # What was flushed came in chunks flush_period_s apart (0.3 s leaves room for a loaded
    # machine): the bound above, whatever the phase of the last flush to the kill.
    ends = chunk_end_times(next(bag.glob('*.mcap')))
    assert len(ends) >= 3 and max(b - a for a, b in zip(ends, ends[1:])) < 0.2 + 0.3, ends
    # Each topic keeps the QoS it was recorded with: sensor data is best effort.
    from rosbags.interfaces import QosReliability
    from rosbags.rosbag2 import Reader
    with Reader(recovered) as reader:
        [connection] = reader.connections
        assert [q.reliability for q in connection.ext.offered_qos_profiles] == \
            [QosReliability.BEST_EFFORT]


def test_sqlite3_storage(procs, tmp_path):
    bag = tmp_path / 'sqlite'
    rec = record_numbered_states(procs, bag, 1.0, signal.SIGINT, '-p', 'storage:=sqlite3')
    assert rec.returncode == 0, log_text(rec)
    assert list(bag.glob('*.db3'))
    assert_recorded_until([bag], rec.stopped_at - 0.4, rec)


def test_split_by_duration(procs, tmp_path):
    bag = tmp_path / 'split'
    rec = record_numbered_states(procs, bag, 2.0, signal.SIGINT, '-p',
                                 'max_bag_duration_s:=0.5')
    assert rec.returncode == 0, log_text(rec)
    parts = sorted(tmp_path.glob('split_*'))
    assert len(parts) >= 3
    # Nothing lost between the parts nor at the end.
    assert_recorded_until(parts, rec.stopped_at - 0.4, rec)


def test_clear_errors_and_nothing_overwritten(procs, tmp_path):
    taken = tmp_path / 'taken'
    taken.mkdir()
    (taken / 'metadata.yaml').write_text('precious')
    rec = recorder(procs, 'exists', taken)
    assert rec.wait(timeout=30) == 2
    assert f'bag path {taken} exists already (nothing was overwritten); choose another ' \
        'bag_path' in log_text(rec)
    assert (taken / 'metadata.yaml').read_text() == 'precious'

    rec = recorder(procs, 'unwritable', '/proc/x/bag')
    assert rec.wait(timeout=30) == 2
    errors = [line for line in log_text(rec).splitlines() if line.startswith('error:')]
    assert len(errors) == 1 and '/proc/x/bag cannot be created' in errors[0]
    assert 'Traceback' not in log_text(rec)

    rec = recorder(procs, 'unknown', tmp_path / 'new', '-p',
                   'topic_types:=[/odd=nowhere_msgs/msg/Odd]')
    assert rec.wait(timeout=30) == 2
    assert 'nowhere_msgs/msg/Odd' in log_text(rec) and '/odd' in log_text(rec)

    from subprocess import run
    missing = run([executable('servobot_bridge', 'bag_recover'), str(tmp_path / 'missing')],
                  capture_output=True, text=True, timeout=60)
    assert missing.returncode == 2 and missing.stderr.count('\n') == 1
    assert 'missing does not exist' in missing.stderr

    corrupt = tmp_path / 'corrupt'
    corrupt.mkdir()
    (corrupt / 'metadata.yaml').write_text('rosbag2_bagfile_information: [1, 2\n')
    (corrupt / 'corrupt_0.mcap').write_bytes(b'\x89MCAP0\r\n' + bytes(100))
    play = procs.start('player', [executable('servobot_bridge', 'player'), '--ros-args',
                                  '-p', f'bag_paths:=[{corrupt}]'])
    assert play.wait(timeout=30) == 2
    assert 'cannot be read' in log_text(play) and str(corrupt) in log_text(play)
    assert (corrupt / 'corrupt_0.mcap').read_bytes()[:8] == b'\x89MCAP0\r\n'


def damage_a_middle_chunk(bag):
    """Overwrite bytes inside the middle chunk's data; return (messages in it, in the bag)."""
    from mcap.reader import make_reader
    [path] = bag.glob('*.mcap')
    with open(path, 'rb') as handle:
        reader = make_reader(handle)
        chunks = reader.get_summary().chunk_indexes
        times = [message.log_time for _, _, message in reader.iter_messages()]
    assert len(chunks) >= 3, 'the recording should hold several flushed chunks'
    chunk = chunks[len(chunks) // 2]
    inside = sum(chunk.message_start_time <= t <= chunk.message_end_time for t in times)
    data = bytearray(path.read_bytes())
    # The chunk record: opcode, length, 3 times/sizes, CRC, compression string, data length.
    start = chunk.chunk_start_offset + 1 + 8 + 24 + 4 + 4 + len(chunk.compression) + 8
    size = min(2000, chunk.compressed_size // 2)
    middle = start + chunk.compressed_size // 4
    data[middle:middle + size] = bytes(b ^ 0xFF for b in data[middle:middle + size])
    path.write_bytes(bytes(data))
    return inside, len(times)


def test_a_damaged_chunk_is_reported_and_skipped_only_when_asked(procs, tmp_path):
    bag = tmp_path / 'damaged'
    assert record_numbered_states(procs, bag, 2.0).returncode == 0
    lost, total = damage_a_middle_chunk(bag)
    # A plain string is a one-element bag_paths; rate 0 and no delays keep the test short.
    player = [executable('servobot_bridge', 'player'), '--ros-args', '-p',
              f'bag_paths:={bag}', '-p', 'rate:=0.0', '-p', 'start_delay_s:=0.0',
              '-p', 'linger_s:=0.0']
    refused = procs.start('refused', player)
    assert refused.wait(timeout=60) == 2
    text = log_text(refused)
    assert 'damaged chunk' in text and f'/sensor_state {lost} messages' in text, text
    assert 'skip_damaged:=true' in text and 'played' not in text

    # skip_damaged (a non-default) plays the rest, and says what it left out.
    skipping = procs.start('skipping', player + ['-p', 'skip_damaged:=true'])
    assert skipping.wait(timeout=60) == 0, log_text(skipping)
    assert f'played {total - lost} messages ({lost} in damaged chunks skipped)' in \
        log_text(skipping)

    from subprocess import run
    recover = run([executable('servobot_bridge', 'bag_recover'), str(bag),
                   str(tmp_path / 'rebuilt')], capture_output=True, text=True, timeout=60)
    assert recover.returncode == 1, recover.stderr
    assert f'/sensor_state {lost} messages' in recover.stderr
    assert f'recovered {total - lost} messages' in recover.stdout
    assert len(recorded_steps_and_times(tmp_path / 'rebuilt')) == total - lost
