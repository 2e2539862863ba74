# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Design rule: the package's layers import downward only (docs/architecture.md, "Layers").

Every ``import`` and ``from ... import`` in every module of ``brake_monitor`` is read with
:mod:`ast`, those inside functions too (a lazy import is still a dependency). A module may import
from its own package (same folder) and from any layer below its own, never from a layer above
or beside it.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / 'brake_monitor'

#: Bottom to top. Packages on one line are peers: they may not import each other.
LAYERS = (
    ('errors',),
    ('frames', 'measurement'),
    ('settings',),
    ('physics', 'j1939', 'sources'),
    ('estimation', 'analysis', 'sim'),
    ('advice',),
    ('replay',),
    ('fleet',),
    ('ros_messages',),
    ('nodes', 'commands'),
    ('cli',),
)
RANK = {unit: i for i, units in enumerate(LAYERS) for unit in units}


def _unit(module):
    """Return the layer unit of ``brake_monitor.<unit>[.rest]`` (None for the package itself)."""
    parts = module.split('.')
    return parts[1] if len(parts) > 1 else None


def _module_name(path):
    rel = path.relative_to(ROOT).with_suffix('')
    return '.'.join(p for p in rel.parts if p != '__init__')


def _imports(path):
    """Yield ``(line, imported module)`` of every brake_monitor import in ``path``."""
    name = _module_name(path)
    package = name if path.name == '__init__.py' else name.rsplit('.', 1)[0]
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split('.')
                base = base[:len(base) - node.level + 1]
                module = '.'.join(base + ([node.module] if node.module else []))
            else:
                module = node.module
            if module == 'brake_monitor':  # from brake_monitor import physics
                for alias in node.names:
                    yield node.lineno, f'brake_monitor.{alias.name}'
            else:
                yield node.lineno, module


def _modules():
    return sorted(PACKAGE.rglob('*.py'))


def test_every_unit_has_a_layer():
    units = {_unit(_module_name(p)) for p in _modules()} - {None}
    assert units <= set(RANK), f'not in LAYERS: {sorted(units - set(RANK))}'
    # the tree docs/architecture.md describes is the one on disk
    assert {'settings', 'physics', 'estimation', 'advice', 'analysis', 'replay'} <= units


def test_imports_run_downward_only():
    wrong = []
    for path in _modules():
        here = _unit(_module_name(path))
        if here is None:
            continue
        for line, module in _imports(path):
            if not module.startswith('brake_monitor.'):
                continue
            there = _unit(module)
            if there == here:
                continue
            if RANK[there] >= RANK[here]:
                wrong.append(f'{path.relative_to(ROOT)}:{line}: {here} (layer {RANK[here]}) '
                             f'imports {module} (layer {RANK[there]})')
    assert not wrong, '\n'.join(wrong)


@pytest.mark.parametrize('source, expected', [
    ('from brake_monitor.advice.advisor import Advisor\n', 'brake_monitor.advice.advisor'),
    ('def f():\n    from brake_monitor import replay\n', 'brake_monitor.replay'),
    ('from . import drum_model\n', 'brake_monitor.physics'),
])
def test_the_check_sees_every_form_of_import(tmp_path, source, expected, monkeypatch):
    # the checker itself: plain, lazy and relative imports are all found
    pkg = tmp_path / 'brake_monitor' / 'physics'
    pkg.mkdir(parents=True)
    mod = pkg / 'gsrs.py'
    mod.write_text(source)
    monkeypatch.setattr(__import__(__name__), 'ROOT', tmp_path)
    assert [m for _, m in _imports(mod)] == [expected]


def test_an_upward_import_is_reported(tmp_path, monkeypatch):
    pkg = tmp_path / 'brake_monitor' / 'physics'
    pkg.mkdir(parents=True)
    (pkg / 'drum_model.py').write_text('from brake_monitor.estimation.drums import x\n')
    monkeypatch.setattr(__import__(__name__), 'ROOT', tmp_path)
    monkeypatch.setattr(__import__(__name__), 'PACKAGE', tmp_path / 'brake_monitor')
    with pytest.raises(AssertionError, match='physics .* imports brake_monitor.estimation'):
        test_imports_run_downward_only()
