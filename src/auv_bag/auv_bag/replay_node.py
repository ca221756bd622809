"""The replay node (``auv_bag replay``): publishes a bag's messages back onto the
graph with their recorded timing scaled by `rate`, as serialized bytes (no
deserialization), with the recorded QoS (latched topics transient local). With `clock`
it publishes /clock from the bag's log times, so nodes on use_sim_time follow the bag.
The command line is `auv_bag.replay`; see docs/recording.md.
"""

import signal
import sys
import time

import rclpy
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock

from auv_bag import playback
from auv_common import interfaces, ros_io
from auv_common.cli import node_help
from auv_common.graph_node import GraphNode
from auv_common.params import ConfigError, node_defaults

CLOCK_TOPIC = interfaces.CLOCK.name


def rclpy_qos(profile):
    """rclpy QoSProfile of a bag_schema.QosProfile (keep_last, reliability, durability)."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=max(1, int(profile.depth)),
        reliability=ReliabilityPolicy.RELIABLE if profile.reliability == 'reliable'
        else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if profile.durability == 'transient_local'
        else DurabilityPolicy.VOLATILE)


class SubscribersMissing(RuntimeError):
    """The subscribers that `wait_for` asks for did not match within start_delay."""


class DamagedWhilePlaying(RuntimeError):
    """A record of the bag was damaged when it came to be played (the file changed after
    it was checked): the playback stopped before it."""


PARAMETERS = playback.PARAMETERS


class Replay(GraphNode):
    """Plays one bag; `play()` returns the number of messages published (it stops early,
    between two messages, once `stop` is called: SIGINT / SIGTERM)."""

    PARAMETERS = PARAMETERS
    READ_ONLY = PARAMETERS.read_only()

    def __init__(self):
        super().__init__('replay', namespace='/')
        self.stopped = False
        p = self.parameter_values
        if not p['bag']:
            raise ConfigError('replay: parameter bag (the bag folder to play) is required')
        playback.check_parameters(p)
        try:
            self.rate = playback.parse_rate(p['rate'])
            self.remaps = playback.parse_remaps(p['remap'] or [])
            self.wait_for = playback.parse_wait_for(p['wait_for'] or [])
            self.reader = playback.BagReader(p['bag'])
            self.selected = playback.select_topics(self.reader.topics, p['topics'] or [])
        except ValueError as error:
            raise ConfigError(f'replay: {error}') from None
        self.publish_clock = bool(p['clock'])
        if self.publish_clock:
            self.selected = [t for t in self.selected if t != CLOCK_TOPIC]
        self.start_delay = float(p['start_delay'])
        self.end_delay = float(p['end_delay'])
        self.publishers_by_topic = {}
        for name in self.selected:
            topic = self.reader.topics[name]
            qos = rclpy_qos(playback.playback_profile(topic.offered_qos_profiles))
            self.publishers_by_topic[name] = self.create_publisher(
                ros_io.msg_class(topic.type), self.remaps.get(name, name), qos)
        self.clock_publisher = (self.create_publisher(Clock, CLOCK_TOPIC,
                                                      ros_io.qos_for(interfaces.CLOCK))
                                if self.publish_clock else None)
        published = {self.remaps.get(n, n): pub for n, pub in self.publishers_by_topic.items()}
        if self.clock_publisher is not None:
            published[CLOCK_TOPIC] = self.clock_publisher
        unknown = sorted(set(self.wait_for) - set(published))
        if unknown:
            raise ConfigError(f'replay: wait_for names topics it does not play: {unknown} '
                              f'(it plays {sorted(published)})')
        self.waited = {published[t]: (t, n) for t, n in self.wait_for.items()}
        self.get_logger().info(
            f'replaying {len(self.selected)} topics of {self.reader.path} at rate '
            f'{self.rate or "max"}{" with /clock" if self.publish_clock else ""}')
        if self.reader.unchecked:
            self.get_logger().warning(self.reader.unchecked)

    def _all_publishers(self):
        pubs = list(self.publishers_by_topic.values())
        if self.clock_publisher is not None:
            pubs.append(self.clock_publisher)
        return pubs

    SETTLE = 1.0  # wall s the subscriber counts must hold before playing

    def wait_for_subscribers(self):
        """Wait, up to start_delay, until every publisher has a subscriber and the
        counts have held for SETTLE seconds (several nodes may be discovering at once;
        a message sent before a subscriber matched is lost to it). With `wait_for`, wait
        for exactly those counts instead, and raise SubscribersMissing naming the topics
        short of them at the deadline."""
        deadline = time.monotonic() + self.start_delay
        if self.waited:
            while time.monotonic() < deadline and not self.stopped:
                if all(p.get_subscription_count() >= n for p, (_, n) in self.waited.items()):
                    return True
                time.sleep(0.02)
            short = [f'{t} has {p.get_subscription_count()} of {n}'
                     for p, (t, n) in self.waited.items() if p.get_subscription_count() < n]
            if short and not self.stopped:
                raise SubscribersMissing(
                    f'replay: subscribers missing after {self.start_delay} s: '
                    + ', '.join(short) + '; nothing was played')
            return True
        last, since = None, time.monotonic()
        while time.monotonic() < deadline and not self.stopped:
            counts = tuple(p.get_subscription_count() for p in self._all_publishers())
            if counts != last:
                last, since = counts, time.monotonic()
            elif all(c > 0 for c in counts) and time.monotonic() - since >= self.SETTLE:
                return True
            time.sleep(0.02)
        return False

    def play(self):
        """Publish every selected message at its due wall time; returns the count."""
        self.wait_for_subscribers()
        start_ns = None
        last_clock = None
        t0 = time.monotonic()
        count = 0
        since_ack = {}
        behind = set()   # topics whose reliable subscribers fell behind a rate max replay
        for topic, log_ns, data in self.reader.messages(self.selected):
            if self.stopped:
                self.get_logger().info(f'stopped after {count} messages')
                break
            if start_ns is None:
                start_ns = log_ns
            due = t0 + playback.wall_offset(log_ns, start_ns, self.rate)
            delay = due - time.monotonic()
            if delay > 0:
                time.sleep(delay)   # a signal ends the sleep; the loop then stops
            if self.clock_publisher is not None and (last_clock is None or log_ns > last_clock):
                self.clock_publisher.publish(Clock(clock=ros_io.ns_to_stamp(log_ns)))
                last_clock = log_ns
            publisher = self.publishers_by_topic[topic]
            publisher.publish(data)
            count += 1
            if self.rate == 0.0:
                # As fast as possible, but never faster than reliable subscribers take it.
                since_ack[topic] = since_ack.get(topic, 0) + 1
                if since_ack[topic] >= publisher.qos_profile.depth // 2 + 1:
                    if not publisher.wait_for_all_acked(Duration(seconds=1.0)):
                        behind.add(topic)   # played on: the history may overwrite
                    since_ack[topic] = 0
        deadline = time.monotonic() + self.end_delay
        unacked = [publisher.topic_name for publisher in self._all_publishers()
                   if not publisher.wait_for_all_acked(
                       Duration(seconds=max(0.0, deadline - time.monotonic())))]
        self.get_logger().info(f'replayed {count} messages in {time.monotonic() - t0:.2f} s')
        if unacked:
            # A reliable subscriber that has not acknowledged may not have everything
            # (it may have matched late, or be slow): say so rather than end silently.
            self.get_logger().warning(
                f'not acknowledged by every reliable subscriber within end_delay '
                f'{self.end_delay} s: {", ".join(sorted(unacked))}; they may have missed '
                f'messages')
        if behind:
            self.get_logger().warning(
                f'at rate max, a reliable subscriber of {", ".join(sorted(behind))} did not '
                f'acknowledge within 1 s; it may have missed messages (play at a rate)')
        if self.reader.lost:
            self.get_logger().warning(f'incomplete bag: {self.reader.lost}')
        if self.reader.damaged:
            raise DamagedWhilePlaying(f'replay: error: stopped after {count} messages: '
                                      f'{self.reader.damaged}')
        return count


def main(args=None):
    """Play the bag and exit 0; SIGINT / SIGTERM (once or twice) stop the playback between
    two messages, exit 0. A bad parameter or a bad or damaged bag exits 2 (nothing
    played), missing subscribers (wait_for) 3, a record found damaged while playing 4
    (what precedes it was played)."""
    node_help('replay', __doc__, 'auv_bag.replay_node', args, node_defaults)
    node = None
    stop = []   # a signal while the node is being made (its bag opened) counts too

    def on_signal(signum, _frame):
        stop.append(signum)
        if node is not None:
            node.stopped = True

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    ros_io.use_dds_profile()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    code = 0
    try:
        node = Replay()
        node.stopped = node.stopped or bool(stop)
        node.play()
    except ConfigError as error:
        print(error, file=sys.stderr, flush=True)
        code = 2
    except SubscribersMissing as error:
        print(error, file=sys.stderr, flush=True)
        code = 3
    except DamagedWhilePlaying as error:
        print(error, file=sys.stderr, flush=True)
        code = 4
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    if code:
        raise SystemExit(code)
    return 0


if __name__ == '__main__':
    main()
