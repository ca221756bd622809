"""The verdict of a run: did it happen as configured? (docs/faults.md, "The verdict")

Made only of what the nodes publish, so it holds for any graph (the runner's, one
started by the launch file or by hand): the last status of each node on /diagnostics
(the plant's missed deadlines, instants held up and refused commands, the refused inputs
of path, guidance and autopilot, the autopilot's safe commands, the path node's envelope
and end) and, for a recorded run, the bag's own record of the plant's instants and of how
far the run got.
`reasons` is pure: a list of one-line reasons why the run is degraded, empty for a run
that happened as configured; `incompleteness` is pure too: why the bag ends before the
end its scenario asked for (the duration, the path's end), or where a run that asked
for no end was stopped; '' when it reached its end.

    python -m auv_bringup.verdict BAG_DIR

judges a recorded run from its bag alone (/diagnostics and the scenario as recorded),
reading it in one pass of bounded memory: prints ``complete``, ``incomplete: <why>``
(with ``; degraded: <reasons>`` when it is both) or ``degraded: <reasons>`` and exits 0,
`INCOMPLETE_EXIT` or `DEGRADED_EXIT` (incomplete wins).
"""

import argparse
import glob
import os
import sys
import time
from dataclasses import dataclass, field

import yaml
from mcap.records import Channel, Message, Schema

from auv_bag.bag_reader import scenario_section
from auv_bag.bag_schema import mcap_path, read_metadata
from auv_bag.instants import InstantBitmap, InstantGrid
from auv_bag.mcap_records import McapDamage, records
from auv_common import interfaces
from auv_common.cdr import clock_ns
from auv_common.cli import bag_hint, description
from auv_common.files import FileProblem, check_regular
from auv_common.interfaces import full_name
from auv_common.params import node_defaults
from auv_common.ros_io import seconds_to_ns

# Exit code of a run (the runner, `make run`, the CLI above) that ended as planned
# but is degraded; 0 is a run that happened as configured, 1 a run that failed (a node
# died, a stall, an interruption), 2 a configuration error.
DEGRADED_EXIT = 3
# Exit code of a recorded run that ends before what its scenario asked for (the
# scenario's duration, or the path's end); it wins over DEGRADED_EXIT.
INCOMPLETE_EXIT = 4

PLANT = 'auv_dynamics/plant'
PATH = 'auv_path/path'
GUIDANCE = 'auv_guidance/guidance'
AUTOPILOT = 'auv_controller/autopilot'
GRAPH_STATUSES = (PLANT, PATH, GUIDANCE, AUTOPILOT)

# Topics the plant publishes once per instant t_k = k control_period, k = 0 .. steps:
# the recording of a run holds every one of them (relative to the namespace but /clock).
PLANT_TOPICS = (interfaces.CLOCK, interfaces.ODOMETRY, interfaces.WATER_VELOCITY,
                interfaces.ACTUATOR_STATE, interfaces.TRUE_CURRENT, interfaces.TRUE_STATE)
# ... and the nodes that answer each instant, once per instant too: the path's target and
# errors, the guidance's reference, the autopilot's commands (a recorder that matched a
# node's publishers late, under load, misses their first instants).
ANSWER_TOPICS = tuple(t for node in ('path', 'guidance', 'autopilot')
                      for t in interfaces.ANSWERS[node])
INSTANT_TOPICS = PLANT_TOPICS + ANSWER_TOPICS


def _count(values, key):
    """An integer status value ('' or missing: 0; not a number: None)."""
    text = values.get(key, '0') or '0'
    try:
        return int(float(text))
    except ValueError:
        return None


def reasons(statuses, recording_losses=None):
    """Why a run is degraded, from `statuses` ({status name: {key: value}}, the last
    DiagnosticStatus values of each node) and `recording_losses` ({topic: (missing,
    expected)} of `recording_losses`; None: not recorded). [] when it is not."""
    found = []
    for name in GRAPH_STATUSES:
        if name not in statuses:
            found.append(f'no status from {name} on {interfaces.DIAGNOSTICS.name} (its health '
                         f'is unknown)')
    plant = statuses.get(PLANT, {})
    for key, what in (('missed_deadlines', 'missed deadlines: the real-time plant advanced '
                                           'periods with no new command'),
                      ('hangs', 'instants held up beyond the plant\'s step_timeout (last: '
                                f'{plant.get("last_hang", "?")})'),
                      ('rejected_commands', 'commands rejected by the plant (malformed, not '
                                            'finite or out of range)'),
                      ('refused_stamps', 'commands refused by the plant for their stamp')):
        n = _count(plant, key)
        if n is None or n > 0:
            found.append(f'{plant.get(key)} {what}')
    for name in (PATH, GUIDANCE, AUTOPILOT):
        values = statuses.get(name, {})
        node = name.split('/')[-1]
        faults = _count(values, 'faults')
        if faults is None or faults > 0:
            refused = _count(values, 'refused_stamps') or 0
            found.append(f'{node}: {values.get("faults")} inputs refused or instants not '
                         f'computed ({refused} for their stamp; last: '
                         f'{values.get("last_fault", "?")})')
    safe = _count(statuses.get(AUTOPILOT, {}), 'safe_commands')
    if safe is None or safe > 0:
        found.append(f'autopilot: {statuses[AUTOPILOT].get("safe_commands")} safe-state '
                     f'commands')
    path = statuses.get(PATH, {})
    breaches = _count(path, 'envelope_breaches')
    if breaches is None or breaches > 0:
        found.append(f'{path.get("envelope", "envelope left")} ({path.get("envelope_breaches")} '
                     f'instants outside; farthest {path.get("max_path_distance_m")} m from the '
                     f'path, shallowest z {path.get("min_z_m")} m)')
    if path.get('vehicle_within_end_band') == 'false':
        distance = path.get('vehicle_end_distance_m', '?')
        try:
            distance = f'{float(distance):.1f}'
        except ValueError:
            pass
        found.append(f'end not reached: {distance} m from the end')
    for topic, (missing, expected) in sorted((recording_losses or {}).items()):
        if missing:
            found.append(f'recording lost messages: {topic}: {missing} of {expected} instants '
                         f'missing from the bag')
    return found


def expected_instants(statuses, period_ns):
    """The stamps (ns) of the plant's instants: k control_period, k = 0 .. steps of the
    plant's last status, as an auv_bag.instants.InstantGrid (a Set of two numbers; None
    without a status)."""
    steps = _count(statuses.get(PLANT, {}), 'steps')
    if steps is None or PLANT not in statuses:
        return None
    return InstantGrid(period_ns, steps)


def _flag(value):
    """A bool parameter as YAML or a status value gives it; None when it is neither."""
    if isinstance(value, bool):
        return value
    text = str(value).strip().lower()
    return {'true': True, 'false': False}.get(text)


def scenario_end(scenario, plant_status=None):
    """(duration s, stop_at_path_end) of the end the run was to reach: the plant's own
    status when it says so (keys duration, stop_at_path_end), else the runner section of
    the scenario (what the runner ran the plant with); None when neither says."""
    for values in (plant_status or {}, scenario_section(scenario or {}, 'runner')):
        if 'duration' not in values:
            continue
        try:
            duration = float(values['duration'])
        except (TypeError, ValueError):
            continue
        at_end = _flag(values.get('stop_at_path_end', False))
        return duration, bool(at_end)
    return None


END_TOLERANCE_NS = 1_000   # the plant stops at t >= duration - 1e-9 s


def incompleteness(end, run_end_ns, completion_ns):
    """Why a recorded run did not reach `end` ((duration s, stop_at_path_end) of
    scenario_end; None: not known), its bag's last instant being `run_end_ns` (None: no
    odometry) and the path complete at `completion_ns` (None: not in the bag): '' when
    it reached the duration, or the path's end when the scenario ends there. A run
    with no end (duration 0, stop_at_path_end false: ``ros2 launch ... end:=loiter``)
    reaches none: it ran until it was stopped (Ctrl-C), and its verdict says where."""
    if end is None:
        return ''
    duration, at_path_end = end
    if duration <= 0.0 and not at_path_end:
        if run_end_ns is None:
            return 'the bag holds no instant of the run (no odometry)'
        return (f'the bag ends at t = {run_end_ns * 1e-9:.1f} s: the run was stopped '
                '(it had no end: duration 0, stop_at_path_end false)')
    if run_end_ns is not None:
        if at_path_end and completion_ns is not None and run_end_ns >= completion_ns:
            return ''
        if duration > 0.0 and run_end_ns >= int(round(duration * 1e9)) - END_TOLERANCE_NS:
            return ''
    if run_end_ns is None:
        return 'the bag holds no instant of the run (no odometry)'
    return (f'the bag ends at t = {run_end_ns * 1e-9:.1f} s'
            + (f' of {duration:g} s' if duration > 0.0 else '')
            + (', before the path end' if at_path_end else ''))


# A long bag's check shows its progress on stderr: every PROGRESS_PERIOD_S wall s, for a
# bag of at least PROGRESS_MIN_BYTES (a paper run's bag, 35 MB, is checked in a few s).
PROGRESS_PERIOD_S = 10.0
PROGRESS_MIN_BYTES = 100_000_000
PROGRESS_EVERY = 4096        # messages between two looks at the clock


class Progress:
    """`checking bag: 412 of 918 MB` lines on `stream`, at most every `period` wall s,
    for `total` bytes of at least `min_bytes` (None: no lines). A line that cannot be
    written (the stream closed) is not retried: the check goes on."""

    def __init__(self, stream, total, period=PROGRESS_PERIOD_S, min_bytes=PROGRESS_MIN_BYTES):
        self._time = time.monotonic
        self.stream = stream if stream is not None and total >= min_bytes else None
        self.total, self.period = total, period
        self.next = self._time() + period
        self.shown = False

    def update(self, done, final=False):
        if self.stream is None or (not final and self._time() < self.next):
            return
        if final and not self.shown:
            return
        self.next = self._time() + self.period
        self.shown = True
        try:
            self.stream.write(f'checking bag: {done / 1e6:.0f} of {self.total / 1e6:.0f} MB\n')
            self.stream.flush()
        except (OSError, ValueError):
            self.stream = None


@dataclass
class BagContent:
    """What a bag's MCAP files hold (not what its metadata.yaml says), gathered in one
    pass of bounded size: per topic the messages and the type, the first and last log
    times, the instants recorded on each of INSTANT_TOPICS (auv_bag.instants bitmaps),
    the last /diagnostics status of each name, the scenario (parsed) and its control
    period, the instant the path was complete (path/complete), the run's last instant
    (the last odometry stamp in the order received, each at most max_stamp_jump after
    the run's instants before it; `ahead` counts the ones further ahead); `damage`:
    where a damaged file stopped the reading ('' if none)."""

    files: list = field(default_factory=list)
    counts: dict = field(default_factory=dict)     # topic -> messages
    types: dict = field(default_factory=dict)      # topic -> message type
    start_ns: int = None
    end_ns: int = None
    instants: dict = field(default_factory=dict)   # full topic name -> InstantBitmap
    statuses: dict = field(default_factory=dict)   # status name -> {key: value}
    scenario: dict = None
    period: float = None
    completion_ns: int = None
    run_end_ns: int = None
    ahead: int = 0
    damage: str = ''

    @property
    def message_count(self):
        return sum(self.counts.values())


def bag_content(bag_dir, namespace=interfaces.NAMESPACE, period=None, progress=None,
                progress_period=PROGRESS_PERIOD_S, progress_min_bytes=PROGRESS_MIN_BYTES):
    """The BagContent of the bag folder `bag_dir`, read from its .mcap files record by
    record, every CRC checked (auv_bag.mcap_records; no file is opened that is not a
    regular file, so a FIFO does not block), in one pass whose memory does not grow with
    the bag (a bit per instant and topic). `period`: the control period (s) when the
    caller knows it (else the scenario's, in the bag). `progress`: a stream for the
    Progress lines of a long bag. ValueError naming the folder when it holds no .mcap
    file."""
    from rosbags.typesys import Stores, get_typestore  # noqa: PLC0415 (slow, not for --help)
    bag_dir = str(bag_dir)
    if os.path.isdir(bag_dir):
        files = sorted(glob.glob(os.path.join(bag_dir, '*.mcap')))
        if not files:
            raise ValueError(f'{bag_dir}: no .mcap file (not a bag folder)')
        for path in files:
            check_regular(path)
    else:
        files = [mcap_path(bag_dir)]
    reader = _Gatherer(namespace, get_typestore(Stores.ROS2_JAZZY), clock_ns, full_name,
                       seconds_to_ns, InstantBitmap)
    reader.content.files = files
    if period:
        reader.set_period(float(period))
    sizes = [os.path.getsize(path) for path in files]
    meter = Progress(progress, sum(sizes), progress_period, progress_min_bytes)
    before = 0
    for path, size in zip(files, sizes):
        schemas, channels = {}, {}
        offset, seen = 0, 0
        try:
            for offset, _chunk, record in records(path):
                if isinstance(record, Message):
                    channel = channels.get(record.channel_id)
                    if channel is not None:
                        reader.add(channel[0], channel[1], record)
                        seen += 1
                        if seen % PROGRESS_EVERY == 0:
                            meter.update(before + offset)
                elif isinstance(record, Schema):
                    schemas[record.id] = record.name
                elif isinstance(record, Channel):
                    channels[record.id] = (record.topic, schemas.get(record.schema_id, ''))
        except McapDamage as damage:
            reader.content.damage = str(damage)
        before += size
    meter.update(before, final=True)
    return reader.content


class _Gatherer:
    """The one pass of bag_content: each message into the BagContent."""

    def __init__(self, namespace, store, clock_ns, full_name, seconds_to_ns, bitmap):
        self.store, self.clock_ns, self.seconds_to_ns = store, clock_ns, seconds_to_ns
        self.instant = {full_name(t.name, namespace) for t in INSTANT_TOPICS}
        self.content = BagContent(instants={name: bitmap() for name in self.instant})
        self.scenario_topic = full_name(interfaces.SCENARIO.name, namespace)
        self.odometry = full_name(interfaces.ODOMETRY.name, namespace)
        self.complete_topic = full_name(interfaces.PATH_COMPLETE.name, namespace)
        self.jump_ns = seconds_to_ns(_default_stamp_jump())

    def set_period(self, period):
        if self.content.period is not None:
            return
        self.content.period = period
        for bitmap in self.content.instants.values():
            bitmap.set_period(self.seconds_to_ns(period))

    def add(self, topic, msgtype, record):
        content = self.content
        content.counts[topic] = content.counts.get(topic, 0) + 1
        content.types.setdefault(topic, msgtype)
        log = record.log_time
        if content.start_ns is None or log < content.start_ns:
            content.start_ns = log
        if content.end_ns is None or log > content.end_ns:
            content.end_ns = log
        try:
            if topic in self.instant:
                stamp = self.clock_ns(record.data)
                content.instants[topic].add(stamp)
                if topic == self.odometry:
                    self._run_end(stamp)
            elif topic == interfaces.DIAGNOSTICS.name:
                for status in self.store.deserialize_cdr(record.data, msgtype).status:
                    content.statuses[status.name] = {kv.key: kv.value for kv in status.values}
            elif topic == self.complete_topic:
                if content.completion_ns is None:
                    msg = self.store.deserialize_cdr(record.data, msgtype)
                    values = dict(zip(msg.name, msg.position))
                    if values.get('complete', 0.0) >= 0.5:
                        content.completion_ns = (int(msg.header.stamp.sec) * 1_000_000_000
                                                 + int(msg.header.stamp.nanosec))
            elif topic == self.scenario_topic:
                self._scenario(self.store.deserialize_cdr(record.data, msgtype).data)
        except Exception:  # noqa: BLE001 - a message that cannot be decoded adds nothing
            pass

    def _run_end(self, stamp):
        """The nodes' rule (auv_common.stamps): an instant stamped more than
        max_stamp_jump after the run's last one is no instant of the run."""
        last = self.content.run_end_ns
        if last is not None and stamp - last > self.jump_ns:
            self.content.ahead += 1
        elif last is None or stamp > last:
            self.content.run_end_ns = stamp

    def _scenario(self, text):
        scenario = yaml.safe_load(text)
        if not isinstance(scenario, dict) or self.content.scenario is not None:
            return
        self.content.scenario = scenario
        for name in ('path', '/**'):
            jump = scenario_section(scenario, name).get('max_stamp_jump')
            if jump is not None:
                try:
                    if float(jump) > 0.0:
                        self.jump_ns = self.seconds_to_ns(float(jump))
                        break
                except (TypeError, ValueError):
                    pass
        period = scenario_section(scenario, '/**').get('control_period')
        if period is not None and float(period) > 0.0:
            self.set_period(float(period))


def _default_stamp_jump():
    return float(node_defaults('path')['max_stamp_jump'])


SHOWN = 4   # the topics a disagreement names (then 'and N more')


def _names(items):
    items = sorted(items)
    return ', '.join(items[:SHOWN]) + (f' and {len(items) - SHOWN} more'
                                       if len(items) > SHOWN else '')


def _bagfile_information(bag_dir):
    """(the rosbag2_bagfile_information section of the bag's metadata.yaml, []) or, when
    it has none to compare, (None, [the one line why]; [] for a bag that is one file).
    FileProblem when metadata.yaml is not a regular file or is too large."""
    try:
        metadata = read_metadata(bag_dir) if os.path.isdir(str(bag_dir)) else None
    except FileProblem:
        raise   # not a file to read (a FIFO, too large): the bag is refused
    except ValueError as error:
        return None, [f'metadata.yaml unreadable: {error}']
    if metadata is None:
        return None, (['no metadata.yaml (the bag was not closed: python -m auv_bag.reindex '
                       'rebuilds it)'] if os.path.isdir(str(bag_dir)) else [])
    info = metadata.get('rosbag2_bagfile_information') if isinstance(metadata, dict) else None
    if not isinstance(info, dict):
        return None, ['metadata.yaml has no rosbag2_bagfile_information section']
    return info, []


def _topic_disagreements(info, content):
    """What the metadata's topics_with_message_count says that the MCAP content does not:
    entries unreadable, topics left out or listed without messages, message counts."""
    found, listed = [], {}
    for item in info.get('topics_with_message_count') or []:
        try:
            listed[str(item['topic_metadata']['name'])] = int(item['message_count'])
        except (KeyError, TypeError, ValueError):
            found.append(f'a topic entry without name or message count ({str(item)[:60]})')
    left_out = set(content.counts) - set(listed)
    if left_out:
        found.append(f'it leaves out {_names(left_out)} (in the MCAP)')
    absent = {t for t, n in listed.items() if n and t not in content.counts}
    if absent:
        found.append(f'it lists messages on {_names(absent)}, which the MCAP does not hold')
    counts = {t: (n, content.counts[t]) for t, n in listed.items()
              if t in content.counts and n != content.counts[t]}
    if counts:
        found.append('message counts '
                     + _names(f'{t} {n} (MCAP {m})' for t, (n, m) in counts.items()))
    return found


def _integer_at(info, *keys):
    """The integer at info[keys[0]][keys[1]]..., None when absent or not an integer."""
    value = info
    for key in keys:
        value = value.get(key) if isinstance(value, dict) else None
    try:
        return int(value)
    except (TypeError, ValueError):
        return None


def _summary_disagreements(info, content):
    """What the metadata's total, start, duration and file list say that the MCAP
    content does not."""
    found = []
    total = _integer_at(info, 'message_count')
    if total != content.message_count:
        found.append(f'message_count {total} (MCAP {content.message_count})')
    if content.start_ns is not None:
        start = _integer_at(info, 'starting_time', 'nanoseconds_since_epoch')
        duration = _integer_at(info, 'duration', 'nanoseconds')
        if start != content.start_ns:
            found.append(f'starting_time {start} ns (MCAP {content.start_ns} ns)')
        if duration != content.end_ns - content.start_ns:
            found.append(f'duration {duration} ns '
                         f'(MCAP {content.end_ns - content.start_ns} ns)')
    names = sorted(os.path.basename(str(n)) for n in info.get('relative_file_paths') or [])
    held = sorted(os.path.basename(f) for f in content.files)
    if names != held:
        found.append(f'relative_file_paths {names} (the folder holds {held})')
    return found


def metadata_disagreements(bag_dir, content):
    """One line for each way the bag's metadata.yaml disagrees with its MCAP content
    (BagContent): topics it leaves out or lists without messages, message counts, the
    total, the start and the duration, the files. [] when they agree. FileProblem
    (auv_common.files) when metadata.yaml is not a regular file or is too large."""
    info, problems = _bagfile_information(bag_dir)
    if info is None:
        return problems
    return [f'metadata.yaml disagrees with the MCAP: {what}'
            for what in _topic_disagreements(info, content)
            + _summary_disagreements(info, content)]


def recording_losses(bag_dir, instants, namespace=interfaces.NAMESPACE, content=None):
    """{topic: (missing, expected)}: how many of the plant's `instants` (stamps, ns: an
    InstantGrid of expected_instants, or any set of stamps) each of INSTANT_TOPICS lacks
    in the bag `bag_dir` (its MCAP content: `content`, read if None). ValueError when
    the bag cannot be read."""
    if content is None:
        try:
            content = bag_content(bag_dir, namespace)
        except (ValueError, OSError) as error:
            raise ValueError(f'{bag_dir}: the recording cannot be checked: {error}') from None
    names = {full_name(t.name, namespace): t.name for t in INSTANT_TOPICS}
    losses = {}
    for topic, bitmap in content.instants.items():
        if topic not in names:
            continue
        if isinstance(instants, InstantGrid):
            missing = bitmap.missing(instants)
        else:
            period = bitmap.period_ns
            missing = sum(1 for stamp in instants if period is None or stamp % period
                          or stamp // period not in bitmap)
        losses[names[topic]] = (missing, len(instants))
    return losses


def checked_instants(statuses, period_ns, content, incomplete):
    """The instants whose recording is checked: the plant's (expected_instants); of a bag
    that ends early (`incomplete`), only up to the last instant every recorded topic
    reached (what was on its way when the recording stopped is no loss)."""
    grid = expected_instants(statuses, period_ns)
    if grid is None or not incomplete:
        return grid
    reached = [b.last_k for b in content.instants.values() if b.last_k is not None]
    return InstantGrid(period_ns, min([grid.steps] + reached)) if reached else grid


@dataclass
class Verdict:
    """A run's verdict: `incomplete`, why its bag ends before its scenario's end ('' if
    it does not), and `reasons`, why it is degraded."""

    incomplete: str = ''
    reasons: list = field(default_factory=list)

    @property
    def line(self):
        """complete | incomplete: WHY[; degraded: REASONS] | degraded: REASONS"""
        parts = ([f'incomplete: {self.incomplete}'] if self.incomplete else []) + (
            ['degraded: ' + '; '.join(self.reasons)] if self.reasons else [])
        return '; '.join(parts) or 'complete'

    @property
    def exit_code(self):
        return INCOMPLETE_EXIT if self.incomplete else DEGRADED_EXIT if self.reasons else 0


def judge_content(bag_dir, content, statuses=None, end=None, period=None):
    """The Verdict on the run recorded in `bag_dir` from its BagContent `content`: the
    nodes' `statuses` (default: the last ones in the bag), the scenario's `end`
    (scenario_end; default: what the bag says) and control `period` (s; default: the
    bag's scenario's), the instants recorded, the bag's own problems."""
    statuses = content.statuses if statuses is None else statuses
    if end is None:
        end = scenario_end(content.scenario, content.statuses.get(PLANT))
    incomplete = incompleteness(end, content.run_end_ns, content.completion_ns)
    period = period or content.period
    instants = (checked_instants(statuses, seconds_to_ns(period), content, incomplete)
                if period else None)
    losses = recording_losses(bag_dir, instants, content=content) if instants else None
    return Verdict(incomplete, reasons(statuses, losses) + bag_problems(bag_dir, content))


def judge_bag(bag_dir, progress=None):
    """The Verdict on the run recorded in `bag_dir`, judged from the MCAP content alone
    (read in one pass; `progress`: a stream for the Progress lines of a long bag): the
    reasons (auv_bringup.verdict.reasons) why it is degraded, each disagreement of
    metadata.yaml with it and the damage that stopped the reading, and whether it
    reached its scenario's end. ValueError for a bag that cannot be read."""
    return judge_content(bag_dir, bag_content(bag_dir, progress=progress))


def bag_problems(bag_dir, content):
    """What is wrong with the bag itself (its BagContent `content`): the damage that
    stopped the reading, each disagreement of metadata.yaml with the MCAP."""
    found = [f'the bag is damaged: {content.damage}'] if content.damage else []
    return found + metadata_disagreements(bag_dir, content)


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog='python -m auv_bringup.verdict', description=description(__doc__),
        epilog=f'Prints "complete" (exit 0), "incomplete: WHY" (exit {INCOMPLETE_EXIT}; '
               f'"; degraded: REASONS" follows when it is both) or "degraded: REASONS" '
               f'(exit {DEGRADED_EXIT}); an unreadable bag exits 2. A bag of '
               f'{PROGRESS_MIN_BYTES // 1_000_000} MB or more shows its progress on stderr '
               f'every {PROGRESS_PERIOD_S:g} s.')
    parser.add_argument('bag', metavar='BAG_DIR',
                        help='the run\'s rosbag2 folder (runs/latest/method1/bag, say)')
    bag = parser.parse_args(argv).bag
    try:
        found = judge_bag(bag, progress=sys.stderr)
    except Exception as error:  # noqa: BLE001 - one line for any unreadable bag
        print(f'verdict: error: {bag}: {" ".join(str(error).split())}{bag_hint(bag)}',
              file=sys.stderr)
        return 2
    print(found.line)
    return found.exit_code


if __name__ == '__main__':
    sys.exit(main())
