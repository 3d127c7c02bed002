"""The shipped example of the user's own spacecraft (params/models/two_panel_sat.yaml and
params/two_panel_sat_detumble_pd.yaml) is what the README says: its first bending mode is near
0.3 Hz, and the detumbling scenario settles through run_scenario.sh with a bag that rosbags opens."""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent / 'ros_helpers'))
from scenario_runs import assert_same_series, run_scenario  # noqa: E402

from ffr.engine.simulation import Simulation, linearised_frequencies_hz  # noqa: E402
from ffr.loop.batch import load_timeseries, run_from_params  # noqa: E402
from ffr.models.spacecraft import spacecraft_from_file  # noqa: E402
from ffr_bag.bag_io import open_bag_reader  # noqa: E402
from ffr_ros.processes import domain_id_for  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
MODEL = REPO / 'params' / 'models' / 'two_panel_sat.yaml'
SCENARIO = REPO / 'params' / 'two_panel_sat_detumble_pd.yaml'


def test_example_vehicle_is_the_one_described():
    """900 kg hub with diag(800, 700, 500) kg m^2, two 6 m panels of 10 kg/m on +y and -y, first
    bending near 0.3 Hz (the panel's clamped value 0.29-0.30 Hz; the mode pair's lower member)."""
    model = spacecraft_from_file(MODEL)
    assert model.report['model_mass_kg'] == np.float64(model.report['model_mass_kg'])
    assert abs(model.report['model_mass_kg'] - (900.0 + 2 * 6.0 * 10.0)) < 1e-3
    assert set(model.panel_tip_nodes) == {'panel_plus_y', 'panel_minus_y'}
    # panels from 1 m to 7 m: lambda (7^3 - 1^3) / 3 each about x and z, nothing about y
    panels = 2 * 10.0 * (7.0 ** 3 - 1.0) / 3.0
    J = np.array(model.report['model_inertia_tensor_kg_m2'])
    assert np.allclose(np.diag(J), [800.0 + panels, 700.0, 500.0 + panels], rtol=1e-5, atol=0.5)
    f = linearised_frequencies_hz(Simulation(model.system.compile()), drop_below_hz=1e-6)
    assert 0.28 < f[0] < 0.32


def test_example_settles_through_the_ros_graph(tmp_path):
    """The file as shipped, on a private domain id (the only change), with its model path made
    absolute as run_scenario.sh's copy makes it."""
    text = SCENARIO.read_text()
    assert 'domain_id: 0\n' in text and 'model: models/two_panel_sat.yaml' in text
    params = tmp_path / SCENARIO.name
    params.write_text(text.replace('domain_id: 0\n', f'domain_id: {domain_id_for("shipped-example")}\n')
                      .replace('model: models/two_panel_sat.yaml', f'model: {MODEL}'))
    done = run_scenario(params, tmp_path / 'run', timeout=900)
    assert done.returncode == 0, done.stdout + done.stderr
    summary = json.loads((tmp_path / 'run' / 'summary.json').read_text())
    assert summary['settled'] is True and summary['ros']['outcome'] == 'completed'
    assert summary['model'] == str(MODEL)
    with open_bag_reader(tmp_path / 'run' / 'bag') as reader:
        counts = dict(reader.message_counts)
    assert counts['/plant/state'] == counts['/controller/torque'] == 15001
    for name in ('rates.png', 'torques.png', 'tip_deflections.png'):
        assert (tmp_path / 'run' / name).stat().st_size > 0
    # gain_preset: model: the run's copy carries the model's inertia, and the ROS run is the batch run
    batch = run_from_params(SCENARIO, tmp_path / 'batch')
    assert summary['controller_gains'] == batch.summary['controller_gains']
    assert_same_series(load_timeseries(tmp_path / 'run' / 'timeseries.npz'), batch.series, 15001)
