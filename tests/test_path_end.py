"""The virtual target after an outage and at the path's end, in the core
(auv_path.mission_target, stepped alike by the node and the batch runner) and through
the path node on the wall clock (sync_mode latest) against a driver of the test's own.

After an odometry gap (silence, or refused NaN odometry) the target goes on from where
it was: no step integrates more than one control period, so in no step does it move
more than a period at its law's speed (7), u_F <= |u_r| + k2 |x_e| + |d_x_hat|.

`path/complete` means the vehicle reached the path's end: a target at the end holds
there while the vehicle goes on towards it; the path is complete at the first instant
the vehicle is within target.end_band of the end point, or, target.end_timeout after the
target got there, anyway, named `end not reached: X m from the end`."""

import math
import re
import time

import numpy as np
import pytest
import yaml

from auv_bringup.scenario import load_scenario
from auv_common import interfaces
from auv_common.mission import MissionEnd
from auv_common.params import ConfigError
from auv_path.mission_target import MissionTarget
from auv_path.parameters import mission_target
from auv_path.path_node import check_parameters
from auv_path.virtual_target import VirtualTarget, end_report
from auv_path.waypoint_path import build_path

DT = 0.1
LENGTH = 20.0
STOP = MissionEnd('stop', 20.0, 1.0)
LOITER = MissionEnd('loiter', 20.0, 1.0)


def line():
    return build_path([0.0, 0.0, 5.0, LENGTH, 0.0, 5.0], ['line'], 1.0)


def fly(target, vehicle, steps):
    """Step `target` over `steps` instants of DT with the vehicle at vehicle(t) ->
    (x, y, u_r); returns [(t, out)]."""
    rows = []
    for k in range(steps):
        t = k * DT
        x, y, u_r = vehicle(t)
        rows.append((t, target.step([x, y, 5.0, 0, 0, 0], [u_r, 0, 0, 0, 0, 0],
                                    DT if k else 0.0)))
    return rows


def first(rows, condition):
    return next((i for i, (_, out) in enumerate(rows) if condition(out)), None)


def law_bound(out, u_r, k2):
    """The speed bound of (7) at an instant: |u_r| + k2 |x_e| + |d_x_hat|, m/s."""
    return abs(u_r) + k2 * abs(out.errors[0]) + abs(out.d_x_hat)


def test_after_a_long_gap_the_target_moves_one_period_at_its_law_speed():
    # A 200 m line; the vehicle 2 m abeam at 1 m/s. At t = 5 s the odometry stops for
    # 9.2 s (the vehicle goes on); later a late message (0.13 s) and a second gap.
    k1, k2 = 0.1, 0.2
    path = build_path([0.0, 0.0, 5.0, 200.0, 0.0, 5.0], ['line'], 1.0)
    target = MissionTarget(VirtualTarget(path, k1=k1, k2=k2), STOP, period=DT,
                           end_band=3.0, end_timeout=30.0)
    times = [k * DT for k in range(51)]
    times += [times[-1] + 9.2 + k * DT for k in range(101)]
    times += [times[-1] + 0.13] + [times[-1] + 0.13 + k * DT for k in range(1, 51)]
    times += [times[-1] + 4.0 + k * DT for k in range(51)]
    rows, gaps, previous = [], [], None
    for t in times:
        dt = 0.0 if previous is None else t - previous
        previous = t
        out = target.step([t, 2.0, 5.0, 0, 0, 0], [1.0, 0, 0, 0, 0, 0], dt)
        rows.append((t, dt, out))
        gaps.append(target.steps.gap)
    for (_, _, before), (_, dt, out) in zip(rows, rows[1:]):
        step = min(dt, DT)
        moved = out.s - before.s
        # Explicit Euler over at most one period with the previous instant's law
        assert moved == pytest.approx(step * before.u_F, abs=1e-12)
        assert moved <= DT * law_bound(before, 1.0, k2) + 1e-12
        assert abs(out.d_x_hat - before.d_x_hat) <= DT * k1 * abs(before.errors[0]) + 1e-12
    # At the 9.2 s gap the vehicle went 9.2 m on; the target one period's u_F (~0.1 m),
    # not 9.2 s of it; then it catches up at its law's speed (k2 x_e + d_x_hat above u_r)
    (_, _, before), (_, _, after) = rows[50], rows[51]
    assert after.s - before.s < 0.15 and after.errors[0] > 8.0
    assert after.u_F > 2.5 and after.u_F <= law_bound(after, 1.0, k2)
    # (7)'s own catch-up: x_e'' + k2 x_e' + k1 x_e = 0, the vehicle overtaken within 5 s
    assert min(out.errors[0] for _, _, out in rows[51:101]) < 0.0
    # Each gap named once, at its first step; the late message only counted
    assert [i for i, g in enumerate(gaps) if g is not None] == [51, 203]
    assert gaps[51] == pytest.approx(9.2) and gaps[203] == pytest.approx(4.0)
    assert target.steps.capped == 3


def test_steps_of_one_period_are_integrated_as_they_come():
    # Lockstep (and a wall clock's nanosecond rounding): the limit changes nothing, bit
    # for bit; the paper run keeps its figures.
    limited = MissionTarget(VirtualTarget(line(), k1=0.1, k2=0.2), STOP, period=DT)
    free = MissionTarget(VirtualTarget(line(), k1=0.1, k2=0.2), STOP)
    for k in range(150):
        dt = 0.0 if k == 0 else DT + (1e-9 if k % 3 else -1e-9)
        eta, nu_r = [0.9 * k * DT, 1.5, 5.0, 0, 0, 0.05], [1.0, 0, 0, 0, 0, 0]
        a, b = limited.step(eta, nu_r, dt), free.step(eta, nu_r, dt)
        assert (a.s, a.d_x_hat, a.u_F, a.errors) == (b.s, b.d_x_hat, b.u_F, b.errors)
    assert limited.steps.capped == 0


def behind_the_end(mission_end):
    """(target, rows, the target's arrival at the end, the completion: row indices) of a
    vehicle that says u_r = 1 m/s but makes 0.6 m/s over ground (a head current): with
    k2 small and no adaptation the target outruns it and reaches the end 6-8 m ahead."""
    target = MissionTarget(VirtualTarget(line(), k1=0.0, k2=0.01), mission_end, period=DT,
                           end_band=3.0, end_timeout=30.0)
    rows = fly(target, lambda t: (0.6 * t, 0.0, 1.0), 600)
    arrived = first(rows, lambda out: out.s >= LENGTH)
    done = first(rows, lambda out: out.complete)
    assert arrived is not None and done is not None
    return target, rows, arrived, done


def test_a_vehicle_behind_the_end_completes_the_path_when_it_enters_the_band():
    target, rows, arrived, done = behind_the_end(STOP)
    t_arrived, out = rows[arrived]
    assert np.linalg.norm(out.errors[:3]) > 5.0          # outside the band then
    assert not rows[arrived][1].complete
    # Held at the end, speed 0, while the vehicle closes in
    for _, held in rows[arrived:done]:
        assert held.s == LENGTH and held.u_F == 0.0 and not held.complete
    # Complete at the first instant within 3 m of the end, not one later
    t_done, out = rows[done]
    distance = np.linalg.norm(out.errors[:3])
    assert 2.9 < distance <= 3.0
    assert np.linalg.norm(rows[done - 1][1].errors[:3]) > 3.0
    assert target.end.within and target.end.distance == pytest.approx(distance)
    assert target.end.waited == pytest.approx(t_done - t_arrived, abs=1e-6)
    assert target.end.text.startswith('the vehicle reached the end: ')
    assert all(out.complete for _, out in rows[done:])


def test_a_vehicle_that_misses_the_end_is_named_after_end_timeout():
    # Abeam of the path, 6 m off it: the target follows its along-track position to the
    # end; the vehicle passes 6 m from the end point and never enters the 3 m band.
    target = MissionTarget(VirtualTarget(line(), k1=0.1, k2=0.2), STOP, period=DT,
                           end_band=3.0, end_timeout=5.0)
    rows = fly(target, lambda t: (t, 6.0, 1.0), 400)
    arrived = first(rows, lambda out: out.s >= LENGTH)
    done = first(rows, lambda out: out.complete)
    t_arrived, t_done = rows[arrived][0], rows[done][0]
    assert t_done - t_arrived == pytest.approx(5.0, abs=1e-6)
    assert not any(out.complete for _, out in rows[:done])
    distance = np.linalg.norm(rows[done][1].errors[:3])
    assert distance > 6.0
    assert not target.end.within and target.end.distance == pytest.approx(distance)
    assert target.end.text == (f'end not reached: {distance:.1f} m from the end, outside '
                               'the 3 m band (target.end_band)')


def test_a_vehicle_in_the_band_completes_at_the_targets_arrival_and_timeout_zero_names_at_once():
    on_line = MissionTarget(VirtualTarget(line(), k1=0.1, k2=0.2), STOP, period=DT,
                            end_band=3.0, end_timeout=30.0)
    rows = fly(on_line, lambda t: (t, 0.5, 1.0), 400)
    assert first(rows, lambda out: out.complete) == first(rows, lambda out: out.s >= LENGTH)
    assert on_line.end.within and on_line.end.waited == 0.0
    at_once = MissionTarget(VirtualTarget(line(), k1=0.1, k2=0.2), STOP, period=DT,
                            end_band=3.0, end_timeout=0.0)
    rows = fly(at_once, lambda t: (t, 6.0, 1.0), 400)
    assert first(rows, lambda out: out.complete) == first(rows, lambda out: out.s >= LENGTH)
    assert not at_once.end.within and at_once.end.waited == 0.0


def test_loiter_starts_after_the_vehicle_reached_the_end():
    _, rows, arrived, done = behind_the_end(LOITER)
    assert done - arrived > 10
    # The loiter target appears the instant after completion, not at the arrival
    assert all(out.path_length == LENGTH for _, out in rows[:done + 1])
    assert rows[done + 1][1].path_length != LENGTH and rows[done + 1][1].complete


def test_the_end_is_read_from_the_parameters_and_bad_values_are_refused():
    values = load_scenario().node('path')
    path, target = mission_target(values)
    assert (target.end_band, target.end_timeout, target.steps.period) == (3.0, 30.0, 0.1)
    for key, value, words in (('target.end_timeout', -1.0, '>= 0'),
                              ('target.end_timeout', math.inf, 'finite'),
                              ('target.end_timeout', True, 'finite'),
                              ('control_period', 0.0, '> 0')):
        with pytest.raises(ConfigError) as error:
            check_parameters({**values, key: value})
        assert key in str(error.value) and words in str(error.value), str(error.value)


def test_end_report_wording():
    assert end_report(0.12, 3.0) == (0.12, True, 'the vehicle reached the end: 0.12 m '
                                     'from it, within the 3 m band (target.end_band)')
    assert end_report(8.44, 3.0) == (8.44, False, 'end not reached: 8.4 m from the end, '
                                     'outside the 3 m band (target.end_band)')


# --- Through the path node, on the wall clock ---

PERIOD = 0.1                    # s between the driver's odometry messages
TIMEOUT = 5.0                   # target.end_timeout of the graph tests, s


def node_parameters(tmp_path, **target):
    tree = {'/**': {'use_sim_time': False, 'sync_mode': 'latest'},
            '/**/path': {'path': {'waypoints': [0.0, 0.0, 5.0, LENGTH, 0.0, 5.0],
                                  'segment_types': ['line']},
                         'target': target}}
    file = tmp_path / 'path.yaml'
    file.write_text(yaml.safe_dump({k: {'ros__parameters': v} for k, v in tree.items()}))
    return file


class Driver:
    """The test's vehicle on the public topics: odometry and water velocity every PERIOD
    wall s, stamped with the wall clock, the vehicle at vehicle(t) -> (x, y, u_over_ground,
    u_r) with t the wall s since start(); records target, path/complete and the path's
    /diagnostics."""

    def __init__(self, ros_node, vehicle):
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import TwistStamped
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import JointState
        from auv_common.ros_io import qos_for, read_named_vector, stamp_to_ns
        self.node, self.vehicle = ros_node, vehicle
        self.sent = {}           # stamp ns -> vehicle position (x, y, z)
        self.targets = {}        # stamp ns -> (s, u_F) from path/errors
        self.completions = []    # (complete, stamp ns, distance)
        self.statuses = []
        fields = interfaces.PATH_ERROR_FIELDS

        def on_errors(msg):
            values, _ = read_named_vector(msg, fields)
            self.targets[stamp_to_ns(msg.header.stamp)] = (values[fields.index('s')],
                                                           values[fields.index('u_F')])

        def on_complete(msg):
            values, _ = read_named_vector(msg, interfaces.PATH_COMPLETE_FIELDS)
            self.completions.append((values[0] == 1.0, stamp_to_ns(msg.header.stamp),
                                     values[1]))

        ros_node.create_subscription(JointState, '/auv/' + interfaces.PATH_ERRORS.name,
                                     on_errors, qos_for(interfaces.PATH_ERRORS))
        ros_node.create_subscription(JointState, '/auv/' + interfaces.PATH_COMPLETE.name,
                                     on_complete, qos_for(interfaces.PATH_COMPLETE))
        ros_node.create_subscription(
            DiagnosticArray, interfaces.DIAGNOSTICS.name,
            lambda m: self.statuses.extend(s for s in m.status if s.name == 'auv_path/path'),
            qos_for(interfaces.DIAGNOSTICS))
        self.pub_odom = ros_node.create_publisher(
            Odometry, '/auv/' + interfaces.ODOMETRY.name, qos_for(interfaces.ODOMETRY))
        self.pub_water = ros_node.create_publisher(
            TwistStamped, '/auv/' + interfaces.WATER_VELOCITY.name,
            qos_for(interfaces.WATER_VELOCITY))
        self.Odometry, self.TwistStamped = Odometry, TwistStamped
        self.t0 = None
        self.next_send = None

    def start(self):
        self.t0 = self.next_send = time.monotonic()

    def send(self, eta=None):
        from auv_common.ros_io import fill_odometry, fill_twist, stamp_to_ns
        x, y, u, u_r = self.vehicle(time.monotonic() - self.t0)
        stamp = self.node.get_clock().now().to_msg()
        eta = [x, y, 5.0, 0.0, 0.0, 0.0] if eta is None else eta
        self.pub_water.publish(fill_twist(self.TwistStamped(), stamp, [u_r, 0, 0, 0, 0, 0]))
        self.pub_odom.publish(fill_odometry(self.Odometry(), stamp, eta, [u, 0, 0, 0, 0, 0]))
        self.sent[stamp_to_ns(stamp)] = np.array(eta[:3])

    def run_until(self, condition, timeout, sending=lambda: True):
        """Drive (a message every PERIOD while sending()) until condition(), at most
        `timeout` wall s; returns condition()."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if condition():
                return True
            if time.monotonic() >= self.next_send:
                self.next_send += PERIOD
                if sending():
                    self.send()
            self.node.spin_until(lambda: time.monotonic() >= self.next_send or condition(),
                                 timeout=PERIOD)
        return condition()

    def complete(self):
        return [c for c in self.completions if c[0]]

    def arrival_ns(self):
        """The first instant the target was at the path's end."""
        at_end = [ns for ns, (s, _) in self.targets.items() if s >= LENGTH - 1e-9]
        return min(at_end) if at_end else None


def start_path(launcher, ros_node, tmp_path, **target):
    proc = launcher.start('auv_path', 'path', params_files=[node_parameters(
        tmp_path, **{'end_timeout': TIMEOUT, **target})])
    assert ros_node.spin_until(lambda: ros_node.count_subscribers(
        '/auv/' + interfaces.ODOMETRY.name) >= 1, 60.0), proc.describe_exit()
    return proc


def test_the_path_node_holds_the_target_until_the_bound_then_names_the_end_not_reached(
        launcher, ros_node, tmp_path):
    # 6 m abeam of the path at 1 m/s: it passes the end 6 m off and goes on.
    driver = Driver(ros_node, lambda t: (t, 6.0, 1.0, 1.0))
    proc = start_path(launcher, ros_node, tmp_path, start='nearest')
    driver.start()
    # The latched "not complete" first: the completion pipe is live
    assert driver.run_until(lambda: driver.completions and driver.targets, 60.0), \
        proc.describe_exit()
    assert not driver.completions[0][0]
    assert driver.run_until(lambda: driver.complete(), 120.0), proc.describe_exit()
    (_, stamp_ns, distance), = driver.complete()
    assert driver.run_until(lambda: stamp_ns in driver.targets, 30.0)
    arrival = driver.arrival_ns()
    assert arrival is not None
    # Not before the bound: complete TIMEOUT s after the target's arrival (the instants
    # come every ~PERIOD: the first at or after the bound), with the target held meanwhile
    assert TIMEOUT - 1e-3 <= (stamp_ns - arrival) * 1e-9 < TIMEOUT + 1.0
    held = [driver.targets[ns] for ns in driver.targets if arrival <= ns <= stamp_ns]
    assert len(held) > 20 and all(s == LENGTH and u == 0.0 for s, u in held)
    # The distance of that instant's vehicle: outside the band
    expected = np.linalg.norm(driver.sent[stamp_ns] - [LENGTH, 0.0, 5.0])
    assert distance == pytest.approx(expected, abs=1e-6) and distance > 6.0
    # Named on /diagnostics with the keys the verdict reads
    assert ros_node.spin_until(lambda: any(
        s.message.startswith('end not reached: ') for s in driver.statuses), 30.0)
    status = next(s for s in driver.statuses if s.message.startswith('end not reached: '))
    values = {v.key: v.value for v in status.values}
    assert values['vehicle_within_end_band'] == 'false'
    assert float(values['vehicle_end_distance_m']) == pytest.approx(distance, abs=1e-3)
    assert status.message.startswith(f'end not reached: {distance:.1f} m from the end')
    assert status.level == status.WARN
    with open(proc.log_path, encoding='utf-8') as log:
        text = log.read()
    assert 'the target holds there until the vehicle is within 3 m' in text
    assert text.count('end not reached: ') == 1


def test_the_path_node_completes_the_path_when_the_vehicle_enters_the_band(
        launcher, ros_node, tmp_path):
    # 0.6 m/s over ground on the line, u_r = 1 m/s: the target (k2 small, no adaptation)
    # outruns it and waits at the end; the vehicle gets there before the bound
    # (here 20 s).
    driver = Driver(ros_node, lambda t: (0.6 * t, 0.0, 0.6, 1.0))
    proc = start_path(launcher, ros_node, tmp_path, k1=0.0, k2=0.01, end_timeout=20.0)
    driver.start()
    assert driver.run_until(lambda: driver.completions and driver.targets, 60.0), \
        proc.describe_exit()
    assert driver.run_until(lambda: driver.complete(), 120.0), proc.describe_exit()
    (_, stamp_ns, distance), = driver.complete()
    assert driver.run_until(lambda: stamp_ns in driver.targets, 30.0)
    arrival = driver.arrival_ns()
    assert arrival is not None and stamp_ns > arrival
    # At the first instant within the band
    distances = {ns: np.linalg.norm(p - [LENGTH, 0.0, 5.0]) for ns, p in driver.sent.items()}
    computed = sorted(ns for ns in driver.targets if arrival <= ns <= stamp_ns)
    assert distances[computed[0]] > 3.5                  # outside when the target arrived
    assert all(distances[ns] > 3.0 for ns in computed[:-1])
    assert computed[-1] == stamp_ns and distance == pytest.approx(distances[stamp_ns])
    assert distance <= 3.0
    assert ros_node.spin_until(lambda: any(
        {v.key: v.value for v in s.values}.get('vehicle_within_end_band') == 'true'
        for s in driver.statuses), 30.0)
    status = next(s for s in driver.statuses if {v.key: v.value for v in s.values}.get(
        'vehicle_within_end_band') == 'true')
    assert status.level == status.OK and 'the vehicle reached the end: ' in status.message


def test_the_path_node_resumes_without_a_jump_after_silence_and_refused_odometry(
        launcher, ros_node, tmp_path):
    # 2 m abeam at 1 m/s on the wall clock; the driver goes silent for 3 s (past the 2 s
    # input timeout), then sends NaN odometry (refused) for 2 s; the vehicle goes on.
    driver = Driver(ros_node, lambda t: (t, 2.0, 1.0, 1.0))
    proc = start_path(launcher, ros_node, tmp_path, start='nearest')
    driver.start()
    assert driver.run_until(lambda: len(driver.targets) >= 10, 60.0), proc.describe_exit()
    def send_nan():
        driver.send([math.nan] * 6)
        return False

    phases = (('silent', 3.0), ('send', 2.0), ('nan', 2.0), ('send', 2.0))
    for mode, seconds in phases:
        end = time.monotonic() + seconds
        if mode == 'nan':
            driver.run_until(lambda: time.monotonic() >= end, seconds + 1.0,
                             sending=send_nan)
        else:
            driver.run_until(lambda: time.monotonic() >= end, seconds + 1.0,
                             sending=lambda: mode == 'send')
    last_good = max(ns for ns, p in driver.sent.items() if np.all(np.isfinite(p)))
    assert ros_node.spin_until(lambda: last_good in driver.targets, 30.0)
    good = sorted(ns for ns, p in driver.sent.items() if np.all(np.isfinite(p)))
    computed = sorted(driver.targets)
    gaps = 0
    for a, b in zip(computed, computed[1:]):
        if any(a < ns < b for ns in good):
            continue        # an answer we did not receive: not one step
        dt = (b - a) * 1e-9
        (s_a, u_a), (s_b, _) = driver.targets[a], driver.targets[b]
        # One step of explicit Euler, over at most one control period (auv_path.time_step)
        step = dt if dt <= PERIOD * (1.0 + 1e-6) else PERIOD
        assert s_b - s_a == pytest.approx(step * u_a, abs=1e-9), (dt, s_a, s_b, u_a)
        if dt > 1.5:
            gaps += 1
            # The vehicle went on 2-3 m; the target one period at its speed then
            assert s_b - s_a < 0.2
            assert driver.sent[b][0] - driver.sent[a][0] > 1.5
            # ... and then catches up: u_F above u_r by the law's k2 x_e
            assert driver.targets[b][1] > 1.2
    assert gaps == 2
    with open(proc.log_path, encoding='utf-8') as log:
        text = log.read()
    # Each outage named once; a loaded machine may also name short gaps (a late sample,
    # 0.2 s: an instant missed), which are not the outages.
    named = [float(x) for x in re.findall(r'odometry gap of ([0-9.]+) s', text)]
    assert len([g for g in named if g > 1.5]) == 2, text
    assert 'target stepped as one control period (0.1 s)' in text
