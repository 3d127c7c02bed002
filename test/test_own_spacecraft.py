"""A vehicle unlike both built-ins, written as a model file in the test, closes the loop in the
batch runner and in the ROS graph (lock-step), with the same trajectory, and its reported inertia
is the hand computation.

The vehicle: a 500 kg hub (inertia diag(300, 250, 200) kg m^2 about its node) with three beam
appendages at different poses, along +y (4 m), along (-1, -1, 0)/sqrt(2) (3 m) and along
(0.3, 0, 1)/|.| (2.5 m), and a 5 kg point mass on the tip of the third; the centre of mass is
therefore off the hub node.
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

sys.path.insert(0, str(Path(__file__).parent / 'ros_helpers'))
from scenario_runs import assert_same_series, run_scenario  # noqa: E402

from ffr.loop.batch import load_timeseries, run_from_params  # noqa: E402
from ffr.scenario.parameters import build_plant, build_scenario, load_parameter_file  # noqa: E402
from ffr_bag.bag_io import open_bag_reader  # noqa: E402
from ffr_ros.processes import domain_id_for  # noqa: E402

RADIUS, E, RHO = 0.03, 7.0e10, 2700.0
HUB_MASS, HUB_J = 500.0, np.diag([300.0, 250.0, 200.0])
TIP_MASS = 5.0
APPENDAGES = {  # name: (unit direction, length)
    'boom_y': (np.array([0.0, 1.0, 0.0]), 4.0),
    'boom_diag': (np.array([-1.0, -1.0, 0.0]) / math.sqrt(2.0), 3.0),
    'boom_up': (np.array([0.3, 0.0, 1.0]) / math.hypot(0.3, 1.0), 2.5),
}
DURATION_S = 3.0
TICKS = 301


def write_model(path: Path) -> Path:
    nodes = [{'name': 'hub', 'position': [0.0, 0.0, 0.0]}]
    bodies = []
    for name, (u, length) in APPENDAGES.items():
        nodes.append({'name': f'{name}_tip', 'position': (u * length).tolist()})
        up = [0.0, 0.0, 1.0] if abs(u[2]) < 0.9 else [1.0, 0.0, 0.0]
        bodies.append({'name': name, 'type': 'beam', 'nodes': ['hub', f'{name}_tip'], 'section': 'tube',
                       'elements_per_segment': 4, 'modes': 2, 'up': up})
    spec = {
        'name': 'three_booms', 'inertia': 'consistent',
        'sections': {'tube': {'shape': 'circle', 'radius': RADIUS, 'E': E, 'rho': RHO}},
        'nodes': nodes, 'bodies': bodies,
        'masses': [{'name': 'hub_body', 'node': 'hub', 'mass': HUB_MASS, 'inertia': np.diag(HUB_J).tolist()},
                   {'name': 'tip_mass', 'node': 'boom_up_tip', 'mass': TIP_MASS}],
        'outputs': {'track_node': 'hub'},
    }
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def hand_inertia() -> np.ndarray:
    """Inertia about the hub node: hub body + slender rods (lambda L^3 / 3 across, rho Ip L along)
    + the tip point mass."""
    area = math.pi * RADIUS ** 2
    polar = math.pi * RADIUS ** 4 / 2.0
    J = HUB_J.copy()
    for u, length in APPENDAGES.values():
        J += RHO * area * length ** 3 / 3.0 * (np.eye(3) - np.outer(u, u)) + RHO * polar * length * np.outer(u, u)
    u, length = APPENDAGES['boom_up']
    r = u * length
    J += TIP_MASS * (r @ r * np.eye(3) - np.outer(r, r))
    return J


def write_scenario(path: Path, model: str, domain_id: int) -> Path:
    J = np.diag(hand_inertia())
    content = {
        'ffr_plant_node': {'ros__parameters': {
            'model': model, 'initial_rates_deg_s': [1.0, -0.5, 0.8], 'duration_s': DURATION_S,
            'domain_id': domain_id, 'settle_hold_s': 1.0}},
        'guidance_node': {'ros__parameters': {'profile': 'detumbling', 'angle_reference': 'hold',
                                              'phase_rate_threshold_deg_s': 0.2}},
        'controller_node': {'ros__parameters': {
            'strategy': 'rate_then_full_state', 'law': 'pd', 'gain_preset': 'chaser',
            'model_inertia': J.tolist(), 'bandwidth_rad_s': 0.3, 'rate_bandwidth_rad_s': 0.3,
            'damping_ratio': 0.9, 'switch_threshold_deg_s': 0.2, 'return_threshold_deg_s': 0.4,
            'torque_limit_nm': 20.0}},
    }
    path.write_text(yaml.safe_dump(content, sort_keys=False))
    return path


def test_report_inertia_is_the_hand_computation(tmp_path):
    """The plant's report gives the model's inertia about the hub; it must be the sum of the parts
    (consistent beam mass reproduces rigid motion exactly, so only round-off separates them)."""
    write_model(tmp_path / 'three_booms.yaml')
    params = write_scenario(tmp_path / 'scenario.yaml', 'three_booms.yaml', 0)
    scenario = build_scenario(load_parameter_file(params))
    assert scenario.plant_config.model_path == str((tmp_path / 'three_booms.yaml').resolve())
    _, report = build_plant(scenario.plant_config)
    J = np.array(report['model_inertia_tensor_kg_m2'])
    assert np.allclose(J, hand_inertia(), rtol=1e-12, atol=1e-9 * np.max(hand_inertia()))
    u, length = APPENDAGES['boom_up']
    assert report['model_mass_kg'] == pytest.approx(
        HUB_MASS + TIP_MASS + RHO * math.pi * RADIUS ** 2 * sum(l for _, l in APPENDAGES.values()), rel=1e-12)
    assert set(report['appendage_tips']) == set(APPENDAGES)


def test_template_keys_are_refused_for_a_model_file(tmp_path):
    write_model(tmp_path / 'three_booms.yaml')
    params = write_scenario(tmp_path / 'scenario.yaml', 'three_booms.yaml', 0)
    content = yaml.safe_load(params.read_text())
    content['ffr_plant_node']['ros__parameters']['panel_elements'] = 3
    params.write_text(yaml.safe_dump(content))
    with pytest.raises(Exception, match='ffr_plant_node.panel_elements = 3 is not allowed; allowed: only with a template'):
        build_scenario(load_parameter_file(params))


@pytest.fixture(scope='module')
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp('own_spacecraft')
    (root / 'models').mkdir()
    write_model(root / 'models' / 'three_booms.yaml')
    params = write_scenario(root / 'scenario.yaml', 'models/three_booms.yaml', domain_id_for('own-spacecraft'))
    done = run_scenario(params, root / 'ros')
    assert done.returncode == 0, done.stdout + done.stderr
    run_from_params(params, root / 'batch')
    return root


def test_ros_lockstep_equals_batch_for_the_users_vehicle(runs):
    """The trajectory through the ROS graph equals the batch runner's (to 1e-9, as for the built-ins)."""
    batch = load_timeseries(runs / 'batch' / 'timeseries.npz')
    ros = load_timeseries(runs / 'ros' / 'timeseries.npz')
    assert_same_series(ros, batch, TICKS)
    assert set(ros.tip_deflections) == set(APPENDAGES)
    assert np.max(np.abs(np.asarray(ros.torque_applied))) > 1.0  # the loop acted


def test_summary_reports_the_model_and_its_inertia(runs):
    summary = json.loads((runs / 'ros' / 'summary.json').read_text())
    batch = json.loads((runs / 'batch' / 'summary.json').read_text())
    assert summary['inertia_report']['model_inertia_tensor_kg_m2'] == batch['inertia_report']['model_inertia_tensor_kg_m2']
    assert np.allclose(summary['inertia_report']['model_inertia_tensor_kg_m2'], hand_inertia(), rtol=1e-12,
                       atol=1e-9 * np.max(hand_inertia()))
    with open_bag_reader(runs / 'ros' / 'bag') as reader:
        assert dict(reader.message_counts)['/plant/state'] == TICKS


def test_inertia_warning_for_a_model_without_inertia_about_an_axis():
    """The warning for a hub without inertia about an axis holds for any model file (here a
    massless hub with one boom along y: almost nothing about y)."""
    from ffr.models.satellites import inertia_warnings
    report = {'model_inertia_kg_m2': [100.0, 0.01, 100.0],
              'model_inertia_tensor_kg_m2': np.diag([100.0, 0.01, 100.0]).tolist()}
    (warning,) = inertia_warnings(report)
    assert 'principal axis [0.0, 1.0, 0.0]' in warning and '1.0e-04 of the largest' in warning
    assert inertia_warnings({'model_inertia_kg_m2': [1.0, 1.0, 1.0],
                             'model_inertia_tensor_kg_m2': np.eye(3).tolist()}) == []
