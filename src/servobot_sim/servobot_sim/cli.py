"""
What the project's commands and child processes share.

cli_error: the one way a command stops on bad input (one line, no traceback).
parse_arguments: a command's argparse options, a misspelt one named as such.
integer: an argparse type, an integer within bounds.
die_with_parent: a child process that cannot outlive the process that started it.
parameters_help: the --help of a node, whose settings are ROS parameters.
start_node, node_command: a node's command, whose start a signal ends quietly.
"""

import argparse
from collections.abc import Callable, Iterable, Sequence
import ctypes
import difflib
import functools
import importlib
import os
import signal
import sys
import textwrap
from typing import Any, NoReturn

_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def cli_error(message: object, code: int = 2) -> NoReturn:
    """Print `error: MESSAGE` on stderr and exit with `code` (2: bad input)."""
    print(f'error: {message}', file=sys.stderr)
    sys.exit(code)


def without_ros_arguments(argv: Sequence[str]) -> list[str]:
    """Return argv without ROS arguments (`--ros-args ...`, up to a `--` or the end)."""
    kept, inside = [], False
    for arg in argv:
        if arg == '--ros-args':
            inside = True
        elif inside and arg == '--':
            inside = False
        elif not inside:
            kept.append(arg)
    return kept


class _Deferred(Exception):
    """An argparse error of parse_arguments' first pass, reported by its second."""


def _raise_deferred(*args: object) -> NoReturn:
    raise _Deferred(*args)


def _ignore(*_args: object) -> None:
    pass


def parse_arguments(parser: argparse.ArgumentParser,
                    argv: Sequence[str] | None = None) -> argparse.Namespace:
    """
    Return parser.parse_args(argv), ROS arguments left out; an unknown option is named first.

    argparse reports missing required options before unknown ones, so that
    `assess --desgn x` said only that --design was required; and the commands
    that took parse_known_args to let `--ros-args` through ran on with a
    misspelt option ignored. Here an unknown argument stops the command
    (argparse's usage and error line, exit 2), naming the nearest option.
    """
    argv = without_ros_arguments(sys.argv[1:] if argv is None else argv)
    # Required options and groups (`one of --trials --bag`) set aside, so that the parse
    # below finds the unknown arguments.
    options: list[Any] = [*parser._actions, *parser._mutually_exclusive_groups]
    required = [item for item in options if item.required]
    for item in required:
        item.required = False
    # Any other error (a bad value) and --help are left to the full parse, whose usage
    # line shows the required options as required.
    parser.error = _raise_deferred  # type: ignore[method-assign,assignment]
    parser.exit = _raise_deferred  # type: ignore[method-assign,assignment]
    parser.print_help = _ignore  # type: ignore[method-assign,assignment]
    try:
        _, unknown = parser.parse_known_args(argv)
    except _Deferred:
        unknown = []
    finally:
        del parser.error, parser.exit, parser.print_help
        for item in required:
            item.required = True
    if unknown:
        options = [option for action in parser._actions for option in action.option_strings]
        nearest = difflib.get_close_matches(unknown[0].split('=', 1)[0], options, n=1)
        parser.error(f'unrecognized argument {unknown[0]!r}'
                     + (f'; did you mean {nearest[0]}?' if nearest else ''))
    return parser.parse_args(argv)


def integer(lo: int, hi: int | None = None) -> Callable[[str], int]:
    """
    Return an argparse type: an integer from lo to hi (None: no upper bound).

    argparse then names the option with the value and its bounds
    (`argument --runs: 0: must be at least 1`), where a bare int let 0 or a
    negative seed through to a traceback or to a protocol's default.
    """
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'{text!r}: must be an integer') from None
        if value < lo or (hi is not None and value > hi):
            bounds = f'at least {lo}' if hi is None else f'from {lo} to {hi}'
            raise argparse.ArgumentTypeError(f'{value}: must be {bounds}')
        return value
    return parse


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
