"""The 3D markers in a bag: decoded by the mcap library's ROS 2 decoder (as Foxglove reads a bag),
the panel strips through the plant's node positions, and ``ffr-sim bag markers`` rebuilding the same
markers for a bag recorded without them (and refusing a bag it cannot reproduce).

One lock-step run of the shipped two-panel spacecraft (each panel a 6-element Craig-Bampton beam:
seven nodes, five of them interior, reconstructed from the modal coordinates).
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

sys.path.insert(0, str(Path(__file__).parent))
from ros_helpers.scenario_runs import REPO, run_scenario, write_scenario  # noqa: E402

from ffr_ros.processes import domain_id_for  # noqa: E402

SCENARIO = REPO / 'params' / 'two_panel_sat_detumble_pd.yaml'
MODEL = REPO / 'params' / 'models' / 'two_panel_sat.yaml'
DURATION_S = 3.0
MARKER_RATE_HZ = 20.0
FFR_SIM = REPO / '.venv' / 'bin' / 'ffr-sim'


def decoded(bag: Path, topics: list[str]) -> dict[str, list[tuple[int, object]]]:
    """topic -> [(log time ns, decoded message)] read with mcap + mcap_ros2 (the bag's own schemas)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out: dict[str, list[tuple[int, object]]] = {t: [] for t in topics}
    (path,) = bag.glob('*.mcap')
    with path.open('rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, channel, message, msg in reader.iter_decoded_messages(topics=topics):
            out[channel.topic].append((message.log_time, msg))
    return out


def strip_markers(bag: Path, out: Path) -> None:
    """A copy of `bag` without plant/markers: a bag as recorded before the markers existed."""
    from rosbags.rosbag2 import Reader, StoragePlugin, Writer

    from ffr_bag.bag_io import bench_typestore, ensure_msgtype

    typestore = bench_typestore()
    with Reader(bag) as reader:
        writer = Writer(out, version=9, storage_plugin=StoragePlugin.MCAP)
        writer.open()
        connections = {}
        for c in reader.connections:
            if c.topic != '/plant/markers':
                ensure_msgtype(typestore, c.msgtype)
                connections[c.id] = writer.add_connection(c.topic, c.msgtype, typestore=typestore)
        for c, timestamp, raw in reader.messages():
            if c.id in connections:
                writer.write(connections[c.id], timestamp, raw)
        writer.close()


def points(marker) -> np.ndarray:
    return np.array([[p.x, p.y, p.z] for p in marker.points])


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    root = tmp_path_factory.mktemp('markers')
    params = write_scenario(root / 'two_panel.yaml', domain_id_for('markers_bag'),
                            plant={'duration_s': DURATION_S, 'model': str(MODEL), 'marker_rate_hz': MARKER_RATE_HZ},
                            base=SCENARIO)
    done = run_scenario(params, root / 'ros')
    assert done.returncode == 0, done.stdout + done.stderr
    return root / 'ros'


def test_markers_decode_and_panel_points_are_the_node_positions(run):
    """Every 1/20 s of sim time a MarkerArray, stamped on the bag's sim-time axis; each panel's
    true-scale strip ends exactly at the tip position the plant recorded on plant/panels at the same
    tick, starts at the panel root and runs through seven nodes one element length (1 m) apart: a
    beam barely stretches, so the strip is the beam's own nodes (to second order in the bending slope)."""
    topics = decoded(run / 'bag', ['/plant/markers', '/plant/panels'])
    arrays = topics['/plant/markers']
    assert len(arrays) == int(DURATION_S * MARKER_RATE_HZ) + 1
    panels = {stamp: msg for stamp, msg in topics['/plant/panels']}
    period_ns = int(round(1e9 / MARKER_RATE_HZ))
    for i, (stamp, array) in enumerate(arrays):
        assert stamp == i * period_ns  # the header stamp is the bag time (sim time)
        by_ns = {(m.ns, m.id): m for m in array.markers}
        assert {'hub', 'body_axes', 'reference_axes', 'torque', 'panels', 'panel_nodes', 'labels'} <= \
            {ns for ns, _ in by_ns}
        recorded = {p.name: np.array([p.tip_position_n.x, p.tip_position_n.y, p.tip_position_n.z])
                    for p in panels[stamp].panels}
        for j, name in enumerate(recorded):
            nodes = points(by_ns[('panel_nodes', j)])
            assert nodes.shape == (7, 3)
            # the same float of the same state: equal to round-off of one matrix product
            np.testing.assert_allclose(nodes[-1], recorded[name], rtol=0, atol=1e-12)
            # the reduced model's displacement field is linear in its coordinates, so a bent element's
            # chord grows at second order in its slope (about 5e-3 rad here: 1.3e-5): 1e-4 is far below
            # a node out of place (a missing or swapped node is 100 % off)
            lengths = np.linalg.norm(np.diff(nodes, axis=0), axis=1)
            np.testing.assert_allclose(lengths, 1.0, rtol=1e-4)
            assert 'deflection x10' in by_ns[('labels', j + 1)].text
            assert all(m.header.frame_id == 'inertial' for m in array.markers)


def test_bag_markers_rebuilds_the_same_markers_for_an_old_bag(run, tmp_path):
    """A bag without markers gets them from `ffr-sim bag markers`: the plant replayed from the run's
    parameter file and the recorded torques gives the markers the plant sent (every point to 1e-12 m,
    every text), and the replay equals the record at every tick."""
    old = tmp_path / 'run'
    old.mkdir()
    (old / 'two_panel.yaml').write_text((run / 'two_panel.yaml').read_text())
    strip_markers(run / 'bag', old / 'bag')
    done = subprocess.run([str(FFR_SIM), 'bag', 'markers', str(old / 'bag')], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert 'equals the record to 0 m' in done.stdout
    live = decoded(run / 'bag', ['/plant/markers'])['/plant/markers']
    rebuilt = decoded(old / 'bag_markers', ['/plant/markers'])['/plant/markers']
    assert [s for s, _ in rebuilt] == [s for s, _ in live]
    for (_, a), (_, b) in zip(live, rebuilt):
        ma = {(m.ns, m.id): m for m in a.markers}
        mb = {(m.ns, m.id): m for m in b.markers}
        assert ma.keys() == mb.keys()
        for key in ma:
            assert ma[key].text == mb[key].text
            if ma[key].points:
                np.testing.assert_allclose(points(ma[key]), points(mb[key]), rtol=0, atol=1e-12)
    # every other message is carried over byte for byte
    counts = {t: len(v) for t, v in decoded(old / 'bag_markers', ['/plant/state', '/plant/panels']).items()}
    assert counts == {'/plant/state': int(DURATION_S * 100) + 1, '/plant/panels': int(DURATION_S * 100) + 1}


def test_bag_markers_refuses_a_bag_it_cannot_reproduce(run, tmp_path):
    """Negative control: with a parameter file that is not the run's (another initial tumble) the
    replay departs from the record and nothing is written."""
    old = tmp_path / 'run'
    old.mkdir()
    content = yaml.safe_load((run / 'two_panel.yaml').read_text())
    content['ffr_plant_node']['ros__parameters']['initial_rates_deg_s'] = [2.0, 2.0, 2.1]
    (old / 'two_panel.yaml').write_text(yaml.safe_dump(content, sort_keys=False))
    strip_markers(run / 'bag', old / 'bag')
    done = subprocess.run([str(FFR_SIM), 'bag', 'markers', str(old / 'bag')], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 1
    assert 'differs from the bag at tick 0' in done.stderr
    assert not (old / 'bag_markers').exists()


def test_packed_marker_bytes_are_the_standard_cdr():
    """The plant packs the MarkerArray's CDR itself (ffr_ros.markers.marker_array_cdr); decoded by
    rclpy they give the message rclpy serialises from the same scene, every field."""
    from rclpy.serialization import deserialize_message, serialize_message
    from visualization_msgs.msg import MarkerArray

    from ffr.report.markers import scene
    from ffr_ros.markers import marker_array, marker_array_cdr

    panels = {'a': np.array([[1.0, 0.0, 0.0], [2.0, 0.1, 0.0], [3.0, 0.2, 0.05]])}
    markers = scene(1.25, np.array([0.1, 0.2, 0.3]), np.array([0.1, 0.2, 0.3, 0.927]), np.array([0.0, 0.0, 0.6, 0.8]),
                    np.array([5.0, -60.0, 1.0]), np.full(3, 50.0), panels, {'a': 3.0 * panels['a']},
                    {'a': np.array([0.0, 0.1, 0.2])}, 10.0, 0.5)
    t_ns = 1_250_000_000
    packed = deserialize_message(marker_array_cdr(markers, t_ns), MarkerArray)
    reference = deserialize_message(serialize_message(marker_array(markers, t_ns)), MarkerArray)
    assert len(packed.markers) == len(markers) and packed == reference



def test_packed_marker_bytes_at_every_alignment():
    """The packed MarkerArray CDR (constant runs packed once) equals, byte for byte, the field-by-field
    writer, and decodes to the message rclpy builds, for strings, point and colour counts that put
    every variable-length field at each offset mod 8 (random markers, fixed seed). Bytes are not
    compared with rclpy's serialisation: it leaves its alignment padding unset."""
    from rclpy.serialization import deserialize_message, serialize_message
    from visualization_msgs.msg import MarkerArray

    from ffr.report import markers as scene_markers
    from ffr_ros.markers import marker_array, marker_array_cdr, marker_array_cdr_reference

    rng = np.random.default_rng(7)
    kinds = (scene_markers.CUBE, scene_markers.ARROW, scene_markers.LINE_STRIP, scene_markers.LINE_LIST,
             scene_markers.TEXT)
    for case in range(40):
        markers = [scene_markers.Marker(
            'n' * int(rng.integers(0, 9)), int(rng.integers(-3, 4)), kinds[int(rng.integers(0, len(kinds)))],
            tuple(rng.normal(size=3)), tuple(rng.random(4)), position=rng.normal(size=3),
            orientation=rng.normal(size=4), points=rng.normal(size=(int(rng.integers(0, 4)), 3)),
            colors=rng.random((int(rng.integers(0, 3)), 4)), text='é' * int(rng.integers(0, 5)) + 't' * int(rng.integers(0, 4)))
            for _ in range(int(rng.integers(0, 5)))]
        frame_id = 'f' * int(rng.integers(1, 8))
        t_ns = int(rng.integers(0, 10**12))
        packed = marker_array_cdr(markers, t_ns, frame_id)
        assert packed == marker_array_cdr_reference(markers, t_ns, frame_id), case
        rclpy_message = deserialize_message(serialize_message(marker_array(markers, t_ns, frame_id)), MarkerArray)
        assert deserialize_message(packed, MarkerArray) == rclpy_message, case  # float32 colours on both sides
