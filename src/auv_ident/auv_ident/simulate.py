"""The manoeuvres flown without ROS: the schedule (auv_ident.schedule) against the
project's plant core, one command per instant as the node answers each odometry.

`fly(plant_vehicle, described, values)` returns the Samples the identification reads:
the plant simulates `plant_vehicle` (a hidden vehicle, say) in still water, the
schedule knows only the `described` vehicle's limits and fin sign. Used by the tests and
docs/ident.md; the graph does the same through the maneuvers node.
"""

from dataclasses import replace

import numpy as np

from auv_common.params import node_defaults
from auv_common.propeller import rad_s_to_rpm, rpm_to_rad_s
from auv_common.vehicle_model import AttitudeSingularityError
from auv_dynamics.plant import ActuatorCommand, Plant, PlantConfig
from auv_ident.fit import MIN_SPEED
from auv_ident.samples import Samples
from auv_ident.schedule import SAFE, Abort, Maneuvers, plan_from_parameters


def maneuver_parameters(overrides=None):
    """The maneuvers node's parameter values: config/ident.yaml's defaults (and the
    shared ones) with `overrides`."""
    values = node_defaults('maneuvers')
    values.update(overrides or {})
    return values


def fly(plant_vehicle, described, values=None, config=None, make_plant=Plant):
    """(Samples, Maneuvers) of the manoeuvres of `values` (maneuver_parameters()) flown
    by a plant of `plant_vehicle`; `config` a PlantConfig (still water at rest by
    default); `make_plant(vehicle, config)` the plant (auv_batch.fast_plant.FastPlant:
    the same trajectory, compiled)."""
    values = maneuver_parameters() if values is None else values
    segments, loops, settings = plan_from_parameters(values, described)
    return fly_schedule(plant_vehicle, Maneuvers(segments, loops, **settings), config,
                        make_plant)


def fly_schedule(plant_vehicle, schedule, config=None, make_plant=Plant):
    """(Samples, schedule) of the Maneuvers `schedule` flown by a plant of
    `plant_vehicle` (as `fly`), one command per instant until it is done or aborts."""
    config = config or PlantConfig.still_water()
    plant = make_plant(plant_vehicle, config)
    out = plant.output()
    rows = []
    while True:
        try:
            command = schedule.command(out.t, out.eta, out.nu_r)
        except Abort:
            command = SAFE
            schedule.done = True
        rows.append((out.t, *out.eta, *out.nu_r, *out.actuators))
        if schedule.done:
            break
        out = plant.step(ActuatorCommand(rpm_to_rad_s(command.rpm), command.stern_plane,
                                         command.rudder))
    data = np.array(rows)
    return Samples(data[:, 0], data[:, 1:7], data[:, 7:13], data[:, 13:16],
                   source='batch'), schedule


def predict_windows(samples, vehicle, window=5.0, make_plant=Plant):
    """(t, measured nu_r, predicted nu_r), arrays over the instants: the model of
    `vehicle` (the plant core, still water) started from the measured state every
    `window` s and driven by the measured actuators (each instant's next actuator state
    as the command) until the next start. Windows slower than auv_ident.fit.MIN_SPEED
    are left out; a window whose simulation fails (an attitude beyond the model's
    range) ends there."""
    period = float(np.median(np.diff(samples.t)))
    base = replace(PlantConfig.still_water(), control_period=period,
                   integration_step=period / max(1, round(period / 0.02)))
    ts, measured, predicted = [], [], []
    k0, n = 0, len(samples)
    while k0 < n - 1:
        k1 = int(np.searchsorted(samples.t, samples.t[k0] + window, side='right')) - 1
        k1 = min(max(k1, k0 + 1), n - 1)
        act = samples.act
        if samples.nu_r[k0, 0] > MIN_SPEED:
            config = replace(base, initial_eta=tuple(samples.eta[k0]),
                             initial_nu=tuple(samples.nu_r[k0]),
                             initial_rpm=rad_s_to_rpm(act[k0, 0]),
                             initial_stern_plane=act[k0, 1], initial_rudder=act[k0, 2])
            plant = make_plant(vehicle, config)
            try:
                for k in range(k0, k1):
                    out = plant.step(ActuatorCommand(*act[k + 1]))
                    ts.append(samples.t[k + 1])
                    measured.append(samples.nu_r[k + 1])
                    predicted.append(out.nu_r)
            except (AttitudeSingularityError, FloatingPointError):
                pass
        k0 = k1
    return np.array(ts), np.array(measured).reshape(-1, 6), np.array(predicted).reshape(-1, 6)
