"""A Monte Carlo sweep: the sweep file (Sweep, load_sweep), the samples it draws (a pure
function of the seed: sample, plant_vehicle) and its failure rules (classify).

A sample is numpy default_rng(seed) drawing scenario overrides (currents, initial state,
any parameter) plus per-coefficient factors on the PLANT's hydrodynamic coefficients (the
autopilot keeps the nominal ones). Run i of a sweep has seed = sweep.seed + i, the same
for every method, so the methods meet the same samples. The format is in docs/batch.md.
"""

import math
import os
from dataclasses import dataclass, field

import numpy as np

from auv_common.params import ConfigError, config_dir, read_yaml, vehicle_from_parameters
from auv_common.vehicle import HYDRODYNAMIC_COEFFICIENTS
from auv_eval.metrics import MetricSettings

DISTRIBUTIONS = ('uniform', 'normal', 'lognormal', 'choice')
# The metrics of the report (RunMetrics names); every scalar metric goes to the CSV.
REPORT_METRICS = ('path_fraction', 't_converge_s', 'rms_cross_track_conv_m',
                  'rms_y_e_conv_m', 'rms_z_e_conv_m', 'max_y_e_conv_m', 'max_z_e_conv_m',
                  'max_overshoot_y_m', 'max_overshoot_z_m', 'steady_y_mean_m',
                  'steady_z_mean_m', 'stern_plane_tv_radps', 'rudder_tv_radps',
                  'stern_plane_cmd_tv_after_radps', 'rudder_cmd_tv_after_radps',
                  'propeller_steps_after', 'path_distance_mean_after_m',
                  'x_tau_abs_integral_ns')
# The metric a sweep adds to RunMetrics' (cross_track_of): its label, unit, factor SI ->
# shown and which way it is better, as the rows of metrics.METRIC_TABLE.
DERIVED_METRICS = {'rms_cross_track_conv_m': (
    'RMS cross-track sqrt(y_e² + z_e²), converged', 'm', 1.0, 'lower')}
# The paired comparison of the report (sweep.compare overrides them).
BOOTSTRAP_RESAMPLES = 10000      # percentile bootstrap over seeds
BOOTSTRAP_CONFIDENCE = 0.95      # of the interval of the median paired difference
BOOTSTRAP_SEED = 0               # numpy default_rng seed of the resampling
SWEEP_KEYS = {'name', 'methods', 'runs', 'seed', 'sample', 'failure', 'metrics', 'compare'}
COMPARE_KEYS = {'reference', 'all_pairs', 'resamples', 'confidence', 'seed'}
CURRENT_KEYS = {'speed', 'direction', 'vertical'}
FAILURE_KEYS = {'max_rms_cross_track_m', 'require_complete'}


@dataclass
class Sweep:
    """A parsed, checked sweep file (see docs/batch.md)."""

    name: str
    methods: dict                 # method name -> scenario file path (or list of paths)
    runs: int                     # runs per method
    seed: int                     # seed of run 0
    overrides: dict               # {section: {dotted: distribution or value}}
    current: dict                 # {'speed'|'direction'|'vertical': distribution}
    coefficients: dict            # {'all' | coefficient name: distribution}
    max_rms_cross_track_m: float  # failure threshold after convergence
    require_complete: bool        # failure when the path is not completed
    source: str = ''
    metric_settings: dict = field(default_factory=dict)
    fast: bool = True             # compiled plant RK4 (False: the plain-Python Plant)
    reference: str = ''           # the paired comparison's reference method ('': the first)
    all_pairs: bool = False       # True: every pair of methods, not each against reference
    resamples: int = BOOTSTRAP_RESAMPLES
    confidence: float = BOOTSTRAP_CONFIDENCE
    bootstrap_seed: int = BOOTSTRAP_SEED

    def seeds(self):
        return [self.seed + i for i in range(self.runs)]

    def comparisons(self):
        """The (method, reference) pairs of the paired comparison: each method against the
        reference (default the first), or every pair (all_pairs) in the file's order."""
        names = list(self.methods)
        if self.all_pairs:
            return [(b, a) for i, a in enumerate(names) for b in names[i + 1:]]
        reference = self.reference or names[0]
        return [(m, reference) for m in names if m != reference]

    def to_dict(self):
        """A plain dict (sent to worker processes / Dask workers)."""
        return dict(self.__dict__)


def as_sweep(sweep):
    """`sweep` itself, or the Sweep of its to_dict() (what a worker receives)."""
    return sweep if isinstance(sweep, Sweep) else Sweep(**sweep)


def metric_settings(values):
    """The MetricSettings of a dict of its fields (sweep.metrics)."""
    return MetricSettings(**values)


# --- The sweep file ---
def _check_distribution(where, spec):
    """Raise ConfigError unless `spec` is a value, a list of specs or {kind: args}."""
    if isinstance(spec, list):
        for i, item in enumerate(spec):
            _check_distribution(f'{where}[{i}]', item)
        return
    if not isinstance(spec, dict):
        if not isinstance(spec, (int, float, str, bool)):
            raise ConfigError(f'{where}: expected a value or a distribution, got {spec!r}')
        return
    if len(spec) != 1 or next(iter(spec)) not in DISTRIBUTIONS:
        raise ConfigError(f'{where}: a distribution is one of {DISTRIBUTIONS} with its '
                          f'arguments, e.g. {{uniform: [0.0, 1.0]}}; got {spec!r}')
    kind, args = next(iter(spec.items()))
    if kind == 'choice':
        if not isinstance(args, list) or not args:
            raise ConfigError(f'{where}: choice needs a non-empty list, got {args!r}')
        return
    if (not isinstance(args, list) or len(args) != 2
            or not all(isinstance(a, (int, float)) and math.isfinite(a) for a in args)):
        raise ConfigError(f'{where}: {kind} needs two finite numbers, got {args!r}')
    if kind == 'uniform' and not args[0] <= args[1]:
        raise ConfigError(f'{where}: uniform needs low <= high, got {args}')
    if kind in ('normal', 'lognormal') and not args[1] >= 0:
        raise ConfigError(f'{where}: {kind} needs sigma >= 0, got {args}')


def load_sweep(path):
    """The Sweep of a YAML file; ConfigError naming the file and the key that is wrong."""
    tree = read_yaml(path)
    if not isinstance(tree, dict) or not isinstance(tree.get('sweep'), dict):
        raise ConfigError(f'{path}: expected a top-level mapping "sweep:"')
    sw = dict(tree['sweep'])
    unknown = set(sw) - SWEEP_KEYS
    if unknown:
        raise ConfigError(f'{path}: sweep: unknown keys {sorted(unknown)} '
                          f'(known {sorted(SWEEP_KEYS)})')
    methods = _load_methods(path, sw.get('methods'))
    runs, seed = sw.get('runs'), sw.get('seed', 0)
    if not isinstance(runs, int) or isinstance(runs, bool) or runs < 1:
        raise ConfigError(f'{path}: sweep.runs: expected an integer >= 1, got {runs!r}')
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise ConfigError(f'{path}: sweep.seed: expected an integer >= 0, got {seed!r}')
    overrides, current, coefficients = _load_sample(path, sw.get('sample') or {})
    threshold, require_complete = _load_failure(path, sw.get('failure') or {})
    settings = sw.get('metrics') or {}
    try:
        metric_settings(settings)
    except (TypeError, ValueError) as error:
        raise ConfigError(f'{path}: sweep.metrics: {error}') from None
    compare = _load_compare(path, sw.get('compare') or {}, methods)
    return Sweep(name=str(sw.get('name', os.path.splitext(os.path.basename(path))[0])),
                 methods=methods, runs=runs, seed=seed, overrides=overrides,
                 current=current, coefficients=coefficients,
                 max_rms_cross_track_m=threshold, require_complete=require_complete,
                 source=os.path.abspath(path), metric_settings=dict(settings), **compare)


def _load_methods(path, methods):
    """{method: scenario file or list of files} of sweep.methods, each file found
    beside the sweep file or in config/ (absolute paths)."""
    if not isinstance(methods, dict) or not methods:
        raise ConfigError(f'{path}: sweep.methods: expected {{name: scenario file}}')
    base = os.path.dirname(os.path.abspath(path))
    resolved = {}
    for name, files in methods.items():
        if isinstance(files, str):
            files = [files]
        if not isinstance(files, list) or not files or \
                not all(isinstance(f, str) for f in files):
            raise ConfigError(f'{path}: sweep.methods.{name}: expected a scenario file or a '
                              f'list of them, got {files!r}')
        found_files = []
        for scenario in files:
            candidates = [os.path.join(base, scenario), os.path.join(config_dir(), scenario)]
            found = [c for c in candidates if os.path.isfile(c)]
            if not found:
                raise ConfigError(f'{path}: sweep.methods.{name}: no scenario file '
                                  f'{scenario!r} (looked in {base} and {config_dir()})')
            found_files.append(os.path.abspath(found[0]))
        resolved[str(name)] = found_files[0] if len(found_files) == 1 else found_files
    return resolved


def _load_sample(path, sample):
    """(overrides, current, coefficients) of sweep.sample, checked."""
    where = f'{path}: sweep.sample'
    if not isinstance(sample, dict) or set(sample) - {'overrides', 'current', 'coefficients'}:
        raise ConfigError(f'{where}: expected overrides, current, coefficients')
    overrides = sample.get('overrides') or {}
    for section, values in overrides.items():
        if not isinstance(values, dict):
            raise ConfigError(f'{where}.overrides.{section}: expected a mapping')
        for key, spec in values.items():
            _check_distribution(f'{where}.overrides.{section}.{key}', spec)
    current = sample.get('current') or {}
    if set(current) - CURRENT_KEYS:
        raise ConfigError(f'{where}.current: keys are speed (m/s), direction '
                          f'(rad), vertical (m/s); got {sorted(current)}')
    if current and set(current) != CURRENT_KEYS:
        raise ConfigError(f'{where}.current: give all of speed, direction, '
                          f'vertical (got {sorted(current)})')
    coefficients = sample.get('coefficients') or {}
    for name, spec in coefficients.items():
        if name != 'all' and name not in HYDRODYNAMIC_COEFFICIENTS:
            raise ConfigError(f'{where}.coefficients.{name}: not a hydrodynamic '
                              f'coefficient of auv_common.vehicle (nor "all")')
        _check_distribution(f'{where}.coefficients.{name}', spec)
    for name, spec in current.items():
        _check_distribution(f'{where}.current.{name}', spec)
    return overrides, current, coefficients


def _load_failure(path, failure):
    """(max_rms_cross_track_m, require_complete) of sweep.failure, checked."""
    if set(failure) - FAILURE_KEYS:
        raise ConfigError(f'{path}: sweep.failure: keys are max_rms_cross_track_m, '
                          f'require_complete; got {sorted(failure)}')
    threshold = failure.get('max_rms_cross_track_m', 1.0)
    if not (isinstance(threshold, (int, float)) and threshold > 0):
        raise ConfigError(f'{path}: sweep.failure.max_rms_cross_track_m: expected > 0 m')
    return float(threshold), bool(failure.get('require_complete', True))


def _load_compare(path, compare, methods):
    """The Sweep fields of sweep.compare (reference, all_pairs, resamples, confidence,
    seed), checked; ConfigError naming the key."""
    where = f'{path}: sweep.compare'
    if not isinstance(compare, dict):
        raise ConfigError(f'{where}: expected a mapping')
    if set(compare) - COMPARE_KEYS:
        raise ConfigError(f'{where}: unknown keys {sorted(set(compare) - COMPARE_KEYS)} '
                          f'(known {sorted(COMPARE_KEYS)})')
    reference = compare.get('reference', '')
    if reference and reference not in methods:
        raise ConfigError(f'{where}.reference: {reference!r} is not one of the methods '
                          f'{list(methods)}')
    all_pairs = compare.get('all_pairs', False)
    if not isinstance(all_pairs, bool):
        raise ConfigError(f'{where}.all_pairs: expected true or false, got {all_pairs!r}')
    if all_pairs and reference:
        raise ConfigError(f'{where}: give reference or all_pairs: true, not both')
    resamples = compare.get('resamples', BOOTSTRAP_RESAMPLES)
    if not isinstance(resamples, int) or isinstance(resamples, bool) or resamples < 100:
        raise ConfigError(f'{where}.resamples: expected an integer >= 100, got {resamples!r}')
    confidence = compare.get('confidence', BOOTSTRAP_CONFIDENCE)
    if not (isinstance(confidence, (int, float)) and not isinstance(confidence, bool)
            and 0.5 <= confidence < 1.0):
        raise ConfigError(f'{where}.confidence: expected a number in [0.5, 1), got '
                          f'{confidence!r}')
    seed = compare.get('seed', BOOTSTRAP_SEED)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise ConfigError(f'{where}.seed: expected an integer >= 0, got {seed!r}')
    return {'reference': str(reference), 'all_pairs': all_pairs, 'resamples': resamples,
            'confidence': float(confidence), 'bootstrap_seed': seed}


# --- Sampling ---
def draw(rng, spec):
    """One value of a distribution spec (a plain value is itself; lists element-wise)."""
    if isinstance(spec, list):
        return [draw(rng, item) for item in spec]
    if not isinstance(spec, dict):
        return spec
    kind, args = next(iter(spec.items()))
    if kind == 'uniform':
        return float(rng.uniform(args[0], args[1]))
    if kind == 'normal':
        return float(rng.normal(args[0], args[1]))
    if kind == 'lognormal':
        return float(rng.lognormal(args[0], args[1]))
    return args[int(rng.integers(len(args)))]


@dataclass
class Sample:
    """What one seed gives: scenario overrides and the plant's coefficient factors."""

    seed: int
    overrides: dict               # {section: {dotted: value}} for load_scenario
    factors: dict                 # {coefficient: factor} on the plant's vehicle
    values: dict                  # flat {name: value} of what was drawn (CSV columns)


def sample(sweep, seed):
    """The Sample of `seed`: draws in a fixed order (overrides sorted by section and key,
    then current speed, direction, vertical, then coefficients in the order of
    auv_common.vehicle.HYDRODYNAMIC_COEFFICIENTS), so it depends on the seed only."""
    sw = as_sweep(sweep)
    rng = np.random.default_rng(seed)
    overrides, values = {}, {}
    for section in sorted(sw.overrides):
        for key in sorted(sw.overrides[section]):
            value = draw(rng, sw.overrides[section][key])
            overrides.setdefault(section, {})[key] = value
            if isinstance(value, list):
                for i, v in enumerate(value):
                    values[f'{section}.{key}[{i}]'] = v
            else:
                values[f'{section}.{key}'] = value
    plant = overrides.setdefault('plant', {})
    plant.setdefault('current.seed', int(seed))
    plant.setdefault('sensors.seed', int(seed))   # the sensor noise of the run (if on)
    if sw.current:
        values.update(_draw_current(rng, sw.current, plant))
    factors = {}
    if sw.coefficients:
        for name in HYDRODYNAMIC_COEFFICIENTS:
            spec = sw.coefficients.get(name, sw.coefficients.get('all'))
            if spec is None:
                continue
            factors[name] = float(draw(rng, spec))
            values[f'factor.{name}'] = factors[name]
    return Sample(seed=int(seed), overrides=overrides, factors=factors, values=values)


def _draw_current(rng, current, plant):
    """Draw the current's speed, direction and vertical speed, set the plant's
    current.velocity and Gauss-Markov means from them; the drawn values by name."""
    speed, direction, vertical = (float(draw(rng, current[k]))
                                  for k in ('speed', 'direction', 'vertical'))
    plant['current.velocity'] = [speed * math.cos(direction),
                                 speed * math.sin(direction), vertical]
    # the Gauss-Markov current wanders around the same mean (its bounds are the
    # scenario's current.gauss_markov.*.min/max)
    plant['current.gauss_markov.speed.mean'] = math.hypot(speed, vertical)
    plant['current.gauss_markov.direction.mean'] = direction
    plant['current.gauss_markov.elevation.mean'] = math.atan2(vertical, speed) \
        if speed or vertical else 0.0
    return {'current.speed': speed, 'current.direction': direction,
            'current.vertical': vertical}


def plant_vehicle(scenario, factors):
    """The plant's VehicleParams of `scenario` with each coefficient times its factor."""
    vehicle = vehicle_from_parameters(scenario.node('plant'), 'plant')
    if not factors:
        return vehicle
    return vehicle.replace(**{k: getattr(vehicle, k) * f for k, f in factors.items()})


# --- The failure rules ---
def cross_track_of(metrics):
    """rms_cross_track_conv_m of a dict of RunMetrics scalars: sqrt(RMS y_e^2 + RMS z_e^2)
    after convergence."""
    return math.hypot(metrics['rms_y_e_conv_m'], metrics['rms_z_e_conv_m'])


def classify(metrics, sweep, status, error):
    """The failure reason of a run ('' when it is not a failure); see docs/batch.md."""
    if status == 'config_error':
        return 'config_error'
    if error:
        return error.split(':', 1)[0]                  # e.g. AttitudeSingularityError
    if sweep.require_complete and status != 'complete':
        return 'incomplete'
    if math.isnan(metrics['t_converge_s']):
        return 'not_converged'
    cross = metrics['rms_cross_track_conv_m']
    if not math.isfinite(cross):
        return 'nan'
    if cross > sweep.max_rms_cross_track_m:
        return 'cross_track'
    return ''
