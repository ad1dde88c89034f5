"""The coordinator with real worker processes: equal results however work is spread."""

import csv
import pathlib
import signal
import statistics
import subprocess
import time

import pytest
import yaml

from harness import (coordinator_command, executable, log_text, new_domain_id, PARAMS, python,
                     read_stats, ROOT, spin_until, wait_for, worker_command)

SMALL = dict(population_size=48, generations=8, checkpoint_every=2, request_timeout_s=3.0,
             environment_file=str(PARAMS / 'environments' / 'random_three.yaml'))
# Long enough to interrupt in the middle: about 0.1 s a generation.
LONGER = dict(SMALL, population_size=192, generations=40)


def run_coordinator(procs, tmp_path, name, timeout_s=120, **params):
    process = procs.start(name, coordinator_command(tmp_path / 'runs', name, **params))
    process.wait(timeout=timeout_s)
    assert process.returncode == 0, log_text(process)
    return tmp_path / 'runs' / name


@pytest.fixture(scope='module')
def reference(tmp_path_factory):
    """The undisturbed runs every other test compares with, each with one local worker."""
    from harness import Processes
    tmp_path = tmp_path_factory.mktemp('reference')
    group = Processes(tmp_path, new_domain_id())
    try:
        small = run_coordinator(group, tmp_path, 'small', local_workers=1, **SMALL)
        longer = run_coordinator(group, tmp_path, 'longer', local_workers=1, **LONGER)
    finally:
        group.stop_all()
    return {'small': read_stats(small), 'longer': read_stats(longer), 'small_dir': small,
            'longer_dir': longer,
            'small_log': (tmp_path / 'small.log').read_text()}


def test_one_run_writes_every_output(reference):
    run = reference['small_dir']
    # Every file of the README's table of a run's outputs (one local worker: worker_0.log).
    for name in ('params.yaml', 'stats.csv', 'best_design.yaml', 'gen0_best_design.yaml',
                 'validated_design.yaml', 'checkpoint.npz', 'run.lock', 'fitness.png',
                 'worker_0.log'):
        assert (run / name).stat().st_size > 0, name
    assert len(reference['small']) == 8
    assert [int(r['generation']) for r in reference['small']] == list(range(8))
    row = reference['small'][-1]
    max_fitness = float(row['best']) / float(row['best_pct']) * 100.0
    for column in ('std', 'min'):  # the README's % columns
        assert float(row[f'{column}_pct']) == pytest.approx(100.0 * float(row[column])
                                                            / max_fitness)
    params = yaml.safe_load((run / 'params.yaml').read_text())
    assert params['population_size'] == 48 and params['rule_mutation_rate'] == 0.01
    assert params['extra_environment_files'] == []
    # The log numbers generations as stats.csv does; the first line (which waits for the
    # workers to start) gives no rate, so the ETA leaves the start-up out.
    # Progress lines come at most once per progress_period_s (1 s), plus the first and
    # the last generation: numbered from 0 to 7 of 0-7, in order.
    lines = [line for line in reference['small_log'].splitlines() if ' gen ' in line]
    numbers = [line.split(' gen ')[1].split()[0] for line in lines]
    generations = [int(n.split('/')[0]) for n in numbers]
    assert numbers[0] == '0/7' and numbers[-1] == '7/7' and all(n.endswith('/7') for n in numbers)
    assert generations == sorted(set(generations))
    assert 's left' not in lines[0] and all('s left' in line for line in lines[1:])
    from servobot_sim.model.design import load_design
    assert load_design(run / 'best_design.yaml').enabled.shape == (1, 12)


def test_two_workers_give_the_same_stats_as_one(procs, tmp_path, reference):
    run = run_coordinator(procs, tmp_path, 'two', local_workers=2, **SMALL)
    assert read_stats(run) == reference['small']


def test_a_worker_with_a_small_budget_gets_its_requests_cut_and_the_same_stats(
        procs, tmp_path, reference):
    # max_request_robot_steps 9000 (default 1e8): 10 of SMALL's designs (3 trials x 300
    # steps). A lone worker was sent the same refused request every request_timeout_s
    # and the run never went on (found by a new-user pass).
    procs.start('budget', worker_command('budget_worker', max_request_robot_steps=9000))
    process = procs.start('budget_run', coordinator_command(
        tmp_path / 'runs', 'budget', local_workers=0, min_workers=1, **SMALL))
    process.wait(timeout=120)
    text = log_text(process)
    assert process.returncode == 0, text
    assert 'worker /budget_worker/evaluate_designs serves at most 9000 robot-steps a request ' \
        '(its max_request_robot_steps): its requests are cut to 10 designs' in text, text
    assert read_stats(tmp_path / 'runs' / 'budget') == reference['small']


def test_the_coordinator_scoring_a_share_itself_gives_the_same_stats(procs, tmp_path,
                                                                       reference):
    # evaluate_here with one local worker: the coordinator's process is the second worker.
    # min_workers 1: the coordinator would not wait for it, and this short run could end
    # before the worker has started.
    run = run_coordinator(procs, tmp_path, 'here', local_workers=1, evaluate_here=True,
                          min_workers=1, **SMALL)
    assert read_stats(run) == reference['small']
    text = (tmp_path / 'here.log').read_text()
    assert 'evaluate_here: this coordinator scores a share of every generation itself' in text
    # Both answered in generation 0: the efficiency counts the seven after it.
    assert 'over 7 generations (from generation 1, the first after all 2 workers had ' \
        'answered) on 2 workers, against' in text, text


def test_sigkill_of_a_worker_mid_run_changes_nothing(procs, tmp_path, reference):
    workers = [procs.start(f'w{i}', worker_command(f'kill_test_worker_{i}')) for i in range(2)]
    # request_timeout_s 30: only re-sending the dead worker's chunks at once (not the
    # timeout) can keep every generation short. verify_fraction 1 (default 0.02): every
    # answer is checked by the other worker, so that checks are in flight to the worker
    # when it dies (one such check held a generation for the whole timeout); checks do
    # not change the statistics, so the run must still equal the reference.
    coordinator = procs.start('coordinator', coordinator_command(
        tmp_path / 'runs', 'killed', local_workers=0, min_workers=2,
        **dict(LONGER, request_timeout_s=30.0, verify_fraction=1.0)))
    stats = tmp_path / 'runs' / 'killed' / 'stats.csv'
    wait_for(lambda: stats.exists() and len(stats.read_text().splitlines()) > 5, 60,
             'five generations')
    workers[0].send_signal(signal.SIGKILL)
    coordinator.wait(timeout=120)
    assert coordinator.returncode == 0, log_text(coordinator)
    assert read_stats(stats.parent) == reference['longer']
    with open(stats) as handle:
        times = [float(row['wall_time_s']) for row in csv.DictReader(handle)]
    slowest = max(times)
    # Far below the 30 s timeout, with room for a loaded CI machine: a tighter bound
    # would measure the machine, not whether the dead worker's chunks were re-sent.
    assert slowest < 10.0, f'a generation took {slowest:.1f} s: the dead worker held it up'
    # After the kill the worker left does the work alone, as the reference's one worker
    # does. The dead worker's unanswered requests made every later generation wait out
    # the 50 ms answer wait (100 ms once it was left out): 65-80 ms against 15-43 ms. The
    # same generations of the two runs, medians, 30 ms apart at most: a wait, not speed.
    with open(reference['longer_dir'] / 'stats.csv') as handle:
        alone = [float(row['wall_time_s']) for row in csv.DictReader(handle)]
    after, one = statistics.median(times[-20:]), statistics.median(alone[-20:])
    assert after < one + 0.030, (f'generations after the kill took {after * 1e3:.0f} ms '
                                 f'(median), one worker alone {one * 1e3:.0f} ms')


def test_a_worker_stopped_mid_run_leaves_the_run_and_changes_nothing(procs, tmp_path, reference):
    # A hand-started worker stopped by SIGTERM (Ctrl-C alike) takes its service out of
    # the graph. The coordinator saw it leave only once its own client to the worker was
    # gone too, which never happened: the name stays in the graph while any client of it
    # does. No answer to this worker can be missing from the results (its requests go
    # elsewhere), so what tells is that the coordinator says the worker left.
    workers = [procs.start(f'w{i}', worker_command(f'stop_test_worker_{i}')) for i in range(2)]
    coordinator = procs.start('coordinator', coordinator_command(
        tmp_path / 'runs', 'stopped', local_workers=0, min_workers=2, **LONGER))
    stats = tmp_path / 'runs' / 'stopped' / 'stats.csv'
    wait_for(lambda: stats.exists() and len(stats.read_text().splitlines()) > 5, 60,
             'five generations')
    workers[0].send_signal(signal.SIGTERM)
    assert workers[0].wait(timeout=10) == 0, log_text(workers[0])
    coordinator.wait(timeout=120)
    text = log_text(coordinator)
    assert coordinator.returncode == 0, text
    assert 'worker left: /stop_test_worker_0/evaluate_designs' in text
    assert 'on 2 workers (1 at the end), against' in text  # the efficiency line says so
    assert read_stats(stats.parent) == reference['longer']


def test_a_lying_worker_is_caught_and_the_result_is_the_honest_one(procs, tmp_path, reference):
    procs.start('liar', [python(), str(ROOT / 'test' / 'helpers' / 'lying_worker.py'),
                         '--ros-args', '-r', '__node:=liar'])
    for i in range(2):
        procs.start(f'honest{i}', worker_command(f'honest_worker_{i}'))
    # verify_fraction 0.5 (default 0.02): catch the liar in generation 0, before any
    # of its answers reaches the GA, so the result must equal the honest run's.
    coordinator = procs.start('coordinator', coordinator_command(
        tmp_path / 'runs', 'liar', local_workers=0, min_workers=3, verify_fraction=0.5,
        **SMALL))
    coordinator.wait(timeout=120)
    text = log_text(coordinator)
    assert coordinator.returncode == 0, text
    assert 'worker /liar/evaluate_designs answered designs' in text
    assert 'excluded for the run' in text
    assert read_stats(tmp_path / 'runs' / 'liar') == reference['small']


def test_a_hung_worker_has_its_designs_sent_elsewhere(procs, tmp_path, reference):
    workers = [procs.start(f'w{i}', worker_command(f'hang_test_worker_{i}')) for i in range(2)]
    coordinator = procs.start('coordinator', coordinator_command(
        tmp_path / 'runs', 'hung', local_workers=0, **LONGER))
    stats = tmp_path / 'runs' / 'hung' / 'stats.csv'
    wait_for(lambda: stats.exists() and len(stats.read_text().splitlines()) > 5, 60,
             'five generations')
    workers[0].send_signal(signal.SIGSTOP)  # alive but hanging: only the timeout tells
    try:
        coordinator.wait(timeout=120)
    finally:
        workers[0].send_signal(signal.SIGCONT)
    assert coordinator.returncode == 0, log_text(coordinator)
    # Its chunks were done elsewhere: by a backup copy once overdue, or after the 3 s
    # timeout ('did not answer in 3 s'), whichever came first; the result is the same.
    assert read_stats(stats.parent) == reference['longer']


def test_a_worker_answering_errors_has_its_designs_sent_elsewhere(procs, tmp_path, reference):
    procs.start('bad', [python(), str(ROOT / 'test' / 'helpers' / 'failing_worker.py')])
    procs.start('good', worker_command('good_test_worker'))
    coordinator = procs.start('coordinator', coordinator_command(
        tmp_path / 'runs', 'errors', local_workers=0, min_workers=2, **SMALL))
    coordinator.wait(timeout=120)
    text = log_text(coordinator)
    assert coordinator.returncode == 0, text
    assert 'worker /failing_worker/evaluate_designs failed' in text
    assert read_stats(tmp_path / 'runs' / 'errors') == reference['small']


def test_a_worker_started_mid_run_gets_work(procs, tmp_path):
    procs.start('w0', worker_command('late_test_worker_0'))
    coordinator = procs.start('coordinator', coordinator_command(
        tmp_path / 'runs', 'late', local_workers=0, **dict(LONGER, generations=400,
                                                           **INTERRUPT)))
    stats = tmp_path / 'runs' / 'late' / 'stats.csv'
    wait_for(lambda: stats.exists() and len(stats.read_text().splitlines()) > 3, 60,
             'three generations')
    late = procs.start('w1', worker_command('late_test_worker_1', log_period_s=0.2))
    wait_for(lambda: 'robot-steps/s' in log_text(late), 60, 'the late worker to get work')
    assert coordinator.poll() is None  # it joined a run in progress
    assert 'worker joined: /late_test_worker_1/evaluate_designs' in log_text(coordinator)
    coordinator.send_signal(signal.SIGINT)
    # Ctrl-C and SIGTERM are a clean stop (issue 10): exit 0, the checkpoint written.
    assert coordinator.wait(timeout=20) == 0, log_text(coordinator)
    assert_interrupt_checkpoint(coordinator, tmp_path / 'runs' / 'late')


def assert_interrupt_checkpoint(coordinator, run):
    """The checkpoint holds the generation the interruption message names."""
    import numpy as np
    text = log_text(coordinator)
    assert 'to resume, run the same command with -p resume:=true added' in text
    generation = int(text.split('checkpoint after ')[1].split()[0])
    with np.load(run / 'checkpoint.npz') as checkpoint:
        assert int(checkpoint['generation']) == generation > 0
    assert generation % INTERRUPT['checkpoint_every'] != 0  # not a periodic checkpoint


# Interrupted runs checkpoint every 1000 generations, so that the checkpoint found after
# SIGINT or SIGTERM can only come from the interruption (it names a generation between).
INTERRUPT = dict(checkpoint_every=1000)


def test_sigkill_of_the_coordinator_then_resume(procs, tmp_path, reference):
    coordinator = procs.start('first', coordinator_command(
        tmp_path / 'runs', 'resumed', local_workers=2, **LONGER))
    run = tmp_path / 'runs' / 'resumed'
    wait_for(lambda: (run / 'stats.csv').exists()
             and len((run / 'stats.csv').read_text().splitlines()) > 12, 60, '12 generations')
    coordinator.send_signal(signal.SIGKILL)
    coordinator.wait()
    # Its local workers die with it (PR_SET_PDEATHSIG): no orphans.
    wait_for(lambda: subprocess.run(['pgrep', '-f', 'worker_resumed_'],
                                    capture_output=True).returncode == 1, 10,
             'the killed coordinator\'s workers to exit')
    resumed = procs.start('second', coordinator_command(
        tmp_path / 'runs', 'resumed', local_workers=2, resume=True, **LONGER))
    resumed.wait(timeout=120)
    assert resumed.returncode == 0, log_text(resumed)
    assert 'resumed' in log_text(resumed)
    assert read_stats(run) == reference['longer']
    # Resumed with fewer generations than it has done, a run is refused (it redid the
    # validation and left stats.csv longer than the run), and nothing of it changes.
    fewer = procs.start('fewer', coordinator_command(
        tmp_path / 'runs', 'resumed', local_workers=0, resume=True,
        **dict(LONGER, generations=LONGER['generations'] - 1)))
    assert fewer.wait(timeout=60) == 2, log_text(fewer)
    assert "field 'generations'" in log_text(fewer) and 'Traceback' not in log_text(fewer)
    assert read_stats(run) == reference['longer']


def test_a_run_folder_has_one_owner_and_a_run_killed_early_resumes(procs, tmp_path,
                                                                   reference):
    # No checkpoint before the end (a non-default): killed early, only generation 0's exists.
    params = dict(LONGER, local_workers=2, checkpoint_every=1000)
    first = procs.start('first', coordinator_command(tmp_path / 'runs', 'early', **params))
    run = tmp_path / 'runs' / 'early'
    wait_for(lambda: (run / 'stats.csv').exists()
             and len((run / 'stats.csv').read_text().splitlines()) > 3, 60, '3 generations')
    # Paused, it still owns the folder but cannot reach its last generation (and write that
    # checkpoint) while the second coordinator starts, however slow the machine.
    first.send_signal(signal.SIGSTOP)
    second = procs.start('second', coordinator_command(tmp_path / 'runs', 'early',
                                                       resume=True, **params))
    assert second.wait(timeout=30) == 2
    assert f'in use by another coordinator (PID {first.pid})' in log_text(second)
    first.send_signal(signal.SIGKILL)
    first.wait()
    resumed = procs.start('resumed', coordinator_command(tmp_path / 'runs', 'early',
                                                         resume=True, **params))
    assert resumed.wait(timeout=120) == 0, log_text(resumed)
    assert 'at generation 0' in log_text(resumed)
    assert read_stats(run) == reference['longer']


def test_sigterm_stops_the_coordinator_and_its_workers(procs, tmp_path):
    coordinator = procs.start('c', coordinator_command(
        tmp_path / 'runs', 'terminated', local_workers=2,
        **dict(LONGER, generations=100000, **INTERRUPT)))
    run = tmp_path / 'runs' / 'terminated'
    wait_for(lambda: (run / 'stats.csv').exists(), 60, 'the first generation')
    wait_for(lambda: len((run / 'stats.csv').read_text().splitlines()) > 3, 60,
             'three generations')
    coordinator.send_signal(signal.SIGTERM)
    # Ctrl-C and SIGTERM are a clean stop (issue 10): exit 0, the checkpoint written.
    assert coordinator.wait(timeout=20) == 0, log_text(coordinator)
    assert_interrupt_checkpoint(coordinator, run)
    assert subprocess.run(['pgrep', '-f', 'worker_terminated_'],
                          capture_output=True).returncode == 1


@pytest.mark.parametrize('override, named', [
    ({'population_size': 1}, 'population_size'),
    ({'environment_file': '/nowhere/env.yaml'}, '/nowhere/env.yaml'),
    ({'rule_mutation_rate': 1.5}, 'rule_mutation_rate'),
    ({'mutation_rate_before_success': -0.2}, 'mutation_rate_before_success'),
    ({'trial_combine': 'median'}, 'trial_combine'),
    ({'populaton_size': 10}, "did you mean 'population_size'"),
    ({'collision_response': 'bounce'}, 'collision_response'),
])
def test_bad_parameters_stop_it_before_anything_starts(procs, tmp_path, override, named):
    params = dict(SMALL, local_workers=1, **override)
    process = procs.start('bad', coordinator_command(tmp_path / 'runs', 'bad', **params))
    assert process.wait(timeout=30) == 2
    text = log_text(process)
    assert named in text and 'error' in text
    # Nothing started: no run folder, so no worker_<i>.log of a local worker either.
    assert not (tmp_path / 'runs' / 'bad').exists()
    assert 'evolving' not in text


@pytest.mark.parametrize('text, named', [
    ('coordinator:\n  ros__parameters:\n    population_size: [256\n', 'not valid YAML at line'),
    # rcl's own parser would stop with a traceback on this one
    ('coordinator:\n  ros_parameters:\n    population_size: 256\n',
     "has no ros__parameters: key; 'ros_parameters' should be 'ros__parameters'"),
    # out of range in a file: the line names the file, the parameter, the value and the range
    ('coordinator:\n  ros__parameters:\n    verify_fraction: 1.5\n',
     "node /coordinator: parameter 'verify_fraction' = 1.5: must be within 0 to 1"),
])
def test_malformed_params_yaml(procs, tmp_path, text, named):
    bad = tmp_path / 'evolve.yaml'
    bad.write_text(text)
    command = coordinator_command(tmp_path / 'runs', 'x')
    command[command.index('--params-file') + 1] = str(bad)
    process = procs.start('yaml', command)
    assert process.wait(timeout=30) == 2
    lines = [line for line in log_text(process).splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith(f'error: {bad}: '), lines
    assert named in lines[0]


def test_an_existing_run_folder_is_not_overwritten(procs, tmp_path):
    run = tmp_path / 'runs' / 'taken'
    run.mkdir(parents=True)
    (run / 'stats.csv').write_text('precious\n')
    process = procs.start('c', coordinator_command(tmp_path / 'runs', 'taken', **SMALL))
    assert process.wait(timeout=30) == 2
    assert 'already exists' in log_text(process)
    assert (run / 'stats.csv').read_text() == 'precious\n'


def test_help_lists_every_parameter_and_starts_no_run(procs, tmp_path):
    # The README's `coordinator --help`, from a folder where a run would write results/.
    from servobot_ga.run.parameters import PARAMETERS
    here = tmp_path / 'here'
    here.mkdir()
    process = procs.start('c', [executable('servobot_ga', 'coordinator'), '--help'], cwd=here)
    assert process.wait(timeout=30) == 0
    text = log_text(process)
    assert text.startswith('usage: coordinator'), text
    assert all(f'  {entry.name} (default ' in text for entry in PARAMETERS)
    assert list(here.iterdir()) == [], 'a run was started'


def test_an_unwritable_output_dir_is_one_line(procs):
    process = procs.start('c', coordinator_command('/proc/x', 'bad', **SMALL))
    assert process.wait(timeout=30) == 2
    text = log_text(process)
    assert "field 'output_dir' = '/proc/x'" in text and 'Traceback' not in text, text


@pytest.mark.parametrize('min_workers', [0, 1])
def test_no_worker_at_all_checkpoints_and_exits(procs, tmp_path, min_workers):
    # worker_group lab_b (default empty): the advice gives the command that starts a
    # worker in it. min_workers 1 (default 0), as experiment --parallel sets it: a wait
    # for workers that found none went on into the first generation ('0 workers ready')
    # and waited as long again there (found by a new-user pass).
    process = procs.start('c', coordinator_command(
        tmp_path / 'runs', 'alone', local_workers=0, no_worker_timeout_s=1.0,
        worker_group='lab_b', min_workers=min_workers, **SMALL))
    assert process.wait(timeout=30) == 3
    text = log_text(process)
    assert ' ready (waited for ' not in text, text
    assert "no EvaluateDesigns worker for 1 s in worker_group 'lab_b'" in text, text
    assert 'ros2 run servobot_sim worker --ros-args -p worker_group:=lab_b,' in text, text
    assert (tmp_path / 'runs' / 'alone' / 'checkpoint.npz').exists()


def test_environment_isolation_is_in_force(procs, ros_node):
    """A test's processes run on its own domain, host-only: another domain sees nothing."""
    import rclpy
    worker = procs.start('isolated', worker_command('isolated_test_worker'))
    environ = dict(line.split('=', 1) for line in pathlib.Path(
        f'/proc/{worker.pid}/environ').read_text().split('\0') if '=' in line)
    assert environ['ROS_DOMAIN_ID'] == str(procs.domain_id)
    assert environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    service = '/isolated_test_worker/evaluate_designs'
    assert spin_until(ros_node, lambda: service in dict(
        ros_node.get_service_names_and_types()), 60), log_text(worker)
    other_domain = new_domain_id()
    assert other_domain != procs.domain_id
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=other_domain)
    try:
        probe = rclpy.create_node('other_domain_probe', context=context)
        deadline = time.monotonic() + 3.0  # discovery on this host takes well under that
        while time.monotonic() < deadline:
            assert service not in dict(probe.get_service_names_and_types())
            time.sleep(0.1)
        probe.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


def test_an_evolved_design_reaches_the_target_through_a_clear_path(procs, tmp_path):
    environment = PARAMS / 'environments' / 'double_ridge.yaml'
    run = run_coordinator(procs, tmp_path, 'clear_path', local_workers=2, population_size=96,
                          generations=60, seed=3, environment_file=str(environment))
    from harness import executable
    assess = subprocess.run(
        [executable('servobot_ga', 'assess'), '--design', str(run / 'best_design.yaml'),
         '--environment', str(environment), '--starts', '10', '--seed', '5'],
        capture_output=True, text=True, timeout=60)
    assert assess.returncode == 0, assess.stderr
    reached = int(assess.stdout.split('reached=')[1].split('/')[0])
    assert reached >= 9, assess.stdout
