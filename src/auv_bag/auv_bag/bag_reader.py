"""Read a recorded run (a rosbag2 folder) into numpy arrays, with the `rosbags` library only.

The reader is independent of the recorder: it opens the bag with
``rosbags.rosbag2.Reader`` and decodes every message with the ROS 2 Jazzy typestore of
``rosbags.typesys`` (``deserialize_cdr``). Time is the messages' header stamp (simulated
time, ns; seconds in `Series.t`), so topics are aligned by stamp, not by arrival.

What comes out, per topic of the graph (names relative to the namespace, as in
auv_common.interfaces), is a `Series`: stamps and named fields. Field names:

- ``odometry``: x y z (m, world_ned), phi theta psi (rad), u v w (m/s), p q r (rad/s)
  (absolute body FRD velocity);
- ``water_velocity``: u_r v_r w_r (m/s), p q r (rad/s);
- ``actuator_cmd`` / ``actuator_state``: propeller (rad/s, the joint's velocity),
  stern_plane, rudder (rad, the joints' position);
- ``wrench_cmd``: X_tau (N), M_tau, N_tau (N m);
- ``target``: x y z (m), theta_F psi_F (rad), u_F (m/s), q_F r_F (rad/s);
- ``truth/current``: v_x v_y v_z (m/s, world_ned);
- ``truth/odometry``, ``truth/water_velocity`` (the plant's exact state when its sensor
  model is on, docs/sensors.md): the fields of ``odometry`` and ``water_velocity``;
- named vectors (``path/errors``, ``guidance/reference``, ``guidance/internals``,
  ``autopilot/internals``, ``truth/state``, ``plant/status``): their own names, values in
  `Series.values`, time derivatives in `Series.rates`.

Plus the desired path (``path``: N x 3 points, world_ned) and the scenario (``scenario``:
the YAML text and its parsed dict).

Bad input raises `BagError` naming the path and what is wrong. A bag cut short (a killed
recorder, a truncated copy) is read message by message up to the first unreadable
record; `RunData.problems` says what was lost and how many messages were read. A message
that is read but cannot be decoded or used (a JointState whose arrays do not match its
names, a CDR payload of the wrong size) is skipped and the reading goes on:
`RunData.skipped` counts them per topic with the first reason, and `problems` says so.
"""

import math
import os
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path

import numpy as np
import yaml

from auv_bag.bag_schema import listed_files, read_metadata
from auv_common import frames, interfaces
from auv_common.cli import bag_hint
from auv_common.params import node_defaults
from auv_common.stamps import AHEAD, classify_stamp


class BagError(Exception):
    """A bag cannot be read: the message names the path and what is wrong."""


@dataclass
class Series:
    """Time series of one topic: stamps and named fields (arrays of equal length)."""

    stamp_ns: np.ndarray                          # int64 header stamps, ns
    values: dict = field(default_factory=dict)    # field name -> float array
    rates: dict = field(default_factory=dict)     # field name -> float array (named vectors)

    @property
    def t(self):
        """Stamps in s."""
        return self.stamp_ns.astype(float) * 1e-9

    def __len__(self):
        return len(self.stamp_ns)

    def __contains__(self, name):
        return name in self.values

    def __getitem__(self, name):
        try:
            return self.values[name]
        except KeyError:
            raise KeyError(f'no field {name!r} (has {sorted(self.values)})') from None


@dataclass
class RunData:
    """Everything a run's bag holds that the comparison uses."""

    name: str                                   # runner.name of the scenario, else the folder
    bag_dir: str
    series: dict = field(default_factory=dict)  # relative topic name -> Series
    path_points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    scenario_text: str = ''
    scenario: dict = field(default_factory=dict)  # {section: ros__parameters dict}
    messages_read: int = 0
    messages_expected: int = 0                  # from metadata.yaml
    problems: list = field(default_factory=list)  # what could not be read, one line each
    skipped: dict = field(default_factory=dict)   # topic -> (messages skipped, first reason)

    def has(self, topic, name=None):
        """Whether the run has `topic` with samples (and field `name`)."""
        s = self.series.get(topic)
        return s is not None and len(s) > 0 and (name is None or name in s)

    def get(self, topic):
        """The Series of `topic`; KeyError naming the run when absent."""
        if not self.has(topic):
            raise KeyError(f'run {self.name!r} has no messages on {topic!r}')
        return self.series[topic]

    def section(self, name):
        """The ros__parameters of scenario section `name`: the key `name` itself or one
        that ends in ``/name`` (``/**/runner``, ``/auv/runner``); {} when absent."""
        return scenario_section(self.scenario, name)

    def parameter(self, section, dotted, default=None):
        """A scenario parameter (dotted name) of `section`, else of ``/**``, else `default`."""
        for sec in (section, '/**'):
            node = self.section(sec)
            for part in dotted.split('.'):
                if not isinstance(node, dict) or part not in node:
                    node = None
                    break
                node = node[part]
            if node is not None:
                return node
        return default


def scenario_section(scenario, name):
    """ros__parameters of section `name` of a parsed parameter file (exact key first,
    then a key ending in ``/name``); {} when absent."""
    keys = [name] + [k for k in scenario if isinstance(k, str) and name != '/**'
                     and k.endswith('/' + name)]
    for key in keys:
        body = scenario.get(key)
        if isinstance(body, dict) and isinstance(body.get('ros__parameters'), dict):
            return body['ros__parameters']
    return {}


# Topics decoded as named vectors (JointState: name / position / velocity).
NAMED_VECTOR_TOPICS = (interfaces.PATH_ERRORS, interfaces.REFERENCE,
                       interfaces.GUIDANCE_INTERNALS, interfaces.AUTOPILOT_INTERNALS,
                       interfaces.TRUE_STATE, interfaces.PLANT_STATUS)
ACTUATOR_TOPICS = (interfaces.ACTUATOR_CMD, interfaces.ACTUATOR_STATE)


def _stamp_ns(header):
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _odometry_fields(msg):
    p, o, t = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
    phi, theta, psi = frames.quaternion_to_euler(o.x, o.y, o.z, o.w)
    return {'x': p.x, 'y': p.y, 'z': p.z, 'phi': phi, 'theta': theta, 'psi': psi,
            'u': t.linear.x, 'v': t.linear.y, 'w': t.linear.z,
            'p': t.angular.x, 'q': t.angular.y, 'r': t.angular.z}, {}


def _target_fields(msg):
    p, o, t = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
    _phi, theta, psi = frames.quaternion_to_euler(o.x, o.y, o.z, o.w)
    return {'x': p.x, 'y': p.y, 'z': p.z, 'theta_F': theta, 'psi_F': psi,
            'u_F': t.linear.x, 'q_F': t.angular.y, 'r_F': t.angular.z}, {}


def _water_fields(msg):
    t = msg.twist
    return {'u_r': t.linear.x, 'v_r': t.linear.y, 'w_r': t.linear.z,
            'p': t.angular.x, 'q': t.angular.y, 'r': t.angular.z}, {}


def _wrench_fields(msg):
    w = msg.wrench
    return {'X_tau': w.force.x, 'M_tau': w.torque.y, 'N_tau': w.torque.z}, {}


def _current_fields(msg):
    v = msg.vector
    return {'v_x': v.x, 'v_y': v.y, 'v_z': v.z}, {}


def _named_vector_fields(msg):
    names = list(msg.name)
    position = np.asarray(msg.position, dtype=float)
    velocity = np.asarray(msg.velocity, dtype=float)
    if len(position) != len(names):
        raise ValueError(f'{len(names)} names but {len(position)} positions')
    values = dict(zip(names, position.tolist()))
    rates = dict(zip(names, velocity.tolist())) if len(velocity) == len(names) else {}
    return values, rates


def _actuator_fields(msg):
    """The joints' commands: the propeller's velocity, the planes' positions. Like the
    plant, a message whose position or velocity array is not one value per name is not
    usable (ValueError)."""
    names = list(msg.name)
    for kind, array in (('positions', msg.position), ('velocities', msg.velocity)):
        if len(array) != len(names):
            raise ValueError(f'{len(names)} names but {len(array)} {kind}')
    values = {}
    for joint in interfaces.ACTUATOR_JOINTS:
        if joint in names:
            i = names.index(joint)
            source = msg.velocity if joint == interfaces.PROPELLER else msg.position
            values[joint] = float(source[i])
    return values, {}


DECODERS = {interfaces.ODOMETRY.name: _odometry_fields,
            interfaces.TARGET.name: _target_fields,
            interfaces.WATER_VELOCITY.name: _water_fields,
            interfaces.WRENCH_CMD.name: _wrench_fields,
            interfaces.TRUE_CURRENT.name: _current_fields,
            interfaces.TRUE_ODOMETRY.name: _odometry_fields,
            interfaces.TRUE_WATER_VELOCITY.name: _water_fields}
DECODERS.update({t.name: _named_vector_fields for t in NAMED_VECTOR_TOPICS})
DECODERS.update({t.name: _actuator_fields for t in ACTUATOR_TOPICS})


class _Collector:
    """Accumulates decoded messages per topic, then builds Series sorted by stamp."""

    def __init__(self, namespace):
        self.prefix = namespace.rstrip('/') + '/'
        self.rows = {}          # topic -> list of (stamp_ns, order, values, rates)
        self.path_points = None
        self.scenario_text = ''
        self.count = 0
        self.skipped = {}       # topic -> [count, the first reason]

    def relative(self, topic):
        return topic[len(self.prefix):] if topic.startswith(self.prefix) else None

    def wanted(self, topic):
        """Whether messages of `topic` are decoded (the others are only counted)."""
        name = self.relative(topic)
        return name is not None and (name in DECODERS or name in (
            interfaces.PATH.name, interfaces.SCENARIO.name))

    def add(self, topic, raw, msgtype, typestore):
        """Count one raw message; decode and keep it if its topic is wanted. A message
        that cannot be decoded or used is skipped (counted per topic with the first
        reason) and the reading goes on."""
        self.count += 1
        if not self.wanted(topic):
            return
        try:
            self._decode(topic, raw, msgtype, typestore)
        except Exception as error:  # noqa: BLE001 - any bad message: skip it, read on
            entry = self.skipped.setdefault(topic, [0, ''])
            if not entry[0]:
                entry[1] = f'message {self.count}: {type(error).__name__}: {error}'
            entry[0] += 1

    def skipped_problems(self):
        """One line per topic with skipped messages: how many and the first reason."""
        return [f'{topic}: skipped {n} unreadable message{"s" if n > 1 else ""} '
                f'(first: {why})' for topic, (n, why) in sorted(self.skipped.items())]

    def _decode(self, topic, raw, msgtype, typestore):
        name = self.relative(topic)
        msg = typestore.deserialize_cdr(raw, msgtype)
        if name == interfaces.PATH.name:
            self.path_points = np.array([[p.pose.position.x, p.pose.position.y,
                                          p.pose.position.z] for p in msg.poses], dtype=float)
            self.path_points = self.path_points.reshape(-1, 3)
            return
        if name == interfaces.SCENARIO.name:
            self.scenario_text = str(msg.data)
            return
        decoder = DECODERS.get(name)
        if decoder is None:
            return
        values, rates = decoder(msg)
        self.rows.setdefault(name, []).append((_stamp_ns(msg.header), self.count, values, rates))

    def run_end(self, max_jump_ns):
        """(the last instant of the run, odometry messages left out): the plant's
        odometry in the order received, each instant at most `max_jump_ns` after the
        instants before it (auv_common.stamps.classify_stamp, the nodes' rule: a message
        stamped further ahead is not an instant of the run but a spoofed or broken one)."""
        last, ahead = None, 0
        for stamp, *_ in sorted(self.rows.get(interfaces.ODOMETRY.name, ()),
                                key=lambda row: row[1]):
            if classify_stamp(stamp, None, last, max_jump_ns) == AHEAD:
                ahead += 1
            elif last is None or stamp > last:
                last = stamp
        return last, ahead

    def series(self, last):
        """{topic: Series}; per stamp the last message received wins (the plant
        re-publishes its first state during discovery). A run's instants are the plant's:
        messages stamped after `last` (run_end: the last odometry of the run; the
        autopilot's last, safe, command when it is stopped after the plant) are left
        out."""
        out = {}
        for name, rows in self.rows.items():
            by_stamp = {}
            for stamp, _order, values, rates in rows:
                if last is None or stamp <= last:
                    by_stamp[stamp] = (values, rates)
            stamps = np.array(sorted(by_stamp), dtype=np.int64)
            fields = {}
            for values, _rates in by_stamp.values():
                for key in values:
                    fields.setdefault(key, None)
            rate_fields = {}
            for _values, rates in by_stamp.values():
                for key in rates:
                    rate_fields.setdefault(key, None)
            ordered = [by_stamp[s] for s in stamps.tolist()]
            vals = {k: np.array([v.get(k, math.nan) for v, _ in ordered], dtype=float)
                    for k in fields}
            rts = {k: np.array([r.get(k, math.nan) for _, r in ordered], dtype=float)
                   for k in rate_fields}
            out[name] = Series(stamps, vals, rts)
        return out


def _storage_files(bag_dir, metadata):
    try:
        _storage, files = listed_files(bag_dir, metadata)
    except ValueError as error:
        raise BagError(str(error)) from None
    info = metadata['rosbag2_bagfile_information']
    return [Path(f) for f in files], int(info.get('message_count', 0) or 0)


def _salvage_mcap(path, collector, typestore):
    """Read an MCAP file that rosbags cannot open (no summary or footer, cut short)
    record by record with rosbags' own MCAP scanner; stop at the first unreadable
    record. Returns (messages read, what stopped the scan or '')."""
    from rosbags.rosbag2.storage_mcap import (  # noqa: PLC0415 (slow import, as in _collect)
        McapReader, read_sized, read_string)

    reader = McapReader(path)
    reader.bio = path.open('rb')
    read = 0
    try:
        if reader.bio.read(8) != b'\x89MCAP0\r\n':
            return 0, 'not an MCAP file (bad magic)'
        op = reader.bio.read(1)
        if op != b'\x01':
            return 0, 'no MCAP header record'
        try:
            profile = read_string(BytesIO(read_sized(reader.bio)))
        except Exception as error:  # noqa: BLE001
            return 0, f'MCAP header unreadable ({error})'
        if profile != 'ros2':
            return 0, 'MCAP profile is not ros2'
        reader.data_start = reader.bio.tell()
        reader.data_end = path.stat().st_size
        try:
            reader.meta_scan()      # schemas and channels (connections) seen on the way
        except Exception:  # noqa: BLE001 - the scan stops where the file is broken
            pass
        if not reader.connections:
            return 0, 'no channel records before the damage'
        try:
            for conn, _ts, raw in reader.messages_scan(reader.connections):
                collector.add(conn.topic, raw, conn.msgtype, typestore)
                read += 1
        except Exception as error:  # noqa: BLE001
            return read, f'{type(error).__name__}: {error}'
        return read, ''
    finally:
        reader.bio.close()


def read_run(bag_dir, namespace=interfaces.NAMESPACE):
    """Read the run recorded in the rosbag2 folder `bag_dir` (MCAP storage) into RunData.

    Raises BagError for a missing folder, a folder that is not a bag (no metadata.yaml,
    no MCAP file), and a bag of which not a single message can be read.
    """
    bag_dir = Path(bag_dir)
    files, expected = _bag_files(bag_dir)
    collector = _Collector(namespace)
    problems = _collect(bag_dir, files, collector)
    problems += collector.skipped_problems()
    if collector.count == 0:
        raise BagError(f'{bag_dir}: no message could be read' +
                       (f' ({"; ".join(problems)})' if problems else ' (empty bag)'))
    if expected and collector.count < expected:
        problems.append(f'read {collector.count} of the {expected} messages that '
                        f'metadata.yaml announces')
    scenario = _scenario_of(collector.scenario_text, problems)
    name = str(scenario_section(scenario, 'runner').get('name') or '') or (
        bag_dir.parent.name if bag_dir.name == 'bag' else bag_dir.name)
    jump = _stamp_jump(scenario, problems)
    last, ahead = collector.run_end(int(round(jump * 1e9)))
    if ahead:
        problems.append(f'{collector.prefix}{interfaces.ODOMETRY.name}: left out {ahead} message'
                        f'{"s" if ahead > 1 else ""} stamped more than {float(jump):g} s '
                        f'(max_stamp_jump) ahead of the run (spoofed or broken stamps)')
    run = RunData(name=name, bag_dir=str(os.path.abspath(bag_dir)),
                  series=collector.series(last), scenario_text=collector.scenario_text,
                  scenario=scenario, messages_read=collector.count,
                  messages_expected=expected, problems=problems,
                  skipped={t: tuple(v) for t, v in collector.skipped.items()})
    if collector.path_points is not None:
        run.path_points = collector.path_points
    return run


def _bag_files(bag_dir):
    """(storage files, messages metadata.yaml announces) of the bag folder; BagError for
    a folder that is missing or not a bag."""
    if not bag_dir.exists():
        raise BagError(f'{bag_dir}: no such folder')
    if not bag_dir.is_dir():
        raise BagError(f'{bag_dir}: not a folder (a rosbag2 bag is a folder with '
                       f'metadata.yaml and .mcap files)')
    try:
        metadata = read_metadata(bag_dir)
    except ValueError as error:
        raise BagError(str(error)) from None
    if metadata is None:
        raise BagError(f'{bag_dir}: no metadata.yaml (not a rosbag2 folder, or the '
                       f'recording did not finish){bag_hint(bag_dir)}')
    return _storage_files(bag_dir, metadata)


def _collect(bag_dir, files, collector):
    """Every readable message of the bag into `collector`: with rosbags' reader, or record
    by record where it cannot open the bag. Returns the problems met."""
    # rosbags takes half a second to import: here, not for a command's --help
    from rosbags.rosbag2 import Reader  # noqa: PLC0415 (slow import, not for --help)
    from rosbags.typesys import Stores, get_typestore  # noqa: PLC0415 (as above)
    typestore = get_typestore(Stores.ROS2_JAZZY)
    problems = []
    try:
        reader = Reader(bag_dir)
        reader.open()
    except Exception as error:  # noqa: BLE001 - rosbags raises several kinds
        problems.append(f'rosbags cannot open the bag ({error}); read record by record')
        for path in files:
            if path.suffix != '.mcap':
                problems.append(f'{path.name}: only MCAP files can be read record by record')
                continue
            n, stop = _salvage_mcap(path, collector, typestore)
            if stop:
                problems.append(f'{path.name}: stopped at the first unreadable record after '
                                f'{n} messages ({stop})')
        return problems
    try:
        for conn, _ts, raw in reader.messages():
            collector.add(conn.topic, raw, conn.msgtype, typestore)
    except Exception as error:  # noqa: BLE001
        problems.append(f'stopped at the first unreadable record after '
                        f'{collector.count} messages ({type(error).__name__}: {error})')
    finally:
        reader.close()
    return problems


def _scenario_of(text, problems):
    """The scenario the bag carries, as a dict ({} for none or a text that is no YAML
    mapping; the latter is a problem)."""
    if not text:
        return {}
    try:
        parsed = yaml.safe_load(text)
    except yaml.YAMLError as error:
        problems.append(f'the scenario text is not valid YAML ({error})')
        return {}
    return parsed if isinstance(parsed, dict) else {}


def _stamp_jump(scenario, problems):
    """The nodes' bound on a stamp's jump (s), as the run had it, else config/'s default
    (a value that is no number > 0 is a problem)."""
    default_jump = float(node_defaults('path')['max_stamp_jump'])
    jump = next((section['max_stamp_jump'] for section in (
        scenario_section(scenario, 'path'), scenario_section(scenario, '/**'))
        if 'max_stamp_jump' in section), default_jump)
    try:
        jump = float(jump)
        if not jump > 0.0:
            raise ValueError
    except (TypeError, ValueError):
        problems.append(f'the scenario\'s max_stamp_jump {jump!r} is not a number > 0: '
                        f'{default_jump:g} s (config/) used to find the run\'s instants')
        jump = default_jump
    return jump
