"""Replay of bags in every rosbag2 storage that `rosbags` reads (written here with
rosbags' own Writer: SQLite3, and MCAP split over two files), and of damaged MCAP bags:
one flipped bit anywhere in a chunk, the data section or the summary refuses the bag,
naming the file, the chunk and its offset; nothing is published."""

import shutil
import subprocess
import sys

import pytest
import yaml
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, \
    QosReliability, QosTime
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from auv_bag import mcap_records, playback
from auv_bag.bag_reader import read_run
from auv_bag.bag_writer import BagWriter, serialize
from auv_common import ros_io

from replay_gate import open_gate
from test_replay_node import N, RELIABLE, STEP_NS, Inbox, run_replay

TS = get_typestore(Stores.ROS2_JAZZY)
INFINITE = QosTime(sec=9223372036, nsec=854775807)
TOPICS = {'/auv/odometry': 'nav_msgs/msg/Odometry',
          '/auv/wrench_cmd': 'geometry_msgs/msg/WrenchStamped'}


def _qos(depth, durability):
    return Qos(history=QosHistory.KEEP_LAST, depth=depth, reliability=QosReliability.RELIABLE,
               durability=durability, deadline=INFINITE, lifespan=INFINITE,
               liveliness=QosLiveliness.AUTOMATIC, liveliness_lease_duration=INFINITE,
               avoid_ros_namespace_conventions=False)


def _step_messages(k):
    """(topic, data) of step k: odometry (x = k), wrench (force.x = 10 + k)."""
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry
    stamp = ros_io.ns_to_stamp(_log_ns(k))
    o = Odometry()
    ros_io.fill_odometry(o, stamp, [k, 2.0 * k, 5.0, 0.0, 0.0, 0.0], [1.5] + [0.0] * 5)
    w = WrenchStamped()
    w.header.stamp = stamp
    w.wrench.force.x = 10.0 + k
    return [('/auv/odometry', serialize(o)), ('/auv/wrench_cmd', serialize(w))]


def _log_ns(k):
    return (k + 10) * STEP_NS


def write_rosbags(bag_dir, storage, steps, path=True):
    """A bag written with rosbags' Writer: the latched /auv/path at t = 0 (if `path`),
    odometry and wrench of the steps of `steps` (a step: {topic: k} of what to write)."""
    from nav_msgs.msg import Path
    with Writer(bag_dir, version=9, storage_plugin=storage) as writer:
        conns = {}
        if path:
            conns['/auv/path'] = writer.add_connection(
                '/auv/path', 'nav_msgs/msg/Path', typestore=TS,
                offered_qos_profiles=[_qos(1, QosDurability.TRANSIENT_LOCAL)])
        for topic, type_name in TOPICS.items():
            conns[topic] = writer.add_connection(
                topic, type_name, typestore=TS,
                offered_qos_profiles=[_qos(100, QosDurability.VOLATILE)])
        if path:
            p = Path()
            p.header.frame_id = 'world_ned'
            writer.write(conns['/auv/path'], 0, serialize(p))
        for step in steps:
            for topic, data in _step_messages(max(step.values())):
                if topic in step:
                    writer.write(conns[topic], _log_ns(step[topic]), data)
    return bag_dir


def write_split_bag(root):
    """An MCAP bag split over two files, as rosbag2 does (one metadata.yaml listing
    both), with overlapping log times: odometry of steps 0-11 and wrench of steps 0-7 in
    the first file, the rest in the second."""
    first = [{'/auv/odometry': k, '/auv/wrench_cmd': k} if k < 8 else {'/auv/odometry': k}
             for k in range(12)]
    second = [{'/auv/wrench_cmd': k} if k < 12 else {'/auv/odometry': k, '/auv/wrench_cmd': k}
              for k in range(8, N)]
    parts = [write_rosbags(root / 'part0', StoragePlugin.MCAP, first),
             write_rosbags(root / 'part1', StoragePlugin.MCAP, second, path=False)]
    bag = root / 'split'
    bag.mkdir()
    metas = []
    for i, part in enumerate(parts):
        meta = yaml.safe_load((part / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
        name = f'split_{i}.mcap'
        shutil.move(str(next(part.glob('*.mcap'))), bag / name)
        meta['files'][0]['path'] = name
        metas.append(meta)
    info = dict(metas[0])
    info['relative_file_paths'] = [m['files'][0]['path'] for m in metas]
    info['files'] = [m['files'][0] for m in metas]
    info['message_count'] = sum(m['message_count'] for m in metas)
    counts = {}
    for m in metas:
        for t in m['topics_with_message_count']:
            counts[t['topic_metadata']['name']] = counts.get(
                t['topic_metadata']['name'], 0) + t['message_count']
    info['topics_with_message_count'] = [dict(t, message_count=counts[t['topic_metadata']['name']])
                                         for t in metas[0]['topics_with_message_count']]
    end = max(m['starting_time']['nanoseconds_since_epoch'] + m['duration']['nanoseconds']
              for m in metas)
    info['duration'] = {'nanoseconds': end - info['starting_time']['nanoseconds_since_epoch']}
    (bag / 'metadata.yaml').write_text(yaml.safe_dump({'rosbag2_bagfile_information': info}))
    return bag


@pytest.fixture(scope='module')
def bags(tmp_path_factory):
    root = tmp_path_factory.mktemp('storages')
    steps = [{'/auv/odometry': k, '/auv/wrench_cmd': k} for k in range(N)]
    return {'sqlite3': write_rosbags(root / 'sqlite', StoragePlugin.SQLITE3, steps),
            'split': write_split_bag(root)}


def expected_order():
    """(topic, log_ns) of every message in log-time order (ties: path, odometry, wrench)."""
    order = [('/auv/path', 0)]
    for k in range(N):
        order += [('/auv/odometry', _log_ns(k)), ('/auv/wrench_cmd', _log_ns(k))]
    return order


@pytest.mark.parametrize('kind', ['sqlite3', 'split'])
def test_reader_reads_sqlite3_and_split_mcap_bags_in_log_time_order(bags, kind):
    # The bag itself is a valid rosbag2 bag: rosbags reads all of it.
    with Reader(bags[kind]) as reader:
        assert reader.message_count == 2 * N + 1
        assert len(list(reader.messages())) == 2 * N + 1
    bag = playback.BagReader(str(bags[kind]))
    assert bag.complete and bag.message_count == 2 * N + 1
    # rosbags writes MCAP chunks without CRCs: the replay says they were not checked.
    assert ('chunks were written without a CRC' in bag.unchecked) == (kind == 'split')
    assert bag.topics['/auv/path'].offered_qos_profiles[0].durability == 'transient_local'
    assert bag.topics['/auv/odometry'].type == 'nav_msgs/msg/Odometry'
    assert [(topic, t) for topic, t, _ in bag.messages()] == expected_order()
    # The bytes are the recorded CDR bytes.
    data = {(topic, t): d for topic, t, d in bag.messages(['/auv/wrench_cmd'])}
    assert data[('/auv/wrench_cmd', _log_ns(9))] == _step_messages(9)[1][1]
    assert len(data) == N
    # compare's reader reads them too.
    run = read_run(bags[kind])
    assert run.problems == [] and run.messages_read == 2 * N + 1
    assert run.get('wrench_cmd')['X_tau'].tolist() == [10.0 + k for k in range(N)]


@pytest.mark.parametrize('kind', ['sqlite3', 'split'])
def test_replay_plays_sqlite3_and_split_mcap_bags(bags, kind, launcher, ros_node):
    from nav_msgs.msg import Odometry
    inbox = Inbox(ros_node, dict(TOPICS, **{'/auv/path': 'nav_msgs/msg/Path'}))
    proc = run_replay(launcher, [str(bags[kind]), '--rate', 'max', '--start-delay', '60',
                                 '--wait-for', '/auv/odometry:=2', '/auv/wrench_cmd:=1',
                                 '/auv/path:=1'])
    open_gate(ros_node, inbox.subscriptions, '/auv/odometry', Odometry)
    ros_node.spin_until(lambda: proc.poll() is not None and
                        len(inbox.got['/auv/wrench_cmd']) >= N and
                        len(inbox.got['/auv/odometry']) >= N and inbox.got['/auv/path'],
                        timeout=60.0)
    assert proc.poll() == 0, open(proc.log_path).read()[-2000:]
    assert [m.pose.pose.position.x for _, m in inbox.got['/auv/odometry']] == \
        [float(k) for k in range(N)]
    assert [m.wrench.force.x for _, m in inbox.got['/auv/wrench_cmd']] == \
        [10.0 + k for k in range(N)]
    assert [m.header.frame_id for _, m in inbox.got['/auv/path']] == ['world_ned']


# --- Damaged bags ---
def _chunk_spans(path):
    """[(chunk number, offset of its record, offset of its records' bytes, their length)]."""
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader
    spans, offset = [], 8
    with open(path, 'rb') as stream:
        for record in StreamReader(stream, emit_chunks=True).records:
            end = stream.tell()
            if isinstance(record, Chunk):
                start = end - len(record.data)
                spans.append((len(spans) + 1, offset, start, len(record.data)))
            offset = end
    return spans


def _flip(path, byte, bit=3):
    data = bytearray(path.read_bytes())
    data[byte] ^= 1 << bit
    path.write_bytes(bytes(data))


@pytest.fixture(scope='module')
def damaged(tmp_path_factory):
    """A bag of several uncompressed chunks (so a flipped bit changes a value, as in the
    issue) and one zstd bag; copies with one bit flipped in chunk 2's records, in the
    data section outside the chunks and in the summary."""
    root = tmp_path_factory.mktemp('damaged')
    bags = {}
    for compression in ('none', 'zstd'):
        bag = root / compression
        with BagWriter(str(bag), chunk_size=2048, compression=compression) as writer:
            ids = {t: writer.add_topic(t, ty, [RELIABLE]) for t, ty in TOPICS.items()}
            for k in range(N):
                for topic, data in _step_messages(k):
                    writer.write(ids[topic], data, _log_ns(k))
        bags[compression] = bag
    mcap = next(bags['none'].glob('*.mcap'))
    spans = _chunk_spans(mcap)
    assert len(spans) >= 3
    number, offset, start, length = spans[1]
    for name, source, byte in (
            ('in_chunk', 'none', start + length // 2),
            ('in_zstd_chunk', 'zstd', _chunk_spans(next(bags['zstd'].glob('*.mcap')))[1][2] + 40),
            ('between_chunks', 'none', spans[1][1] - 5),     # a message index record
            ('in_summary', 'none', mcap.stat().st_size - 8 - 29 - 40)):
        copy = root / name
        shutil.copytree(bags[source], copy)
        _flip(next(copy.glob('*.mcap')), byte)
        bags[name] = copy
    bags['chunk'] = (number, offset)
    return bags


def test_a_flipped_bit_anywhere_refuses_the_bag_naming_file_chunk_and_offset(damaged):
    for name in ('none', 'zstd'):
        intact = playback.BagReader(str(damaged[name]))
        assert len(list(intact.messages())) == 2 * N and intact.unchecked == ''
    number, offset = damaged['chunk']
    for name, want in (('in_chunk', f'chunk {number} (the record at byte {offset}): the '
                                    f'chunk fails its CRC check'),
                       ('in_zstd_chunk', f'chunk {number} (the record at byte '),
                       ('between_chunks', 'the data section fails its CRC check'),
                       ('in_summary', 'the summary section fails its CRC check')):
        mcap = next(damaged[name].glob('*.mcap'))
        with pytest.raises(ValueError) as error:
            playback.BagReader(str(damaged[name]))
        message = str(error.value)
        assert message.startswith(f'{mcap}: ') and want in message, (name, message)
        assert 'nothing was played' in message and '\n' not in message
        # The record reader names the same place.
        with pytest.raises(mcap_records.McapDamage) as damage:
            list(mcap_records.records(str(mcap)))
        assert not damage.value.cut and want in str(damage.value)


def _replay_parameters(path, **values):
    """A parameter file for the replay node (started as its executable)."""
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': values}}))
    return path


def test_a_chunk_lost_from_a_file_without_crcs_refuses_the_bag(bags, tmp_path):
    """A file written without CRCs (rosbags' writer) whose chunk's opcode has a flipped
    bit: the chunk is no longer read as one, and the message count the summary's
    statistics announce tells."""
    bag = tmp_path / 'split'
    shutil.copytree(bags['split'], bag)
    mcap = bag / 'split_1.mcap'
    spans = _chunk_spans(mcap)
    _flip(mcap, spans[0][1], bit=6)
    with pytest.raises(ValueError, match=r'messages readable but its statistics announce '
                                         r'\d+: the bag is damaged: nothing was played') as error:
        playback.BagReader(str(bag))
    assert str(error.value).startswith(f'{mcap}: ')


def test_replay_publishes_nothing_of_a_damaged_bag_and_says_why(damaged, launcher, ros_node,
                                                                tmp_path):
    """The intact bag plays every message into the test's subscription; the same bag with
    one bit flipped inside a chunk's records (a value of an odometry message) publishes
    nothing, the replay node exits 2 naming the file and the chunk, and so does the
    command line, in one line, before any ROS."""
    from nav_msgs.msg import Odometry
    inbox = Inbox(ros_node, {'/auv/odometry': 'nav_msgs/msg/Odometry'})
    good = launcher.start('auv_bag', 'replay', name='replay_good', params_files=[
        _replay_parameters(tmp_path / 'good.yaml', bag=str(damaged['none']), rate=0.0,
                           start_delay=60.0, topics=['/auv/odometry'],
                           wait_for=['/auv/odometry:=2'])])
    open_gate(ros_node, inbox.subscriptions, '/auv/odometry', Odometry)
    ros_node.spin_until(lambda: good.poll() is not None and
                        len(inbox.got['/auv/odometry']) >= N, timeout=60.0)
    assert good.poll() == 0 and len(inbox.got['/auv/odometry']) == N
    inbox.got['/auv/odometry'].clear()
    bad = launcher.start('auv_bag', 'replay', name='replay_bad', params_files=[
        _replay_parameters(tmp_path / 'bad.yaml', bag=str(damaged['in_chunk']), rate=0.0,
                           start_delay=5.0, topics=['/auv/odometry'])])
    ros_node.spin_until(lambda: bad.poll() is not None, timeout=60.0)
    log = open(bad.log_path, encoding='utf-8').read()
    mcap = next(damaged['in_chunk'].glob('*.mcap'))
    assert bad.poll() == 2, log[-2000:]
    assert f'{mcap}: chunk {damaged["chunk"][0]} ' in log and 'fails its CRC check' in log
    # It refused before its first message (its own word), and nothing came.
    assert 'nothing was played' in log, log[-2000:]
    assert inbox.got['/auv/odometry'] == []
    cli = subprocess.run([sys.executable, '-m', 'auv_bag.replay', str(damaged['in_chunk'])],
                         capture_output=True, text=True, timeout=120)
    lines = cli.stderr.strip().splitlines()
    assert cli.returncode == 2 and len(lines) == 1, cli.stderr
    assert lines[0].startswith(f'replay: error: {mcap}: chunk ')
    assert 'nothing was played' in lines[0]
