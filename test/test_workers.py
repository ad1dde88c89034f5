"""Workers of another group, workers given too much work, stopped mid-batch or kept busy."""

import dataclasses
import re
import signal
import time

import numpy as np

from harness import (coordinator_command, log_text, PARAMS, spin_until, wait_for,
                     worker_command)
from test_coordinator import LONGER, SMALL


def test_worker_groups_keep_workers_apart(procs, tmp_path):
    ours = procs.start('ours', worker_command('group_worker', worker_group='lab_a'))
    theirs = procs.start('theirs', worker_command('root_worker'))
    # Each worker's log names the service it serves in full, as a coordinator finds it.
    wait_for(lambda: 'serving /lab_a/group_worker/evaluate_designs' in log_text(ours)
             and 'serving /root_worker/evaluate_designs' in log_text(theirs), 60, 'the workers')
    coordinator = procs.start('coordinator', coordinator_command(
        tmp_path / 'runs', 'grouped', local_workers=0, min_workers=1, worker_group='lab_a',
        **SMALL))
    coordinator.wait(timeout=120)
    text = log_text(coordinator)
    assert coordinator.returncode == 0, text
    assert 'worker joined: /lab_a/group_worker/evaluate_designs' in text
    assert 'root_worker' not in text
    # The run's end: its stack efficiency, against the kernel on its own last generation.
    efficiency = re.search(r'stack efficiency (\d+\.\d\d): .* on 1 worker, against '
                           r'(\d+\.\d\d) M/s of the kernel on one core \(the last generation '
                           r'scored again in this process, best of 3\)', text)
    assert efficiency and float(efficiency[1]) > 0 and float(efficiency[2]) > 0, text


def _big_request(trials, max_steps):
    from servobot_sim.bench_sim import random_designs
    from servobot_sim.evaluate_designs.codec import make_request
    from servobot_sim.model.evaluation import load_scenario
    scenario = load_scenario(PARAMS / 'environments' / 'central_mountain.yaml',
                             PARAMS / 'gaits.yaml', PARAMS / 'sensor_base.yaml',
                             trials=trials, max_steps=max_steps)
    # A goal no trial reaches (a blind design got to this one in 250 steps, so the
    # request was over in 15 ms): every trial runs to max_steps.
    scenario = dataclasses.replace(scenario, arena=dataclasses.replace(
        scenario.arena, success_radius_cm=0.0))
    designs = random_designs(np.random.default_rng(3), 1)
    designs.enabled[:] = False  # blind: it walks on for every step
    seeds = np.arange(trials, dtype=np.uint64).reshape(1, trials)
    return make_request(designs, seeds, scenario)


def test_a_request_over_the_budget_is_refused(procs, ros_node):
    from servobot_msgs.srv import EvaluateDesigns
    # A budget below the default: the request bounds (trials <= 1000, max_steps <=
    # 100000) keep one design at 1e8 robot-steps, which the default budget allows.
    procs.start('worker', worker_command('budget_worker', max_request_robot_steps=10**7))
    client = ros_node.create_client(EvaluateDesigns, '/budget_worker/evaluate_designs')
    assert client.wait_for_service(timeout_sec=30)
    future = client.call_async(_big_request(trials=1000, max_steps=100000))
    assert spin_until(ros_node, future.done, 10), 'no quick reply'
    reply = future.result()
    assert reply.result == EvaluateDesigns.Response.RESULT_OVER_BUDGET
    assert 'max_request_robot_steps (10000000)' in reply.message, reply.message
    assert reply.max_request_robot_steps == 10**7  # in every answer: a coordinator cuts to it


def test_two_workers_of_one_name_are_warned_of(procs, tmp_path):
    # -r __node: the same name for both (default worker_<host>_<pid>). They counted as
    # one, half the pool idle, and nothing said so (found by a new-user pass).
    twins = [procs.start(f'twin{i}', worker_command('twin_worker')) for i in range(2)]
    wait_for(lambda: all('serving' in log_text(twin) for twin in twins), 60, 'the workers')
    # LONGER: a run of seconds, for discovery to find both (SMALL's ends in 0.4 s).
    coordinator = procs.start('coordinator', coordinator_command(
        tmp_path / 'runs', 'twins', local_workers=0, min_workers=1, **LONGER))
    coordinator.wait(timeout=120)
    text = log_text(coordinator)
    assert coordinator.returncode == 0, text
    assert '2 workers serve /twin_worker/evaluate_designs: they count as one' in text, text


def test_a_worker_stops_within_a_second_mid_batch(procs, ros_node):
    from servobot_msgs.srv import EvaluateDesigns
    for number, name in ((signal.SIGINT, 'sigint'), (signal.SIGTERM, 'sigterm')):
        worker = procs.start(name, worker_command(f'{name}_worker', log_period_s=0.2))
        client = ros_node.create_client(EvaluateDesigns, f'/{name}_worker/evaluate_designs')
        assert client.wait_for_service(timeout_sec=30)
        # 1000 x 100,000 robot-steps: within the budget, half a minute of kernel.
        future = client.call_async(_big_request(trials=1000, max_steps=100000))
        spin_until(ros_node, lambda: False, 1.0)  # the request is under way
        assert worker.poll() is None
        assert not future.done(), f'{name}: the request ended before the signal'
        sent = time.monotonic()
        worker.send_signal(number)
        worker.wait(timeout=10)
        assert time.monotonic() - sent < 1.0, f'{name}: {time.monotonic() - sent:.2f} s'


def test_a_busy_worker_answers_its_parameter_services_and_logs(procs, ros_node):
    # The worker answers evaluate_designs outside the executor (ros_util.DirectService);
    # its other services and its timer are served between requests.
    from rcl_interfaces.srv import GetParameters
    from servobot_msgs.srv import EvaluateDesigns
    worker = procs.start('worker', worker_command('busy_worker', log_period_s=0.3))
    client = ros_node.create_client(EvaluateDesigns, '/busy_worker/evaluate_designs')
    parameters = ros_node.create_client(GetParameters, '/busy_worker/get_parameters')
    assert client.wait_for_service(timeout_sec=30)
    assert parameters.wait_for_service(timeout_sec=30)
    request = _big_request(trials=3, max_steps=300)
    asked = parameters.call_async(GetParameters.Request(names=['log_period_s']))
    answers = 0
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and not (asked.done() and answers >= 50):
        future = client.call_async(request)
        assert spin_until(ros_node, future.done, 10), 'no reply'
        assert future.result().success, future.result().message
        answers += 1
    assert asked.done(), f'no parameter reply while {answers} requests were answered'
    assert [v.double_value for v in asked.result().values] == [0.3]
    wait_for(lambda: 'robot-steps/s while simulating' in log_text(worker), 10,
             'the throughput log line')


def test_answers_are_taken_from_a_wait_set_of_the_clients_alone(procs, ros_node):
    """ResponseWaitSet, the coordinator's way to its workers' answers, over real DDS."""
    from servobot_msgs.srv import EvaluateDesigns
    from servobot_sim.ros_util import ResponseWaitSet
    procs.start('worker', worker_command('direct_worker'))
    client = ros_node.create_client(EvaluateDesigns, '/direct_worker/evaluate_designs')
    assert client.wait_for_service(timeout_sec=30)
    responses = ResponseWaitSet(ros_node.context)
    assert responses.wait([client], 0.05) == 0  # nothing asked: it times out, takes nothing
    futures = [client.call_async(_big_request(trials=1, max_steps=10)) for _ in range(2)]
    answered = 0
    deadline = time.monotonic() + 10
    while answered < 2 and time.monotonic() < deadline:
        answered += responses.wait([client], 0.5)
    assert answered == 2
    assert all(future.done() and future.result().success for future in futures)
    assert not client._pending_requests  # each answered request left the client's table
