#!/usr/bin/env python3
"""Mend the known defects of PyPI's ros-jazzy-* wheels so colcon can build interfaces.

The message wheels' exported CMake targets name the wheel builder's paths
(/opt/python/cp311-cp311/...), and CMake's generate step fails on them. This
rewrites them to this interpreter's include directory and numpy's, and with
--check only reports what is still wrong (exit 1), so that set-up can fail with
a sentence instead of a CMake stack trace.
"""

import argparse
import pathlib
import sys
import sysconfig

BUILDER_PYTHON_INCLUDE = '/opt/python/cp311-cp311/include/python3.11'
BUILDER_NUMPY_INCLUDE = (
    '/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include')
BUILDER_PREFIX = '/opt/python/cp311-cp311'


def cmake_files(prefix):
    return sorted(pathlib.Path(prefix, 'share').glob('*/cmake/*.cmake'))


def defective_files(prefix):
    return [path for path in cmake_files(prefix)
            if BUILDER_PREFIX in path.read_text(errors='replace')]


def mend(prefix):
    import numpy
    replacements = {
        BUILDER_NUMPY_INCLUDE: numpy.get_include(),
        BUILDER_PYTHON_INCLUDE: sysconfig.get_paths()['include'],
    }
    mended = 0
    for path in defective_files(prefix):
        text = path.read_text()
        for wrong, right in replacements.items():
            text = text.replace(wrong, right)
        path.write_text(text)
        mended += 1
    return mended


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--prefix', default=sys.prefix,
                        help='environment whose share/*/cmake files to mend')
    parser.add_argument('--check', action='store_true',
                        help='only report files that still name the builder paths')
    args = parser.parse_args(argv)
    if not args.check:
        mended = mend(args.prefix)
        if mended:
            print(f'mend_wheels: rewrote wheel-builder paths in {mended} CMake files')
    remaining = defective_files(args.prefix)
    if remaining:
        print(
            'set-up error: the ros-jazzy-* message wheels still reference the wheel '
            f'builder\'s paths under {BUILDER_PREFIX} in {len(remaining)} CMake '
            f'files (first: {remaining[0]}). CMake cannot generate the '
            'servobot_msgs build with them. Run scripts/mend_wheels.py (set-up does '
            'this), or reinstall the wheels with scripts/setup.sh --reinstall.',
            file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
