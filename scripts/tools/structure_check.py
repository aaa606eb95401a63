#!/usr/bin/env python3
"""Functions over 50 lines and classes over 20 attributes in ros2_ws/src (tests left out): the size
targets of the components redesign, by an ast walk.

    python3 scripts/tools/structure_check.py [ROOT]      # prints one line per offender; none: clean

A function counts from its ``def`` to its last line; a class's attributes are its ``self.NAME = ...``
stores (anywhere in its methods) plus its annotated class-level fields (a dataclass's fields).
"""
from __future__ import annotations

import ast
import sys
from pathlib import Path

MAX_LINES, MAX_ATTRIBUTES = 50, 20


def attributes(cls: ast.ClassDef) -> set[str]:
    names = {s.target.id for s in cls.body if isinstance(s, ast.AnnAssign) and isinstance(s.target, ast.Name)}
    for node in ast.walk(cls):
        if isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store) and \
                isinstance(node.value, ast.Name) and node.value.id == 'self':
            names.add(node.attr)
    return names


def offenders(root: Path) -> list[str]:
    out = []
    for path in sorted(root.rglob('*.py')):
        if '/test/' in path.as_posix() or {'build', 'install'} & set(path.parts):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_LINES:
                    out.append(f'{path}:{node.lineno} function {node.name}: {n} lines')
            elif isinstance(node, ast.ClassDef):
                n = len(attributes(node))
                if n > MAX_ATTRIBUTES:
                    out.append(f'{path}:{node.lineno} class {node.name}: {n} attributes')
    return out


def main(argv=None) -> int:
    args = sys.argv[1:] if argv is None else argv
    root = Path(args[0]) if args else Path(__file__).resolve().parents[2] / 'ros2_ws' / 'src'
    found = offenders(root)
    print('\n'.join(found) if found else f'clean: no function over {MAX_LINES} lines, no class over '
          f'{MAX_ATTRIBUTES} attributes under {root}')
    return 1 if found else 0


if __name__ == '__main__':
    raise SystemExit(main())
