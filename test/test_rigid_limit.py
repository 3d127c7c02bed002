"""Rigid-body limit: as the appendages stiffen, the closed-loop response of any model tends to the
rigid plant's with the model's inertia.

The two-panel example detumbles for 20 s with PD at 20 N m (the actuator saturates, so the torque
steps). Its panels are made 400 and 1600 times stiffer (first bending 6 and 12 Hz instead of 0.3).
A torque step excites each panel mode with a hub-rate amplitude of order (T / J) (coupling) / omega,
so the largest rate difference from the rigid run falls as 1 / omega, i.e. 1 / sqrt(E): four times
the stiffness halves it (measured ratio 1.91, difference 0.43 % of the peak rate at 1600x). The
test asks for a ratio in [1.7, 2.4] (the 1 / sqrt(E) law, against 4 for a 1 / E law or 1 for no
convergence) and for the stiffer run to be within 1 % of the peak rate.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from ffr.loop.batch import run_parameters
from ffr.scenario.parameters import load_parameter_file
from ffr.schema.yaml_files import load_yaml_file

REPO = Path(__file__).resolve().parents[1]
MODEL = REPO / 'params' / 'models' / 'two_panel_sat.yaml'
SCENARIO = REPO / 'params' / 'two_panel_sat_detumble_pd.yaml'


def _max_rate_difference(tmp_path: Path, stiffening: float) -> tuple[float, float]:
    spec = load_yaml_file(MODEL)  # as ROS reads it: 7.0e10 is a number (PyYAML: a string)
    spec['sections']['panel']['E'] = spec['sections']['panel']['E'] * stiffening
    model = tmp_path / f'stiff_{stiffening:g}.yaml'
    model.write_text(yaml.safe_dump(spec, sort_keys=False))
    omega = {}
    for plant in ('flexible', 'rigid'):
        params = load_parameter_file(SCENARIO)
        params['ffr_plant_node'].update(model=str(model), plant=plant, duration_s=20.0)
        omega[plant] = run_parameters(params, plots=False).series.omega
    peak = float(np.max(np.abs(omega['rigid'])))
    return float(np.max(np.abs(omega['flexible'] - omega['rigid']))), peak


def test_stiff_appendages_converge_to_the_rigid_plant(tmp_path):
    soft, peak = _max_rate_difference(tmp_path, 400.0)
    stiff, _ = _max_rate_difference(tmp_path, 1600.0)
    assert 1.7 < soft / stiff < 2.4
    assert stiff < 0.01 * peak
