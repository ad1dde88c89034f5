"""Looking up ROS message classes by their type name (e.g. servobot_msgs/msg/SensorState)."""

import importlib


def message_class(type_name):
    """Return the Python class of a message type name, or raise ValueError naming it."""
    parts = type_name.split('/')
    if len(parts) != 3 or parts[1] != 'msg':
        raise ValueError(f'message type {type_name!r} is not of the form package/msg/Name')
    try:
        return getattr(importlib.import_module(f'{parts[0]}.msg'), parts[2])
    except (ImportError, AttributeError):
        raise ValueError(f'message type {type_name!r} is not installed here') from None
