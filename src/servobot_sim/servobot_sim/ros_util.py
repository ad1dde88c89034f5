"""ROS glue every package's nodes share: declared parameters with ranges, the spin loop, QoS."""

import contextlib
import difflib
import faulthandler
import os
import re
import signal
import sys
import time
import weakref
from typing import Any, Callable, Iterator, Sequence, TypeVar

import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.signals import SignalHandlerOptions
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.service import Service

from servobot_sim.cli import cli_error, parameters_help, without_ros_arguments
from servobot_sim.model.config import ConfigError, load_yaml

# The project's QoS profiles, built once. LATCHED: the last message is kept for
# late joiners (the arena, the path, the generation statistics). RELIABLE: commands
# and trial records, none lost while a subscriber keeps up. Sensor streams use
# rclpy's qos_profile_sensor_data (best effort: a late reading is worth nothing).
LATCHED = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
RELIABLE = QoSProfile(depth=100, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.RELIABLE)

# Declared by rclpy itself in every node.
ALWAYS_ALLOWED = {'use_sim_time'}
RCLPY_DECLARED = ALWAYS_ALLOWED | {'start_type_description_service'}


def declare(node: Node, name: str, default: Any, description: str, lo: float | None = None,
            hi: float | None = None, read_only: bool = False) -> Any:
    """
    Declare parameter `name` and return its value; out-of-range values raise ValueError.

    The ValueError names the node, the parameter and the value, so a bad
    params file stops a node with a sentence rather than a traceback.
    """
    descriptor = ParameterDescriptor(description=description, read_only=read_only)
    if lo is not None or hi is not None:
        if isinstance(default, bool) or not isinstance(default, (int, float)):
            raise TypeError(f'range given for non-numeric parameter {name}')
        if isinstance(default, int):
            descriptor.integer_range = [IntegerRange(
                from_value=int(lo if lo is not None else -2**63),
                to_value=int(hi if hi is not None else 2**63 - 1), step=0)]
        else:
            descriptor.floating_point_range = [FloatingPointRange(
                from_value=float(lo if lo is not None else -1e308),
                to_value=float(hi if hi is not None else 1e308), step=0.0)]
    given = _normalise_override(node, name, default)

    def where():  # only for an error: _given_in reads the params files
        return f'{_given_in(node, name)}node {node.get_fully_qualified_name()}: parameter {name!r}'
    if given is not None and given.type_ == Parameter.Type.NOT_SET:  # `-p name:=[]` and the like
        raise ValueError(f'{where()} has no value: it must be {_kind(default)}, like its '
                         f'default {_as_written(default)}')
    try:
        value = node.declare_parameter(name, default, descriptor).value
    except InvalidParameterValueException:
        value = given.value if given is not None else default
        raise ValueError(f'{where()} = {value!r}: must be within '
                         f'{_bound(lo, "-inf")} to {_bound(hi, "inf")}') from None
    except Exception as error:  # rclpy raises several types for a wrongly typed value
        if type(error).__name__ in ('InvalidParameterTypeException',):
            value = given.value if given is not None else None
            raise ValueError(f'{where()} = {value!r}: must be {_kind(default)}, like its '
                             f'default {_as_written(default)}') from None
        raise
    if name.endswith(('_file', '_files')):
        _check_input_files(where, value)
    return value


def _as_written(value: Any) -> str:
    """Return a default as a params file or -p writes it (true, not Python's True)."""
    return str(value).lower() if isinstance(value, bool) else repr(value)


_KINDS = {bool: 'a boolean (true or false)', int: 'an integer', float: 'a number',
          str: 'a string'}
_LIST_KINDS = {bool: 'a list of booleans', int: 'a list of integers',
               float: 'a list of numbers', str: 'a list of strings'}


def _kind(default):
    """Return what a parameter with this default takes, in words: 'an integer'."""
    if isinstance(default, list):
        return _LIST_KINDS.get(type(default[0]), 'a list') if default else 'a list'
    return _KINDS.get(type(default), type(default).__name__)


def _check_input_files(where, value):
    """Raise ValueError when a file parameter's (non-empty) path is not a readable file."""
    from servobot_sim.model.paths import resolve
    for path in (value if isinstance(value, list) else [value]):
        if path and not os.path.isfile(resolve(path)):
            raise ValueError(f'{where()} = {path!r}: no such file (looked in the working '
                             'directory, $SERVOBOT_ROOT and the installed params/)')


def _bound(value, missing):
    if value is None:
        return missing
    return str(value) if isinstance(value, int) else f'{value:g}'  # 2**63 - 1 exactly


def _given_in(node, name):
    """Return 'FILE: ' when a --params-file of this process sets parameter name for node."""
    argv = sys.argv
    if any(flag in ('-p', '--param') and value.split(':=')[0] == name
           for flag, value in zip(argv, argv[1:])):
        return ''  # given on the command line, which a file does not override
    for path in reversed(params_files(argv)):
        try:
            _, matching = _node_sections(path, node.get_fully_qualified_name())
        except ValueError:
            continue
        if any(name in _flatten(parameters) for _, parameters in matching):
            return f'{path}: '
    return ''


def _normalise_override(node, name, default):
    """
    Return the value given for parameter name (None: none), taken as its default's type.

    What rclpy would refuse although the meaning is plain: a plain string for a
    list of strings (a one-element list), an empty list `[]` for a list of
    strings (rcl cannot tell its type, and rclpy cannot hold an empty one: the
    project's lists of strings take [''] for none), an integer for a float,
    integers for floats.
    """
    override = node._parameter_overrides.get(name)
    if override is None:
        return None
    value, kind = override.value, Parameter.Type
    typed = None
    if isinstance(default, list) and default:
        of = type(default[0])
        if of is str and (override.type_ == kind.NOT_SET or isinstance(value, str)):
            typed = [''] if override.type_ == kind.NOT_SET else [value]
        elif of is float and override.type_ == kind.INTEGER_ARRAY:
            typed = [float(v) for v in value]
        if typed is not None:
            typed_kind = kind.from_parameter_value(default)
            override = node._parameter_overrides[name] = Parameter(name, typed_kind, typed)
    elif isinstance(default, float) and override.type_ == kind.INTEGER:
        override = node._parameter_overrides[name] = Parameter(name, kind.DOUBLE, float(value))
    return override


def params_files(argv: Sequence[str]) -> list[str]:
    """Return the files of the --params-file arguments in argv."""
    return [value for flag, value in zip(argv, argv[1:]) if flag == '--params-file']


def check_params_files(argv: Sequence[str]) -> None:
    """
    Fail early, naming the file, when a --params-file is missing or malformed.

    Malformed: not YAML, or a section whose parameters are not under
    `ros__parameters:` (rcl would fail with a traceback).
    """
    for path in params_files(argv):
        list(_sections(load_yaml(path), path))


def _sections(data, path, prefix=''):
    """
    Yield (node name, parameters) of a params file's `<node>: ros__parameters:` sections.

    A value that is not a section, or a node's section without `ros__parameters:`,
    raises ConfigError naming the file and the section.
    """
    for key, value in data.items():
        name = prefix + '/' + str(key).strip('/')
        if not isinstance(value, dict):
            raise ConfigError(path, name, value, 'must be a section holding '
                              'ros__parameters: (or namespaces of such sections)')
        if 'ros__parameters' in value:
            yield name, value['ros__parameters'] or {}
            continue
        typo = difflib.get_close_matches('ros__parameters', [str(k) for k in value], n=1)
        if typo or not all(isinstance(v, dict) for v in value.values()):
            # a node's section without the key (a namespace holds only sections)
            hint = f"; {typo[0]!r} should be 'ros__parameters'" if typo else ''
            raise ConfigError(path, name, sorted(map(str, value)),
                              f'has no ros__parameters: key{hint}')
        yield from _sections(value, path, name)


def _node_sections(path, node_name):
    """Return (all sections, those naming node_name) of a params file."""
    sections = list(_sections(load_yaml(path), path))
    return sections, [(s, params) for s, params in sections if section_matches(s, node_name)]


def _flatten(parameters, prefix=''):
    names = []
    for key, value in (parameters.items() if isinstance(parameters, dict) else ()):
        if isinstance(value, dict):
            names += _flatten(value, f'{prefix}{key}.')
        else:
            names.append(f'{prefix}{key}')
    return names


def section_matches(section: str, node_name: str) -> bool:
    """Whether a params-file section name (with rcl's * and ** wildcards) names node_name."""
    pattern = ''.join('(/[^/]+)*' if token == '**' else
                      '/' + '[^/]*'.join(map(re.escape, token.split('*')))
                      for token in section.strip('/').split('/'))
    return re.fullmatch(pattern, node_name) is not None


def _did_you_mean(name, candidates):
    close = difflib.get_close_matches(name, candidates, n=1)
    return f'; did you mean {close[0]!r}?' if close else ''


HELP_FLAGS = ('-h', '--help')


def help_asked(argv: Sequence[str]) -> bool:
    """
    Whether -h or --help is among a command's arguments, before --ros-args or after it.

    Read from argv itself: rcl's own parsing of the ROS arguments would read the
    params files too, and a malformed one would fail there with a traceback.
    """
    return any(arg in HELP_FLAGS for arg in argv[1:])


def without_help(args: Sequence[str] | None) -> list[str]:
    """Return args (None: sys.argv) without -h and --help, which rcl refuses among its own."""
    return [arg for arg in (sys.argv if args is None else args) if arg not in HELP_FLAGS]


def parameter_help(node: Node, program: str) -> str:
    """Return a node's --help: how its parameters are given, then each one's value and range."""
    entries = []
    for name in node._parameters:
        if name in RCLPY_DECLARED:
            continue
        descriptor = node.describe_parameter(name)
        head = f'{name} = {node.get_parameter(name).value!r}'
        ranges = list(descriptor.integer_range) or list(descriptor.floating_point_range)
        if ranges:
            head += f' in [{ranges[0].from_value!r}, {ranges[0].to_value!r}]'
        entries.append((head, descriptor.description))
    return parameters_help(os.path.basename(program), [
        'Parameters (name = value with the arguments given, range, description):'], entries)


_CHECKED: weakref.WeakSet[Node] = weakref.WeakSet()  # nodes reject_unknown_parameters passed


def reject_unknown_parameters(node: Node, args: Sequence[str] | None = None) -> None:
    """
    Raise ValueError naming a parameter given to node that it does not declare.

    With --help among the arguments (besides the ROS ones) it prints
    parameter_help instead and exits with 0, before the node starts its work.

    Call it after the last declare(). Checks -p assignments and the sections of
    each --params-file that name this node; a params file with no section for
    the node is refused. A wildcard section (`/**:`) may serve several nodes,
    so its keys are not checked against this one's.
    """
    if node in _CHECKED:  # by its constructor already, before its work; spin_node asks again
        return
    argv = sys.argv if args is None else args
    if help_asked(argv):
        print(parameter_help(node, argv[0]))
        raise SystemExit(0)  # nothing started yet: a node calls this after its last declare
    declared = set(node._parameters) | ALWAYS_ALLOWED
    name = node.get_fully_qualified_name()
    shared = set()
    for path in params_files(argv):
        sections, matching = _node_sections(path, name)
        if not matching:
            close = difflib.get_close_matches(name, [s for s, _ in sections], n=1)
            raise ValueError(
                f'{path}: no section for node {name} (sections: '
                f'{", ".join(s for s, _ in sections) or "none"})'
                + (f'; did you mean {name!r} instead of {close[0]!r}?' if close else ''))
        for section, params in matching:
            keys = _flatten(params)
            if '*' in section:
                shared.update(keys)
                continue
            for key in keys:
                if key not in declared:
                    raise ValueError(f'{path}: section {section}: node {name} has no '
                                     f'parameter {key!r}' + _did_you_mean(key, declared))
    # Overrides hold the -p assignments and the params files' matching sections.
    for key in node._parameter_overrides:
        if key not in declared and key not in shared:
            raise ValueError(f'node {name}: unknown parameter {key!r}'
                             + _did_you_mean(key, declared))
    _CHECKED.add(node)


# How often the spin loop looks whether Ctrl-C or SIGTERM asked it to stop (s).
STOP_POLL_S = 0.1


class Stopped(BaseException):
    """
    Ctrl-C or SIGTERM asked the process to stop: raised where a long loop looks (check_stop).

    A BaseException, as KeyboardInterrupt is, so that no `except Exception` on
    its way to the node's main takes a stop for an error.
    """


class StopRequest:
    """
    Ctrl-C and SIGTERM only set a flag, which the spin loop reads between callbacks.

    Within raising() they raise Stopped instead, where no rcl call can be under way.
    """

    def __init__(self):
        self.requested = False
        self._raise_now = False
        for number in (signal.SIGINT, signal.SIGTERM):
            signal.signal(number, self._request)

    def _request(self, number, frame):
        self.requested = True
        if self._raise_now:
            self._raise_now = False
            raise Stopped()

    @contextlib.contextmanager
    def raising(self) -> Iterator[None]:
        """
        Within the block a signal raises Stopped at once, wherever the main thread is.

        Only for code that makes no rcl call: a blocking read (input()) or a
        computation in this process, which would else finish before the flag is read.
        """
        self._raise_now = True  # first: a signal just before the look below still raises
        try:
            if self.requested:
                raise Stopped()
            yield
        finally:
            self._raise_now = False


# The process's StopRequest, once install_stop_request (or spin_node) made it.
_stop: StopRequest | None = None


def install_stop_request() -> StopRequest:
    """
    Have Ctrl-C and SIGTERM only set a flag from now on; return it (stop_requested() reads it).

    start_ros calls it before rclpy.init(..., signal_handler_options=
    SignalHandlerOptions.NO), so that no signal shuts the context down under an
    rcl call; a node's main that runs its own loop rather than spin_node calls
    start_ros, and its loop calls check_stop() between its steps and waits.
    """
    global _stop
    _stop = StopRequest()
    return _stop


def stop_requested() -> bool:
    """Whether Ctrl-C or SIGTERM asked the process to stop: a long callback looks, and ends."""
    return _stop is not None and _stop.requested


def check_stop() -> None:
    """Raise Stopped when Ctrl-C or SIGTERM asked the process to stop."""
    if stop_requested():
        raise Stopped()


@contextlib.contextmanager
def stop_raising() -> Iterator[None]:
    """
    Within the block Ctrl-C or SIGTERM raises Stopped at once (StopRequest.raising).

    Only around code that makes no rcl call. Without install_stop_request, a no-op.
    """
    if _stop is None:
        yield
        return
    with _stop.raising():
        yield


class DirectService:
    """
    One service answered from a wait set of its own, outside the executor.

    For every callback, rclpy's SingleThreadedExecutor gathers the entities of
    its nodes into a new wait set (a node has six parameter services besides its
    own), waits, runs the callback as a task, then waits once more (its guard
    condition, triggered by the task, wakes it): about 0.3 ms of CPU for one
    request, as much as a worker's whole handling of one. Here a request costs
    one wait on one service. The service stays one of its node's, so an
    executor spinning the node answers it too when it finds a request first.
    The callback must be a plain function (not a coroutine).
    """

    def __init__(self, service: Service, context: Context):
        self.service = service
        self.context = context
        self._types: Any = service.srv_type  # its Request and Response classes
        handle: Any = context.handle
        with handle:
            self._wait_set = _rclpy.WaitSet(0, 0, 0, 0, 1, 0, handle)

    def serve(self, timeout_s: float) -> bool:
        """Wait up to timeout_s for a request and answer it; return whether one was answered."""
        service = self.service
        with service.handle:
            self._wait_set.clear_entities()
            self._wait_set.add_service(service.handle)
            self._wait_set.wait(int(timeout_s * 1e9))
            if not self.context.ok():
                raise ExternalShutdownException()
            if not self._wait_set.get_ready_entities('service'):
                return False
            request, header = service.handle.service_take_request(self._types.Request)
        if header is None:  # taken by another thread since
            return False
        service.send_response(service.callback(request, self._types.Response()), header)
        return True


class ResponseWaitSet:
    """
    The answers of service clients taken from a wait set of their own, outside the executor.

    The client side of DirectService: waiting in SingleThreadedExecutor.spin_once
    gathers all of the node's entities into a new wait set, and an answer then
    costs a task and a second wake-up; here one wait covers the clients with
    requests in flight, and each answer completes its call_async future at
    once. The clients stay their node's, so an executor spinning the node
    still takes an answer it finds first.
    """

    def __init__(self, context: Context):
        self.context = context
        self._wait_set: Any = None
        self._shape: tuple[int, bool] | None = None  # (clients, a guard condition) it holds

    def wait(self, clients: Sequence[Any], timeout_s: float, wake: Any = None) -> int:
        """
        Wait up to timeout_s for answers to clients; complete their futures; return how many.

        wake, a GuardCondition, also ends the wait when triggered (or triggered before).
        """
        shape = (len(clients), wake is not None)
        if shape != self._shape:
            handle: Any = self.context.handle
            with handle:
                self._wait_set = _rclpy.WaitSet(0, int(shape[1]), 0, len(clients), 0, 0, handle)
            self._shape = shape
        with contextlib.ExitStack() as held:
            for client in clients:
                held.enter_context(client.handle)
            if wake is not None:
                held.enter_context(wake.handle)
            self._wait_set.clear_entities()
            for client in clients:
                self._wait_set.add_client(client.handle)
            if wake is not None:
                self._wait_set.add_guard_condition(wake.handle)
            self._wait_set.wait(int(timeout_s * 1e9))
            if not self.context.ok():
                raise ExternalShutdownException()
            ready = self._wait_set.get_ready_entities('client')
            taken = [(client, *client.handle.take_response(client.srv_type.Response))
                     for client in clients if client.handle.pointer in ready]
        answered = 0
        for client, header, response in taken:
            if header is None:  # taken by the executor since
                continue
            try:
                future = client.get_pending_request(header.request_id.sequence_number)
            except KeyError:  # a request given up on
                continue
            future.set_result(response)
            answered += 1
        return answered


# Fast DDS 2.14 can deadlock destroying a participant while it removes a remote one that
# just left (seen once in CI: a worker stopped as its coordinator exited spun for minutes
# in DomainParticipant::set_listener, its discovery threads waiting on a mutex). A stop
# then ends the process anyway, this long after its teardown began (s).
TEARDOWN_TIMEOUT_S = 10.0


@contextlib.contextmanager
def teardown_watchdog(timeout_s: float = TEARDOWN_TIMEOUT_S) -> Iterator[None]:
    """
    Within the block (a node's destruction and rclpy's shutdown) the process ends after timeout_s.

    By faulthandler's own thread, which needs no GIL (the stuck call holds it): it
    prints every thread's stack, saying where it hung, and exits with code 1.
    """
    faulthandler.dump_traceback_later(timeout_s, exit=True)
    try:
        yield
    finally:
        faulthandler.cancel_dump_traceback_later()


def start_ros(args: Sequence[str] | None) -> StopRequest:
    """
    Check the command line, install_stop_request, then rclpy.init without rclpy's handlers.

    Returns the stop flag. Bad arguments or a missing or malformed params file
    stop the process with one line (exit 2) before rcl reads them.
    -h and --help are kept from rcl, which refuses them among its own arguments;
    a node answers them once it has declared its parameters.
    """
    argv = sys.argv if args is None else args
    try:
        check_params_files(argv)  # first: rcl's parse of the arguments reads them too
    except ValueError as error:
        cli_error(error)
    check_ros_arguments(argv)
    stop = install_stop_request()
    rclpy.init(args=without_help(args), signal_handler_options=SignalHandlerOptions.NO)
    return stop


def check_ros_arguments(argv: Sequence[str]) -> None:
    """
    Stop with one line (exit 2) when a node's command line is not `[--help] --ros-args ...`.

    A node takes its settings as ROS parameters: an argument outside --ros-args
    (`-p seed:=5` without it, which rcl would ignore or take for a remap) or a
    malformed one inside (rcl's own errors are tracebacks) is refused here.
    """
    program = os.path.basename(argv[0]) if argv else 'node'
    for arg in without_ros_arguments(argv[1:]):
        if arg not in HELP_FLAGS:
            if arg.startswith('-') and difflib.get_close_matches(arg, HELP_FLAGS, n=1):
                cli_error(f'{program}: unknown option {arg!r}; did you mean --help?')
            cli_error(f'{program}: argument {arg!r} outside --ros-args; a node takes its '
                      f'settings as parameters after it: {program} --ros-args -p NAME:=VALUE '
                      '(--help lists them)')
    # Parsed here rather than by rclpy.init, which raises a bare RCLError for a malformed
    # argument and logs an rcl error line besides.
    try:
        rclpy.utilities.remove_ros_args(without_help(argv))
    except _rclpy.UnknownROSArgsError as error:
        cli_error(f'{program}: unknown ROS arguments {error}; a parameter is given as '
                  '-p NAME:=VALUE and a file as --params-file FILE')
    except _rclpy.RCLInvalidROSArgsError as error:
        detail = str(error).split(', at /')[0].removeprefix('Failed to parse ROS arguments: ')
        cli_error(f'{program}: {detail} (write -p NAME:=VALUE)')


def shut_down_ros(node: Node | None) -> None:
    """Destroy node (None: none was made), then shut rclpy down, under teardown_watchdog."""
    with teardown_watchdog():
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


NodeType = TypeVar('NodeType', bound=Node)


def spin_node(factory: Callable[[], NodeType], args: list[str] | None = None,
              direct: Callable[[NodeType], Service] | None = None) -> None:
    """
    Create a node with factory() and spin it until Ctrl-C or SIGTERM; exit code 0.

    rclpy's own signal handlers shut the context down from another thread at the
    moment the signal comes, so a publish or a log line under way (in a callback,
    a thread or destroy_node) fails with RCLError or "Failed to publish log
    message to rosout". Here a signal only ends the spin loop: the node is
    destroyed while its context is still valid, and rclpy shuts down after it.
    A ValueError while constructing (a bad parameter or parameter file, an
    undeclared parameter) is reported in one line naming what was wrong, and
    the process exits with 2.

    direct: returns the node's busiest service, answered as a DirectService;
    the node's other entities (parameter services, timers) are then served by
    the executor when that service is idle and at least every STOP_POLL_S.
    """
    stop = start_ros(args)
    node = None
    try:
        node = factory()
        reject_unknown_parameters(node, args)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        fast = DirectService(direct(node), node.context) if direct else None
        others_served = time.monotonic()
        while not stop.requested and rclpy.ok():
            if fast is None:
                executor.spin_once(timeout_sec=STOP_POLL_S)
                continue
            answered = fast.serve(STOP_POLL_S)
            if not answered or time.monotonic() - others_served >= STOP_POLL_S:
                executor.spin_once(timeout_sec=0)
                others_served = time.monotonic()
    except (KeyboardInterrupt, ExternalShutdownException, Stopped):
        pass
    except ValueError as error:
        cli_error(error)
    finally:
        shut_down_ros(node)
