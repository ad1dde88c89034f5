"""
What the project's commands and child processes share.

cli_error: the one way a command stops on bad input (one line, no traceback).
die_with_parent: a child process that cannot outlive the process that started it.
parameters_help: the --help of a node, whose settings are ROS parameters.
start_node, node_command: a node's command, whose start a signal ends quietly.
"""

from collections.abc import Callable, Iterable, Sequence
import ctypes
import functools
import importlib
import os
import signal
import sys
import textwrap
from typing import NoReturn

_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def cli_error(message: object, code: int = 2) -> NoReturn:
    """Print `error: MESSAGE` on stderr and exit with `code` (2: bad input)."""
    print(f'error: {message}', file=sys.stderr)
    sys.exit(code)


def parameters_help(program: str, intro: Sequence[str],
                    entries: Iterable[tuple[str, str]]) -> str:
    """Return a node's --help: its usage, the intro lines, then each (head line, description)."""
    lines = [f'usage: {program} [--help] --ros-args [--params-file FILE] [-p NAME:=VALUE ...]',
             '', *intro, '']
    for head, description in entries:
        lines.append(f'  {head}')
        lines += textwrap.wrap(description, 88, initial_indent=' ' * 6,
                               subsequent_indent=' ' * 6)
    return '\n'.join(lines)


def die_with_parent() -> None:
    """
    Have the kernel send this process SIGTERM when its parent dies.

    Linux only; for subprocess.Popen's preexec_fn. However the parent dies
    (SIGKILL and crashes included), the child is not left behind.
    """
    libc = ctypes.CDLL('libc.so.6', use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


def _stopped_while_starting(signum: int, _frame: object) -> NoReturn:
    sys.stdout.flush()
    # One write, the newline in it: print's two would let another process's line (the
    # experiment's, on the same terminal) in between.
    sys.stderr.write(f'{signal.Signals(signum).name} while starting: nothing was started\n')
    sys.stderr.flush()
    # Not SystemExit: raised from a signal handler, it lands in whatever the main thread
    # was running, which may swallow it (code that catches everything, C code that clears
    # errors): once a controller printed this line and went on to start (CI, 2026-12-24).
    # Nothing has been started or written yet, so nothing is lost by leaving at once.
    os._exit(0)


def start_node(module: str) -> None:
    """
    Import a node's module and run its main(); a signal before main takes over ends quietly.

    A node's imports (rclpy, numpy, numba, matplotlib) take a second or two, and
    Ctrl-C or SIGTERM in them raised KeyboardInterrupt there, a traceback and
    exit code 130 or -15. Until the node installs its own handling
    (ros_util.install_stop_request, at the start of its main or in spin_node),
    a signal now ends the process with one line and code 0, as a stop does
    later: nothing had started.
    """
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, _stopped_while_starting)
    importlib.import_module(module).main()


def node_command(module: str) -> Callable[[], None]:
    """Return the console command (a setup.py entry point) of the node in module."""
    return functools.partial(start_node, module)
