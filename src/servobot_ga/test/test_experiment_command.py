"""The experiment command's option checks, made before any run or worker starts."""

import pytest

from servobot_ga.lab import experiment_command


@pytest.mark.parametrize('words, named', [
    # --pool-workers with --parallel 1 and no --worker-group was ignored without a word.
    (['--pool-workers', '2'], '--pool-workers is the shared pool\'s'),
    (['--pool-workers', '0', '--parallel', '2'], '--pool-workers 0 with --parallel'),
])
def test_pool_options_that_could_not_work_are_refused(tmp_path, capsys, words, named):
    with pytest.raises(SystemExit) as stop:
        experiment_command.main(words + ['--out', str(tmp_path / 'runs')])
    assert stop.value.code == 2
    assert f': error: {named}' in capsys.readouterr().err.splitlines()[-1]
    assert not (tmp_path / 'runs').exists()
