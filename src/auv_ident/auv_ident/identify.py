"""python -m auv_ident.identify BAG... -o vehicle.yaml: the vehicle.* model from manoeuvre
recordings (docs/ident.md).

Reads each bag (auv_bag.bag_reader), fits the coefficients of auv_ident.fit against the
described vehicle (`--prior FILE`, a parameter file with `vehicle.*` in `/**`; default
config/remus100.yaml), prints each coefficient with its 95 % confidence interval, the
fit's residuals per degree of freedom and what the identified model predicts (steady
speed at the nominal rpm, turn radius at full rudder at u_rd), the turn and vertical
radius, climb and dive MEASURED at each speed of the plan (auv_ident.measure, the plan's
segments found again by replaying the schedule, `--plan FILE`) beside the model's, and
each manoeuvre that did not settle; writes the parameter file
`/**: ros__parameters: vehicle: ...` that nodes and scenarios take as it is (the
measured figures in its `# maneuvering.*` comment lines), and with
`--plots DIR` the measured against the predicted generalized forces.
Bad input: one line naming what is wrong, exit code 2.
"""

import argparse
import dataclasses
import math
import os
import sys

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402

import numpy as np  # noqa: E402

from auv_bag.bag_reader import BagError, read_run  # noqa: E402
from auv_common import propeller  # noqa: E402
from auv_common.params import (ConfigError, node_defaults, read_parameter_file,  # noqa: E402
                               vehicle_from_parameters)
from auv_common.vehicle import VehicleParams  # noqa: E402
from auv_ident import measure  # noqa: E402
from auv_ident.fit import FITTED, fit  # noqa: E402
from auv_ident.samples import from_run  # noqa: E402
from auv_ident.schedule import Maneuvers, plan_from_parameters  # noqa: E402
from auv_ident.simulate import predict_windows  # noqa: E402
from auv_path.feasibility import maneuver_limits  # noqa: E402


def steady_speed(vehicle, rpm):
    """Straight, level, fins neutral: u = sqrt(T(rpm) / -X_uu), m/s (the surge balance
    of the model; T the propeller law's at rpm)."""
    thrust = propeller.thrust(vehicle, propeller.rpm_to_rad_s(rpm))
    return math.sqrt(thrust / -vehicle.X_uu) if vehicle.X_uu < 0.0 else math.inf


def predictions(vehicle, u_rd):
    """{what: value} the model predicts: the targets of docs/ident.md, and the
    feasibility check's vertical radius, climb and dive at full stern plane."""
    limits = maneuver_limits(vehicle, float(u_rd))
    return {'steady speed at prop_nominal_rpm, m/s':
            steady_speed(vehicle, vehicle.prop_nominal_rpm),
            f'turn radius at full rudder, u_rd = {u_rd:g} m/s, m': limits.turn_radius,
            'vertical radius at full stern plane, m': limits.pitch_radius,
            'climb at full stern plane, deg': math.degrees(limits.climb),
            'dive at full stern plane, deg': math.degrees(limits.dive)}


def parameter_yaml(result, sources, figures=None):
    """The text of the parameter file of the identified vehicle: every vehicle.* (fitted
    ones with their interval and the prior as a comment), and the figures measured per
    speed (auv_ident.measure.table) as its `# maneuvering.*` comment lines."""
    fitted = {c.name: c for c in result.coefficients}
    lines = ['# The vehicle identified by python -m auv_ident.identify from',
             *[f'#   {s}' for s in sources],
             f'# ({result.rows} instants). Fitted coefficients: the value, its 95 % '
             'interval, the prior;',
             '# the others are the described vehicle\'s. docs/ident.md.',
             '/**:', '  ros__parameters:', '    vehicle:']
    for field in dataclasses.fields(VehicleParams):
        value = getattr(result.vehicle, field.name)
        line = f'      {field.name}: {value!r}'
        if field.name in fitted:
            c = fitted[field.name]
            interval = f'on bound {c.bound}' if c.bound else f'+- {c.ci95:.3g}'
            line = f'{line:<44s} # {interval}, prior {c.prior:g}'
        lines.append(line)
    if figures:
        lines += measure.table_lines(figures)
    return '\n'.join(lines) + '\n'


# What each degree of freedom's coefficients predict, and the manoeuvres that inform
# them (auv_ident.schedule's plan): the words of the report's "what this means".
WEAKENS = {'surge': ('the steady speed at an rpm', 'the rpm ladder'),
           'sway': ('the turn radius', 'the circles and the zig-zags'),
           'yaw': ('the turn radius', 'the circles and the zig-zags'),
           'heave': ('the vertical radius, the climb and the dive', 'the pitch and depth steps'),
           'pitch': ('the vertical radius, the climb and the dive',
                     'the pitch and depth steps')}


def dof_of(name):
    """The degree of freedom whose equation holds the fitted coefficient `name`."""
    return next(dof for dof, names in FITTED.items() if name in names)


def meaning(result):
    """Lines in words of what the coefficients on a bound and those of a sign opposite
    to the description's mean for the fit: which prediction each weakens, and which
    manoeuvres would inform it. [] when there are none."""
    held = [c for c in result.coefficients if c.bound]
    odd = [c for c in result.coefficients if not c.bound and c.prior * c.value < 0.0]
    lines = []
    for c in held:
        weak, manoeuvres = WEAKENS[dof_of(c.name)]
        lines.append(f'- {c.name} is held at its bound {c.bound} (the physics\' side of 0): '
                     f'the data alone would give it the wrong sign, so its term is '
                     f'switched off and the prediction of {weak} rests on the other terms of '
                     f'its equation; '
                     f'more of {manoeuvres} (at the mission\'s speed) would inform it.')
    for c in odd:
        weak, manoeuvres = WEAKENS[dof_of(c.name)]
        sure = abs(c.value) > c.ci95
        lines.append(f'- {c.name} came out {c.value:.4g} against the description\'s '
                     f'{c.prior:.4g}: ' + (
                         'the data are sure of it (its interval excludes 0): the vehicle '
                         'differs from its description here' if sure else
                         'its interval includes 0: the data cannot tell its sign') +
                     f'; the prediction of {weak} depends on it.')
    return ['', 'what this means for the fit:', *lines] if lines else []


def report(result, u_rd):
    """The printed summary: coefficients, residuals, predictions."""
    out = [f'{result.rows} instants fitted', '',
           f'{"coefficient":<22s}{"prior":>12s}{"identified":>14s}{"95 % interval":>16s}']
    for c in result.coefficients:
        interval = f'on bound {c.bound}' if c.bound else '+- ' + format(c.ci95, '.3g')
        line = f'{c.name:<22s}{c.prior:>12.5g}{c.value:>14.5g}{interval:>16s}'
        if c.bound:
            line += f'   (not determined: unbounded {c.unbounded:.4g})'
        elif c.prior * c.value < 0.0:
            line += '   (sign opposite to the description\'s)'
        out.append(line)
    held = [c.name for c in result.coefficients if c.bound]
    if held:
        out += ['', f'on their bound (the data did not determine them; the unbounded fit '
                f'would give them the wrong sign): {", ".join(held)}']
    out += meaning(result)
    out += ['', f'{"residual (N, N m)":<22s}{"prior rms":>12s}{"fitted rms":>14s}{"R^2":>10s}']
    for dof, (before, after, r2) in result.residuals.items():
        out.append(f'{dof:<22s}{before:>12.4g}{after:>14.4g}{r2:>10.5f}')
    out += ['', f'{"prediction":<52s}{"prior":>10s}{"identified":>12s}']
    for (what, before), after in zip(predictions(result.prior, u_rd).items(),
                                     predictions(result.vehicle, u_rd).values()):
        out.append(f'{what:<52s}{before:>10.3f}{after:>12.3f}')
    return '\n'.join(out)


def measured_report(result, figures):
    """Lines: per speed, the turn and vertical radius, climb and dive measured on the
    manoeuvres beside the identified model's prediction (auv_path.feasibility), and each
    manoeuvre whose response did not settle."""
    out = ['', 'measured on the manoeuvres (steady track) against the identified model, a '
           'fin at its limit:',
           f'{"speed m/s":<10s}{"rpm":>8s}{"turn radius m":>20s}{"vertical radius m":>20s}'
           f'{"climb deg":>18s}{"dive deg":>18s}']
    for k, speed in enumerate(figures['speeds']):
        model = maneuver_limits(result.vehicle, speed)
        pairs = ((figures['turn_radius'][k], model.turn_radius),
                 (figures['vertical_radius'][k], model.pitch_radius),
                 (figures['climb_deg'][k], math.degrees(model.climb)),
                 (figures['dive_deg'][k], math.degrees(model.dive)))
        cells = [f'{f"{got:.2f} / {want:.2f}":>{width}s}'
                 for (got, want), width in zip(pairs, (20, 20, 18, 18))]
        out.append(f'{speed:<10g}{figures["rpm"][k]:>8.0f}' + ''.join(cells))
    out.append('(measured / model; rpm: what the trim pass gave the speed, straight and '
               'level)')
    for line in figures['unsettled']:
        out.append(f'did not settle (its figures left out): {line}')
    return out


def flown_of(samples, prior, plan):
    """What the plan `plan` (the maneuvers node's parameters) flew in `samples`: the
    schedule replayed over the recorded instants (auv_ident.measure.replay)."""
    segments, loops, settings = plan_from_parameters(plan, prior, 'the plan')
    return measure.replay(samples, Maneuvers(segments, loops, **settings))


def plan_values(path):
    """The maneuvers parameters of the plan flown: config/ident.yaml's, with the /** and
    /**/maneuvers sections of `path` (None: as they are)."""
    values = node_defaults('maneuvers')
    if path is not None:
        nodes = read_parameter_file(path)
        for section in ('/**', '/**/maneuvers', 'maneuvers', '/maneuvers'):
            values.update(nodes.get(section, {}))
    return values


def plot(result, folder, samples=()):
    """<folder>/forces.png: per degree of freedom, the measured M nu_r' against the
    identified model's F over the instants; <folder>/predictions.png: u_r, w_r, q, r
    measured against the identified model simulated from the measured state every 5 s
    (auv_ident.simulate.predict_windows), for each Samples. Returns the paths and the
    RMS of those prediction errors ({quantity: rms})."""
    os.makedirs(folder, exist_ok=True)
    dofs = list(result.measured)
    fig, axes = plt.subplots(len(dofs), 1, figsize=(11, 2.2 * len(dofs)), sharex=True)
    for ax, dof in zip(axes, dofs):
        ax.plot(result.t, result.measured[dof], lw=0.8, label='measured M dnu_r/dt')
        ax.plot(result.t, result.predicted[dof], lw=0.8, ls='--', label='identified model F')
        ax.set_ylabel(f'{dof}\n{"N" if dof in ("surge", "sway", "heave") else "N m"}')
        ax.grid(alpha=0.3)
    axes[0].legend(loc='upper right', fontsize=8)
    axes[-1].set_xlabel('t, s (instants of all bags in turn)')
    fig.tight_layout()
    path = os.path.join(folder, 'forces.png')
    fig.savefig(path, dpi=110)
    plt.close(fig)
    paths, errors = [path], {}
    quantities = (('u_r', 0, 'm/s'), ('w_r', 2, 'm/s'), ('q', 4, 'rad/s'), ('r', 5, 'rad/s'))
    for index, s in enumerate(samples):
        t, measured, predicted = predict_windows(s, result.vehicle)
        if not len(t):
            continue
        fig, axes = plt.subplots(len(quantities), 1, figsize=(11, 8), sharex=True)
        for ax, (name, j, unit) in zip(axes, quantities):
            ax.plot(t, measured[:, j], '.', ms=1.5, label='measured')
            ax.plot(t, predicted[:, j], '.', ms=1.5, label='identified model, 5 s windows')
            ax.set_ylabel(f'{name}, {unit}')
            ax.grid(alpha=0.3)
            errors.setdefault(name, []).append(predicted[:, j] - measured[:, j])
        axes[0].legend(loc='upper right', fontsize=8, markerscale=6)
        axes[-1].set_xlabel('t, s')
        fig.tight_layout()
        paths.append(os.path.join(folder, f'predictions_{index}.png'))
        fig.savefig(paths[-1], dpi=110)
        plt.close(fig)
    return paths, {k: float(np.sqrt(np.mean(np.concatenate(v) ** 2))) for k, v in errors.items()}


def load_prior(path):
    """The described VehicleParams: config's vehicle.* overridden by `path`'s /** (None:
    config/remus100.yaml as it is). ConfigError / ValueError naming the file."""
    values = node_defaults('plant')
    if path is not None:
        nodes = read_parameter_file(path)
        given = {k: v for k, v in nodes.get('/**', {}).items() if k.startswith('vehicle.')}
        if not given:
            raise ConfigError(f'{path}: no vehicle.* parameters in its /** section')
        values.update(given)
    return vehicle_from_parameters(values, path or 'config/remus100.yaml')


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog='python -m auv_ident.identify',
        description='Fit the vehicle.* model to manoeuvre bags (docs/ident.md).')
    parser.add_argument('bags', nargs='+', metavar='BAG', help='rosbag2 folders of '
                        'auv_ident maneuvers runs')
    parser.add_argument('-o', '--output', required=True, help='parameter file to write')
    parser.add_argument('--prior', help='parameter file describing the vehicle (vehicle.* '
                        'in /**); default config/remus100.yaml')
    parser.add_argument('--prior-sd', type=float, default=1.0, help='prior standard '
                        'deviation of each fitted coefficient, a fraction of its prior '
                        'value (default 1.0)')
    parser.add_argument('--u-rd', type=float, default=None, help='speed of the turn-radius '
                        'prediction, m/s (default: u_rd of config/run.yaml)')
    parser.add_argument('--plan', metavar='FILE', help='parameter file of the manoeuvres '
                        'flown (its /** and /**/maneuvers sections; default '
                        'config/ident.yaml): their segments are found again in the bags')
    parser.add_argument('--plots', metavar='DIR', help='write the measured-against-'
                        'predicted figure here')
    args = parser.parse_args(argv)
    try:
        if not (math.isfinite(args.prior_sd) and args.prior_sd > 0.0):
            raise ValueError(f'--prior-sd: must be > 0, got {args.prior_sd!r}')
        u_rd = node_defaults('path')['u_rd'] if args.u_rd is None else args.u_rd
        if not (math.isfinite(u_rd) and u_rd > 0.0):
            raise ValueError(f'--u-rd: must be > 0 m/s, got {u_rd!r}')
        prior = load_prior(args.prior)
        samples = [from_run(read_run(bag), prior) for bag in args.bags]
        result = fit(samples, prior, prior_sd=args.prior_sd)
        plan = plan_values(args.plan)
        figures = measure.table([(s, flown_of(s, prior, plan)) for s in samples],
                                float(plan['steady_time']))
    except (BagError, ConfigError, ValueError) as error:
        print(f'identify: {error}', file=sys.stderr)
        return 2
    print('\n'.join([report(result, u_rd), *measured_report(result, figures)]))
    with open(args.output, 'w', encoding='utf-8') as stream:
        stream.write(parameter_yaml(result, [os.path.abspath(b) for b in args.bags],
                                    figures))
    print(f'\nwrote {args.output}')
    if args.plots:
        paths, errors = plot(result, args.plots, samples)
        print('5 s prediction error (rms): ' + ', '.join(f'{k} {v:.3g}'
                                                          for k, v in errors.items()))
        for path in paths:
            print(f'wrote {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
