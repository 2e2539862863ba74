# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Parameter files: ROS 2 ``--params-file`` YAML read without rclpy, checked against the schema.

A parameter file has the form the ROS 2 launch system and ``--params-file`` accept::

    /**:                      # every node (shared: vehicle, drums, road, calibration)
      ros__parameters:
        vehicle:
          mass_kg: 49000.0
    can_ingest:               # one node's own settings
      ros__parameters:
        source:
          type: bag

Nested keys flatten to dotted names (``vehicle.mass_kg``), as ROS does. Every name must be in
:mod:`brake_monitor.settings.schema`; values are type- and range-checked exactly as the nodes
check them (a double written ``30`` instead of ``30.0`` is refused, as rclpy refuses it).
Defaults come from the package's own ``config/*.yaml``; files given later override earlier ones.
"""

import difflib
import os
from pathlib import Path
from typing import Any, Callable, Collection, Iterable, Mapping, Optional, Union

from brake_monitor.errors import ConfigError, ParameterSource
from brake_monitor.settings.schema import ParamSpec, SCHEMA, SHARED
import yaml

# Groups a user's file must define in full or not at all (a new truck is never silently
# completed with the Table 2 truck's values).
COMPLETE_GROUPS = ('vehicle', 'drums')

#: A flat ``{dotted name: value}`` dict of one node's (or the shared) parameters.
Params = dict[str, Any]

#: The YAML loader: libyaml's C SafeLoader when PyYAML was built with it (about 10x faster on
#: the 16 default files, the same documents), else the pure-Python SafeLoader.
YAML_LOADER: Any = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)

_ARRAY_ITEM = {'double_array': 'double', 'integer_array': 'integer',
               'string_array': 'string', 'bool_array': 'bool'}


def default_config_dir() -> Path:
    """
    Return the folder holding the package's default ``config/*.yaml``.

    Order: ``$BRAKE_MONITOR_CONFIG_DIR``; the source tree (``<repo>/config`` next to the
    package, as in a checkout or an editable install); the ament share folder of an installed
    package.
    """
    env = os.environ.get('BRAKE_MONITOR_CONFIG_DIR')
    if env:
        return Path(env)
    here = Path(__file__).resolve().parents[2] / 'config'
    if here.is_dir():
        return here
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory('brake_monitor')) / 'config'
    except Exception:  # noqa: BLE001 - any failure means: not installed the ROS way
        raise ConfigError('config', 'cannot find the default config folder; set '
                          'BRAKE_MONITOR_CONFIG_DIR') from None


def default_config_files() -> list[Path]:
    """Return the package's default parameter files, in load order."""
    return sorted(default_config_dir().glob('*.yaml'))


def _flatten(tree: Mapping[str, Any], prefix: str, source: ParameterSource,
             out: Params) -> None:
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            if not value:
                raise ConfigError(name, 'empty mapping', source)
            _flatten(value, name + '.', source, out)
        else:
            out[name] = value


def _suggest(node: str, name: str) -> str:
    known = [spec.name for (n, _), spec in SCHEMA.items() if node == SHARED or n in (node, SHARED)]
    close = difflib.get_close_matches(name, known, n=1)
    return f" (did you mean '{close[0]}'?)" if close else ''


def check_value(spec: ParamSpec, value: Any, source: ParameterSource = None) -> Any:
    """Check one value against its spec; return it (ints for integer, floats for double)."""
    kind = spec.ros_type
    if kind in _ARRAY_ITEM:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(spec.name, f'expected a list ({kind}), got {value!r}', source)
        lo, hi = spec.length or (0, None)
        if len(value) < lo or (hi is not None and len(value) > hi):
            want = f'{lo}' if hi == lo else f'{lo} to {hi if hi is not None else "any"}'
            raise ConfigError(spec.name, f'expected {want} items, got {len(value)}', source)
        item_kind = _ARRAY_ITEM[kind]
        return [_check_scalar(spec, item_kind, v, source, f'[{i}]') for i, v in enumerate(value)]
    return _check_scalar(spec, kind, value, source, '')


def _check_scalar(spec: ParamSpec, kind: str, value: Any, source: ParameterSource,
                  where: str) -> Any:
    label = spec.name + where
    if kind == 'double':
        if isinstance(value, bool) or not isinstance(value, float):
            hint = f'; write {value}.0' if isinstance(value, int) and not isinstance(
                value, bool) else ''
            raise ConfigError(label, f'expected a double, got {value!r}{hint}', source)
    elif kind == 'integer':
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(label, f'expected an integer, got {value!r}', source)
    elif kind == 'bool':
        if not isinstance(value, bool):
            raise ConfigError(label, f'expected true or false, got {value!r}', source)
    elif kind == 'string':
        if not isinstance(value, str):
            raise ConfigError(label, f'expected a string, got {value!r}', source)
        if spec.choices and value not in spec.choices:
            raise ConfigError(label, f'{value!r} is not one of {", ".join(spec.choices)}',
                              source)
        return value
    if kind in ('double', 'integer'):
        if value != value:  # NaN
            raise ConfigError(label, 'is NaN', source)
        if spec.minimum is not None and value < spec.minimum:
            raise ConfigError(label, f'{value} is below the minimum {spec.minimum}', source)
        if spec.maximum is not None and value > spec.maximum:
            raise ConfigError(label, f'{value} is above the maximum {spec.maximum}', source)
    return value


def read_parameter_file(path: Union[str, 'os.PathLike[str]']) -> dict[str, Params]:
    """Read one YAML parameter file; return ``{node_or_SHARED: {name: value}}``, checked."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise ConfigError('file', f'cannot read: {err.strerror}', path) from None
    try:
        doc = yaml.load(text, Loader=YAML_LOADER)  # noqa: S506 - a safe loader
    except yaml.YAMLError as err:
        mark = getattr(err, 'problem_mark', None)
        line = f' at line {mark.line + 1}' if mark else ''
        raise ConfigError('file', f'not valid YAML{line}', path) from None
    if doc is None:
        return {}
    if not isinstance(doc, dict):
        raise ConfigError('file', 'expected a mapping of node names to ros__parameters', path)
    result: dict[str, Params] = {}
    wildcard: Params = {}  # node parameters set under /**: every node that declares them
    for node_key, section in doc.items():
        node = SHARED if node_key in ('/**', '**') else str(node_key).lstrip('/')
        if not isinstance(section, dict) or set(section) != {'ros__parameters'}:
            raise ConfigError(str(node_key), "expected exactly one key 'ros__parameters'", path)
        flat: Params = {}
        _flatten(section['ros__parameters'] or {}, '', path, flat)
        checked = result.setdefault(node, {})
        for name, value in flat.items():
            spec = SCHEMA.get((SHARED, name)) or SCHEMA.get((node, name))
            if spec is None and node == SHARED and _declaring_nodes(name):
                wildcard[name] = value
                continue
            if spec is None:
                raise ConfigError(name, f'unknown parameter{_suggest(node, name)}', path)
            checked[name] = check_value(spec, value, path)
    for name, value in wildcard.items():  # as ROS: a node's own section wins over /**
        for node in _declaring_nodes(name):
            own = result.setdefault(node, {})
            if name not in own:
                own[name] = check_value(SCHEMA[(node, name)], value, path)
    return result


def _declaring_nodes(name: str) -> list[str]:
    """Return the nodes that declare the node parameter ``name`` (empty: none does)."""
    return [node for (node, n) in SCHEMA if n == name and node != SHARED]


class ParameterSet:
    """Merged, checked parameters from the defaults and any override files."""

    def __init__(self, sections: dict[str, Params],
                 sources: dict[tuple[str, str], Path]) -> None:
        self._sections = sections
        self._sources = sources

    def shared(self) -> Params:
        """Return the parameters every node shares (vehicle, drums, road, calibration)."""
        return dict(self._sections.get(SHARED, {}))

    def for_node(self, node: str) -> Params:
        """Return shared parameters merged with ``node``'s own (node wins)."""
        merged = self.shared()
        merged.update(self._sections.get(node, {}))
        return merged

    def source_of(self, name: str, node: str = SHARED) -> Optional[Path]:
        """Return the file that last set ``name`` (for error messages)."""
        return self._sources.get((node, name)) or self._sources.get((SHARED, name))


def load_parameters(files: Iterable[Union[str, 'os.PathLike[str]']] = (),
                    with_defaults: bool = True,
                    complete_groups: Collection[str] = ()) -> ParameterSet:
    """
    Load the default config then ``files`` (later files win); return a ParameterSet.

    ``complete_groups`` names prefixes (``'vehicle'``, ``'drums'``) that each of ``files`` must
    define in full when it defines any of them: a vehicle file that forgets a key is refused
    rather than silently completed with the default truck's value.
    """
    sections: dict[str, Params] = {}
    sources: dict[tuple[str, str], Path] = {}
    paths = list(default_config_files()) if with_defaults else []
    user_files = [Path(f) for f in files]
    for path in paths + user_files:
        content = read_parameter_file(path)
        if path in user_files:
            check_complete_groups(content.get(SHARED, {}), complete_groups, path)
        for node, values in content.items():
            sections.setdefault(node, {}).update(values)
            for name in values:
                sources[(node, name)] = path
    _check_cross(sections, sources)
    if with_defaults:
        for (node, name), spec in SCHEMA.items():
            if node == SHARED and name not in sections.get(SHARED, {}):
                raise ConfigError(name, 'missing from the default config',
                                  default_config_dir())
    return ParameterSet(sections, sources)


def check_complete_groups(names: Collection[str], groups: Iterable[str],
                          path: ParameterSource) -> None:
    """
    Refuse ``path`` when it sets some but not all shared parameters of one of ``groups``.

    ``names``: the parameter names the file sets. Used by :func:`load_parameters` and by the
    nodes for their ``--params-file`` files.
    """
    for group in groups:
        prefix = group + '.'
        if not any(name.startswith(prefix) for name in names):
            continue
        for (node, name) in SCHEMA:
            if node == SHARED and name.startswith(prefix) and name not in names:
                raise ConfigError(name, 'missing (a file that defines '
                                  f"'{group}' must define all of it)", path)


def check_same_lengths(specs: Iterable[ParamSpec], values: Mapping[str, Any],
                       source_of: Callable[[str], ParameterSource]) -> None:
    """Refuse an array parameter whose length differs from its ``same_length_as`` partner."""
    for spec in specs:
        other = spec.same_length_as
        if other and spec.name in values and other in values and \
                len(values[spec.name]) != len(values[other]):
            raise ConfigError(spec.name, f'has {len(values[spec.name])} items but {other} has '
                              f'{len(values[other])}', source_of(spec.name))


def _check_cross(sections: dict[str, Params],
                 sources: dict[tuple[str, str], Path]) -> None:
    """Array parameters that must have the same length as another (drum groups)."""
    for node, values in sections.items():
        specs = [spec for (n, _), spec in SCHEMA.items() if n == node]

        def source_of(name: str, node: str = node) -> Optional[Path]:
            return sources.get((node, name))

        check_same_lengths(specs, values, source_of)
