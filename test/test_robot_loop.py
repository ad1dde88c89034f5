"""
From the robot back into the simulator: gait trials through the bridge, fitted to a table.

The BS2 emulator plays a "true" robot whose gait table differs from the
shipped one (--gaits); gait_trial walks the trials through the real bridge; the
end poses are read from the emulator's event log (the simulated robot's pose
after every cycle), as a user would measure them; fit_gaits must recover the
emulator's truth, not the shipped defaults. The light calibration goes the
same way: emulators placed (--start-pose) at known distances from a lamp with
a "true" light model (--light-calibration), the bridge's raw readings
recorded into a bag, and calibrate_lights must recover that model.
"""

import json
import math
import signal
import subprocess
import time

import numpy as np
import pytest
import yaml

from harness import executable, log_text, PARAMS, ros_env, wait_for

DESIGN = PARAMS / 'designs' / 'evolved_open_arena.yaml'
TRUTH = PARAMS / 'examples' / 'gaits_straight_20pct_slower.yaml'
# An empty 40 x 40 m floor: the emulator cannot carry the robot back to the start
# between trials, so the trials follow each other and must never meet a wall.
FLOOR = {'name': 'open_floor', 'width_cm': 4000.0, 'height_cm': 4000.0, 'obstacles': [],
         'ir_lights': [], 'uv_lights': [], 'start': {'x_cm': 2000.0, 'y_cm': 2000.0,
                                                     'jitter_cm': 0.0},
         'target': {'x_cm': 3990.0, 'y_cm': 3990.0}, 'success_radius_cm': 1.0}


def emulator_has(option):
    result = subprocess.run([executable('servobot_bridge', 'bs2_emulator'), '--help'],
                            capture_output=True, text=True, timeout=60)
    return option in result.stdout


def start_robot(procs, tmp_path, *options):
    """Emulator (a true robot on an open floor) and bridge; returns the emulator."""
    floor = tmp_path / 'floor.yaml'
    floor.write_text(yaml.safe_dump(FLOOR))
    link = tmp_path / 'tty'
    emulator = procs.start('emulator', [
        executable('servobot_bridge', 'bs2_emulator'), '--link', str(link), '--design',
        str(DESIGN), '--environment', str(floor), '--events', str(tmp_path / 'events.jsonl'),
        # The emulator's default cycle is the firmware's own (longer than the bridge's
        # 0.5 s watchdog, which is how gait_trial stops the robot after n cycles).
        '--seed', '5', *options])
    procs.start('bridge', [
        executable('servobot_bridge', 'bridge'), '--ros-args', '-p', f'port:={link}',
        '-p', f'design_file:={DESIGN}', '-p', 'wait_for_port:=true'])
    # The pose before a trial is the one after the cycle before it: let one pass first.
    events = tmp_path / 'events.jsonl'
    wait_for(lambda: events.exists() and '"cycle"' in events.read_text(), 60,
             'the emulator\'s first cycle')
    return emulator


def gait_trial(procs, tmp_path, name, *params, stdin=None):
    command = [executable('servobot_bridge', 'gait_trial'), '--ros-args',
               '-p', f'bag_path:={tmp_path / name}', *params]
    return subprocess.run(command, input=stdin, capture_output=True, text=True, timeout=120,
                          env=ros_env(procs.domain_id))


def walked_trials(tmp_path):
    """The emulator's runs of walking cycles: (gait, cycles, end pose in the start's frame)."""
    cycles = [json.loads(line) for line in (tmp_path / 'events.jsonl').read_text().splitlines()
              if '"cycle"' in line]
    trials, count = [], 0
    for i, cycle in enumerate(cycles):
        if cycle['walking'] and i > 0 and not cycles[i - 1]['walking']:
            start, count = cycles[i - 1], 0
        count += cycle['walking']
        if cycle['walking'] and (i + 1 == len(cycles) or not cycles[i + 1]['walking']):
            dx, dy = cycle['x'] - start['x'], cycle['y'] - start['y']
            c, s = math.cos(start['theta']), math.sin(start['theta'])
            turn = math.degrees(cycle['theta'] - start['theta'])
            trials.append((cycle['gait'], count, c * dx + s * dy, -s * dx + c * dy,
                           (turn + 180.0) % 360.0 - 180.0))
    return trials


@pytest.mark.skipif(not emulator_has('--gaits'),
                    reason='bs2_emulator has no --gaits option: it cannot play a robot whose '
                           'gaits differ from the simulator\'s')
def test_fitting_emulated_trials_recovers_the_emulators_truth(procs, tmp_path):
    tracked = tmp_path / 'tracked.csv'
    start_robot(procs, tmp_path, '--gaits', str(TRUTH), '--trials-csv', str(tracked))
    # Two gaits, not all 16, to keep the test short: 7 (left_2) walks 20 % less far on
    # this robot than in the shipped table, 0 (left_40) walks as shipped.
    gaits, trials, cycles = [7, 0], 6, 3
    run = gait_trial(procs, tmp_path, 'trials', '-p', f'gaits:={gaits}', '-p',
                     f'trials:={trials}', '-p', f'cycles:={cycles}', '-p', 'walk_only:=true')
    assert run.returncode == 0, run.stderr
    assert 'may have walked' not in run.stderr
    walked = walked_trials(tmp_path)
    # Exactly the commanded cycles, gait by gait: the robot stopped after each trial.
    assert [(g, n) for g, n, *_ in walked] == [(g, cycles) for g in gaits for _ in range(trials)]
    # The emulator's tracker (--trials-csv, what the README tells a user to fit) wrote
    # the same trials, each end pose in its start's frame, as this test reads them from
    # the event log.
    # (A trial's row is written at the cycle standing still after it.)
    wait_for(lambda: len(tracked.read_text().splitlines()) == len(walked) + 1, 30,
             'the tracker\'s last trial')
    rows = tracked.read_text().splitlines()
    assert rows[0] == 'gait,cycles,x_cm,y_cm,heading_deg'
    assert len(rows) - 1 == len(walked)
    for row, (g, n, x, y, h) in zip(rows[1:], walked):
        gait, count, *pose = row.split(',')
        assert (int(gait), int(count)) == (g, n)
        assert np.allclose([float(v) for v in pose], [x, y, h], atol=2e-3), (row, x, y, h)
    out = tmp_path / 'fitted.yaml'
    fit = subprocess.run([executable('servobot_bridge', 'fit_gaits'), '--trials', str(tracked),
                          '--out', str(out), '--unmeasured-from', str(PARAMS / 'gaits.yaml')],
                         capture_output=True, text=True, timeout=120)
    assert fit.returncode == 0, fit.stderr
    assert fit.stdout.strip().splitlines()[-1] == f'fitted=2/16 trials=12 out={out}'
    side = yaml.safe_load((tmp_path / 'fitted_uncertainty.yaml').read_text())['gaits']
    truth = yaml.safe_load(TRUTH.read_text())['gaits']
    shipped = yaml.safe_load((PARAMS / 'gaits.yaml').read_text())['gaits']
    for gait in gaits:
        value, error = side[gait]['value'], side[gait]['standard_error']
        z = {f: (value[f] - truth[gait][f]) / error[f] for f in ('forward_cm', 'lateral_cm',
                                                                 'turn_deg')}
        print(f'gait {gait}: fitted - truth in standard errors: {z}')
        # 6 trials: (fitted - truth) / SE is Student's t with 5 degrees of freedom.
        assert all(abs(v) < 4.0 for v in z.values()), (gait, z)
    # Gait 7 walks 20 % less far on this robot than in the shipped table: the fit says so.
    forward, error = side[7]['value']['forward_cm'], side[7]['standard_error']['forward_cm']
    print(f'gait 7 forward_cm: fitted {forward} ± {error}, emulator\'s truth '
          f'{truth[7]["forward_cm"]}, shipped {shipped[7]["forward_cm"]}')
    assert abs(forward - shipped[7]['forward_cm']) > 5 * error, (forward, error)


def test_gait_trial_asks_for_poses_or_reads_them_and_records_a_bag(procs, tmp_path):
    emulator = start_robot(procs, tmp_path)
    # One gait, 2 trials of 2 cycles (not 16 x 5 x 4): enough to see both ways of entering.
    # Interactive: Enter to start each trial, then the end pose; a typo is asked again.
    answers = '\n1.5 0.2 -3\n\nabc\n2.5 0.1 4\n'
    run = gait_trial(procs, tmp_path, 'asked', '-p', 'gaits:=[3]', '-p', 'trials:=2', '-p',
                     'cycles:=2', stdin=answers)
    assert run.returncode == 0, run.stderr
    assert "error: 'abc' is not three numbers" in run.stderr
    assert (tmp_path / 'asked.csv').read_text().splitlines() == [
        'gait,cycles,x_cm,y_cm,heading_deg', '3,2,1.500,0.200,-3.000', '3,2,2.500,0.100,4.000']
    # Non-interactive: the same poses from a CSV; the bag holds commands and trials.
    run = gait_trial(procs, tmp_path, 'from_csv', '-p', 'gaits:=[3]', '-p', 'trials:=2', '-p',
                     'cycles:=2', '-p', f'poses_csv:={tmp_path / "asked.csv"}')
    assert run.returncode == 0, run.stderr
    from servobot_bridge.bags.bag_files import open_bag, project_typestore, read_messages
    store = project_typestore()
    commands, trials = [], []
    for connection, _, data in read_messages(open_bag(tmp_path / 'from_csv')):
        message = store.deserialize_cdr(data, connection.msgtype)
        if connection.topic == '/gait_command':
            commands.append(message.gait)
        elif connection.topic == '/gait_trial/trial':
            trials.append((message.gait, message.cycles, message.x_cm, message.late_frames))
    assert commands == [3] * 4 and trials == [(3, 2, 1.5, 0), (3, 2, 2.5, 0)]
    walked = walked_trials(tmp_path)
    assert [(g, n) for g, n, *_ in walked] == [(3, 2)] * 4
    # fit_gaits reads that bag: gait 3 measured twice, fewer than its default 3 trials.
    fit = subprocess.run([executable('servobot_bridge', 'fit_gaits'), '--bag',
                          str(tmp_path / 'from_csv'), '--out', str(tmp_path / 'f.yaml'),
                          '--unmeasured-from', str(PARAMS / 'gaits.yaml')],
                         capture_output=True, text=True, timeout=120)
    assert fit.returncode == 2 and fit.stderr.count('\n') == 1
    assert 'too few trials: gait(s) 3 (2)' in fit.stderr
    # A poses CSV that does not match the plan stops before walking a wrong trial.
    run = gait_trial(procs, tmp_path, 'mismatch', '-p', 'gaits:=[4]', '-p', 'trials:=2',
                     '-p', 'cycles:=2', '-p', f'poses_csv:={tmp_path / "asked.csv"}')
    assert run.returncode == 2 and 'poses_csv row 1 is gait 3' in run.stderr
    assert len(walked_trials(tmp_path)) == 4 and emulator.poll() is None


def test_a_run_without_a_bridge_leaves_no_bag_in_the_way(procs, tmp_path):
    # No bridge, no robot: the first trial waits frame_timeout_s (its default) for a
    # sensor state, then fails; its empty bag is removed, so the same command runs again.
    for attempt in range(2):
        run = gait_trial(procs, tmp_path, 'nobridge', '-p', 'walk_only:=true')
        assert run.returncode == 2, run.stderr
        errors = [line for line in run.stderr.splitlines() if line.startswith('error:')]
        assert errors == [
            'error: no sensor_state for 5 s during gait 0: is the bridge running and the robot '
            f'connected? (no trial was recorded: the empty bag {tmp_path / "nobridge"} is '
            'removed)'], (attempt, run.stderr)
        assert not (tmp_path / 'nobridge').exists()


def test_the_readmes_reassessment_numbers():
    readme = (PARAMS.parent / 'README.md').read_text()
    for label, gaits in (('shipped (what it was evolved on)', PARAMS / 'gaits.yaml'),
                         ('the "true" robot', TRUTH)):
        printed = readme.split(f'| {label} | `', 1)[1].split('`', 1)[0]
        run = subprocess.run([executable('servobot_ga', 'assess'), '--design', str(DESIGN),
                              '--environment', str(PARAMS / 'environments' / 'open_arena.yaml'),
                              '--gaits', str(gaits)], capture_output=True, text=True, timeout=120)
        assert run.stdout.strip().splitlines()[-1] == printed, label


LAMP_XY = (800.0, 500.0)
# The design's front sensors are mounted 15 cm ahead of the centre (params/sensor_base.yaml).
FRONT_MOUNT_CM = 15.0


def light_test_design(tmp_path):
    """ir_front and uv_front face forward (the lamps); uv_rear faces away: it reads dark."""
    data = yaml.safe_load((PARAMS / 'designs' / 'example_design.yaml').read_text())
    for sensor in data['design']['sensors']:
        sensor['enabled'] = sensor['name'] in ('ir_front', 'uv_front', 'uv_rear')
        if sensor['enabled']:
            sensor['heading_deg'] = 180.0 if sensor['name'] == 'uv_rear' else 0.0
    path = tmp_path / 'light_design.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


def raw_light_run(procs, tmp_path, name, design, floor, truth, pose, cycles):
    """One emulator placed at pose until the bridge has answered `cycles` frames; its window."""
    events = tmp_path / f'{name}.jsonl'
    started = time.time()
    emulator = procs.start(name, [
        executable('servobot_bridge', 'bs2_emulator'), '--link', str(tmp_path / 'tty'),
        '--design', str(design), '--environment', str(floor), '--light-calibration',
        str(truth), '--events', str(events), '--start-pose', ','.join(map(str, pose))])
    def answered():
        assert emulator.poll() is None, log_text(emulator)
        # A valid cycle is a frame the bridge read, published on raw_light and answered.
        return events.exists() and events.read_text().count('"valid": true') >= cycles
    wait_for(answered, 60, f'{cycles} answered frames from {name}')
    emulator.send_signal(signal.SIGINT)
    assert emulator.wait(timeout=10) == 0, log_text(emulator)
    assert '"walking": true' not in events.read_text()  # it stood where it was put
    return started, time.time()


def test_calibrating_emulated_light_readings_recovers_the_emulators_truth(procs, tmp_path):
    shipped = yaml.safe_load((PARAMS / 'light_calibration.yaml').read_text())
    # The "true" robot's sensors read 30 % higher than the shipped table everywhere.
    truth_table = {'description': 'the shipped table, readings 30 % higher',
                   'dark_reading': round(shipped['dark_reading'] * 1.3)}
    for kind in ('infrared', 'ultraviolet'):
        truth_table[kind] = {'distance_cm': shipped[kind]['distance_cm'],
                             'reading': [round(r * 1.3) for r in shipped[kind]['reading']]}
    truth = tmp_path / 'true_lights.yaml'
    truth.write_text(yaml.safe_dump(truth_table))
    # An empty 10 x 10 m floor with an infrared and an ultraviolet lamp at one place:
    # calibrate_lights fits both kinds, so both are measured at every distance.
    floor = tmp_path / 'light_floor.yaml'
    floor.write_text(yaml.safe_dump({**FLOOR, 'width_cm': 1000.0, 'height_cm': 1000.0,
                                     'ir_lights': [list(LAMP_XY)],
                                     'uv_lights': [list(LAMP_XY)],
                                     'start': {'x_cm': 100.0, 'y_cm': 100.0, 'jitter_cm': 0.0},
                                     'target': {'x_cm': 990.0, 'y_cm': 990.0}}))
    design = light_test_design(tmp_path)
    link, bag = tmp_path / 'tty', tmp_path / 'lights'
    # The bridge waits for the emulators' port: one emulator per distance, one after the
    # other on the same link, as a user moves the robot between readings.
    procs.start('bridge', [
        executable('servobot_bridge', 'bridge'), '--ros-args', '-p', f'port:={link}',
        '-p', f'design_file:={design}', '-p', 'wait_for_port:=true'])
    # Only the raw readings: the recorder's default topics do not include them.
    recorder = procs.start('recorder', [
        executable('servobot_bridge', 'recorder'), '--ros-args', '-p', f'bag_path:={bag}',
        '-p', 'topics:=[/bridge/raw_light]'])
    wait_for(lambda: 'recording /bridge/raw_light' in log_text(recorder), 60,
             'the recorder to subscribe to /bridge/raw_light')
    # Three distances (not the table's nine) keep the test short; 4 answered frames per
    # distance leave one to spare over calibrate_lights' default min_readings of 3.
    distances = [30.0, 100.0, 200.0]
    windows = [raw_light_run(procs, tmp_path, f'at_{d:g}cm', design, floor, truth,
                             (LAMP_XY[0] - FRONT_MOUNT_CM - d, LAMP_XY[1], 0.0), 4)
               for d in distances]
    recorder.send_signal(signal.SIGINT)
    assert recorder.wait(timeout=10) == 0, log_text(recorder)
    # The segments as a user writes them down: seconds from the bag's start (`ros2 bag
    # info`'s Start) while the robot stood at each distance; the dark reading from
    # uv_rear (reading index 6), which faces away from the lamp, in the first stretch.
    from servobot_bridge.bags.bag_files import open_bag
    reader = open_bag(bag)
    bag_start_s = reader.start_time / 1e9
    reader.close()
    rows = [(max(0.0, a - bag_start_s), b - bag_start_s) for a, b in windows]
    segments = tmp_path / 'segments.csv'
    segments.write_text('start_s,end_s,sensor,distance_cm\n' + ''.join(
        f'{a:.3f},{b:.3f},{sensor},{d:g}\n' for (a, b), d in zip(rows, distances)
        for sensor in (0, 4)) + f'{rows[0][0]:.3f},{rows[0][1]:.3f},6,\n')
    out = tmp_path / 'fitted_lights.yaml'
    fit = subprocess.run([executable('servobot_bridge', 'calibrate_lights'), '--bag', str(bag),
                          '--segments', str(segments), '--out', str(out)],
                         capture_output=True, text=True, timeout=120)
    assert fit.returncode == 0, fit.stderr
    assert fit.stdout.strip().splitlines()[-1] == f'kinds=2 distances=3+3 out={out}'
    fitted = yaml.safe_load(out.read_text())
    side = yaml.safe_load((tmp_path / 'fitted_lights_uncertainty.yaml').read_text())
    for kind in ('infrared', 'ultraviolet'):
        assert fitted[kind]['distance_cm'] == distances
        for point in side[kind]:
            d, value, error = point['distance_cm'], point['reading'], point['standard_error']
            true = float(np.interp(d, truth_table[kind]['distance_cm'],
                                   truth_table[kind]['reading']))
            default = float(np.interp(d, shipped[kind]['distance_cm'],
                                      shipped[kind]['reading']))
            print(f'{kind} {d:g} cm: fitted {value} ± {error} (n={point["count"]}), '
                  f'emulator\'s truth {true}, shipped {default}')
            assert point['count'] >= 3
            # The emulator's readings carry no noise (standard error 0): the only error is
            # RCTIME's whole count, at most half a count from the true table's value.
            assert abs(value - true) <= max(3 * error, 0.5), (kind, d, value, true)
            assert abs(value - default) > 0.2 * default, (kind, d, value, default)
    assert fitted['dark_reading'] == truth_table['dark_reading'] != shipped['dark_reading']


@pytest.mark.parametrize('pose, error', [
    ('1,2', "error: --start-pose '1,2': must be X,Y,HEADING_DEG"),
    ('4100,20,0', "error: --start-pose 4100,20: outside the arena 'open_floor' (0-4000 x "
     '0-4000 cm)')])
def test_a_bad_start_pose_is_a_one_line_error(tmp_path, pose, error):
    floor = tmp_path / 'floor.yaml'
    floor.write_text(yaml.safe_dump(FLOOR))
    run = subprocess.run([executable('servobot_bridge', 'bs2_emulator'), '--link',
                          str(tmp_path / 'tty'), '--design', str(DESIGN), '--environment',
                          str(floor), '--start-pose', pose],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and run.stderr.count('\n') == 1, run.stderr
    assert run.stderr.startswith(error), run.stderr
    assert not (tmp_path / 'tty').exists()


def test_unwritable_outputs_of_the_emulator_are_clear_errors(tmp_path):
    emulator = [executable('servobot_bridge', 'bs2_emulator'), '--design', str(DESIGN)]
    run = subprocess.run(emulator + ['--link', str(tmp_path / 'tty'), '--trials-csv',
                                     '/proc/x/trials.csv'],
                         capture_output=True, text=True, timeout=60)
    assert (run.returncode, run.stderr) == (
        2, 'error: /proc/x/trials.csv: cannot be created (No such file or directory)\n')
    # A link in a folder that does not exist: argparse's usage, then the error.
    run = subprocess.run(emulator + ['--link', str(tmp_path / 'none' / 'tty')],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and run.stderr.splitlines()[-1].endswith(
        f'error: --link {tmp_path / "none" / "tty"}: its folder does not exist'), run.stderr
    assert 'Traceback' not in run.stderr
