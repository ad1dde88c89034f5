"""servobot_msgs over real DDS between processes: a topic and a service with its error path."""

import time

import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, qos_profile_sensor_data, ReliabilityPolicy

from harness import (executable, log_text, PARAMS, python, ROOT, spin_until, wait_for,
                     worker_command)


def test_sensor_state_arrives_intact_from_another_process(procs, ros_node):
    from servobot_msgs.msg import SensorState
    received = {}
    ros_node.create_subscription(SensorState, 'sensor_state',
                                 lambda m: received.setdefault(m.step, m),
                                 qos_profile_sensor_data)
    procs.start('publisher', [python(), str(ROOT / 'test' / 'helpers' /
                                            'publish_sensor_state.py'), '20'])
    assert spin_until(ros_node, lambda: len(received) == 20, 30), received.keys()
    for step, message in received.items():
        assert message.detected == (0b101000000001 + step) & 0xFFF
        assert message.enabled == 0b111100001111
        assert message.header.frame_id == 'base_link'


def call(node, client, request, timeout_s=30):
    assert client.wait_for_service(timeout_sec=timeout_s), 'service never appeared'
    future = client.call_async(request)
    assert spin_until(node, future.done, timeout_s), 'no reply'
    return future.result()


def test_evaluate_designs_service_and_its_error_path(procs, ros_node):
    from servobot_msgs.srv import EvaluateDesigns
    from servobot_sim.bench_sim import random_designs
    from servobot_sim.evaluate_designs.codec import from_array, make_request
    from servobot_sim.model.evaluation import evaluate_designs, load_scenario
    worker = procs.start('worker', worker_command('interface_test_worker'))
    scenario = load_scenario(PARAMS / 'environments' / 'double_ridge.yaml',
                             PARAMS / 'gaits.yaml', PARAMS / 'sensor_base.yaml')
    rng = np.random.default_rng(9)
    designs = random_designs(rng, 16)
    seeds = rng.integers(0, 2**63, (16, 3), dtype=np.uint64)
    client = ros_node.create_client(EvaluateDesigns, '/interface_test_worker/evaluate_designs')

    reply = call(ros_node, client, make_request(designs, seeds, scenario))
    assert reply.success and reply.result == EvaluateDesigns.Response.RESULT_OK, reply.message
    local = evaluate_designs(designs, seeds, scenario)
    np.testing.assert_array_equal(from_array(reply.fitness, np.float64), local.fitness)
    np.testing.assert_array_equal(from_array(reply.trial_steps, np.uint32).reshape(16, 3),
                                  local.trial_steps)
    assert reply.robot_steps == local.robot_steps

    bad = make_request(designs, seeds, scenario)
    bad.rule_gait[20] = 16
    reply = call(ros_node, client, bad)
    assert not reply.success
    assert reply.result == EvaluateDesigns.Response.RESULT_INVALID_REQUEST
    assert "'rule_gait[20]' = 16" in reply.message and len(reply.fitness) == 0

    bad = make_request(designs, seeds, scenario)
    bad.sensor_heading_deg[3] = float('nan')
    reply = call(ros_node, client, bad)
    assert reply.result == EvaluateDesigns.Response.RESULT_INVALID_REQUEST
    assert 'sensor_heading_deg[3]' in reply.message
    assert worker.poll() is None, log_text(worker)  # errors never crash the worker


def test_lockstep_simulator_and_controller_equal_the_batch_evaluator(procs, ros_node):
    from nav_msgs.msg import Path
    from servobot_sim.model.design import load_design
    from servobot_sim.model.evaluation import evaluate_designs, load_scenario
    design_file = PARAMS / 'designs' / 'example_design.yaml'
    environment = PARAMS / 'environments' / 'random_three.yaml'
    seed = 4242
    scenario = load_scenario(environment, PARAMS / 'gaits.yaml', PARAMS / 'sensor_base.yaml')
    expected = np.zeros((scenario.max_steps + 1, 3))
    result = evaluate_designs(load_design(design_file), np.array([[seed]], dtype=np.uint64),
                              scenario, path=expected)
    steps = int(result.trial_steps[0, 0])
    expected = expected[:steps + 1]

    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    paths = []
    ros_node.create_subscription(Path, 'path', paths.append, latched)
    common = ['-p', f'design_file:={design_file}']
    procs.start('simulator', [executable('servobot_sim', 'simulator'), '--ros-args', *common,
                              '-p', f'environment_file:={environment}', '-p', f'seed:={seed}',
                              '-p', 'mode:=lockstep'])
    procs.start('controller', [executable('servobot_sim', 'controller'), '--ros-args', *common])
    assert spin_until(ros_node, lambda: paths and len(paths[-1].poses) == steps + 1, 60), \
        f'path has {len(paths[-1].poses) if paths else 0} poses, want {steps + 1}'
    time.sleep(0.3)  # nothing may follow the last step
    ros_node.test_executor.spin_once(timeout_sec=0.1)
    poses = paths[-1].poses
    assert len(poses) == steps + 1
    xy = np.array([[p.pose.position.x, p.pose.position.y] for p in poses]) * 100.0
    np.testing.assert_allclose(xy, expected[:, :2], rtol=0, atol=1e-9)
    theta = np.array([2 * np.arctan2(p.pose.orientation.z, p.pose.orientation.w)
                      for p in poses])
    np.testing.assert_allclose(np.angle(np.exp(1j * (theta - expected[:, 2]))), 0, atol=1e-9)


def test_realtime_simulator_waits_for_a_controller_started_later(procs, ros_node):
    # The README's order: the simulator first, the controller 5 s later.
    from nav_msgs.msg import Path
    from servobot_msgs.msg import SensorState
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    states, paths = [], []
    ros_node.create_subscription(SensorState, 'sensor_state', states.append,
                                 qos_profile_sensor_data)
    ros_node.create_subscription(Path, 'path', paths.append, latched)
    design = ['-p', f'design_file:={PARAMS / "designs" / "example_design.yaml"}']
    procs.start('simulator', [executable('servobot_sim', 'simulator'), '--ros-args', *design,
                              '-p', 'mode:=realtime'])
    spin_until(ros_node, lambda: False, 5.0)
    # Without a controller the state is republished, unchanged, every step period.
    assert len(states) >= 2 and {s.step for s in states} == {0}
    controller = procs.start('controller', [executable('servobot_sim', 'controller'),
                                            '--ros-args', *design])
    assert spin_until(ros_node, lambda: paths and len(paths[-1].poses) >= 4, 30), \
        log_text(controller)
    assert max(s.step for s in states) >= 2


@pytest.mark.parametrize('package, name, typo, meant, params', [
    ('servobot_ga', 'coordinator', 'populaton_size', 'population_size', []),
    ('servobot_sim', 'worker', 'log_period', 'log_period_s', []),
    ('servobot_sim', 'simulator', 'mod', 'mode', []),
    ('servobot_sim', 'controller', 'design_fil', 'design_file', []),
    # A missing port is waited for, so that only the typo can stop the bridge.
    ('servobot_bridge', 'bridge', 'bauds', 'baud',
     ['-p', 'wait_for_port:=true', '-p', 'port:=/nonexistent/ttyUSB0']),
    ('servobot_bridge', 'recorder', 'topic', 'topics', ['-p', 'bag_path:={tmp}/bag']),
    ('servobot_bridge', 'player', 'rat', 'rate', ['-p', 'bag_paths:=/nonexistent/bag']),
])
def test_every_node_refuses_an_unknown_parameter(procs, tmp_path, package, name, typo, meant,
                                                 params):
    params = [p.format(tmp=tmp_path) for p in params]
    if name == 'coordinator':
        params += ['-p', f'output_dir:={tmp_path}']
    process = procs.start(name, [executable(package, name), '--ros-args', *params,
                                 '-p', f'{typo}:=1'])
    assert process.wait(timeout=60) == 2, log_text(process)
    errors = [line for line in log_text(process).splitlines() if line.startswith('error:')]
    assert len(errors) == 1 and f"unknown parameter '{typo}'" in errors[0], log_text(process)
    assert f"did you mean '{meant}'" in errors[0]
    # Nothing was created: no run folder, no bag.
    assert not [path for path in tmp_path.iterdir() if path.is_dir()]


@pytest.mark.parametrize('setting, refused', [
    ('prot:=/dev/ttyUSB1', "unknown parameter 'prot'"),
    ('baud:=12345', "'baud' = 12345: not a rate the BS2 supports"),
    ('reply_wait_s:=5.0', 'reply_wait_s'),  # past the BS2's 150 ms SERIN wait
])
def test_the_bridge_refuses_bad_parameters_before_it_opens_the_port(procs, setting, refused):
    import os
    import pty
    import tty
    master, slave = pty.openpty()  # a port that opens: the robot may be on it
    tty.setraw(slave)
    try:
        process = procs.start('bridge', [executable('servobot_bridge', 'bridge'), '--ros-args',
                                         '-p', f'port:={os.ttyname(slave)}', '-p', setting])
        assert process.wait(timeout=60) == 2, log_text(process)
        text = log_text(process)
        errors = [line for line in text.splitlines() if line.startswith('error:')]
        assert len(errors) == 1 and refused in errors[0], text
        assert 'opened' not in text
    finally:
        os.close(master)
        os.close(slave)


@pytest.mark.parametrize('package, name, arguments, refused', [
    # Parameters without --ros-args: rcl would ignore them, or take one for a remap.
    ('servobot_ga', 'coordinator', ['-p', 'generations:=3'],
     "argument '-p' outside --ros-args"),
    # A misspelt --help: it was taken for an argument outside --ros-args.
    ('servobot_ga', 'coordinator', ['--hlep'], "unknown option '--hlep'; did you mean --help?"),
    ('servobot_sim', 'simulator', ['--ros-args', '-p', 'seed=5'],
     "Couldn't parse parameter override rule: '-p seed=5'"),
    ('servobot_ga', 'coordinator', ['--ros-args', 'generations:=5'],
     "unknown ROS arguments ['generations:=5']"),
    # `[]` for a list of strings (which rcl cannot type) and an integer for a float are
    # taken: the error is the typo's, looked for once every parameter is declared.
    ('servobot_ga', 'coordinator', ['--ros-args', '-p', 'extra_environment_files:=[]',
                                    '-p', 'no_worker_timeout_s:=3', '-p', 'populaton_size:=8'],
     "unknown parameter 'populaton_size'"),
    ('servobot_bridge', 'player', ['--ros-args', '-p', 'bag_paths:=[]'],
     "parameter 'bag_paths' is required"),
    ('servobot_ga', 'coordinator', ['--ros-args', '-p', 'population_size:=abc'],
     "parameter 'population_size' = 'abc': must be an integer, like its default 256"),
    ('servobot_bridge', 'gait_trial', ['--ros-args', '-p', 'gaits:=[a,b]'],
     "parameter 'gaits' = ['a', 'b']: must be a list of integers"),
    ('servobot_bridge', 'gait_trial', ['--ros-args', '-p', 'gaits:=[]'],
     "parameter 'gaits' has no value: it must be a list of integers"),
    ('servobot_sim', 'simulator',
     ['--ros-args', '-p', 'environment_file:=params/environments/nope.yaml'],
     "parameter 'environment_file' = 'params/environments/nope.yaml': no such file"),
])
def test_a_malformed_command_line_is_refused_in_one_line(procs, tmp_path, package, name,
                                                          arguments, refused):
    if name == 'coordinator' and '--ros-args' in arguments:
        arguments = arguments + ['-p', f'output_dir:={tmp_path}']
    process = procs.start(name, [executable(package, name), *arguments])
    assert process.wait(timeout=60) == 2, log_text(process)
    text = log_text(process)
    errors = [line for line in text.splitlines() if line.startswith('error:')]
    assert len(errors) == 1 and refused in errors[0], text
    assert 'Traceback' not in text and 'WARN' not in text, text
    assert not [path for path in tmp_path.iterdir() if path.is_dir()]  # no run folder


def test_params_files_name_the_node_and_allow_wildcards(procs, tmp_path):
    controller = [executable('servobot_sim', 'controller'), '--ros-args', '--params-file']
    other = tmp_path / 'other.yaml'
    other.write_text('controler:\n  ros__parameters:\n    rule_priority: highest_index\n')
    process = procs.start('no_section', controller + [str(other)])
    assert process.wait(timeout=60) == 2
    assert f'{other}: no section for node /controller' in log_text(process)
    assert "did you mean '/controller' instead of '/controler'" in log_text(process)

    typo = tmp_path / 'typo.yaml'
    typo.write_text('controller:\n  ros__parameters:\n    rule_prority: highest_index\n')
    process = procs.start('typo', controller + [str(typo)])
    assert process.wait(timeout=60) == 2
    assert "has no parameter 'rule_prority'; did you mean 'rule_priority'" in log_text(process)

    # A wildcard section may hold other nodes' parameters; use_sim_time is every node's.
    shared = tmp_path / 'shared.yaml'
    shared.write_text('/**:\n  ros__parameters:\n    use_sim_time: false\n    seed: 3\n'
                      'controller:\n  ros__parameters:\n    rule_priority: highest_index\n')
    process = procs.start('shared', controller + [str(shared)])
    wait_for(lambda: 'ready' in log_text(process) or process.poll() is not None, 30,
             'the controller')
    assert process.poll() is None, log_text(process)


@pytest.mark.parametrize('package, name', [
    ('servobot_ga', 'assess'), ('servobot_ga', 'bag_plots'),
    ('servobot_sim', 'plot_environments'), ('servobot_sim', 'bench_sim'),
    ('servobot_sim', 'bench_lockstep'),
    ('servobot_ga', 'bench_dispatch'), ('servobot_ga', 'bench_stack'),
    ('servobot_ga', 'bench_unequal'), ('servobot_bridge', 'bench_recorder'),
    ('servobot_bridge', 'bench_bridge'), ('servobot_bridge', 'bs2_emulator'),
    ('servobot_bridge', 'mounting_sheet')])
def test_tools_help_describes_every_option_and_its_default(package, name):
    import re
    import subprocess
    out = subprocess.run([executable(package, name), '--help'], capture_output=True,
                         text=True, timeout=60).stdout
    lines = out.split('options:')[1].splitlines()[1:]
    for i, line in enumerate(lines):
        # An option alone on its line has its description on the next one.
        if re.fullmatch(r'  -[-\w]+( [A-Z_]+)?', line):
            assert lines[i + 1].startswith(' ' * 20), (name, line)
    assert len(re.findall(r'\(default:\s', out)) >= 2, out


@pytest.mark.parametrize('package, name', [
    ('servobot_sim', 'worker'), ('servobot_sim', 'simulator'), ('servobot_sim', 'controller'),
    ('servobot_bridge', 'bridge'), ('servobot_bridge', 'recorder'),
    ('servobot_bridge', 'player'), ('servobot_bridge', 'gait_trial')])
def test_nodes_help_lists_each_parameter_and_its_range_and_starts_nothing(procs, package,
                                                                          name):
    # Exit 0 at once, not a node spinning until a signal (each one did before), and
    # before it reads a file or logs a line (the simulator and the controller did both).
    import re
    process = procs.start(name, [executable(package, name), '--help'])
    assert process.wait(timeout=60) == 0, log_text(process)
    lines = log_text(process).splitlines()
    assert lines[0].startswith(f'usage: {name} [--help] --ros-args'), lines
    heads = [k for k, line in enumerate(lines) if re.fullmatch(r'  \w+ = .+', line)]
    assert len(heads) >= 2, lines
    for k in heads:  # each with its description on the next line
        assert lines[k + 1].startswith(' ' * 6) and lines[k + 1].strip(), lines[k]
    if name != 'controller':  # its two parameters are a file and a word
        assert any(re.search(r' in \[[-0-9.e+]+, [-0-9.e+]+\]$', lines[k]) for k in heads)


def drive_over_topics(ros_node, namespace, gaits, timeout_s=60):
    """Send one GaitCommand per SensorState of a lock-step simulator; return its Path poses."""
    from nav_msgs.msg import Path
    from servobot_msgs.msg import GaitCommand, SensorState
    reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    publisher = ros_node.create_publisher(GaitCommand, f'{namespace}/gait_command', reliable)
    paths = []

    def answer(state):
        if state.step < len(gaits):
            command = GaitCommand()
            command.gait = int(gaits[state.step])
            command.step = state.step
            publisher.publish(command)

    ros_node.create_subscription(SensorState, f'{namespace}/sensor_state', answer,
                                 qos_profile_sensor_data)
    ros_node.create_subscription(Path, f'{namespace}/path', paths.append, latched)
    assert spin_until(ros_node, lambda: paths and len(paths[-1].poses) == len(gaits) + 1,
                      timeout_s), f'{namespace}: {len(paths[-1].poses) if paths else 0} poses'
    return np.array([[p.pose.position.x * 100.0, p.pose.position.y * 100.0,
                      2 * np.arctan2(p.pose.orientation.z, p.pose.orientation.w)]
                     for p in paths[-1].poses])


def test_a_robot_pressed_against_a_wall_turns_free_over_topics(procs, ros_node):
    # Issue 11: the paper's robot "can work its way free of the obstacle due to its
    # non-deterministic gait". Drive the live simulator head-on into the west wall with
    # the straightest gaits, then take the sharpest left turn: with the default collision
    # response it turns away within a few steps; with `reject` (the old model) it cannot.
    from servobot_sim.model.design import load_design
    from servobot_sim.model.evaluation import load_scenario
    from servobot_sim.model.live import LiveRobot
    environment = PARAMS / 'environments' / 'open_arena.yaml'
    design_file = PARAMS / 'designs' / 'example_design.yaml'
    scenario = load_scenario(environment, PARAMS / 'gaits.yaml', PARAMS / 'sensor_base.yaml')
    designs = load_design(design_file)
    # A seed whose start faces west (within 10 degrees), so that the robot meets the wall
    # head-on, away from the target in the east.
    seed = next(s for s in range(1000) if abs(np.angle(
        -np.exp(1j * LiveRobot(designs, scenario, s).pose[2]))) < 0.17)
    press, turn = 16, 6
    gaits = [7, 8] * (press // 2) + [0] * turn  # left_2/right_2 alternate: straight ahead
    for response in ('slide', 'reject'):
        procs.start(f'simulator_{response}', [
            executable('servobot_sim', 'simulator'), '--ros-args', '-r', f'__ns:=/{response}',
            '-p', f'design_file:={design_file}', '-p', f'environment_file:={environment}',
            '-p', f'seed:={seed}', '-p', f'collision_response:={response}'])
    turned = {}
    for response in ('slide', 'reject'):
        poses = drive_over_topics(ros_node, f'/{response}', gaits)
        x, y, theta = poses[press]
        front = x - 15.0 * (abs(np.cos(theta)) + abs(np.sin(theta)))
        # Pressed against it: slide closes the gap, reject stops within one step of it.
        assert front < (1.0 if response == 'slide' else 10.0), poses[press]
        assert abs(np.angle(-np.exp(1j * theta))) < 0.35, poses[press]
        turned[response] = np.degrees(np.abs(np.angle(np.exp(1j * (poses[press + 3:, 2]
                                                                   - theta)))))
    assert turned['slide'][0] > 90.0, turned  # 3 steps of the 40-degree turn
    assert turned['reject'].max() < 1.0, turned
