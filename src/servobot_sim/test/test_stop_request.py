"""Ctrl-C and SIGTERM under ros_util.install_stop_request: a flag, or Stopped where allowed."""

import os
import signal
import time

import pytest

from servobot_sim import ros_util
from servobot_sim.ros_util import (check_stop, install_stop_request, stop_raising,
                                   stop_requested, Stopped)


@pytest.fixture
def stop(monkeypatch):
    """Install a StopRequest for this test alone; restore the handlers and the flag after."""
    saved = {number: signal.getsignal(number)
             for number in (signal.SIGINT, signal.SIGTERM, signal.SIGALRM)}
    monkeypatch.setattr(ros_util, '_stop', None)
    yield install_stop_request()
    for number, handler in saved.items():
        signal.signal(number, handler)


@pytest.mark.parametrize('number', [signal.SIGINT, signal.SIGTERM], ids=['sigint', 'sigterm'])
def test_a_signal_only_sets_the_flag_that_check_stop_raises(stop, number):
    check_stop()  # no stop yet
    os.kill(os.getpid(), number)
    time.sleep(0.01)  # the handler runs here, and raises nothing
    assert stop.requested and stop_requested()
    with pytest.raises(Stopped):
        check_stop()


@pytest.mark.parametrize('number', [signal.SIGINT, signal.SIGTERM], ids=['sigint', 'sigterm'])
def test_within_stop_raising_a_signal_ends_a_blocking_wait_at_once(stop, number):
    # The signal comes 50 ms into the wait, from an alarm.
    signal.signal(signal.SIGALRM, lambda *_: os.kill(os.getpid(), number))
    started = time.monotonic()
    with pytest.raises(Stopped):
        with stop_raising():
            signal.setitimer(signal.ITIMER_REAL, 0.05)
            time.sleep(10)  # as input() waits for a line
    assert time.monotonic() - started < 5
    # Outside the block a signal is a flag again.
    os.kill(os.getpid(), number)
    time.sleep(0.01)
    assert stop.requested


def test_stop_raising_after_a_stop_raises_before_its_block(stop):
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(0.01)
    ran = []
    with pytest.raises(Stopped):
        with stop_raising():
            ran.append(1)
    assert not ran


def test_help_is_asked_before_or_after_ros_args_and_kept_from_rcl():
    from servobot_sim.ros_util import help_asked, without_help
    assert help_asked(['worker', '--help']) and help_asked(['worker', '-h', '--ros-args'])
    # after --ros-args, rcl refused it with UnknownROSArgsError and a traceback
    argv = ['worker', '--ros-args', '-p', 'a:=b', '--help']
    assert help_asked(argv) and without_help(argv) == ['worker', '--ros-args', '-p', 'a:=b']
    assert not help_asked(['worker', '--ros-args', '-p', 'name:=-h'])
    # A params file is never read here (rcl's parsing of a malformed one fails).
    assert not help_asked(['coordinator', '--ros-args', '--params-file', '/nowhere.yaml'])


def test_a_teardown_that_hangs_holding_the_gil_still_ends_the_process():
    # As Fast DDS's deadlock in DomainParticipant::set_listener does: a C call that never
    # returns and keeps the GIL (PyDLL does not release it), so no Python thread could act.
    import subprocess
    import sys
    import time
    script = ('import ctypes\n'
              'from servobot_sim.ros_util import teardown_watchdog\n'
              'with teardown_watchdog(0.5):\n'
              '    ctypes.PyDLL("libc.so.6").sleep(60)\n')
    started = time.monotonic()
    run = subprocess.run([sys.executable, '-c', script], capture_output=True, text=True,
                         timeout=30)
    assert time.monotonic() - started < 20  # not the 60 s of the hung call
    assert run.returncode == 1 and 'Timeout' in run.stderr, run.stderr
    # ... and a teardown that ends in time leaves the process alone
    script = ('import time\n'
              'from servobot_sim.ros_util import teardown_watchdog\n'
              'with teardown_watchdog(0.5):\n'
              '    pass\n'
              'time.sleep(1.0)\n'
              'print("still here")\n')
    run = subprocess.run([sys.executable, '-c', script], capture_output=True, text=True,
                         timeout=30)
    assert run.returncode == 0 and 'still here' in run.stdout, run.stderr
