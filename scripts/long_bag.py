"""Write a long synthetic bag from a short recorded one, to measure the bag checks
(python -m auv_bringup.verdict, the runner's) on a mission of hours.

    python scripts/long_bag.py SOURCE_BAG OUT_BAG --hours 24

SOURCE_BAG: a run recorded by the runner with `stop_at_path_end: false` and a duration of
at least CYCLE_FROM + 10 s (120 s, say). Its messages before CYCLE_FROM are written as
they are; those from CYCLE_FROM to the run's end are written again and again, each
time later by their span (log time and every message's leading stamp, header or
builtin Time, shifted), up to the duration asked; then the last instant and a final
status of each node (its instant counts set to the whole run's). The scenario's
runner.duration says the new duration, so the bag reads as a complete run of that
length: the same topics, rates, sizes and writer (auv_bag.bag_writer) as a real one.
"""

import argparse
import struct
import sys

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from auv_bag.bag_schema import mcap_path, parse_qos_profiles
from auv_bag.bag_writer import BagWriter, serialize
from auv_bag.reindex import scan
from auv_bringup.verdict import bag_content
from auv_common.ros_io import ns_to_stamp

CYCLE_FROM = 20.0   # s: the repeated span starts here (after the start-up's topics)
SECOND = 1_000_000_000


def shifted(data, shift_ns):
    """CDR bytes whose leading builtin_interfaces/Time (a Header's stamp, /clock, a
    ParameterEvent's stamp) is `shift_ns` later."""
    order = '<' if data[1] & 1 else '>'
    sec, nanosec = struct.unpack_from(order + 'iI', data, 4)
    total = sec * SECOND + nanosec + shift_ns
    return data[:4] + struct.pack(order + 'iI', *divmod(total, SECOND)) + data[12:]


def stamped(schema):
    """Whether a message of this ros2msg schema starts with a stamp."""
    first = next(line for line in schema.data.decode().splitlines()
                 if line.strip() and not line.startswith('#'))
    return first.split()[0] in ('std_msgs/Header', 'builtin_interfaces/Time')


def final_statuses(found, topics, end_ns, steps):
    """The last plant/status and /diagnostics of the source, as the run's end would send
    them: stamped `end_ns`, the plant's steps `steps`, each node's last instant and the
    plant's sim_time at the end."""
    last = {}
    for message in found.messages:
        topic = topics[message.channel_id][0]
        if topic.endswith('/plant/status'):
            last['status'] = message
        elif topic == '/diagnostics':
            msg = deserialize_message(message.data, DiagnosticArray)
            for status in msg.status:
                last[status.name] = message
    out = []
    for key, message in last.items():
        if key == 'status':
            msg = deserialize_message(message.data, JointState)
            msg.position[list(msg.name).index('steps')] = float(steps)
        else:
            msg = deserialize_message(message.data, DiagnosticArray)
            msg.status = [s for s in msg.status if s.name == key]
            for value in msg.status[0].values:
                if value.key == 'steps':
                    value.value = str(steps)
                elif value.key in ('last_instant_s', 'sim_time'):
                    value.value = f'{end_ns / SECOND:.3f}'
        msg.header.stamp = ns_to_stamp(end_ns)
        out.append((message.channel_id, serialize(msg)))
    return out


def with_duration(data, total_ns):
    """The CDR bytes of a recorded scenario (std_msgs/String) whose runner.duration is
    `total_ns`."""
    text = deserialize_message(data, String).data
    head, tail = text.split('runner:', 1)
    line = next(row for row in tail.splitlines() if row.strip().startswith('duration:'))
    tail = tail.replace(line, line.split('duration:')[0] + f'duration: {total_ns / SECOND:.1f}',
                        1)
    return serialize(String(data=head + 'runner:' + tail))


def span_plan(found, hours):
    """(start, end, span, cycles, total) of the repeated span, ns (cycles a count): from
    CYCLE_FROM to the source's last message, repeated to about `hours`."""
    end_ns = max(m.log_time for m in found.messages)
    start_ns = int(CYCLE_FROM * SECOND)
    span_ns = end_ns - start_ns
    total_ns = int(round(hours * 3600 * SECOND))
    cycles = max(1, round((total_ns - start_ns) / span_ns))
    return start_ns, end_ns, span_ns, cycles, start_ns + cycles * span_ns


class LongBag:
    """The bag written: the source's channels, its messages written shifted in time."""

    def __init__(self, found, out, total_ns):
        self.bag = BagWriter(out)
        self.total_ns = total_ns
        self.channels, self.topics = {}, {}
        for old_id, channel in sorted(found.channels.items()):
            schema = found.schemas[channel.schema_id]
            self.channels[old_id] = self.bag.add_topic(
                channel.topic, schema.name,
                parse_qos_profiles(channel.metadata.get('offered_qos_profiles', '')),
                definition=schema.data.decode(),
                type_hash=channel.metadata.get('topic_type_hash'))
            self.topics[old_id] = (channel.topic, stamped(schema))

    def write(self, message, shift_ns, data=None):
        """A source message `shift_ns` later (its stamp too; the scenario with the new
        duration), with `data` instead of its own when given."""
        topic, has_stamp = self.topics[message.channel_id]
        data = message.data if data is None else data
        if topic.endswith('/scenario'):
            data = with_duration(data, self.total_ns)
        elif has_stamp and shift_ns:
            data = shifted(data, shift_ns)
        self.bag.write(self.channels[message.channel_id], data, message.log_time + shift_ns)


def write_spans(out, found, start_ns, end_ns, span_ns, cycles):
    """The source's messages before `start_ns` once, then those of [start_ns, end_ns)
    `cycles` times, each cycle a span later."""
    repeated = [m for m in found.messages if start_ns <= m.log_time < end_ns]
    for message in found.messages:
        if message.log_time < start_ns:
            out.write(message, 0)
    for cycle in range(cycles):
        for message in repeated:
            out.write(message, cycle * span_ns)
        if cycle % 10 == 0:
            print(f'\r{cycle + 1} of {cycles} spans', end='', file=sys.stderr, flush=True)


def main(argv=None):
    parser = argparse.ArgumentParser(prog='python scripts/long_bag.py',
                                     description=' '.join(__doc__.split('\n\n')[0].split()))
    parser.add_argument('source', help='a short recorded bag folder')
    parser.add_argument('out', help='the bag folder to write (must not exist)')
    parser.add_argument('--hours', type=float, required=True, help='its duration, h')
    args = parser.parse_args(argv)
    found = scan(mcap_path(args.source))
    period_ns = int(round(bag_content(args.source).period * SECOND))
    start_ns, end_ns, span_ns, cycles, total_ns = span_plan(found, args.hours)
    out = LongBag(found, args.out, total_ns)
    write_spans(out, found, start_ns, end_ns, span_ns, cycles)
    last_shift = total_ns - end_ns
    statuses = {'/diagnostics', 'plant/status'}
    for message in found.messages:
        if message.log_time == end_ns and not any(
                out.topics[message.channel_id][0].endswith(s) for s in statuses):
            out.write(message, last_shift)
    for channel_id, data in final_statuses(found, out.topics, total_ns, total_ns // period_ns):
        out.bag.write(out.channels[channel_id], data, total_ns)
    metadata = out.bag.close()
    print(f'\n{args.out}: {metadata["message_count"]} messages, {total_ns / SECOND / 3600:.2f} h '
          f'({cycles} spans of {span_ns / SECOND:.0f} s)', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
