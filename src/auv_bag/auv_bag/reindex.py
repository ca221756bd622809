"""Rebuild a bag's metadata.yaml from its .mcap alone: ``python -m auv_bag.reindex
BAG_DIR`` (what ``ros2 bag reindex`` does), for bags whose recorder was killed.

The MCAP file is read record by record up to the first damaged or missing record. If it
ends properly (summary and footer), only metadata.yaml is written. Otherwise the file is
rewritten with every message that could be read (schemas, channels and their metadata
kept; summary, index and the 'rosbag2' metadata record added) and the damaged original
is kept beside it as ``<name>.mcap.truncated``.

``--out NEW_FOLDER`` leaves BAG_DIR as it is and writes the repaired bag (a complete
MCAP and metadata.yaml) into NEW_FOLDER, created for it: for a bag on a full disk, a
read-only mount or in an immutable folder. A rewrite in place that fails (the disk
filled meanwhile) removes its partial file and leaves the bag as it was.
"""

import argparse
import itertools
import os
import shutil
import sys

from mcap.records import Channel, DataEnd, Footer, Message, Schema
from mcap.writer import CompressionType, Writer

from auv_bag import bag_schema
from auv_bag.bag_schema import TopicRecord
from auv_bag.bag_writer import LIBRARY
from auv_bag.mcap_records import McapDamage, records
from auv_common.files import check_regular


class Scan:
    """What a pass over an MCAP file found: schemas, channels, messages (in file order;
    only with keep, else none), each channel's message count, the first and last log
    time, whether the file ended properly, and what stopped the pass (`error`, '' if
    nothing; `damage`: the McapDamage, None if nothing)."""

    def __init__(self):
        self.schemas = {}
        self.channels = {}
        self.messages = []
        self.counts = {}      # channel id -> messages
        self.message_count = 0
        self.start_ns = None
        self.end_ns = None
        self.complete = False
        self.error = ''
        self.damage = None


def scan(path, keep=True):
    """Read every intact record of an MCAP file, every CRC checked (auv_bag.mcap_records);
    a damaged or truncated file stops at the first damaged record. keep false: the
    messages are counted, not kept (memory that does not grow with the file: reindex
    writes them in a second pass, `intact_messages`)."""
    result = Scan()
    saw_data_end = False
    try:
        for _offset, _chunk, record in records(path):
            if isinstance(record, Schema):
                result.schemas.setdefault(record.id, record)
            elif isinstance(record, Channel):
                result.channels.setdefault(record.id, record)
            elif isinstance(record, Message):
                if keep:
                    result.messages.append(record)
                result.counts[record.channel_id] = result.counts.get(record.channel_id, 0) + 1
                result.message_count += 1
                if result.start_ns is None or record.log_time < result.start_ns:
                    result.start_ns = record.log_time
                if result.end_ns is None or record.log_time > result.end_ns:
                    result.end_ns = record.log_time
            elif isinstance(record, DataEnd):
                saw_data_end = True
            elif isinstance(record, Footer):
                result.complete = saw_data_end
    except McapDamage as damage:
        # What was read before the damage stays.
        result.error, result.damage = damage.detail, damage
    return result


def intact_messages(path):
    """The messages of an MCAP file in file order, up to its first damaged record (the
    point where scan stops), read as they come."""
    try:
        for _offset, _chunk, record in records(path):
            if isinstance(record, Message):
                yield record
    except McapDamage:
        return


def topic_records(found):
    """TopicRecords (with message counts) of the channels of a Scan."""
    counts = found.counts
    records = []
    for channel_id, channel in sorted(found.channels.items()):
        schema = found.schemas.get(channel.schema_id)
        if schema is None:
            continue
        records.append(TopicRecord(
            channel.topic, schema.name,
            bag_schema.parse_qos_profiles(channel.metadata.get('offered_qos_profiles', '')),
            channel.metadata.get('topic_type_hash', ''), counts.get(channel_id, 0),
            channel.message_encoding))
    return records


def metadata_of(file_name, found):
    """The BagMetadata mapping of a Scan."""
    return bag_schema.bag_metadata(file_name, topic_records(found), found.start_ns or 0,
                                   found.end_ns or 0, found.message_count)


ROOM_MARGIN = 1 << 20   # bytes beyond the bag's own size a rewrite in place wants free


def room_for(bag_dir):
    """Why a rewrite in place of `bag_dir` should not be tried ('' if it may): the
    rewrite takes about the size of its .mcap again, and metadata.yaml some more, on a
    disk that may be the one that filled."""
    try:
        path = bag_schema.mcap_path(bag_dir)
        size = os.path.getsize(path)
        disk = os.statvfs(os.path.dirname(os.path.abspath(path)))
    except (OSError, ValueError):
        return ''   # reindex says what is wrong with the folder itself
    free = disk.f_bavail * disk.f_frsize
    if free < size + ROOM_MARGIN:
        return (f'{free} bytes free on its disk, {size + ROOM_MARGIN} wanted for a '
                f'rewrite of its {size} bytes')
    return ''


def rewrite(path, found, metadata, compression=CompressionType.ZSTD, target=None):
    """Write the Scan's schemas and channels and the intact messages of `path` (read
    again, as they come: the memory does not grow with the bag) as a complete MCAP at
    `target` (default `path` + '.reindex'); a write that fails removes the partial file."""
    tmp = target or path + '.reindex'
    try:
        _write_mcap(tmp, path, found, metadata, compression)
    except OSError:
        try:
            os.remove(tmp)
        except OSError:
            pass
        raise
    return tmp


def _write_mcap(tmp, path, found, metadata, compression):
    with open(tmp, 'wb') as stream:
        writer = Writer(stream, compression=compression, enable_data_crcs=True)
        writer.start(profile='ros2', library=LIBRARY)
        schema_ids, channel_ids = {}, {}
        for old_id, schema in sorted(found.schemas.items()):
            schema_ids[old_id] = writer.register_schema(schema.name, schema.encoding,
                                                        schema.data)
        for old_id, channel in sorted(found.channels.items()):
            if channel.schema_id not in schema_ids:
                continue
            channel_ids[old_id] = writer.register_channel(
                channel.topic, channel.message_encoding, schema_ids[channel.schema_id],
                dict(channel.metadata))
        # No more than the first pass counted (the file may have grown since).
        for message in itertools.islice(intact_messages(path), found.message_count):
            if message.channel_id in channel_ids:
                writer.add_message(channel_ids[message.channel_id], message.log_time,
                                   message.data, message.publish_time, message.sequence)
        writer.add_metadata('rosbag2',
                            {'serialized_metadata': bag_schema.serialized_metadata(metadata)})
        writer.finish()


def reindex(bag_dir, out_dir=None):
    """Rebuild <bag_dir>/metadata.yaml (and a readable .mcap if it was truncated); with
    `out_dir`, a new folder (it must not exist), write the repaired bag there (its MCAP
    always rewritten) and leave `bag_dir` untouched.

    Returns (metadata, rewritten: bool, scan)."""
    path = bag_schema.mcap_path(bag_dir)
    bag_dir = os.path.dirname(os.path.abspath(path))
    metadata_path = os.path.join(bag_dir, 'metadata.yaml')
    if out_dir is None and os.path.lexists(metadata_path):
        check_regular(metadata_path)   # a FIFO or a device there is not ours to replace
    if out_dir is not None and os.path.lexists(out_dir):
        raise ValueError(f'--out {out_dir}: exists already (a new folder is made for the '
                         f'repaired bag)')
    found = scan(path, keep=False)
    if not found.channels and not found.message_count and found.error:
        raise ValueError(f'{path}: nothing readable ({found.error})')
    file_name = os.path.basename(path)
    metadata = metadata_of(file_name, found)
    if out_dir is not None:
        os.makedirs(out_dir)
        try:
            rewrite(path, found, metadata, target=os.path.join(out_dir, file_name))
            bag_schema.write_metadata_file(out_dir, metadata)
        except OSError:
            shutil.rmtree(out_dir, ignore_errors=True)   # the folder was made for it
            raise
        return metadata, True, found
    rewritten = not found.complete
    if rewritten:
        tmp = rewrite(path, found, metadata)
        os.replace(path, path + '.truncated')
        os.replace(tmp, path)
    bag_schema.write_metadata_file(bag_dir, metadata)
    return metadata, rewritten, found


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog='python -m auv_bag.reindex',
        description='Rebuild metadata.yaml (and a readable MCAP if truncated) of a bag.')
    parser.add_argument('bag_dir', help='the bag folder (holding one .mcap file)')
    parser.add_argument('--out', metavar='NEW_FOLDER',
                        help='write the repaired bag into this new folder and leave BAG_DIR '
                             'as it is (a bag on a full disk, a read-only mount, an '
                             'immutable folder)')
    args = parser.parse_args(argv)
    try:
        metadata, rewritten, found = reindex(args.bag_dir, args.out)
    except ValueError as error:   # not a bag it can read (nothing written)
        print(f'reindex: {error}', file=sys.stderr)
        return 2
    except OSError as error:
        print(f'reindex: {error}', file=sys.stderr)
        return 1
    topics = len(metadata['topics_with_message_count'])
    where = f' into {args.out}' if args.out else ''
    print(f'{args.bag_dir}: {metadata["message_count"]} messages on {topics} topics'
          + (f'; MCAP rewritten{where} (original ended with '
             f'{found.error or ("a summary" if found.complete else "no summary")})'
             if rewritten else ''))
    return 0


if __name__ == '__main__':
    sys.exit(main())
