"""What the identification reads: the recorded instants of a manoeuvre run as arrays.

`Samples` holds, per instant (stamp order): the pose eta (world_ned), the velocity
relative to the water nu_r (base_link_frd) and the actuators' actual state (propeller
rad/s, stern plane and rudder rad). `from_run` builds it from a bag read by
auv_bag.bag_reader (odometry, water_velocity, actuator_state or else actuator_cmd passed
through the described vehicle's rate limits); `from_arrays` from a batch run.
"""

from dataclasses import dataclass

import numpy as np

from auv_common import interfaces


@dataclass
class Samples:
    """Instants of one continuous recording (arrays of equal length N)."""

    t: np.ndarray          # (N,) s
    eta: np.ndarray        # (N, 6) [x y z phi theta psi]
    nu_r: np.ndarray       # (N, 6) [u_r v_r w_r p q r]
    act: np.ndarray        # (N, 3) [propeller rad/s, stern plane rad, rudder rad]
    source: str = ''

    def __len__(self):
        return len(self.t)


def slewed(t, commands, rates, start=(0.0, 0.0, 0.0)):
    """The actuators' state at the instants `t` when each command (N, 3) is held from
    its instant to the next and the actuators move towards it at most at `rates`
    (3 numbers, per s), as the plant's actuators do (auv_dynamics.actuators.slew)."""
    state = np.array(start, dtype=float)
    out = np.empty((len(t), 3))
    for k in range(len(t)):
        out[k] = state
        if k + 1 < len(t):
            step = np.asarray(rates) * (t[k + 1] - t[k])
            state = state + np.clip(commands[k] - state, -step, step)
    return out


def from_run(run, vehicle):
    """Samples of a auv_bag.bag_reader.RunData; ValueError naming the bag and what is
    missing. `vehicle` (the described VehicleParams) gives the rate limits used when the
    bag has no actuator_state."""
    for topic in (interfaces.ODOMETRY.name, interfaces.WATER_VELOCITY.name):
        if not run.has(topic):
            raise ValueError(f'{run.bag_dir}: no {topic} messages: not a manoeuvre recording')
    water = run.get(interfaces.WATER_VELOCITY.name)
    odom = run.get(interfaces.ODOMETRY.name)
    tw, iw = np.unique(water.stamp_ns, return_index=True)
    to, io = np.unique(odom.stamp_ns, return_index=True)
    tw, to = tw * 1e-9, to * 1e-9
    # The instants: the stamps of the denser of the two (a driver's water velocity may
    # come at a quarter of the odometry's rate), the other interpolated onto them.
    t = tw if len(tw) >= len(to) else to[(to >= tw[0]) & (to <= tw[-1])]
    nu_r = np.column_stack([np.interp(t, tw, water[f][iw])
                            for f in ('u_r', 'v_r', 'w_r', 'p', 'q', 'r')])
    eta = np.column_stack([np.interp(t, to, odom[f][io]) for f in ('x', 'y', 'z', 'phi',
                                                                   'theta')]
                          + [np.interp(t, to, np.unwrap(odom['psi'][io]))])
    joints = (interfaces.PROPELLER, interfaces.STERN_PLANE, interfaces.RUDDER)
    if run.has(interfaces.ACTUATOR_STATE.name):
        state = run.get(interfaces.ACTUATOR_STATE.name)
        act = np.column_stack([np.interp(t, state.t, state[j]) for j in joints])
    elif run.has(interfaces.ACTUATOR_CMD.name):
        cmd = run.get(interfaces.ACTUATOR_CMD.name)
        index = np.clip(np.searchsorted(cmd.t, t, side='right') - 1, 0, len(cmd) - 1)
        held = np.column_stack([cmd[j][index] for j in joints])
        held[t < cmd.t[0]] = 0.0
        act = slewed(t, held, (vehicle.prop_accel_max, vehicle.fin_rate_max,
                               vehicle.fin_rate_max))
    else:
        raise ValueError(f'{run.bag_dir}: neither actuator_state nor actuator_cmd messages')
    inside = (t >= to[0]) & (t <= to[-1])
    return Samples(t[inside], eta[inside], nu_r[inside], act[inside], source=str(run.bag_dir))
