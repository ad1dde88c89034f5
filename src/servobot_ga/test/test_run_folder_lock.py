"""A run folder: one owner at a time (its lock), and the resume checks that need it."""

import signal
import subprocess
import sys

import pytest
import yaml
from servobot_sim.model.config import ConfigError

from servobot_ga.run.folder import RunFolder

PARAMS = {'seed': 1, 'population_size': 48, 'generations': 8, 'resume': False}


def created(path, **changes):
    folder = RunFolder(path)
    folder.create(False, dict(PARAMS, **changes))
    return folder


def test_a_new_folder_is_created_and_an_existing_one_refused(tmp_path):
    folder = created(tmp_path / 'run')
    assert folder.params.exists()
    folder.release()
    with pytest.raises(ConfigError, match='already exists'):
        created(tmp_path / 'run')


def test_resume_needs_a_checkpoint_and_the_same_parameters(tmp_path):
    folder = created(tmp_path / 'run')
    folder.release()
    with pytest.raises(ConfigError, match='no checkpoint to resume from'):
        RunFolder(tmp_path / 'run').create(True, dict(PARAMS, resume=True))
    folder.save_checkpoint({'generation': 0})
    with pytest.raises(ConfigError, match='differs from the run being resumed') as error:
        RunFolder(tmp_path / 'run').create(True, dict(PARAMS, resume=True, population_size=64))
    assert error.value.field == 'population_size' and error.value.value == (48, 64)
    assert 'only these may change: ' in str(error.value) and 'generations' in str(error.value)
    # More generations do not change the result so far: a run may be extended, and its
    # params.yaml says so (its resume stays as the run began).
    resumed = RunFolder(tmp_path / 'run')
    resumed.create(True, dict(PARAMS, resume=True, generations=20))
    assert resumed.load_checkpoint()['generation'] == 0
    assert yaml.safe_load(resumed.params.read_text()) == dict(PARAMS, generations=20)
    # What the run was started with, for the coordinator to say a resume extends it.
    assert resumed.resumed_params['generations'] == PARAMS['generations'] != 20


def test_a_refused_resume_of_a_run_that_is_not_there_leaves_no_folder(tmp_path):
    with pytest.raises(ConfigError, match='no checkpoint to resume from'):
        RunFolder(tmp_path / 'misspelt').create(True, dict(PARAMS, resume=True))
    assert not (tmp_path / 'misspelt').exists()
    # A folder that was there before is left as it was.
    (tmp_path / 'other').mkdir()
    (tmp_path / 'other' / 'notes.txt').write_text('mine')
    with pytest.raises(ConfigError, match='no checkpoint to resume from'):
        RunFolder(tmp_path / 'other').create(True, dict(PARAMS, resume=True))
    assert (tmp_path / 'other' / 'notes.txt').read_text() == 'mine'


def test_a_second_owner_is_refused_and_told_the_holder(tmp_path):
    import os
    held = created(tmp_path / 'run')
    holder = f'in use by another coordinator \\(PID {os.getpid()}\\)'
    with pytest.raises(ConfigError, match=holder):
        RunFolder(tmp_path / 'run').create(True, dict(PARAMS, resume=True))
    held.release()
    with pytest.raises(ConfigError, match='no checkpoint'):  # released: only the check fails
        RunFolder(tmp_path / 'run').create(True, dict(PARAMS, resume=True))


def test_the_lock_goes_with_a_killed_process(tmp_path):
    holder = subprocess.Popen(
        [sys.executable, '-c', 'import sys, time; from servobot_ga.run.folder import RunFolder; '
         f'held = RunFolder({str(tmp_path / "run")!r}); held.create(False, {PARAMS!r}); '
         'print("held", flush=True); time.sleep(60)'], stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline() == 'held\n'
    with pytest.raises(ConfigError, match=f'PID {holder.pid}'):
        RunFolder(tmp_path / 'run').create(True, dict(PARAMS, resume=True))
    holder.send_signal(signal.SIGKILL)
    holder.wait()
    with pytest.raises(ConfigError, match='no checkpoint'):  # the lock is free again
        RunFolder(tmp_path / 'run').create(True, dict(PARAMS, resume=True))


def test_an_unwritable_output_dir_is_one_line(tmp_path):
    with pytest.raises(ConfigError, match='output_dir') as error:
        RunFolder('/proc/x/run').create(False, PARAMS)
    assert '\n' not in str(error.value)
