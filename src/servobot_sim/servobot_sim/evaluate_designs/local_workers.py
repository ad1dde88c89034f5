"""Worker processes that the coordinator starts itself and never leaves behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

from servobot_sim.cli import die_with_parent
from servobot_sim.evaluate_designs.worker_node import group_namespace, private_group


def _worker_preexec():
    die_with_parent()  # a worker never outlives its coordinator
    os.setpgid(0, 0)  # and Ctrl-C in the terminal reaches only the coordinator


class LocalWorkers:
    """
    Start `count` servobot_sim workers as child processes; stop them on close().

    They serve in worker_group `group`: by default one private to this process,
    so another coordinator on the domain does not take them.
    """

    def __init__(self, count, log_dir, run_name, group=None, slowdowns=()):
        self.processes = []
        self.logs = []
        self.services = []
        self.group = private_group(os.getpid()) if group is None else group
        namespace = group_namespace(self.group)
        for i in range(count):
            log = open(os.path.join(log_dir, f'worker_{i}.log'), 'ab')
            name = f'worker_{run_name}_{os.getpid()}_{i}'.replace('-', '_').replace('.', '_')
            command = [sys.executable, '-m', 'servobot_sim.evaluate_designs.worker_node',
                       '--ros-args', '-r', f'__node:={name}',
                       '-p', f'worker_group:={self.group}']
            if i < len(slowdowns):  # benchmarks of unequal workers
                command += ['-p', f'slowdown:={float(slowdowns[i])}']
            self.services.append(f'{namespace}/{name}/evaluate_designs')
            self.processes.append(subprocess.Popen(
                command, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                preexec_fn=_worker_preexec))
            self.logs.append(log)

    def dead_services(self) -> set[str]:
        """Return the services of the workers whose process has ended."""
        return {service for service, process in zip(self.services, self.processes)
                if process.poll() is not None}

    def close(self, timeout_s: float = 5.0) -> None:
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
