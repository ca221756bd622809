"""The bag writer: bags that an independent reader (`rosbags`) opens, with the schema,
QoS, type-hash, compression and metadata.yaml layout of rosbag2 Jazzy; the rules of the
message definitions; bad input; and the write rate of a whole run (printed)."""


import pytest
import yaml
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap.records import Chunk
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from auv_bag import bag_schema
from auv_bag.bag_schema import QosProfile
from auv_bag.bag_writer import BagWriter, serialize

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
RELIABLE = QosProfile(depth=100)
LATCHED = QosProfile(depth=1, durability='transient_local')


def make_bag(bag_dir, steps=200):
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Path
    from sensor_msgs.msg import JointState
    with BagWriter(str(bag_dir), chunk_size=4096) as bag:
        path = bag.add_topic('/auv/path', 'nav_msgs/msg/Path', [LATCHED])
        joints = bag.add_topic('/auv/actuator_cmd', 'sensor_msgs/msg/JointState', [RELIABLE])
        wrench = bag.add_topic('/auv/wrench_cmd', 'geometry_msgs/msg/WrenchStamped', [RELIABLE])
        msg = Path()
        msg.header.frame_id = 'world_ned'
        bag.write(path, serialize(msg), 0)
        for k in range(steps):
            t = k * 100_000_000
            bag.write(joints, serialize(JointState(name=['propeller'],
                                                           velocity=[float(k)])), t)
            w = WrenchStamped()
            w.wrench.torque.y = -0.5 * k
            bag.write(wrench, serialize(w), t)
    return bag


def test_rosbags_reads_every_message_back(tmp_path):
    make_bag(tmp_path / 'bag')
    with Reader(tmp_path / 'bag') as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts == {'/auv/path': 1, '/auv/actuator_cmd': 200, '/auv/wrench_cmd': 200}
        assert reader.message_count == 401
        assert reader.duration == 199 * 100_000_000 + 1  # rosbags adds 1 ns
        seen = {'/auv/actuator_cmd': [], '/auv/wrench_cmd': []}
        for con, log_ns, raw in reader.messages():
            msg = TYPESTORE.deserialize_cdr(raw, con.msgtype)
            if con.topic == '/auv/actuator_cmd':
                seen[con.topic].append((log_ns, msg.velocity[0]))
            elif con.topic == '/auv/wrench_cmd':
                seen[con.topic].append((log_ns, msg.wrench.torque.y))
            else:
                assert msg.header.frame_id == 'world_ned'
        assert seen['/auv/actuator_cmd'] == [(k * 100_000_000, float(k)) for k in range(200)]
        assert seen['/auv/wrench_cmd'] == [(k * 100_000_000, -0.5 * k) for k in range(200)]
        qos = {c.topic: c.ext.offered_qos_profiles[0] for c in reader.connections}
        assert qos['/auv/path'].durability.name == 'TRANSIENT_LOCAL'
        assert qos['/auv/wrench_cmd'].depth == 100


def test_mcap_is_rosbag2_jazzy_shaped(tmp_path):
    bag = make_bag(tmp_path / 'bag')
    with open(bag.path, 'rb') as stream:
        reader = make_reader(stream)
        header = reader.get_header()
        summary = reader.get_summary()
        assert header.profile == 'ros2'
        schemas = {s.name: s for s in summary.schemas.values()}
        assert set(schemas) == {'nav_msgs/msg/Path', 'sensor_msgs/msg/JointState',
                                'geometry_msgs/msg/WrenchStamped'}
        assert all(s.encoding == 'ros2msg' for s in schemas.values())
        text = schemas['nav_msgs/msg/Path'].data.decode()
        # Root, then dependencies each once after 80 '=' and 'MSG: pkg/Type'.
        assert text.startswith(bag_schema.msg_text('nav_msgs/msg/Path'))
        for dep in ('std_msgs/Header', 'geometry_msgs/PoseStamped', 'geometry_msgs/Pose',
                    'builtin_interfaces/Time', 'geometry_msgs/Point'):
            assert text.count('=' * 80 + '\nMSG: ' + dep + '\n') == 1, dep
        for channel in summary.channels.values():
            assert channel.message_encoding == 'cdr'
            type_name = summary.schemas[channel.schema_id].name
            assert channel.metadata['topic_type_hash'] == bag_schema.type_hash(type_name)
            profiles = yaml.safe_load(channel.metadata['offered_qos_profiles'])
            assert profiles[0]['history'] == 'keep_last'
            assert profiles[0]['deadline'] == {'sec': 9223372036, 'nsec': 854775807}
        metadata_index = [m.name for m in summary.metadata_indexes]
        assert metadata_index == ['rosbag2']
        assert summary.statistics.message_count == 401
    with open(bag.path, 'rb') as stream:
        chunks = [r for r in StreamReader(stream, emit_chunks=True).records
                  if isinstance(r, Chunk)]
    assert len(chunks) > 1 and all(c.compression == 'zstd' for c in chunks)


def test_metadata_yaml_fields(tmp_path):
    make_bag(tmp_path / 'bag')
    info = yaml.safe_load((tmp_path / 'bag' / 'metadata.yaml').read_text())
    meta = info['rosbag2_bagfile_information']
    assert meta['version'] == 9 and meta['storage_identifier'] == 'mcap'
    assert meta['relative_file_paths'] == ['bag_0.mcap']
    assert meta['duration'] == {'nanoseconds': 199 * 100_000_000}
    assert meta['starting_time'] == {'nanoseconds_since_epoch': 0}
    assert meta['message_count'] == 401
    assert meta['compression_format'] == '' and meta['compression_mode'] == ''
    assert meta['files'][0]['message_count'] == 401 and meta['ros_distro'] == 'jazzy'
    topics = {t['topic_metadata']['name']: t for t in meta['topics_with_message_count']}
    wrench = topics['/auv/wrench_cmd']
    assert wrench['message_count'] == 200
    assert wrench['topic_metadata']['serialization_format'] == 'cdr'
    assert wrench['topic_metadata']['type_description_hash'] == \
        bag_schema.type_hash('geometry_msgs/msg/WrenchStamped')
    # metadata.yaml and the channel carry the same QoS (rosbags matches them).
    with open(tmp_path / 'bag' / 'bag_0.mcap', 'rb') as stream:
        summary = make_reader(stream).get_summary()
    channel = next(c for c in summary.channels.values() if c.topic == '/auv/wrench_cmd')
    assert yaml.safe_load(channel.metadata['offered_qos_profiles']) == \
        wrench['topic_metadata']['offered_qos_profiles']


def test_serialize_drops_what_rclpy_appends_after_the_data():
    """The wire bytes (as the recorder gets them) have no trailing junk; rclpy's
    serialize_message may have; `serialize` gives what rosbags accepts, same values."""
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    msg = JointState(name=['propeller', 'stern_plane', 'rudder'], position=[0.0, 1.0, 2.0],
                     velocity=[1.0, 2.0, 3.0])
    raw = serialize_message(msg)
    data = serialize(msg)
    assert len(data) % 4 == 0 and len(data) <= len(raw) and raw.startswith(data)
    back = TYPESTORE.deserialize_cdr(data, 'sensor_msgs/msg/JointState')
    assert list(back.velocity) == [1.0, 2.0, 3.0] and list(back.name) == msg.name


def test_definitions_and_bad_input(tmp_path):
    assert bag_schema.msg_dependencies('std_msgs/Header header\nPose[] poses\nfloat64 x\n'
                                       '# Twist comment\nstring<=8 s\n', 'geometry_msgs') == \
        ['geometry_msgs/Pose', 'std_msgs/Header']
    with pytest.raises(bag_schema.SchemaError, match='no_such_msgs/msg/Thing'):
        bag_schema.full_definition('no_such_msgs/msg/Thing')
    with pytest.raises(bag_schema.SchemaError, match='not a message type'):
        bag_schema.type_hash('Odometry')
    with pytest.raises(ValueError, match='compression'):
        BagWriter(str(tmp_path / 'x'), compression='gzip')
    BagWriter(str(tmp_path / 'y')).close()
    with pytest.raises(FileExistsError, match='exists already'):
        BagWriter(str(tmp_path / 'y'))
    profile = QosProfile(history='unknown', depth=0, deadline=(1, 5))
    assert bag_schema.parse_qos_profiles(bag_schema.qos_profiles_yaml([profile])) == [profile]


def test_a_whole_run_reads_back_complete_and_in_order(tmp_path):
    """~3500 steps x 15 topics (a 350 s run, several chunks): every message comes back,
    each topic's 3500 in time order (the writer's speed is make bench's, not a test's)."""
    from nav_msgs.msg import Odometry
    odom = serialize(Odometry())
    with BagWriter(str(tmp_path / 'big')) as bag:
        channels = [bag.add_topic(f'/auv/t{i}', 'nav_msgs/msg/Odometry', [RELIABLE])
                    for i in range(15)]
        for k in range(3500):
            for channel in channels:
                bag.write(channel, odom, k * 100_000_000)
    with Reader(tmp_path / 'big') as reader:
        assert reader.message_count == 52500
        times = {}
        for connection, t, raw in reader.messages():
            assert raw == odom
            times.setdefault(connection.topic, []).append(t)
    assert sorted(times) == sorted(f'/auv/t{i}' for i in range(15))
    assert all(v == [k * 100_000_000 for k in range(3500)] for v in times.values())
