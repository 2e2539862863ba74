# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Typed settings: fields from the schema, values from config/*.yaml, checks in the schema."""

import dataclasses
import shutil

from brake_monitor.advice.advisor import AdvisorSettings
from brake_monitor.advice.lookahead import LookAheadSettings
from brake_monitor.errors import ConfigError
from brake_monitor.estimation.drum_state_file import DrumStateParams
from brake_monitor.estimation.drums import DrumFilterParams
from brake_monitor.estimation.estimator import EstimatorSettings
from brake_monitor.estimation.grade import GradeFilterParams
from brake_monitor.estimation.plausibility import PlausibilityLimits
from brake_monitor.estimation.service_brake import ServiceBrakeParams
from brake_monitor.physics import thermal_model
from brake_monitor.physics.engine_torque import EngineTorqueParams
from brake_monitor.settings.files import default_config_dir, load_parameters
from brake_monitor.settings.model import load_config
from brake_monitor.settings.schema import SCHEMA, THERMAL_MODELS
import pytest

GROUPS = (EstimatorSettings, GradeFilterParams, DrumFilterParams, AdvisorSettings,
          EngineTorqueParams, LookAheadSettings, DrumStateParams,
          ServiceBrakeParams)  # issue 9: the pedal's service-brake force
# Parameters only the ROS nodes read (message frames, diagnostics, node-side buffering).
NODE_ONLY = {
    'estimator': {'reorder_window_s', 'frame_id', 'profile_frame_id', 'hardware_id',
                  'diagnostics.period_s', 'diagnostics.stale_s', 'input_batch',
                  # the test rig's topics (issue 9): the node, and replay by name
                  'thermocouples.subscribe', 'thermocouples.topic_pattern'},
    'advisor': {'frame_id', 'hardware_id', 'diagnostics.period_s', 'diagnostics.stale_s',
                'status.check_period_s', 'status.no_speed_s'},
}
_ROS_TYPE = {str: 'string', float: 'double', int: 'integer', bool: 'bool'}


def _build(cls, params, source=None):
    if cls is DrumFilterParams:
        return cls.from_params(params, load_config().drums, source)
    return cls.from_params(params, source)


@pytest.mark.parametrize('cls', GROUPS)
def test_every_field_is_a_schema_parameter_of_its_type_without_a_default(cls):
    for field in dataclasses.fields(cls):
        name = cls.parameter_names()[field.name]
        kind = SCHEMA[(cls.NODE, name)].ros_type
        if field.type is tuple:
            assert kind.endswith('_array'), name
        else:
            assert kind == _ROS_TYPE[field.type], name
        assert field.default is dataclasses.MISSING, f'{cls.__name__}.{field.name}'
        assert field.default_factory is dataclasses.MISSING


@pytest.mark.parametrize('node', sorted(NODE_ONLY))
def test_every_parameter_of_the_node_is_consumed_once(node):
    used = [name for cls in GROUPS if cls.NODE == node
            for name in cls.parameter_names().values()]
    if node == 'estimator':  # the plausibility table (config/plausibility.yaml), issue 8
        used += PlausibilityLimits.parameter_names()
    assert len(used) == len(set(used))
    own = {name for (n, name) in SCHEMA if n == node}
    assert set(used) | NODE_ONLY[node] == own
    assert not set(used) & NODE_ONLY[node]


@pytest.mark.parametrize('cls', GROUPS)
def test_defaults_are_the_package_yaml(cls, tmp_path, monkeypatch):
    """defaults() reads config/*.yaml: a changed file changes it, nothing else holds a value."""
    params = load_parameters().for_node(cls.NODE)
    assert cls.defaults(**_context(cls)) == _build(cls, params)
    field, name = next((f, n) for f, n in cls.parameter_names().items()
                       if SCHEMA[(cls.NODE, n)].ros_type == 'double')
    config = tmp_path / 'config'
    shutil.copytree(default_config_dir(), config)
    text = (config / f'{cls.NODE}.yaml').read_text()
    leaf = name.rsplit('.', 1)[-1]
    old = f'{leaf}: {params[name]!r}'
    assert text.count(old) == 1, old
    value = SCHEMA[(cls.NODE, name)].minimum
    (config / f'{cls.NODE}.yaml').write_text(text.replace(old, f'{leaf}: {value!r}'))
    monkeypatch.setenv('BRAKE_MONITOR_CONFIG_DIR', str(config))
    assert getattr(cls.defaults(**_context(cls)), field) == value != params[name]


def _context(cls):
    return {'drums': load_config().drums} if cls is DrumFilterParams else {}


@pytest.mark.parametrize('cls', GROUPS)
def test_a_missing_parameter_is_named(cls):
    params = load_parameters().for_node(cls.NODE)
    name = list(cls.parameter_names().values())[-1]
    del params[name]
    with pytest.raises(ConfigError) as err:
        _build(cls, params, 'node.yaml')
    assert str(err.value).startswith(f"node.yaml: parameter '{name}': not set")


@pytest.mark.parametrize('cls, name, value, problem', [
    (EstimatorSettings, 'input_timeout_s', 0.0, 'is below the minimum 0.1'),
    (EstimatorSettings, 'fuel_cut_demand_fraction', 1, 'expected a double, got 1; write 1.0'),
    (GradeFilterParams, 'grade.reset_after_rejections', 0, 'is below the minimum 1'),
    (DrumFilterParams, 'drum.thermal_model', 'newton',
     'is not one of paper, gsrs, paper_radiation, two_node'),
    (AdvisorSettings, 'min_speed_mps', float('nan'), 'is NaN'),
])
def test_values_are_checked_by_the_schema(cls, name, value, problem):
    """Type, range and choice checks are check_value's, whoever builds the settings."""
    params = dict(load_parameters().for_node(cls.NODE), **{name: value})
    with pytest.raises(ConfigError) as err:
        _build(cls, params, 'node.yaml')
    assert str(err.value).startswith(f"node.yaml: parameter '{name}': ")
    assert str(err.value).endswith(problem) and '\n' not in str(err.value)


def test_both_thermal_model_parameters_take_the_model_names():
    """One list of names: the schema's, which make_thermal_model builds."""
    assert SCHEMA[('estimator', 'drum.thermal_model')].choices is THERMAL_MODELS
    assert SCHEMA[('advisor', 'thermal_model')].choices is THERMAL_MODELS
    cfg = load_config()
    for name in THERMAL_MODELS:
        assert thermal_model.make_thermal_model(name, cfg) is not None
    with pytest.raises(ValueError, match="unknown thermal model 'newton'"):
        thermal_model.make_thermal_model('newton', cfg)
