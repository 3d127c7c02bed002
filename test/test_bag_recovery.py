"""The crash-safe MCAP writer and the recovery of an unfinished bag, without ROS processes.

A bag is written with ``ffr.bagfile.mcap_bag.BagWriter``; a kill is imitated by copying the file
as it stands mid-recording and cutting it at every kind of place (inside a chunk, between a chunk
and its message indexes, inside a message index). ``recover_bag`` must leave a bag that rosbags
and the mcap library both read, holding exactly the messages of the chunks that were complete,
with a metadata.yaml that matches the file.
"""
from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from ffr.bagfile.mcap_bag import BagWriter
from ffr.bagfile.recovery import BagRecoveryError, is_finished, recover_bag, scan
from ffr_bag.bag_io import bench_typestore, open_bag_reader

TYPE = 'geometry_msgs/msg/Vector3Stamped'
QOS = [{'history': 'keep_last', 'depth': 1000, 'reliability': 'reliable', 'durability': 'volatile',
        'deadline': {'sec': 2147483647, 'nsec': 4294967295}, 'lifespan': {'sec': 2147483647, 'nsec': 4294967295},
        'liveliness': 'automatic', 'liveliness_lease_duration': {'sec': 2147483647, 'nsec': 4294967295},
        'avoid_ros_namespace_conventions': False}]


def _torque(typestore, k: int) -> bytes:
    from rosbags.typesys.stores.ros2_jazzy import (builtin_interfaces__msg__Time as Time,
                                                   geometry_msgs__msg__Vector3 as Vector3,
                                                   std_msgs__msg__Header as Header)
    msg = typestore.types[TYPE](header=Header(stamp=Time(sec=k, nanosec=0), frame_id='base_link'),
                                vector=Vector3(x=float(k), y=0.0, z=0.0))
    return bytes(typestore.serialize_cdr(msg, TYPE))


@pytest.fixture(scope='module')
def recording(tmp_path_factory):
    """A bag of two topics whose chunks close every 10 messages, and snapshots of its file after
    each chunk (what a kill right then would have left), plus the finished bag."""
    tmp = tmp_path_factory.mktemp('recording')
    typestore = bench_typestore()
    msgdef, _ = typestore.generate_msgdef(TYPE, ros_version=2)
    writer = BagWriter(tmp / 'bag', chunk_age_s=1e9, chunk_bytes=10 ** 9)
    torque = writer.add_channel('/controller/torque', TYPE, msgdef, QOS, typestore.hash_rihs01(TYPE))
    applied = writer.add_channel('/plant/applied_torque', TYPE, msgdef, QOS, typestore.hash_rihs01(TYPE))
    snapshots = []  # (file bytes, messages per topic in complete chunks)
    done = {'/controller/torque': 0, '/plant/applied_torque': 0}
    for k in range(60):
        writer.write(torque, k * 10_000_000, _torque(typestore, k), k)
        writer.write(applied, k * 10_000_000 + 1, _torque(typestore, -k), k)
        if k % 10 == 9:
            writer.flush()
            done = {topic: k + 1 for topic in done}
            snapshots.append((writer.path.read_bytes(), dict(done)))
    # raw bytes that are no message at all are kept as they are
    writer.write(torque, 61 * 10_000_000, b'\x00\x01\x02', 61)
    unfinished = writer.path.read_bytes()
    writer.close()
    return tmp, snapshots, unfinished, typestore


def _recovered_copy(tmp: Path, name: str, data: bytes) -> Path:
    bag = tmp / name
    bag.mkdir()
    (bag / f'{name}_0.mcap').write_bytes(data)
    return bag


def _counts_with_both_readers(bag: Path) -> dict[str, int]:
    with open_bag_reader(bag) as reader:
        counts = reader.message_counts
        values = [m.message.vector.x for m in reader.messages(['/controller/torque'])]
    assert values == [float(k) for k in range(len(values))]
    [path] = bag.glob('*.mcap')
    seen: dict[str, int] = {}
    with open(path, 'rb') as handle:
        reader = make_reader(handle, decoder_factories=[DecoderFactory()])
        for _, channel, _, decoded in reader.iter_decoded_messages():
            seen[channel.topic] = seen.get(channel.topic, 0) + 1
            assert decoded.header.frame_id == 'base_link'
    assert {t: n for t, n in counts.items() if n} == seen
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert {t['topic_metadata']['name']: t['message_count'] for t in meta['topics_with_message_count']} == counts
    assert meta['message_count'] == sum(counts.values())
    return counts


def test_finished_bag_is_read_by_rosbags_and_mcap(recording):
    tmp, _, _, _ = recording
    bag = tmp / 'bag'
    with open_bag_reader(bag) as reader:
        assert reader.message_counts == {'/controller/torque': 61, '/plant/applied_torque': 60}
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['version'] == 9 and meta['ros_distro'] == 'jazzy'
    topic = meta['topics_with_message_count'][0]['topic_metadata']
    assert topic['offered_qos_profiles'] == QOS
    assert topic['type_description_hash'].startswith('RIHS01_') and len(topic['type_description_hash']) == 71
    [path] = bag.glob('*.mcap')
    with open(path, 'rb') as handle:
        summary = make_reader(handle).get_summary()
    channel = next(c for c in summary.channels.values() if c.topic == '/controller/torque')
    assert yaml.safe_load(channel.metadata['offered_qos_profiles']) == QOS
    assert channel.metadata['topic_type_hash'] == topic['type_description_hash']
    assert summary.statistics.message_count == 121


# Where a kill cuts the file of the 5th chunk's group (chunk, then one message index per topic,
# each about 175 bytes here): bytes cut from its end, and how many chunks must survive.
CUTS = {'at the end of the 4th group': (None, 4), 'inside the last message index': (1, 5),
        'inside the 2nd message index': (30, 5), 'into the 1st message index': (200, 5),
        'inside the 5th chunk': (500, 4)}


@pytest.mark.parametrize('case', list(CUTS))
def test_cut_file_is_recovered_to_its_complete_chunks(recording, case):
    tmp, snapshots, _, _ = recording
    cut_back, chunks = CUTS[case]
    data = snapshots[4][0]
    cut = len(snapshots[3][0]) if cut_back is None else len(data) - cut_back
    bag = _recovered_copy(tmp, f'cut_{cut_back}', data[:cut])
    report = recover_bag(bag)
    assert not report.was_finished
    # a chunk whose message indexes were cut is kept (they are rebuilt); a cut chunk is dropped
    assert _counts_with_both_readers(bag) == snapshots[chunks - 1][1]
    assert is_finished(next(bag.glob('*.mcap')))


def test_unfinished_bag_with_an_open_chunk_and_raw_bytes(recording):
    """A kill with messages only in the writer's memory loses those alone; bytes that are no
    message, in a complete chunk, stay in the bag as they were written."""
    tmp, snapshots, unfinished, _ = recording
    bag = _recovered_copy(tmp, 'open_chunk', unfinished)
    recover_bag(bag)
    with open_bag_reader(bag) as reader:
        assert reader.message_counts == snapshots[-1][1]
    again = recover_bag(bag)
    assert again.was_finished and again.counts == snapshots[-1][1]


def test_recovery_refuses_what_is_no_bag(tmp_path):
    (tmp_path / 'x.mcap').write_bytes(b'not an mcap file at all')
    with pytest.raises(BagRecoveryError, match='no MCAP magic'):
        scan(tmp_path / 'x.mcap')
    with pytest.raises(BagRecoveryError, match='does not exist'):
        recover_bag(tmp_path / 'missing')


def test_ffr_sim_bag_recover_command(recording, tmp_path):
    """The user's command: ffr-sim bag recover BAG prints what it kept; a bad path exits 2."""
    _, snapshots, _, _ = recording
    bag = _recovered_copy(tmp_path, 'cli', snapshots[1][0][:-5])
    ffr_sim = Path(sys.executable).parent / 'ffr-sim'
    done = subprocess.run([str(ffr_sim), 'bag', 'recover', str(bag)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert 'recovered' in done.stdout and '/controller/torque 20' in done.stdout
    bad = subprocess.run([str(ffr_sim), 'bag', 'recover', str(tmp_path / 'nothing')], capture_output=True,
                         text=True, timeout=60)
    assert bad.returncode == 2 and 'does not exist' in bad.stderr
    shutil.rmtree(bag)
