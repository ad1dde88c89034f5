"""The set-up script: idempotent, and a broken wheel set-up says what is wrong."""

import os
import subprocess
import sys

from harness import executable, ROOT

BUILDER = '/opt/python/cp311-cp311/include/python3.11'


def test_unmended_wheels_fail_with_a_sentence(tmp_path):
    cmake = tmp_path / 'share' / 'std_msgs' / 'cmake'
    cmake.mkdir(parents=True)
    (cmake / 'export_std_msgs__rosidl_generator_pyExport.cmake').write_text(
        f'INTERFACE_INCLUDE_DIRECTORIES "{BUILDER}"\n')
    check = subprocess.run([sys.executable, str(ROOT / 'scripts' / 'mend_wheels.py'),
                            '--check', '--prefix', str(tmp_path)], capture_output=True, text=True)
    assert check.returncode == 1
    assert 'wheel builder' in check.stderr and 'std_msgs' in check.stderr
    mend = subprocess.run([sys.executable, str(ROOT / 'scripts' / 'mend_wheels.py'),
                           '--prefix', str(tmp_path)], capture_output=True, text=True)
    assert mend.returncode == 0, mend.stderr
    assert BUILDER not in next(cmake.iterdir()).read_text()


def test_a_second_set_up_skips_the_installs():
    for _ in range(2):  # the first brings the workspace up to date, the second has nothing to do
        run = subprocess.run([str(ROOT / 'scripts' / 'setup.sh')], capture_output=True,
                             text=True)
        assert run.returncode == 0, run.stderr
    assert '.venv is up to date' in run.stdout and 'install/ is up to date' in run.stdout
    assert 'compiling the simulator kernel' not in run.stdout  # done once per build


def test_set_up_options():
    usage = subprocess.run([str(ROOT / 'scripts' / 'setup.sh'), '--help'], capture_output=True,
                           text=True)
    assert usage.returncode == 0 and '--reinstall' in usage.stdout, usage
    assert 'setup:' not in usage.stdout  # and did nothing
    wrong = subprocess.run([str(ROOT / 'scripts' / 'setup.sh'), '--reinstal'],
                           capture_output=True, text=True)
    assert wrong.returncode == 2 and 'unknown option --reinstal' in wrong.stderr, wrong


def test_nodes_find_the_installed_params_from_any_directory(tmp_path):
    # Run from a folder that holds no params/ and without $SERVOBOT_ROOT: the
    # default relative paths must come from the packages' installed share/.
    env = {key: value for key, value in os.environ.items() if key != 'SERVOBOT_ROOT'}
    run = subprocess.run(
        [executable('servobot_ga', 'assess'), '--design', 'params/designs/evolved_open_arena.yaml',
         '--environment', 'params/environments/open_arena.yaml', '--starts', '3'],
        capture_output=True, text=True, cwd=tmp_path, env=env, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip().splitlines()[-1].startswith('reached=')
    share = ROOT / 'install' / 'servobot_sim' / 'share' / 'servobot_sim' / 'params'
    installed = sorted(p.name for p in (share / 'environments').glob('*.yaml'))
    assert installed == sorted(p.name for p in (ROOT / 'params' / 'environments').glob('*.yaml'))
