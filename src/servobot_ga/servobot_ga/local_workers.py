"""Worker processes that the coordinator starts itself and never leaves behind."""

import ctypes
import os
import signal
import subprocess
import sys

_PR_SET_PDEATHSIG = 1


def _die_with_parent():
    # Linux: the kernel sends SIGTERM to the worker when the coordinator dies,
    # however it dies (SIGKILL and crashes included).
    libc = ctypes.CDLL('libc.so.6', use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    os.setpgid(0, 0)  # and Ctrl-C in the terminal reaches only the coordinator


class LocalWorkers:
    """Start `count` servobot_sim workers as child processes; stop them on close()."""

    def __init__(self, count, log_dir, run_name):
        self.processes = []
        self.logs = []
        for i in range(count):
            log = open(os.path.join(log_dir, f'worker_{i}.log'), 'ab')
            name = f'worker_{run_name}_{os.getpid()}_{i}'.replace('-', '_')
            command = [sys.executable, '-m', 'servobot_sim.worker_node',
                       '--ros-args', '-r', f'__node:={name}']
            self.processes.append(subprocess.Popen(
                command, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                preexec_fn=_die_with_parent))
            self.logs.append(log)

    def close(self, timeout_s=5.0):
        for process in self.processes:
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
        for process in self.processes:
            try:
                process.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        for log in self.logs:
            log.close()
        self.processes = []
        self.logs = []
