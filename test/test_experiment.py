"""The experiment command end to end on the quick protocol: its numbers, and its resumption."""

import pathlib
import re
import subprocess

import pytest


from harness import executable, new_domain_id, PARAMS, ros_env, ROOT

ASSESS_SEED = 424242  # the report's fresh starts (servobot_ga.lab.report.analysis)
QUICK_STARTS = 20  # the quick protocol's assess_starts
ENVIRONMENTS = ('central_mountain', 'double_ridge', 'single_left_ridge', 'single_right_ridge',
                'random_one', 'random_two', 'random_three')


def table_rows(report, heading):
    """Return the cells of the rows of the first table after a heading."""
    section = report.split(heading, 1)[1]
    rows = []
    for line in section.splitlines():
        if line.startswith('|'):
            rows.append([cell.strip() for cell in line.strip('|').split('|')])
        elif rows:
            break
    return rows[2:]  # without the header and the separator


def assessed(design, env):
    """Reached count of `assess` (the user's command) from the report's fresh starts."""
    result = subprocess.run(
        [executable('servobot_ga', 'assess'), '--design', str(design), '--environment',
         str(PARAMS / 'environments' / f'{env}.yaml'), '--gaits', str(PARAMS / 'gaits.yaml'),
         '--sensor-base', str(PARAMS / 'sensor_base.yaml'), '--starts', str(QUICK_STARTS),
         '--seed', str(ASSESS_SEED)], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    reached, starts = re.search(r'reached=(\d+)/(\d+)', result.stdout).groups()
    assert int(starts) == QUICK_STARTS
    return int(reached)


def test_quick_protocol_end_to_end(tmp_path):
    env = ros_env(new_domain_id())
    command = [executable('servobot_ga', 'experiment'), '--protocol', 'quick',
               '--out', str(tmp_path / 'runs'), '--report', str(tmp_path / 'report'),
               '--params', str(PARAMS)]
    first = subprocess.run(command, capture_output=True, text=True, env=env, cwd=ROOT,
                           timeout=1500)
    assert first.returncode == 0, first.stdout[-3000:] + first.stderr[-3000:]
    report = (tmp_path / 'report' / 'results.md').read_text()
    for section in ('## The paper\'s experiment', '## The paper\'s five claims',
                    'Future work (a)', 'Future work (b)', 'Future work (c)',
                    '## What was calibrated, and what it decides', '## Wall time'):
        assert section in report
    assert len(re.findall(r'^\d\. \*\*.*: (holds|differs|not testable)\.\*\*', report,
                          re.MULTILINE)) == 5
    # Every link resolves; the other protocols' reports, not written here, are named with
    # the command that writes them instead.
    assert_links_resolve(tmp_path / 'report' / 'results.md')
    assert 'sensitivity.md, which `--protocol sensitivity` writes' in report
    figures = tmp_path / 'report' / 'results'
    for name in ('fitness_random_two.png', 'paths_double_ridge.png', 'generality.png',
                 'success.png', 'fitness_combined.png', 'fitness_central_mountain_tall.png',
                 'fitness_random_one_pairs.png'):
        assert (figures / name).stat().st_size > 5000, name

    # The numbers: each base run's success in the per-run table is what `assess` gives
    # for its validated design from the same fresh starts, and the per-environment table
    # is the mean of those.
    runs_root = tmp_path / 'runs' / 'quick'
    per_run = [row for row in table_rows(report, '## Per run') if row[0] == 'base']
    assert len(per_run) == 2 * len(ENVIRONMENTS)
    success = {}
    for row in per_run:
        env_name, seed, elite, gen0 = row[1], int(row[2]), row[3], row[4]
        folder = runs_root / 'base' / env_name / f'run{seed - 1000}'
        reached = assessed(folder / 'validated_design.yaml', env_name)
        assert elite == f'{reached}/{QUICK_STARTS}', (env_name, seed)
        if seed == 1000:  # the generation-0 best, recorded by the coordinator
            assert gen0 == f'{assessed(folder / "gen0_best_design.yaml", env_name)}/' \
                f'{QUICK_STARTS}', (env_name, seed)
        success.setdefault(env_name, []).append(reached / QUICK_STARTS)
    per_env = {row[0]: row for row in table_rows(report, '## The paper\'s experiment')}
    for env_name, values in success.items():
        assert per_env[env_name][1] == str(len(values))
        mean = float(per_env[env_name][2].split()[0])
        assert mean == round(100 * sum(values) / len(values)), env_name

    # Run again: every run is found finished, nothing is recomputed, the report is rewritten.
    (tmp_path / 'report' / 'results.md').unlink()
    second = subprocess.run(command, capture_output=True, text=True, env=env, cwd=ROOT,
                            timeout=900)
    assert second.returncode == 0, second.stderr[-3000:]
    assert '0 to run' in second.stdout
    assert (tmp_path / 'report' / 'results.md').read_text() == report


def _as_a_background_job():
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # what `experiment ... &` in a script gets


@pytest.mark.parametrize('stop', ['ctrl_c', 'timeout'])
def test_an_interrupted_experiment_gives_its_own_advice_to_resume(tmp_path, stop):
    import os
    import signal
    import time
    command = [executable('servobot_ga', 'experiment'), '--protocol', 'quick',
               '--experiments', 'base', '--environments', 'central_mountain', '--runs', '1',
               '--out', str(tmp_path / 'runs'), '--report', str(tmp_path / 'report'),
               '--params', str(PARAMS)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               text=True, env=ros_env(new_domain_id()), cwd=ROOT,
                               start_new_session=True, preexec_fn=_as_a_background_job)
    # Its coordinator's first checkpoint is written before its workers start.
    checkpoint = tmp_path / 'runs' / 'quick' / 'base' / 'central_mountain' / 'run0' / \
        'checkpoint.npz'
    deadline = time.monotonic() + 120
    while not checkpoint.exists() and time.monotonic() < deadline:
        time.sleep(0.02)
    if stop == 'ctrl_c':
        os.killpg(process.pid, signal.SIGINT)  # the terminal signals the whole group
    else:  # as `timeout` does: SIGTERM to the command, then to its whole group
        process.send_signal(signal.SIGTERM)
        # A moment later, so that the two are not one pending signal: the second then
        # comes while the experiment stops its coordinator.
        time.sleep(0.2)
        os.killpg(process.pid, signal.SIGTERM)
    out, _ = process.communicate(timeout=120)
    assert process.returncode == 130, out
    assert 'Traceback' not in out, out  # the second signal came during the stop
    # The coordinator's own advice (resume:=true) is the experiment's here.
    assert 'resume:=true' not in out, out
    assert out.count('run the same command again to resume') == 2, out  # both of them


def test_two_runs_at_once_over_one_pool_equal_the_runs_alone(tmp_path):
    from harness import read_stats
    env = ros_env(new_domain_id())
    # Two environments, one run each, of the base experiment: the smallest plan with two runs.
    plan = ['--protocol', 'quick', '--experiments', 'base', '--runs', '1',
            '--environments', 'random_one,random_two', '--params', str(PARAMS)]
    for name, extra in (('alone', []), ('together', ['--parallel', '2'])):
        done = subprocess.run(
            [executable('servobot_ga', 'experiment'), '--out', str(tmp_path / name),
             '--report', str(tmp_path / f'{name}_report')] + plan + extra,
            capture_output=True, text=True, env=env, cwd=ROOT, timeout=600)
        assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    # It says which group the runs use (before, only with --worker-group: a new-user pass).
    assert re.search(r'the runs share a pool of \d+ local workers, group experiment_\d+ ',
                     done.stdout), done.stdout
    for environment in ('random_one', 'random_two'):
        run = pathlib.Path('quick') / 'base' / environment / 'run0'
        assert read_stats(tmp_path / 'together' / run) == read_stats(tmp_path / 'alone' / run)


def test_a_run_with_no_worker_ends_the_experiment_with_its_code_and_what_to_do(tmp_path):
    import shutil
    # The params folder's no_worker_timeout_s 2 s (default 60 s), to end sooner; a group
    # no worker serves. The experiment exited 1, against the README's 3, and its advice
    # was the coordinator's 'set local_workers > 0' (found by a new-user pass).
    params = tmp_path / 'params'
    shutil.copytree(PARAMS, params)
    evolve = params / 'evolve.yaml'
    evolve.write_text(re.sub(r'no_worker_timeout_s: \S+', 'no_worker_timeout_s: 2.0',
                             evolve.read_text()))
    done = subprocess.run(
        [executable('servobot_ga', 'experiment'), '--protocol', 'quick', '--experiments',
         'base', '--runs', '1', '--environments', 'random_one', '--params', str(params),
         '--out', str(tmp_path / 'runs'), '--pool-workers', '0', '--worker-group', 'nobody'],
        capture_output=True, text=True, env=ros_env(new_domain_id()), cwd=ROOT, timeout=300)
    assert done.returncode == 3, done.stdout[-3000:] + done.stderr[-3000:]
    assert re.search(r'error: the coordinator for \S+run0 exited with 3 \(no worker\): start '
                     r'workers of group nobody \(install/servobot_sim/lib/servobot_sim/worker '
                     r'--ros-args -p worker_group:=nobody, or ros2 run servobot_sim worker '
                     r'--ros-args -p worker_group:=nobody\), '
                     r'or give --pool-workers N; then run the same command again to resume',
                     done.stderr), done.stderr
    assert 'Traceback' not in done.stderr, done.stderr


def run_experiment(tmp_path, *words, timeout=600):
    """Run the experiment command into tmp_path/runs and tmp_path/report; return its report."""
    env = ros_env(new_domain_id())
    done = subprocess.run(
        [executable('servobot_ga', 'experiment'), *words, '--out', str(tmp_path / 'runs'),
         '--report', str(tmp_path / 'report'), '--params', str(PARAMS), '--parallel', '2'],
        capture_output=True, text=True, env=env, cwd=ROOT, timeout=timeout)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return done


def assert_links_resolve(report):
    """Every local link of a report written outside docs/ reaches an existing file."""
    targets = [t for t in re.findall(r'!?\[[^\]]*\]\(([^)\s]+)\)', report.read_text())
               if '://' not in t and not t.startswith('#')]
    assert targets, 'no links found: the pattern no longer matches the report'
    broken = [t for t in targets if not (report.parent / t.split('#')[0]).exists()]
    assert not broken, f'{report.name} links files that do not exist: {broken}'


def test_sensitivity_protocol_tiny_end_to_end(tmp_path):
    # The README's `--protocol sensitivity` at its quick sizes, on two environments (Random
    # Two and Double Ridge: claims 1, 2, 4 and 5 testable) and one variation of each kind
    # (a coordinator parameter, a derived environment, a derived gait table), to stay
    # within a minute or so; test_variations.py checks the plan of all of them.
    chosen = 'gait_noise_x0,collision_reject,ir_lamp_corner'  # in the protocol's order
    run_experiment(tmp_path, '--protocol', 'sensitivity_quick', '--environments',
                   'random_two,double_ridge', '--variations', chosen)
    report = (tmp_path / 'report' / 'sensitivity.md').read_text()
    assert_links_resolve(tmp_path / 'report' / 'sensitivity.md')
    rows = {row[0]: row for row in table_rows(report, '## The five claims per variation')}
    assert list(rows) == ['defaults'] + chosen.split(',')
    verdict = re.compile(r'\**(holds|differs|not testable)')
    for name, row in rows.items():
        assert len(row) == 7
        for cell, reference in zip(row[2:], rows['defaults'][2:]):
            word, reference_word = verdict.match(cell), verdict.match(reference)
            assert word and reference_word, (name, cell)
            if name != 'defaults':  # a verdict unlike the defaults' is marked flipped
                assert ('(flipped)' in cell) == (word.group(1) != reference_word.group(1))
    assert (tmp_path / 'report' / 'sensitivity' / 'success.png').stat().st_size > 5000
    # The numbers are measured in the variation's own arena and gaits: the success table's
    # cells are what `assess` gives for each validated elite with the derived files.
    root = tmp_path / 'runs' / 'sensitivity_quick'
    success = {row[0]: row for row in table_rows(report, '## Fresh-start success per variation')}
    for name, gaits, env_file in (
            ('ir_lamp_corner', PARAMS / 'gaits.yaml',
             root / 'environments' / 'ir_lamp_corner' / 'random_two.yaml'),
            ('gait_noise_x0', root / 'gaits' / 'gait_noise_x0.yaml',
             PARAMS / 'environments' / 'random_two.yaml')):
        folder = root / 'sensitivity' / name / 'random_two' / 'run0'
        result = subprocess.run(
            [executable('servobot_ga', 'assess'), '--design',
             str(folder / 'validated_design.yaml'), '--environment', str(env_file),
             '--gaits', str(gaits), '--sensor-base', str(PARAMS / 'sensor_base.yaml'),
             '--starts', '10', '--seed', str(ASSESS_SEED)],
            capture_output=True, text=True, cwd=ROOT, timeout=300)
        reached = int(re.search(r'reached=(\d+)/10', result.stdout).group(1))
        assert success[name][1] == str(10 * reached), name
    params = (root / 'sensitivity' / 'collision_reject' / 'double_ridge' / 'run0' /
              'params.yaml').read_text()
    assert 'collision_response: reject' in params


def test_family_protocol_tiny_end_to_end(tmp_path):
    # The README's `--protocol family` at its quick sizes, with 3 of the 20 family layouts
    # and one hand-drawn environment (Random Two, for its place in the histogram), to stay
    # within a minute or so; test_variations.py checks the whole protocol's plan.
    run_experiment(tmp_path, '--protocol', 'family_quick', '--environments', 'random_two',
                   '--family-layouts', '3')
    report = (tmp_path / 'report' / 'family.md').read_text()
    assert_links_resolve(tmp_path / 'report' / 'family.md')
    layouts = table_rows(report, '### Per family layout')
    assert [row[0] for row in layouts] == ['family_s1_00', 'family_s1_01', 'family_s1_02']
    generality = {row[0]: row for row in table_rows(report, '## Generality on the held-out')}
    assert set(generality) >= {'specialist random_two', 'all seven, seed 1000'}
    held_out = sorted((PARAMS / 'environments' / 'family_held_out').glob('*.yaml'))
    # The specialist's held-out mean is what `assess` gives on each held-out layout.
    folder = tmp_path / 'runs' / 'family_quick' / 'base' / 'random_two' / 'run0'
    reached = []
    for layout in held_out:
        result = subprocess.run(
            [executable('servobot_ga', 'assess'), '--design',
             str(folder / 'validated_design.yaml'), '--environment', str(layout),
             '--gaits', str(PARAMS / 'gaits.yaml'), '--sensor-base',
             str(PARAMS / 'sensor_base.yaml'), '--starts', '10', '--seed', '434343'],
            capture_output=True, text=True, cwd=ROOT, timeout=300)
        reached.append(int(re.search(r'reached=(\d+)/10', result.stdout).group(1)))
    mean = float(generality['specialist random_two'][2].split()[0])
    assert mean == round(10 * sum(reached) / len(reached))
    for name in ('histogram.png', 'held_out.png'):
        assert (tmp_path / 'report' / 'family' / name).stat().st_size > 5000


@pytest.mark.parametrize('option, value, error', [
    ('--environments', 'central_montain', "error: environment 'central_montain': no file "),
    ('--experiments', 'bse', "error: unknown experiment 'bse' (one of base, ")])
def test_a_misspelt_name_is_a_one_line_error_naming_the_choices(tmp_path, option, value, error):
    run = subprocess.run([executable('servobot_ga', 'experiment'), '--protocol', 'quick',
                          option, value, '--out', str(tmp_path / 'runs'), '--params',
                          str(PARAMS)], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert run.returncode == 2 and run.stderr.count('\n') == 1, run.stderr
    assert run.stderr.startswith(error), run.stderr
    if option == '--environments':
        assert '(one of ' in run.stderr and 'central_mountain' in run.stderr, run.stderr
    assert not (tmp_path / 'runs').exists() or not any((tmp_path / 'runs').rglob('*.npz'))
