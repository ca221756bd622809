"""The saturation metrics (auv_eval.metrics, docs/compare.md): the definitions on
made-up signals with answers known by hand, where the limits come from, the report's
table, and the indicator on the limit cycles that method 1 really has on mismatched plants."""

import math
import os

import numpy as np
import pytest

from auv_bag.bag_reader import RunData, Series
from auv_batch.batch import BatchRun, batch_metrics, run_data
from auv_eval.compare import format_value, saturation_table
from auv_eval.compute import compute_metrics
from auv_eval.metrics import MetricSettings
from auv_eval.saturation import (ActuatorRanges, actuator_ranges, burst_durations, limit_bursts,
                                 limit_cycle_time, limit_flags, limit_returns, rate_limited_share)
from auv_bringup.scenario import load_scenario
from auv_common.params import config_dir

SCENARIOS = os.path.join(config_dir(), 'scenarios')
DT = 0.1


def _series(t, **fields):
    return Series(np.rint(np.asarray(t) * 1e9).astype(np.int64),
                  {k: np.asarray(v, dtype=float) for k, v in fields.items()})


def test_flags_and_bursts():
    x = np.array([0.0, 1.0, 1.0, 0.9995, 0.5, -1.0, -1.0, -1.0, 0.2, 1.0])
    flags = limit_flags(x, -1.0, 1.0, tol=1e-3)          # within 0.002 of a limit
    assert flags.tolist() == [0, 1, 1, 1, 0, -1, -1, -1, 0, 1]
    assert limit_bursts(flags) == [(1, 3, 1), (5, 7, -1), (9, 9, 1)]
    t = np.arange(x.size) * DT
    # A command holds until the next sample; the last one for one median period.
    assert burst_durations(t, limit_bursts(flags)) == pytest.approx([0.3, 0.3, 0.1])
    # A propeller with the range [0, max]: 0 is its lower limit.
    assert limit_flags([0.0, 0.0001, 50.0, 159.9], 0.0, 160.0, 1e-3).tolist() == [-1, -1, 0, 1]


def test_returns_need_depth_and_window():
    t = np.arange(0.0, 60.0, DT)
    x = np.zeros_like(t)
    x[10:20] = 1.0        # at the upper limit
    x[30:35] = 1.0        # back at it 1 s later, but it only went to 0.9: no return
    x[20:30] = 0.9
    x[50:60] = -1.0       # the other limit 1.5 s later: a return
    x[75:80] = 1.0        # 1.5 s after, far away between: a return
    x[300:310] = -1.0     # 22 s later: outside the 10 s window, not a return
    bursts = limit_bursts(limit_flags(x, -1.0, 1.0, 1e-3))
    assert len(bursts) == 5
    assert limit_returns(t, x, bursts, -1.0, 1.0, depth=0.25, window=10.0) == [2, 3]
    # Two returns in a chain, from the start of burst 1 to the hold of burst 3.
    assert limit_cycle_time(t, bursts, [2, 3], min_returns=2) == pytest.approx(8.0 - 3.0)
    assert limit_cycle_time(t, bursts, [2, 3], min_returns=3) == 0.0


def test_rate_limited_share():
    t = np.arange(0.0, 1.1, DT)                      # 10 periods
    x = np.concatenate([np.arange(6) * 0.05, np.full(5, 0.25)])   # 0.5 rad/s, then still
    assert rate_limited_share(t, x, rate=0.5, tol=0.01) == pytest.approx(0.5)
    assert rate_limited_share(t, x, rate=0.6, tol=0.01) == 0.0


def _made_up_run(scenario):
    """A 100 s run: converged from 10 s; the rudder chatters between its limits for
    20 s (0.5 s at each), the stern plane sits at +limit for 30 s, the propeller at 0."""
    t = np.arange(0.0, 100.0, DT)
    lim = math.radians(13.6)
    rudder = np.zeros_like(t)
    chatter = (t >= 40.0) & (t < 60.0)
    rudder[chatter] = lim * np.where(np.floor((t[chatter] - 40.0) / 0.5) % 2 == 0, 1, -1)
    stern = np.where((t >= 5.0) & (t < 35.0), lim, 0.01)
    prop = np.zeros_like(t)
    act = _series(t, propeller=prop, stern_plane=stern, rudder=rudder)
    errors = _series(t, x_e=np.zeros_like(t), y_e=np.where(t < 10.0, 5.0, 0.1),
                     z_e=np.zeros_like(t), segment=np.zeros_like(t))
    return RunData(name='made_up', bag_dir='-', scenario=scenario,
                   series={'path/errors': errors, 'actuator_cmd': act, 'actuator_state': act})


SCENARIO = {'/**': {'ros__parameters': {'vehicle': {
    'prop_rpm_max': 1525.0, 'fin_angle_max_deg': 13.6, 'prop_rpm_rate_max': 1000.0,
    'fin_rate_max_deg_s': 30.0}}},
    '/**/autopilot': {'ros__parameters': {'actuators': {'reverse_thrust': False}}}}


def test_saturation_metrics_of_a_made_up_run():
    m = compute_metrics(_made_up_run(SCENARIO), MetricSettings())
    assert m.t_converge_s == pytest.approx(10.0)
    # Rudder: 200 instants at a limit of 1000; 39 returns (40 bursts of 0.5 s, each at
    # the other limit), one chain over the 20 s.
    assert m.rudder_sat_share == pytest.approx(0.2)
    assert m.rudder_sat_share_conv == pytest.approx(200 / 900)
    assert m.rudder_sat_burst_max_s == pytest.approx(0.5)
    assert m.rudder_limit_returns == 39
    assert m.rudder_limit_cycle_share == pytest.approx(20.0 / 100.0)
    # 41 jumps (into the chatter, 39 reversals, out of it) of >= 13.6 deg in 0.1 s, far
    # above 30 deg/s: rate-limited periods by the rule (|step| >= 0.99 x rate x dt).
    assert m.rudder_rate_limited_share == pytest.approx(41 / 999)
    # Stern plane: one 30 s burst, no return, no limit cycle.
    assert m.stern_plane_sat_share == pytest.approx(0.3)
    assert m.stern_plane_sat_share_conv == pytest.approx(250 / 900)
    assert m.stern_plane_sat_burst_max_s == pytest.approx(30.0)
    assert m.stern_plane_limit_returns == 0 and m.stern_plane_limit_cycle_share == 0.0
    # Propeller at 0 all the time: at its lower limit (no reverse thrust).
    assert m.propeller_sat_share == 1.0 and m.propeller_sat_burst_max_s == pytest.approx(100.0)


def test_limits_come_from_the_scenario():
    ranges = actuator_ranges(_made_up_run(SCENARIO))
    assert ranges.prop_min == 0.0
    assert ranges.prop_max == pytest.approx(1525.0 * 2.0 * math.pi / 60.0)
    assert ranges.fin_max == pytest.approx(math.radians(13.6))
    assert ranges.fin_rate == pytest.approx(math.radians(30.0))
    # The plant's section wins over /** (a plant with other limits), and reversing
    # thrust makes -max the propeller's lower limit.
    scenario = dict(SCENARIO)
    scenario['/**/plant'] = {'ros__parameters': {'vehicle': {'fin_angle_max_deg': 20.0}}}
    scenario['/**/autopilot'] = {'ros__parameters': {'actuators': {'reverse_thrust': True}}}
    ranges = actuator_ranges(_made_up_run(scenario))
    assert ranges.fin_max == pytest.approx(math.radians(20.0))
    assert ranges.prop_min == -ranges.prop_max
    m = compute_metrics(_made_up_run(scenario))
    assert m.propeller_sat_share == 0.0          # 0 rpm is mid-range with reverse thrust
    assert m.stern_plane_sat_share == 0.0        # 13.6 deg is inside +-20 deg
    # Without the limits in the scenario: NaN and a note, no guess.
    bare = compute_metrics(_made_up_run({}))
    assert math.isnan(bare.rudder_sat_share)
    assert any('actuator limits' in note for note in bare.notes)


def test_report_table_shows_each_actuator():
    m = compute_metrics(_made_up_run(SCENARIO))
    lines = saturation_table([m], MetricSettings())
    rows = [line for line in lines if line.startswith('| made_up |')]
    assert [row.split(' | ')[1] for row in rows] == ['propeller', 'stern_plane', 'rudder']
    cells = rows[2].rstrip(' |').split(' | ')[2:]
    assert cells == [format_value(v) for v in (
        100 * m.rudder_sat_share, 100 * m.rudder_sat_share_conv, m.rudder_sat_burst_max_s,
        100 * m.rudder_rate_limited_share, m.rudder_limit_returns,
        100 * m.rudder_limit_cycle_share)]
    assert cells[0] == '20' and cells[1] == '22.222' and cells[4] == '39'


def test_batch_run_carries_the_plants_limits():
    """BatchRun's metrics judge limits on the plant's vehicle (plant_vehicle included);
    run_data alone has no scenario, so compute_metrics on it says so."""
    scenario = load_scenario(overrides={'runner': {'duration': 3.0}})
    run = BatchRun(scenario)
    nominal = run.plant.vehicle
    small_fins = nominal.replace(fin_angle_max_deg=5.0)
    ranges = BatchRun(scenario, plant_vehicle=small_fins).actuator_ranges()
    assert ranges.fin_max == pytest.approx(math.radians(5.0))
    result = run.run(stop_on_complete=False)
    assert result.extra['actuator_ranges'] == ActuatorRanges.of_vehicle(nominal, False)
    m = batch_metrics(result)
    # From rest the BASMC asks for full thrust: the propeller is at its limit throughout.
    assert m.propeller_sat_share == 1.0
    assert math.isnan(compute_metrics(run_data(result)).propeller_sat_share)


@pytest.mark.parametrize('plant_file, joint', [('plant_thrust_6x.yaml', 'propeller'),
                                               ('plant_finlift_3x.yaml', 'stern_plane')])
def test_method1_limit_cycles_on_mismatched_plants(plant_file, joint):
    """Reproduced: the paper's BASMC chatters the propeller between
    0 and mid-range when the plant's thrust is 6x the model's, and bangs the stern plane
    between its limits when the fin lift is 3x; the PID holds both."""
    path = os.path.join(SCENARIOS, plant_file)
    for law, lower in (('basmc', True), ('pid', False)):
        scenario = load_scenario(path, overrides={'autopilot': {'law': law}})
        m = batch_metrics(BatchRun(scenario, fast=True).run())
        cycle = getattr(m, f'{joint}_limit_cycle_share')
        if lower:
            assert cycle > 0.5 and getattr(m, f'{joint}_limit_returns') > 40, law
            assert getattr(m, f'{joint}_sat_share') > 0.4, law
        else:
            assert cycle == 0.0 and getattr(m, f'{joint}_limit_returns') <= 1, law
            assert getattr(m, f'{joint}_sat_share') < 0.05, law
