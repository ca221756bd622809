"""Write a rosbag2 bag (Jazzy, MCAP storage) from serialized CDR messages.

No rclpy here: the recorder hands over bytes as they came off the wire, tests and batch
runs hand over ``rclpy.serialization.serialize_message`` output. The bag is a folder
with one ``<name>_0.mcap`` (profile ros2, ros2msg schemas, cdr messages, compressed
chunks) and ``metadata.yaml`` written by `BagWriter.close`.
"""

import datetime
import os
import time

from mcap.writer import CompressionType, Writer

from auv_bag import bag_schema
from auv_bag.bag_schema import TopicRecord

COMPRESSIONS = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
                'none': CompressionType.NONE}
LIBRARY = 'auv_bag.bag_writer (mcap-python)'


def serialize(msg):
    """CDR bytes of an rclpy message as a publisher puts them on the wire.

    ``rclpy.serialization.serialize_message`` (rmw_fastrtps, Jazzy) may return up to 8
    bytes of uninitialized memory after the data; strict readers (the `rosbags` library)
    reject such messages. The wire never carries them, so they are cut here: the shortest
    4-byte-aligned prefix that still deserializes to the same message."""
    from rclpy.serialization import (  # noqa: PLC0415 (the writer is rclpy-free: reindex)
        deserialize_message, serialize_message)
    data = serialize_message(msg)
    cls = type(msg)
    best = data
    for cut in (4, 8):
        if len(data) - cut < 4:
            break
        try:
            if deserialize_message(data[:-cut], cls) != msg:
                break
        except Exception:  # noqa: BLE001 - too short: the bytes were data
            break
        best = data[:-cut]
    return best


def default_bag_name(now=None):
    """rosbag2's default folder name: rosbag2_YYYY_MM_DD-HH_MM_SS."""
    now = now or datetime.datetime.now()
    return now.strftime('rosbag2_%Y_%m_%d-%H_%M_%S')


class BagWriter:
    """An open bag: `add_topic` then `write` messages, `close` to finalize.

    chunk_size: uncompressed bytes per chunk; flush_period: wall seconds after which a
    partly filled chunk is written to disk anyway (None: only when full), so that a
    killed writer leaves every message older than that readable (see reindex).
    """

    def __init__(self, bag_dir, chunk_size=1 << 20, compression='zstd', flush_period=1.0):
        if compression not in COMPRESSIONS:
            raise ValueError(f'compression must be one of {sorted(COMPRESSIONS)}, '
                             f'got {compression!r}')
        if int(chunk_size) <= 0:
            raise ValueError(f'chunk_size must be > 0 bytes, got {chunk_size!r}')
        bag_dir = os.path.abspath(bag_dir)
        if os.path.exists(bag_dir):
            raise FileExistsError(f'bag folder {bag_dir} exists already')
        os.makedirs(bag_dir)
        self.bag_dir = bag_dir
        self.file_name = os.path.basename(bag_dir) + '_0.mcap'
        self.path = os.path.join(bag_dir, self.file_name)
        self._stream = open(self.path, 'wb')
        # Chunk and summary CRCs are on by default; the data section's CRC (over every
        # record outside the chunks too) is turned on, so that a reader can check all of
        # the file (auv_bag.mcap_records).
        self._writer = Writer(self._stream, chunk_size=int(chunk_size),
                              compression=COMPRESSIONS[compression], enable_data_crcs=True)
        self._writer.start(profile='ros2', library=LIBRARY)
        self._schemas = {}    # type -> schema id
        self._channels = {}   # topic -> channel id
        self.topics = {}      # topic -> TopicRecord
        self._counts = {}     # channel id -> messages
        self.message_count = 0
        self.start_ns = None
        self.end_ns = None
        self.flush_period = flush_period
        self._last_flush = time.monotonic()
        self._unflushed = 0
        self.closed = False
        self.mcap_finished = False   # summary and footer written, the file closed

    def add_topic(self, name, type_name, qos_profiles, definition=None, type_hash=None):
        """Declare a topic (once); qos_profiles: the publishers' `bag_schema.QosProfile`s.

        Returns the channel id to pass to `write`."""
        if name in self._channels:
            return self._channels[name]
        schema_id = self._schemas.get(type_name)
        if schema_id is None:
            text = definition if definition is not None else \
                bag_schema.full_definition(type_name)
            schema_id = self._writer.register_schema(
                name=type_name, encoding=bag_schema.SCHEMA_ENCODING, data=text.encode())
            self._schemas[type_name] = schema_id
        digest = type_hash if type_hash is not None else bag_schema.type_hash(type_name)
        profiles = list(qos_profiles)
        channel_id = self._writer.register_channel(
            topic=name, message_encoding=bag_schema.MESSAGE_ENCODING, schema_id=schema_id,
            metadata={'offered_qos_profiles': bag_schema.qos_profiles_yaml(profiles),
                      'topic_type_hash': digest})
        self._channels[name] = channel_id
        self._counts[channel_id] = 0
        self.topics[name] = TopicRecord(name, type_name, profiles, digest)
        return channel_id

    def channel(self, name):
        """The channel id of a declared topic (KeyError if not declared)."""
        return self._channels[name]

    def write(self, channel_id, data, log_time_ns, publish_time_ns=None):
        """Append one serialized message (bytes) on a channel at a log time (ns)."""
        log_time_ns = int(log_time_ns)
        self._writer.add_message(channel_id=channel_id, log_time=log_time_ns, data=data,
                                 publish_time=log_time_ns if publish_time_ns is None
                                 else int(publish_time_ns))
        self._counts[channel_id] += 1
        self.message_count += 1
        if self.start_ns is None or log_time_ns < self.start_ns:
            self.start_ns = log_time_ns
        if self.end_ns is None or log_time_ns > self.end_ns:
            self.end_ns = log_time_ns
        self._unflushed += 1

    def write_topic(self, name, data, log_time_ns, publish_time_ns=None):
        """`write` by topic name."""
        self.write(self._channels[name], data, log_time_ns, publish_time_ns)

    def maybe_flush(self, now=None):
        """Write the current partial chunk if flush_period has passed since the last flush."""
        if self.flush_period is None or not self._unflushed:
            return False
        now = time.monotonic() if now is None else now
        if now - self._last_flush < self.flush_period:
            return False
        self.flush()
        return True

    def flush(self):
        """Write the current partial chunk (compressed) and flush the file to the OS."""
        # mcap 1.6.0 (pinned) has no public call to end a chunk early.
        self._writer._Writer__finalize_chunk()
        self._stream.flush()
        self._last_flush = time.monotonic()
        self._unflushed = 0

    def metadata(self, custom_data=None):
        """The BagMetadata mapping of what has been written so far."""
        for name, record in self.topics.items():
            record.message_count = self._counts[self._channels[name]]
        return bag_schema.bag_metadata(self.file_name, list(self.topics.values()),
                                       self.start_ns or 0, self.end_ns or 0,
                                       self.message_count, custom_data)

    def close(self, custom_data=None):
        """Finalize: the 'rosbag2' metadata record, the MCAP summary and index, then
        metadata.yaml. Returns the metadata mapping. OSError when a write fails (a full
        disk, a file-size limit, a folder made immutable); `mcap_finished` then says
        whether the MCAP file itself was complete (only metadata.yaml missing)."""
        if self.closed:
            return self.metadata(custom_data)
        metadata = self.metadata(custom_data)
        if not self.mcap_finished:
            self._writer.add_metadata('rosbag2', {
                'serialized_metadata': bag_schema.serialized_metadata(metadata)})
            self._writer.finish()
            self._stream.close()
            self.mcap_finished = True
        bag_schema.write_metadata_file(self.bag_dir, metadata)
        self.closed = True
        return metadata

    def abandon(self):
        """After a failed write: close the file without writing anything more (what is
        buffered and not yet written is lost; what reached the file stays, readable up to
        the first incomplete record: auv_bag.reindex)."""
        self.closed = True
        try:
            self._stream.close()   # its buffer's flush fails again; the file is closed
        except OSError:
            pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
