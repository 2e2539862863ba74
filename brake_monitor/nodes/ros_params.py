# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Declare a node's parameters from the schema and check them exactly as the CLI does.

Every parameter of ``settings.schema.specs_for_node(node)`` is declared with its type and a
``ParameterDescriptor`` (description, range, constraints, read-only: the nodes read their
parameters once at start-up). Defaults are the package's ``config/*.yaml``
(:mod:`brake_monitor.settings.files`), so a node started without ``--params-file`` has the values
the command-line tools have. Values are then read back into a flat dict and run through the
CLI's checks (:func:`brake_monitor.settings.files.check_value`, array lengths, ``same_length_as``,
complete vehicle/drum groups per file, :func:`brake_monitor.settings.model.config_from_params`).
Any problem raises :class:`~brake_monitor.errors.ConfigError` naming the parameter and the file;
:func:`brake_monitor.nodes.node_main.run_node` logs it as one fatal line and exits 1.

Only public rclpy API: a node is built with ``automatically_declare_parameters_from_overrides``
(:data:`NODE_OPTIONS`), so every name given by ``--params-file`` or ``-p`` is declared at
construction and readable with ``list_parameters`` / ``get_parameter`` (unknown names are found
there); each schema name is then re-declared with its type and descriptor, and rclpy applies the
override again. rclpy does not expose a node's command-line arguments, so the ``--params-file``
paths are taken from the arguments the process was started with (``sys.argv``; tests pass
``argv``); they only name the file in messages and feed the per-file completeness check, whose
parameter names :func:`rclpy.parameter.parameter_dict_from_yaml_file` reads.
"""

from dataclasses import dataclass
import difflib
import fnmatch
import math
import sys

from brake_monitor.errors import ConfigError
from brake_monitor.settings.files import check_complete_groups, check_same_lengths, check_value, \
    COMPLETE_GROUPS, load_parameters
from brake_monitor.settings.model import config_from_params
from brake_monitor.settings.schema import specs_for_node
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                              ParameterUninitializedException)
from rclpy.parameter import Parameter, parameter_dict_from_yaml_file
import yaml

_TYPES = {
    'double': Parameter.Type.DOUBLE, 'integer': Parameter.Type.INTEGER,
    'bool': Parameter.Type.BOOL, 'string': Parameter.Type.STRING,
    'double_array': Parameter.Type.DOUBLE_ARRAY, 'integer_array': Parameter.Type.INTEGER_ARRAY,
    'string_array': Parameter.Type.STRING_ARRAY, 'bool_array': Parameter.Type.BOOL_ARRAY,
}
_INT64 = 2 ** 63 - 1
# Parameters rclpy itself declares or interprets; never reported as unknown.
_ROS_OWN = ('use_sim_time', 'start_type_description_service')
_ROS_OWN_PREFIX = ('qos_overrides.',)
#: Keyword arguments of ``rclpy.node.Node`` that :func:`declare_node_parameters` relies on.
NODE_OPTIONS = {'automatically_declare_parameters_from_overrides': True}


@dataclass(frozen=True)
class NodeParameters:
    """A node's checked parameters: ``values`` (flat ``{name: value}``) and ``config``."""

    values: dict
    config: object  # brake_monitor.settings.model.Config

    def __getitem__(self, name):
        """Return the value of parameter ``name``."""
        return self.values[name]


def descriptor_for(spec, read_only=True):
    """Return the ParameterDescriptor of one schema entry (description, range, constraints)."""
    desc = ParameterDescriptor(name=spec.name, type=_TYPES[spec.ros_type].value,
                               description=spec.description, read_only=read_only)
    constraints = []
    scalar = not spec.ros_type.endswith('_array')
    item = spec.ros_type[:-len('_array')] if not scalar else spec.ros_type
    if spec.minimum is not None or spec.maximum is not None:
        lo = spec.minimum if spec.minimum is not None else None
        hi = spec.maximum if spec.maximum is not None else None
        if item == 'double' and scalar:
            desc.floating_point_range = [FloatingPointRange(
                from_value=float(lo if lo is not None else -math.inf),
                to_value=float(hi if hi is not None else math.inf), step=0.0)]
        elif item == 'integer' and scalar:
            desc.integer_range = [IntegerRange(
                from_value=int(lo if lo is not None else -_INT64),
                to_value=int(hi if hi is not None else _INT64), step=1)]
        else:  # rclpy checks ranges of scalars only; arrays are checked by check_value
            constraints.append(f'each item in [{lo}, {hi}]')
    if spec.length:
        lo, hi = spec.length
        constraints.append(f'{lo} items' if lo == hi else
                           f'{lo} to {hi if hi is not None else "any number of"} items')
    if spec.same_length_as:
        constraints.append(f'as many items as {spec.same_length_as}')
    if spec.choices:
        constraints.append('one of: ' + ', '.join(spec.choices))
    desc.additional_constraints = '; '.join(constraints)
    return desc


def params_files_from_args(argv=None):
    """Return the ``--params-file`` paths among ROS arguments (``sys.argv`` by default)."""
    argv = sys.argv if argv is None else argv
    files, ros = [], False
    for i, arg in enumerate(argv):
        if arg == '--ros-args':
            ros = True
        elif arg == '--' and ros:
            ros = False
        elif ros and arg == '--params-file' and i + 1 < len(argv):
            files.append(argv[i + 1])
    return files


def _section_applies(key, node_fqn):
    key = str(key)
    if key in ('/**', '**'):
        return True
    pattern = '/' + key.lstrip('/')
    return fnmatch.fnmatchcase(node_fqn, pattern.replace('**', '*'))


def _file_names(path, node_fqn):
    """Return the dotted parameter names a params file sets for this node (no checks)."""
    try:
        with open(path) as stream:
            doc = yaml.safe_load(stream) or {}
        names = set()
        for key in doc if isinstance(doc, dict) else ():
            if _section_applies(key, node_fqn):  # one section at a time: rclpy merges shallowly
                names.update(parameter_dict_from_yaml_file(str(path), target_nodes=[key]))
    except (OSError, RuntimeError, yaml.YAMLError) as err:
        raise ConfigError('file', f'cannot read parameter file: {err}', path) from None
    return names


def _override_source(files):
    return ', '.join(files) if files else 'ROS arguments'


def _to_python(spec, value):
    if spec.ros_type.endswith('_array'):
        return list(value)
    return value


def _take_overrides(node):
    """
    Return ``{name: value}`` of the overrides auto-declared on ``node``, and undeclare them.

    ROS's own parameters (``use_sim_time``, ``qos_overrides.*``) stay declared for rclpy.
    """
    overrides = {}
    for name in node.list_parameters([], 0).names:
        if name in _ROS_OWN or name.startswith(_ROS_OWN_PREFIX):
            continue
        overrides[name] = node.get_parameter(name).value
        node.undeclare_parameter(name)
    return overrides


def declare_node_parameters(node, node_name=None, writable=(), argv=None):
    """
    Declare every parameter of ``node_name`` on ``node``; return checked NodeParameters.

    ``node`` must be built with :data:`NODE_OPTIONS`. ``node_name`` is the schema's node key
    (default: ``node.get_name()``); parameters named in ``writable`` are not read-only.
    ``argv``: the ROS arguments holding the ``--params-file`` options (default ``sys.argv``).
    Raises ConfigError naming the parameter and the file that set it (a ``--params-file``, or
    the default config file).
    """
    node_name = node_name or node.get_name()
    specs = specs_for_node(node_name)
    pset = load_parameters()
    defaults = pset.for_node(node_name)
    files = params_files_from_args(argv)
    overrides = _take_overrides(node)
    override_src = _override_source(files)

    def source_of(name):
        if name in overrides:
            return override_src
        return pset.source_of(name, node_name)

    known = {s.name for s in specs}
    for name in overrides:
        if name in known:
            continue
        close = difflib.get_close_matches(name, sorted(known), n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else ''
        raise ConfigError(name, f'unknown parameter of {node_name}{hint}', override_src)
    for path in files:  # as the CLI does: a file sets all of vehicle.* / drums.* or none
        check_complete_groups(_file_names(path, node.get_fully_qualified_name()),
                              COMPLETE_GROUPS, path)

    values = {}
    for spec in specs:
        descriptor = descriptor_for(spec, read_only=spec.name not in writable)
        default = defaults.get(spec.name)
        initial = default if default is not None else _TYPES[spec.ros_type]
        try:
            param = node.declare_parameter(spec.name, initial, descriptor)
        except (InvalidParameterTypeException, InvalidParameterValueException):
            given = overrides[spec.name] if spec.name in overrides else default
            given = _to_python(spec, given) if isinstance(given, (list, tuple)) or \
                hasattr(given, 'tolist') else given
            check_value(spec, given, source_of(spec.name))  # raises the CLI's message
            raise ConfigError(spec.name, f'refused by rclpy: {given!r}',
                              source_of(spec.name)) from None
        try:
            value = param.value if param.type_ != Parameter.Type.NOT_SET else None
        except ParameterUninitializedException:
            value = None
        if value is None:
            raise ConfigError(spec.name, 'not set (no default in config/ and none given)',
                              override_src)
        values[spec.name] = check_value(spec, _to_python(spec, value), source_of(spec.name))
    check_same_lengths(specs, values, source_of)
    try:
        config = config_from_params(values)
    except ConfigError as err:
        raise ConfigError(err.parameter, err.problem, source_of(err.parameter)) from None
    return NodeParameters(values, config)
