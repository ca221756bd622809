"""The ROS-free part of playing a bag back (``python -m auv_bag.replay``): reading a bag
in log-time order, the schedule, topic selection, remapping, the QoS to offer. The node
is auv_bag.replay_node, the command line auv_bag.replay. See docs/recording.md.
"""

from dataclasses import dataclass

from mcap.reader import make_reader

from auv_bag import bag_schema
from auv_bag.bag_schema import QosProfile, parse_qos_profiles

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
    """The topics and messages of a bag's MCAP file, messages in log-time order.

    A file without a summary (its recorder was killed) or that cannot be indexed is read
    record by record (auv_bag.reindex.scan) up to its first damaged record; `lost`
    then says what stopped the reading (and `complete` is false). ValueError, one line
    naming the file, when nothing playable is in it (not an MCAP file, no channel)."""

    def __init__(self, bag):
        self.path = bag_schema.mcap_path(bag)
        self.lost = ''
        self._scanned = None
        try:
            with open(self.path, 'rb') as stream:
                summary = make_reader(stream).get_summary()
        except OSError as error:
            raise ValueError(f'{self.path}: cannot read: {error.strerror}') from None
        except Exception as error:  # noqa: BLE001 - mcap raises several kinds
            summary = None
            why = f'{type(error).__name__}: {error}'
        else:
            why = 'no summary'
        if summary is None:
            self._scan(why)
            return
        self.topics = {}
        for channel in summary.channels.values():
            schema = summary.schemas.get(channel.schema_id)
            if schema is None:
                raise ValueError(f'{self.path}: channel {channel.topic} has no schema')
            self.topics[channel.topic] = BagTopic(
                channel.topic, schema.name,
                tuple(parse_qos_profiles(channel.metadata.get('offered_qos_profiles', ''))))
        stats = summary.statistics
        self.message_count = stats.message_count if stats else None
        self.start_ns = stats.message_start_time if stats else None
        self.end_ns = stats.message_end_time if stats else None

    @property
    def complete(self):
        return not self.lost

    def _scan(self, why):
        from auv_bag.reindex import scan
        found = scan(self.path)
        self.topics = {}
        for channel in found.channels.values():
            schema = found.schemas.get(channel.schema_id)
            if schema is None:
                continue
            self.topics[channel.topic] = BagTopic(
                channel.topic, schema.name,
                tuple(parse_qos_profiles(channel.metadata.get('offered_qos_profiles', ''))))
        if not self.topics:
            raise ValueError(f'{self.path}: not a playable MCAP bag ({found.error or why}; '
                             f'no channel could be read)')
        keep = {cid for cid, c in found.channels.items() if c.topic in self.topics}
        messages = sorted((m for m in found.messages if m.channel_id in keep),
                          key=lambda m: m.log_time)
        self._scanned = [(found.channels[m.channel_id].topic, m.log_time, m.data)
                         for m in messages]
        self.message_count = len(self._scanned)
        self.start_ns = messages[0].log_time if messages else None
        self.end_ns = messages[-1].log_time if messages else None
        if found.complete and not found.error:
            return  # intact, only without a summary
        self.lost = (f'{self.path}: {why}, read record by record: {self.message_count} '
                     f'messages up to {"the end" if not found.error else found.error}; '
                     f'whatever followed is lost')

    def messages(self, topics=None):
        """(topic, log_time_ns, data) of the selected topics in log-time order (ties in
        the order they were written). A damaged record met on the way ends the
        iteration and is described in `lost`."""
        wanted = None if topics is None else set(topics)
        if self._scanned is not None:
            for item in self._scanned:
                if wanted is None or item[0] in wanted:
                    yield item
            return
        with open(self.path, 'rb') as stream:
            reader = make_reader(stream)
            try:
                for _schema, channel, message in reader.iter_messages(
                        topics=None if topics is None else list(topics), log_time_order=True):
                    yield channel.topic, message.log_time, message.data
            except Exception as error:  # noqa: BLE001 - damaged chunk: stop there
                self.lost = (f'{self.path}: stopped at a damaged record '
                             f'({type(error).__name__}: {error}); the rest is lost')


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


def check_parameters(p, source='replay'):
    """The replay's parameter ranges (node and scenario loader; the bag itself is checked
    when it is opened): ConfigError naming the key."""
    from auv_common.params import ConfigError
    try:
        parse_rate(p['rate'])
        parse_remaps(p['remap'] or [])
        parse_wait_for(p['wait_for'] or [])
    except ValueError as error:
        raise ConfigError(f'{source}: {error}') from None
    for name in ('start_delay', 'end_delay'):
        if not float(p[name]) >= 0.0:
            raise ConfigError(f'{source}: {name} must be >= 0 s, got {p[name]!r}')
    bad = [t for t in (p['topics'] or []) if not isinstance(t, str) or not t.startswith('/')]
    if bad:
        raise ConfigError(f'{source}: topics must be absolute names, got {bad}')
