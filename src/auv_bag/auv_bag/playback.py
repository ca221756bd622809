"""The ROS-free part of playing a bag back (``python -m auv_bag.replay``): reading a bag
(MCAP, split MCAP or SQLite3; damaged files refused) in log-time order, the schedule,
topic selection, remapping, the QoS to offer. The node is auv_bag.replay_node, the
command line auv_bag.replay. See docs/recording.md.
"""

import glob
import heapq
import os
from dataclasses import dataclass

from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Message
from mcap.records import Schema as McapSchema

from auv_bag import bag_schema, mcap_records
from auv_bag.bag_schema import QosProfile, parse_qos_profiles
from auv_common.params import ConfigError
from auv_common.schema import ANY, BOOL, FLOAT, STR, Schema, Spec

# rosbag2 offers its default history on playback when the recorded one is not usable
# (publishers report history 'unknown', depth 0): keep_last with this depth.
DEFAULT_DEPTH = 100


@dataclass(frozen=True)
class BagTopic:
    """A recorded topic: name, type and the QoS profiles its publishers offered."""

    name: str
    type: str
    offered_qos_profiles: tuple


class BagReader:
    """The topics and messages of a bag, messages in log-time order, in the storages that
    rosbag2 Jazzy writes and `rosbags` reads: a folder with metadata.yaml listing one or
    several (split) MCAP files, or SQLite3 (.db3) files; a folder without metadata.yaml
    (its recorder was killed) with one .mcap file; or an .mcap file.

    MCAP files are read with the `mcap` library, checked record by record first
    (auv_bag.mcap_records: every chunk's CRC, the data section's and the summary's): a
    damaged file refuses the whole bag (ValueError naming the file, the chunk and its
    offset; nothing is played). A file cut short (no footer: a killed recorder, a
    truncated copy) plays what precedes the cut; `lost` says what was lost (and
    `complete` is false). The messages of split files are merged by log time. SQLite3
    bags are read with `rosbags` (rosbags.rosbag2.Reader); they carry no checksums.
    `unchecked` names the MCAP files with chunks written without a CRC (0: rosbags'
    writer), which could not be checked.
    Either way the messages are the serialized CDR bytes as stored. ValueError, one line
    naming the bag or file, for anything not playable."""

    def __init__(self, bag):
        storage, files, folder = locate(bag)
        self.path = files[0] if len(files) == 1 else folder
        self.damaged = ''   # a damaged record met while playing (the file changed)
        if storage == 'sqlite3':
            self._parts = [_RosbagsBag(folder, files)]
        else:
            self._parts = [_McapFile(f) for f in files]
        self.topics = {}
        for part in self._parts:
            for name, topic in part.topics.items():
                known = self.topics.setdefault(name, topic)
                if known.type != topic.type:
                    raise ValueError(f'{folder}: topic {name} is {known.type} in one file '
                                     f'and {topic.type} in {part.path}')
        self.lost = '; '.join(part.lost for part in self._parts if part.lost)
        # What could not be checked (MCAP chunks written without a CRC; SQLite3 files).
        self.unchecked = '; '.join(part.unchecked for part in self._parts if part.unchecked)
        counts = [part.message_count for part in self._parts]
        self.message_count = None if None in counts else sum(counts)

    @property
    def complete(self):
        return not self.lost

    def messages(self, topics=None):
        """(topic, log_time_ns, data) of the selected topics in log-time order (ties in
        the order they were written, the files in their listed order). A damaged record
        met on the way (the file changed since it was checked) ends the iteration; it is
        described in `damaged`."""
        wanted = None if topics is None else set(topics)
        streams = [part.messages(wanted) for part in self._parts]
        try:
            if len(streams) == 1:
                yield from streams[0]
            else:
                yield from heapq.merge(*streams, key=lambda item: item[1])
        finally:
            self.damaged = '; '.join(part.damaged for part in self._parts if part.damaged)


def locate(bag):
    """(storage identifier, [files], folder) of the bag at `bag` (a folder or an .mcap
    file); ValueError naming it when there is none."""
    bag = str(bag)
    if os.path.isfile(bag):
        if bag.endswith('.db3'):
            raise ValueError(f'{bag}: an SQLite3 file is played from its bag folder (the '
                             f'folder with metadata.yaml): give the folder')
        return bag_schema.STORAGE_IDENTIFIER, [bag], os.path.dirname(bag)
    if not os.path.isdir(bag):
        raise ValueError(f'no bag at {bag!r}')
    metadata = bag_schema.read_metadata(bag)
    if metadata is None:
        if glob.glob(os.path.join(bag, '*.db3')):
            raise ValueError(f'{bag}: SQLite3 files but no metadata.yaml: not a complete '
                             f'rosbag2 bag')
        return bag_schema.STORAGE_IDENTIFIER, [bag_schema.mcap_path(bag)], bag
    storage, files = bag_schema.listed_files(bag, metadata)
    return storage, files, bag


def _topic(name, type_name, qos_profiles):
    return BagTopic(name, type_name, tuple(qos_profiles))


def _summary(path):
    """The MCAP file's summary, None when it has none that reads (the check says why)."""
    try:
        with open(path, 'rb') as stream:
            return make_reader(stream).get_summary()
    except OSError as error:
        raise ValueError(f'{path}: cannot read: {error.strerror}') from None
    except Exception:  # noqa: BLE001 - mcap raises several kinds; the check says why
        return None


@dataclass
class _Records:
    """What a record-by-record read of an MCAP file found (see _read_records)."""

    schemas: dict
    channels: dict
    damage: object = None      # the McapDamage that stopped the read, None: none
    count: int = 0             # messages
    chunks: int = 0
    without_crc: int = 0       # chunks written without a CRC


def _read_records(path, kept):
    """Every record of the MCAP file at `path`, checked (mcap_records): its schemas,
    channels, messages counted (and appended to `kept` as (channel id, log time, data)
    when it is a list), chunks and chunks without a CRC."""
    found = _Records({}, {})
    try:
        for _offset, _chunk, record in mcap_records.records(path):
            if isinstance(record, Chunk):
                found.chunks += 1
                found.without_crc += record.uncompressed_crc == 0
            elif isinstance(record, McapSchema):
                found.schemas.setdefault(record.id, record)
            elif isinstance(record, Channel):
                found.channels.setdefault(record.id, record)
            elif isinstance(record, Message):
                found.count += 1
                if kept is not None:
                    kept.append((record.channel_id, record.log_time, record.data))
    except mcap_records.McapDamage as error:
        found.damage = error
    except OSError as error:
        raise ValueError(f'{path}: cannot read: {error.strerror}') from None
    return found


class _McapFile:
    """One MCAP file, checked record by record when opened (see BagReader)."""

    def __init__(self, path):
        self.path = path
        self.lost = ''
        self.unchecked = ''
        self.damaged = ''
        summary = _summary(path)
        # Without a chunk index the messages are kept from the check, to be sorted.
        self._kept = [] if summary is None or not summary.chunk_indexes else None
        found = _read_records(path, self._kept)
        damage, count = found.damage, found.count
        self.topics = {}
        self._topic_of = {}
        for cid, channel in found.channels.items():
            schema = found.schemas.get(channel.schema_id)
            if schema is None:
                continue
            self._topic_of[cid] = channel.topic
            self.topics[channel.topic] = _topic(
                channel.topic, schema.name,
                parse_qos_profiles(channel.metadata.get('offered_qos_profiles', '')))
        if not self.topics:
            raise ValueError(f'{path}: not a playable MCAP bag '
                             f'({damage.detail if damage else "no channel"}; '
                             f'no channel could be read)')
        if damage is not None and not damage.cut:
            raise ValueError(f'{damage}; the bag is damaged: nothing was played '
                             f'(nothing altered is ever played)')
        stats = summary.statistics if summary is not None and damage is None else None
        if stats is not None and stats.message_count != count:
            raise ValueError(f'{path}: {count} messages readable but its statistics '
                             f'announce {stats.message_count}: the bag is damaged: nothing '
                             f'was played (nothing altered is ever played)')
        if found.without_crc:
            self.unchecked = (f'{path}: {found.without_crc} of {found.chunks} chunks were '
                              f'written without a CRC: their data could not be checked')
        self.message_count = count
        if self._kept is not None:
            self._kept.sort(key=lambda item: item[1])    # stable: ties in file order
        if damage is not None:
            self.lost = (f'{path}: no summary, read record by record: {count} messages up '
                         f'to {damage.detail}; whatever followed is lost')

    def messages(self, wanted):
        if self._kept is not None:
            for cid, log_time, data in self._kept:
                topic = self._topic_of.get(cid)
                if topic is not None and (wanted is None or topic in wanted):
                    yield topic, log_time, data
            return
        with open(self.path, 'rb') as stream:
            reader = make_reader(stream, validate_crcs=True)
            try:
                for _schema, channel, message in reader.iter_messages(
                        topics=None if wanted is None else sorted(wanted),
                        log_time_order=True):
                    yield channel.topic, message.log_time, message.data
            except Exception as error:  # noqa: BLE001 - changed since checked: stop there
                self.damaged = (f'{self.path}: a damaged record met while playing '
                                f'({type(error).__name__}: {error}); the rest was not '
                                f'played')


class _RosbagsBag:
    """An SQLite3 bag (all its files), read with rosbags.rosbag2.Reader."""

    def __init__(self, folder, files):
        from rosbags.rosbag2 import Reader  # noqa: PLC0415 (rosbags: slow import, SQLite3 only)
        self.path = folder
        self.lost = ''
        self.unchecked = ''       # SQLite3 has no checksums to check: said in the docs
        self.damaged = ''
        try:
            with Reader(folder) as reader:
                connections = list(reader.connections)
                self.message_count = reader.message_count
        except Exception as error:  # noqa: BLE001 - rosbags raises several kinds
            raise ValueError(f'{folder}: rosbags cannot open the bag '
                             f'({type(error).__name__}: {error})') from None
        self.topics = {}
        for conn in connections:
            qos = getattr(conn.ext, 'offered_qos_profiles', None) or []
            self.topics.setdefault(conn.topic, _topic(conn.topic, conn.msgtype,
                                                      [rosbags_qos(q) for q in qos]))
        if not self.topics:
            raise ValueError(f'{folder}: not a playable bag (no topic in {files})')

    def messages(self, wanted):
        from rosbags.rosbag2 import Reader  # noqa: PLC0415 (rosbags: slow import, SQLite3 only)
        try:
            with Reader(self.path) as reader:
                connections = [c for c in reader.connections
                               if wanted is None or c.topic in wanted]
                if not connections:
                    return
                for conn, log_time, data in reader.messages(connections):
                    yield conn.topic, log_time, bytes(data)
        except Exception as error:  # noqa: BLE001 - a malformed database file
            self.damaged = (f'{self.path}: unreadable while playing '
                            f'({type(error).__name__}: {error}); the rest was not played')


def rosbags_qos(qos):
    """Our QosProfile of a rosbags.interfaces.Qos (its enums are rmw's numbers)."""
    def duration(t):
        return {'sec': int(t.sec), 'nsec': int(t.nsec)}
    return QosProfile.from_dict({
        'history': qos.history.value, 'depth': qos.depth,
        'reliability': qos.reliability.value, 'durability': qos.durability.value,
        'deadline': duration(qos.deadline), 'lifespan': duration(qos.lifespan),
        'liveliness': qos.liveliness.value,
        'liveliness_lease_duration': duration(qos.liveliness_lease_duration),
        'avoid_ros_namespace_conventions': qos.avoid_ros_namespace_conventions})


# --- Options ---
def parse_rate(value):
    """Rate factor: a number >= 0, or 'max' (= 0: as fast as possible, order kept)."""
    if isinstance(value, str) and value.strip().lower() == 'max':
        return 0.0
    try:
        rate = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"rate must be a number >= 0 or 'max', got {value!r}") from None
    if not rate >= 0.0 or rate == float('inf'):
        raise ValueError(f"rate must be a number >= 0 or 'max', got {value!r}")
    return rate


def parse_remaps(items):
    """{from: to} of 'from:=to' items (absolute topic names)."""
    remaps = {}
    for item in items or ():
        source, sep, target = str(item).partition(':=')
        if not sep or not source.startswith('/') or not target.startswith('/'):
            raise ValueError(f"remap must be '/from:=/to' with absolute names, got {item!r}")
        remaps[source] = target
    return remaps


def parse_wait_for(items):
    """{topic: count} of 'topic:=N' items (absolute topic names, N >= 1)."""
    wanted = {}
    for item in items or ():
        topic, sep, count = str(item).partition(':=')
        try:
            n = int(count)
        except ValueError:
            n = 0
        if not sep or not topic.startswith('/') or n < 1:
            raise ValueError(f"wait_for must be '/topic:=N' with an absolute name and "
                             f"N >= 1, got {item!r}")
        wanted[topic] = n
    return wanted


def select_topics(available, wanted):
    """The recorded topic names to play: all when `wanted` is empty; ValueError naming
    the wanted topics the bag does not have."""
    if not wanted:
        return sorted(available)
    missing = [t for t in wanted if t not in available]
    if missing:
        raise ValueError(f'topics not in the bag: {missing} (it has {sorted(available)})')
    return sorted(set(wanted))


def playback_profile(offered):
    """The QosProfile to publish with, from the profiles recorded for a topic: their
    reliability and durability (what matching depends on), keep_last with the recorded
    depth when usable, else DEFAULT_DEPTH (1 for transient local)."""
    if not offered:
        return QosProfile(depth=DEFAULT_DEPTH)
    first = offered[0]
    reliability = 'reliable' if all(p.reliability == 'reliable' for p in offered) \
        else 'best_effort'
    latched = all(p.durability == 'transient_local' for p in offered)
    depth = first.depth if first.history == 'keep_last' and first.depth > 0 else \
        (1 if latched else DEFAULT_DEPTH)
    return QosProfile(history='keep_last', depth=depth, reliability=reliability,
                      durability='transient_local' if latched else 'volatile')


def wall_offset(log_ns, start_ns, rate):
    """Wall seconds after the start at which a message of log time `log_ns` is due; 0 for
    rate 0 (as fast as possible)."""
    if rate == 0.0:
        return 0.0
    return (log_ns - start_ns) * 1e-9 / rate


_RESTART = 'the playback is set up at start; restart the replay'


def _spec(description, unit='', kind=ANY, **bounds):
    """A replay parameter's Spec: read-only (the playback is set up at start)."""
    return Spec(description, unit, kind=kind, read_only=_RESTART, **bounds)


# The replay node's parameters (auv_bag.replay_node declares them).
PARAMETERS = Schema({
    'bag': _spec('the bag folder (or its .mcap file) to play', kind=STR),
    'rate': _spec("speed factor over the recorded timing; 0 or 'max': as fast as possible"),
    'topics': _spec('full topic names to play; empty: every topic of the bag'),
    'remap': _spec("remappings '/from:=/to' of recorded topic names"),
    'clock': _spec('publish /clock from the log times (and drop the recorded /clock)',
                   kind=BOOL),
    'start_delay': _spec('wall time to wait at most for subscribers to match before '
                         'playing', 's', FLOAT, low=0.0),
    'wait_for': _spec("subscriber counts '/topic:=N' that must match before playing"),
    'end_delay': _spec('wall time to wait at most for subscribers to acknowledge at the end',
                       's', FLOAT, low=0.0),
})


def check_parameters(p, source='replay'):
    """Every start-up check of the replay's parameters (the node and the scenario loader;
    the bag itself is checked when it is opened): ConfigError naming the key. Nothing
    else to return: the bag is opened by the node."""
    PARAMETERS.check(p, source)
    try:
        parse_rate(p['rate'])
        parse_remaps(p['remap'] or [])
        parse_wait_for(p['wait_for'] or [])
    except ValueError as error:
        raise ConfigError(f'{source}: {error}') from None
    bad = [t for t in (p['topics'] or []) if not isinstance(t, str) or not t.startswith('/')]
    if bad:
        raise ConfigError(f'{source}: topics must be absolute names, got {bad}')
