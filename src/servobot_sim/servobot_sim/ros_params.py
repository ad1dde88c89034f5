"""ROS glue shared by the nodes: declared parameters with ranges, and the spin loop."""

import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterValueException


def declare(node, name, default, description, lo=None, hi=None, read_only=False):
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
    try:
        return node.declare_parameter(name, default, descriptor).value
    except InvalidParameterValueException as error:
        raise ValueError(f'node {node.get_name()}: parameter {name!r}: {error}') from None
    except Exception as error:  # rclpy raises several types for a wrongly typed value
        if type(error).__name__ in ('InvalidParameterTypeException',):
            raise ValueError(f'node {node.get_name()}: parameter {name!r} must be of the '
                             f'type of its default {default!r}: {error}') from None
        raise


def spin_node(factory, args=None):
    """
    Create a node with factory() and spin it, as ros2/demos does.

    A ValueError while constructing (a bad parameter or parameter file) is
    reported in one line naming what was wrong, and the process exits with 2.
    """
    rclpy.init(args=args)
    node = None
    try:
        node = factory()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as error:
        print(f'error: {error}', file=sys.stderr)
        sys.exit(2)
    except Exception:
        # Ctrl-C or SIGTERM shuts the context down; a spin already under way can then
        # fail with RCLError instead of ExternalShutdownException. That is a clean stop.
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
