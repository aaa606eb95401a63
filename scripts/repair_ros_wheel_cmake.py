#!/usr/bin/env python3
"""Repair the CMake exports of the ROS 2 Jazzy wheels so that colcon can build interfaces.

Why: the ``ros-jazzy-*`` wheels on the package index were built in a manylinux
container whose interpreter lived in ``/opt/python/cp311-cp311``. Their exported
CMake targets (``share/*/cmake/export_*__rosidl_generator_pyExport.cmake``) still
name that interpreter's include directory and numpy's include directory as
``INTERFACE_INCLUDE_DIRECTORIES``. Those paths do not exist on this machine, and
CMake refuses to generate a project that links such a target ("Imported target
... includes non-existent path"). Every ``rosidl_generate_interfaces`` package
that depends on e.g. ``std_msgs`` hits this.

What: replace the two build-machine paths with this interpreter's include
directory and ``numpy.get_include()``. The rewrite is idempotent (a second run
finds nothing to change) and touches only files under the given prefix.

Usage: repair_ros_wheel_cmake.py PREFIX   (PREFIX is the venv, i.e. sys.prefix)
"""
import sys
import sysconfig
from pathlib import Path

import numpy

BUILD_PYTHON_INCLUDE = '/opt/python/cp311-cp311/include/python3.11'
BUILD_NUMPY_INCLUDE = '/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include'


def repair(prefix: Path) -> int:
    """Rewrite the exported CMake files under ``prefix``; return how many changed."""
    replacements = {
        BUILD_NUMPY_INCLUDE: numpy.get_include(),
        BUILD_PYTHON_INCLUDE: sysconfig.get_paths()['include'],
    }
    changed = 0
    for path in sorted(prefix.glob('share/*/cmake/export_*__rosidl_generator_pyExport.cmake')):
        text = path.read_text()
        new = text
        for old, repl in replacements.items():
            new = new.replace(old, repl)
        if new != text:
            path.write_text(new)
            changed += 1
    return changed


def main(argv):
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    prefix = Path(argv[1])
    for name, path in (('python include', sysconfig.get_paths()['include']),
                       ('numpy include', numpy.get_include())):
        if not Path(path).is_dir():
            print(f'repair_ros_wheel_cmake: {name} directory {path} does not exist', file=sys.stderr)
            return 1
    changed = repair(prefix)
    print(f'repair_ros_wheel_cmake: {changed} exported CMake file(s) repaired under {prefix}')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
