"""The nodes declare their parameters from the schema, and refuse a bad value in its words.

In-process nodes on a private ROS_DOMAIN_ID; nothing is published.
"""
from __future__ import annotations

import sys
from pathlib import Path


import pytest

sys.path.insert(0, str(Path(__file__).parent / 'ros_helpers'))
from scenario_runs import node_class  # noqa: E402
import rclpy

from ffr.schema.scenario import CONTROLLER_SECTION, GUIDANCE_SECTION, PLANT_SECTION
from ffr_ros import topics
from ffr_ros.node_parameters import NodeParameterError, section_specs
from ffr_ros.processes import domain_id_for


MODULES = {'ffr_plant_node': 'plant_node', 'controller_node': 'controller_node'}


@pytest.fixture
def ros(monkeypatch):
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain_id_for('node-parameters')))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    made = []

    def node(package: str, cls: str, parameters: list[str]):
        rclpy.init(args=['--ros-args', *[a for p in parameters for a in ('-p', p)]])
        made.append(node_class(package, cls, MODULES[package])())
        return made[-1]

    yield node
    for n in made:
        n.destroy_node()
    if rclpy.ok():
        rclpy.shutdown()


def test_declared_keys_are_the_schema_keys():
    """Every schema key of a section (but ROS's own use_sim_time) is declared, with its description."""
    for section in (PLANT_SECTION, GUIDANCE_SECTION, CONTROLLER_SECTION):
        specs = {s.name: s for s in section_specs(section, node_only=None)}
        assert set(specs) == {k.name for k in section.keys} - {'use_sim_time'}
        for key in section.keys:
            if key.name in specs:
                assert specs[key.name].allowed == key.allowed()
                assert specs[key.name].description.startswith(key.description)


def test_controller_descriptors_carry_unit_and_range(ros):
    node = ros('controller_node', 'ControllerNode', [])
    (rate,) = node.describe_parameters(['control_rate_hz'])
    assert rate.description == 'control rate (its period is whole plant steps) [Hz]'
    assert rate.additional_constraints == 'a number in (0, 1000] Hz'
    assert rate.floating_point_range[0].from_value == 0.0 and rate.floating_point_range[0].to_value == 1000.0
    (depth,) = node.describe_parameters(['qos_depth'])
    assert depth.integer_range[0].from_value == 1 and depth.integer_range[0].to_value == 100000
    assert node.get_parameter('qos_depth').value == 1000


@pytest.mark.parametrize('parameter, fragment', [
    ('control_rate_hz:=5000.0', 'controller_node.control_rate_hz = 5000.0 is not allowed; allowed: a number in (0, 1000] Hz'),
    ('qos_depth:=0', 'controller_node.qos_depth = 0 is not allowed; allowed: an integer in [1, 100000]'),
    ('damping_ratio:=-1.0', 'controller_node.damping_ratio = -1.0 is not allowed'),
])
def test_out_of_range_values_are_refused_in_the_schema_words(ros, parameter, fragment):
    """rclpy refuses a value outside a descriptor's range with its own message; the node says it
    as the batch runner does."""
    with pytest.raises((NodeParameterError, Exception)) as info:
        ros('controller_node', 'ControllerNode', [parameter])
    assert fragment in str(info.value)


def test_plant_integer_key_refuses_a_decimal(ros):
    """panel_elements: 3.9 reaches the node as a double; the schema refuses it (no rounding)."""
    with pytest.raises(Exception) as info:
        ros('ffr_plant_node', 'PlantNode', ['panel_elements:=3.9', 'young_modulus:=7.0e10'])
    assert 'ffr_plant_node.panel_elements = 3.9 is not allowed; allowed: an integer in [1, 50]' in str(info.value)


def test_body_frame_default_is_the_topic_contract():
    assert PLANT_SECTION['body_frame_id'].default == topics.BODY_FRAME_ID
