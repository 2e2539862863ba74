# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Node parameters: declared from the schema, defaults = the CLI's, same checks as the CLI."""

from brake_monitor.errors import ConfigError
from brake_monitor.nodes.ros_params import declare_node_parameters, descriptor_for, NODE_OPTIONS
from brake_monitor.settings.files import check_value, load_parameters
from brake_monitor.settings.model import load_config
from brake_monitor.settings.schema import SCHEMA, specs_for_node
import pytest
import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter

pytestmark = pytest.mark.ros  # rclpy contexts and nodes

NODE = 'can_ingest'


@pytest.fixture
def context():
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def _declare(context, *ros_args, name=NODE):
    cli = ['--ros-args', *ros_args] if ros_args else None
    node = Node(name, context=context, cli_args=cli, **NODE_OPTIONS)
    try:
        return declare_node_parameters(node, NODE, argv=cli or []), node
    except Exception:
        node.destroy_node()
        raise


def test_defaults_are_the_cli_defaults(context):
    params, node = _declare(context)
    try:
        cli = load_parameters().for_node(NODE)
        assert params.values == cli
        assert params.config == load_config(node=NODE)
        # every schema parameter of the node is declared, with its type and description
        for spec in specs_for_node(NODE):
            desc = node.describe_parameter(spec.name)
            assert desc.description == spec.description
            assert desc.read_only
        mass = node.describe_parameter('vehicle.mass_kg')
        assert mass.type == Parameter.Type.DOUBLE.value
        assert (mass.floating_point_range[0].from_value,
                mass.floating_point_range[0].to_value) == (1000.0, 100000.0)
        bitrate = node.describe_parameter('source.bitrate')
        assert bitrate.integer_range[0].to_value == 1000000
        assert 'one of: live, bag, log' in node.describe_parameter('source.type') \
            .additional_constraints
        # read-only: a running node refuses changes it would not apply
        result = node.set_parameters([Parameter('replay.rate', value=2.0)])[0]
        assert not result.successful
    finally:
        node.destroy_node()


def test_descriptor_of_arrays_states_item_range_and_length():
    desc = descriptor_for(SCHEMA[('/**', 'drums.count')])
    assert 'each item in [1, 12]' in desc.additional_constraints
    assert 'as many items as drums.groups' in desc.additional_constraints
    assert not desc.integer_range  # rclpy checks scalar ranges only; check_value does arrays


def test_override_is_applied(context, tmp_path):
    f = tmp_path / 'ingest.yaml'
    f.write_text('can_ingest:\n  ros__parameters:\n    source:\n      type: log\n'
                 '      log_path: /data/drive.log\n    replay:\n      rate: 4.0\n')
    params, node = _declare(context, '--params-file', str(f), '-p', 'vehicle.mass_kg:=40000.0')
    node.destroy_node()
    assert params['source.type'] == 'log'
    assert params['replay.rate'] == 4.0
    assert params.config.vehicle.mass_kg == 40000.0


@pytest.mark.parametrize('arg, name, problem', [
    ('replay.rate:=2', 'replay.rate', 'expected a double, got 2; write 2.0'),
    ('vehicle.mass_kg:=-5.0', 'vehicle.mass_kg', 'below the minimum'),
    ('source.type:=can', 'source.type', 'is not one of live, bag, log'),
    ('drums.count:=[2,4]', 'drums.count', 'has 2 items but drums.groups has 3'),
    ('drums.mass_kg:=[38.0,48.0,500.0]', 'drums.mass_kg[2]', 'above the maximum'),
    ('stale.slow_timeouts_s:=[1.0]', 'stale.slow_timeouts_s', 'has 1 items but'),
    ('drums.brake_force_share:=[0.5,0.5,0.5]', 'drums.brake_force_share', 'not 1'),
    ('replay.rat:=2.0', 'replay.rat', "did you mean 'replay.rate'"),
])
def test_bad_values_are_refused_like_the_cli(context, arg, name, problem):
    with pytest.raises(ConfigError) as err:
        _declare(context, '-p', arg)
    assert err.value.parameter == name
    assert problem in str(err.value)
    assert '\n' not in str(err.value)


def test_same_message_as_the_cli_for_a_wrong_type():
    spec = SCHEMA[(NODE, 'replay.rate')]
    with pytest.raises(ConfigError) as cli:
        check_value(spec, 2, 'x.yaml')
    assert 'write 2.0' in str(cli.value)


def test_partial_vehicle_file_is_refused_naming_the_file(context, tmp_path):
    f = tmp_path / 'truck.yaml'
    f.write_text('/**:\n  ros__parameters:\n    vehicle:\n      mass_kg: 30000.0\n')
    with pytest.raises(ConfigError) as err:
        _declare(context, '--params-file', str(f))
    assert str(f) in str(err.value)
    assert "a file that defines 'vehicle' must define all of it" in str(err.value)


def test_sections_for_other_nodes_do_not_apply(context, tmp_path):
    f = tmp_path / 'other.yaml'
    f.write_text('some_other_node:\n  ros__parameters:\n    vehicle:\n      mass_kg: 1.0\n')
    params, node = _declare(context, '--params-file', str(f))
    node.destroy_node()
    assert params['vehicle.mass_kg'] == load_parameters().shared()['vehicle.mass_kg']


def test_bad_or_unknown_value_in_a_params_file_names_the_file(context, tmp_path):
    f = tmp_path / 'ingest.yaml'
    f.write_text('can_ingest:\n  ros__parameters:\n    replay:\n      rate: -1.0\n')
    with pytest.raises(ConfigError) as err:
        _declare(context, '--params-file', str(f))
    assert str(err.value) == (f"{f}: parameter 'replay.rate': -1.0 is below the minimum 0.0")
    f.write_text('can_ingest:\n  ros__parameters:\n    replay:\n      rat: 2.0\n')
    with pytest.raises(ConfigError) as err:
        _declare(context, '--params-file', str(f))
    assert str(err.value).startswith(f"{f}: parameter 'replay.rat': unknown parameter")


def test_qos_overrides_are_left_to_rclpy(context):
    """-p qos_overrides.* is not an unknown parameter and still reaches the publisher's QoS."""
    from rclpy.qos_overriding_options import QoSOverridingOptions
    from std_msgs.msg import Empty
    params, node = _declare(context, '-p', 'qos_overrides./x.publisher.depth:=3')
    try:
        pub = node.create_publisher(Empty, '/x', 10,
                                    qos_overriding_options=QoSOverridingOptions
                                    .with_default_policies())
        assert pub.qos_profile.depth == 3
        assert params['replay.rate'] == load_parameters().for_node(NODE)['replay.rate']
    finally:
        node.destroy_node()


def test_only_public_rclpy_api():
    """No private rclpy state (``node._parameter_overrides``): overrides come from the node."""
    import inspect
    from brake_monitor.nodes import ros_params
    assert '._parameter_overrides' not in inspect.getsource(ros_params)
