"""Where the project's parameter files are found."""

import os
import pathlib


def workspace_root():
    """Return the workspace root: $SERVOBOT_ROOT (set by scripts/env.sh), else the cwd."""
    return pathlib.Path(os.environ.get('SERVOBOT_ROOT', os.getcwd()))


def resolve(path):
    """Resolve a parameter file path: absolute, else relative to the cwd, else to the root."""
    path = pathlib.Path(os.path.expanduser(str(path)))
    if path.is_absolute() or path.exists():
        return path
    candidate = workspace_root() / path
    return candidate if candidate.exists() else path
