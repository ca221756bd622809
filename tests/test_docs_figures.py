"""The figures of README.md and docs/ that a command of the repository computes in
seconds are recomputed here, with that command's own functions, and compared cell by
cell with the page: a change of a law, the plant, the sensor model or a metric that
moves a figure fails here until the page is brought up to date.

A printed figure matches when the computed value, rounded to the decimals the page
shows, is the page's number. The runs are batch runs (`auv_batch.batch`, the compiled
plant): the graph gives the same trajectory to 1e-6 m (tests/test_batch_fast.py), so a
table of `make run` is checked here without starting ROS. Each run is made once per
session and shared by the tables that use it.

Figures that take minutes (the scenario matrix, Monte Carlo sweeps), timings and runs on
a vehicle model outside the repository are not checked: each such table has a line
under it naming its command, or where and when it was measured
(test_every_figure_table_is_checked_or_says_where_it_came_from)."""

import glob
import math
import os
import re
import unicodedata

import pytest

from auv_common.params import read_parameter_file

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIG = os.path.join(REPO, 'config')
NUMBER = re.compile(r'[-−+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?')
_runs = {}


# ---------------------------------------------------------------- reading the pages

def page_text(page):
    return open(os.path.join(REPO, page), encoding='utf-8').read()


def cells(line):
    """The cells of a table row (an escaped pipe, `\\|`, is inside a cell)."""
    return [c.strip() for c in re.split(r'(?<!\\)\|', line.strip().strip('|'))]


def tables(text):
    """[(line number, header cells, [row cells, ...]), ...] of the Markdown tables."""
    found, lines = [], text.splitlines()
    i = 0
    while i < len(lines) - 1:
        if lines[i].startswith('|') and re.fullmatch(r'\|[-| :]+\|?', lines[i + 1].strip()):
            j = i + 2
            while j < len(lines) and lines[j].startswith('|'):
                j += 1
            found.append((i + 1, cells(lines[i]), [cells(r) for r in lines[i + 2:j]]))
            i = j
        else:
            i += 1
    return found


def tables_with(header_start, pages=None):
    """(page, rows) of every table whose header begins with the cells header_start."""
    pages = pages or ['README.md'] + sorted(
        os.path.relpath(p, REPO) for p in glob.glob(os.path.join(REPO, 'docs', '*.md')))
    return [(page, rows) for page in pages for _, header, rows in tables(page_text(page))
            if header[:len(header_start)] == list(header_start)]


def numbers(cell):
    """The numbers written in a cell, as text ('−' read as '-'; bold marks aside)."""
    return [n.replace('−', '-') for n in NUMBER.findall(cell.replace('*', ''))]


def shown(value, text):
    """Is `value`, rounded to the decimals of `text`, the number `text`?"""
    text = text.replace('−', '-')
    decimals = len(text.split('.')[1]) if '.' in text and 'e' not in text else 0
    if 'e' in text:
        return math.isclose(value, float(text), rel_tol=5e-3)
    return float(f'{value:.{decimals}f}') == float(text)


def check_cell(where, cell, values):
    """The first len(values) numbers of `cell` are `values` as printed; [] of mismatches."""
    printed = numbers(cell)
    if len(printed) < len(values):
        return [f'{where}: {cell!r} has {len(printed)} numbers, expected {len(values)}']
    return [f'{where}: {cell!r}: {text} is not {value!r}'
            for text, value in zip(printed, values) if not shown(value, text)]


# ---------------------------------------------------------------- the runs

def files_of(scenario='paper_method1', method=None, sensors=None):
    """The files of a run: config/scenarios/<scenario>.yaml (None: none, the defaults),
    then config/methods/<method>.yaml and config/sensors/<sensors>.yaml if given."""
    files = [os.path.join(CONFIG, 'scenarios', f'{scenario}.yaml')] if scenario else []
    if method:
        files.append(os.path.join(CONFIG, 'methods', f'{method}.yaml'))
    if sensors:
        files.append(os.path.join(CONFIG, 'sensors', f'{sensors}.yaml'))
    return tuple(files)


def batch(files):
    """(metrics, field_table's figures plus `path_m`, the path's length) of one batch run
    of `files` (once a session)."""
    if files not in _runs:
        from auv_batch.batch import batch_metrics, run_batch, run_data
        from auv_batch.field_table import figures_of
        from auv_bringup.scenario import load_scenario
        scenario = load_scenario(list(files))
        result = run_batch(scenario, fast=True)
        m = batch_metrics(result, scenario.name)
        figures = dict(figures_of(result, scenario.name, m), path_m=float(
            run_data(result, scenario.name).get('path/errors')['path_length'][-1]))
        _runs[files] = (m, figures)
    return _runs[files]


# ---------------------------------------------------------------- the paper's scenario

DEG = math.degrees
# Row label of the paper tables (README.md, docs/) -> [(metric, scale), ...] of its cell.
PAPER_ROWS = {
    'convergence time (\\|P_e1\\| <= 1 m held 10 s)': [('t_converge_s', 1)],
    'RMS y_e / z_e after convergence': [('rms_y_e_conv_m', 1), ('rms_z_e_conv_m', 1)],
    'max overshoot of \\|y_e\\| / \\|z_e\\| after a segment switch':
        [('max_overshoot_y_m', 1), ('max_overshoot_z_m', 1)],
    'steady \\|y_e\\| / \\|z_e\\| on the straight legs, mean':
        [('steady_y_mean_m', 1), ('steady_z_mean_m', 1)],
    'u_r - u_rd, RMS': [('speed_error_rms_mps', 1)],
    'u_F - speed over ground, mean / RMS':
        [('target_speed_error_mean_mps', 1), ('target_speed_error_rms_mps', 1)],
    'RMS alpha_hat - alpha / beta_hat - beta':
        [('alpha_hat_error_rms_rad', DEG), ('beta_hat_error_rms_rad', DEG)],
    'fin total variation, stern plane / rudder, whole run':
        [('stern_plane_tv_radps', DEG), ('rudder_tv_radps', DEG)],
    'the same in steady tracking (after convergence, away from switches)':
        [('stern_plane_tv_steady_radps', DEG), ('rudder_tv_steady_radps', DEG)],
    'path complete at (the run ends there)': [('duration_s', 1)],
}
PAPER_HEADER = ('metric', 'method 1 (improved ILOS + BASMC)', 'method 2 (classic ILOS + PID)')


def paper_tables():
    return tables_with(PAPER_HEADER)


def test_the_paper_tables_are_there():
    pages = [page for page, _ in paper_tables()]
    assert 'README.md' in pages, pages
    rows = [r[0] for _, rows in paper_tables() for r in rows]
    assert set(rows) == set(PAPER_ROWS), set(PAPER_ROWS) - set(rows)


@pytest.mark.parametrize('page,rows', paper_tables(), ids=lambda x: x if isinstance(x, str)
                         else '')
def test_paper_table_is_what_a_batch_run_gives(page, rows):
    """`make run`'s table: batch runs of paper_method1.yaml and paper_method2.yaml."""
    runs = [batch(files_of('paper_method1'))[0], batch(files_of('paper_method2'))[0]]
    wrong = []
    for row in rows:
        assert row[0] in PAPER_ROWS, f'{page}: a row this test does not know: {row[0]!r}'
        for m, cell in zip(runs, row[1:3]):
            values = [scale(getattr(m, key)) if callable(scale) else getattr(m, key)
                      for key, scale in PAPER_ROWS[row[0]]]
            if all(math.isnan(v) for v in values):
                if numbers(cell):
                    wrong.append(f'{page}: {row[0]}: {cell!r}, the run has no such figure')
                continue
            wrong += check_cell(f'{page}: {row[0]}', cell, values)
    assert not wrong, '\n'.join(wrong)


# ---------------------------------------------------------------- noisy navigation

FIELD_SENSORS = {'none': 'off', '0.1 m, 0.1 s': 'white_0.1m', '0.5 m, 0.2 s': 'white_0.5m'}
FIELD_LAWS = {'method 1': None, 'method 2': 'method2', 'field': 'field'}


def field_cells(f):
    from auv_batch.field_table import figure_cells
    return figure_cells(f)


def test_field_table_is_what_field_table_computes():
    """docs/field.md's table is `python -m auv_batch.field_table`'s (9 rows)."""
    rows = [r for _, rows in tables_with(('sensors', 'law', 'fin travel stern / rudder, deg/s'),
                                         ['docs/field.md']) for r in rows]
    assert len(rows) == 9, rows
    for row in rows:
        sensors, law = row[0], row[1].strip('*')
        f = batch(files_of(method=FIELD_LAWS[law], sensors=FIELD_SENSORS[sensors]))[1]
        assert tuple(c.strip('*') for c in row[2:5]) == field_cells(f), row
        assert row[5] == ('complete' if f['complete'] else 'NOT complete'), row


def test_readme_field_rows_are_the_0_1_m_case_rounded():
    labels = {'method 1 (the paper)': None, 'method 2 (PID)': 'method2', '`field.yaml`': 'field'}
    rows = [r for _, rows in tables_with(('law', 'fin travel stern / rudder'), ['README.md'])
            for r in rows]
    assert [r[0] for r in rows] == list(labels), rows
    wrong = []
    for row in rows:
        f = batch(files_of(method=labels[row[0]], sensors='white_0.1m'))[1]
        wrong += check_cell(f'README: {row[0]}', row[1], [f['stern_deg_s'], f['rudder_deg_s']])
        wrong += check_cell(f'README: {row[0]}', row[2], [f['prop_steps']])
        wrong += check_cell(f'README: {row[0]}', row[3], [f['distance_m']])
    assert not wrong, '\n'.join(wrong)


SENSOR_LAWS = {'method 1': None, 'method 2': 'method2', 'method 2 (PID)': 'method2',
               'field': 'field'}


def test_sensor_presets_table_is_what_batch_runs_give():
    """docs/sensors.md's table of every preset, both paper laws (metrics of the truth)."""
    rows = [r for _, rows in tables_with(('sensors', 'law', 'stern / rudder, deg/s',
                                          'propeller steps >= 500 rpm, after 60 s / whole run'),
                                         ['docs/sensors.md']) for r in rows]
    assert len(rows) == 9, rows
    wrong = []
    for row in rows:
        m, f = batch(files_of(method=SENSOR_LAWS[row[1]], sensors=row[0]))
        where = f'docs/sensors.md: {row[0]} {row[1]}'
        wrong += check_cell(where, row[2], [f['stern_deg_s'], f['rudder_deg_s']])
        wrong += check_cell(where, row[3], [m.propeller_steps_after, m.propeller_steps])
        wrong += check_cell(where, row[4], [100 * m.propeller_sat_share_after])
        wrong += check_cell(where, row[5], [100 * m.rudder_sat_share_after])
        wrong += check_cell(where, row[6], [m.rms_y_e_conv_m])
    assert not wrong, '\n'.join(wrong)


def test_vehicle_presets_field_table_is_what_field_table_computes():
    rows = [r for _, rows in tables_with(('sensors', 'law', 'stern / rudder, deg/s',
                                          'propeller steps >= 500 rpm',
                                          'mean distance to the path after 150 s'),
                                         ['docs/sensors.md']) for r in rows]
    assert len(rows) == 6, rows
    for row in rows:
        f = batch(files_of(method=SENSOR_LAWS[row[1].strip('*')], sensors=row[0]))[1]
        assert tuple(c.strip('*') for c in row[2:5]) == field_cells(f), row
        assert row[5] == ('complete' if f['complete'] else 'NOT complete'), row


# ---------------------------------------------------------------- every scenario by every method

def matrix_check(page, header_start, methods, columns):
    """A scenario-matrix table of `page` (rows: scenarios, `paper` = the defaults; each
    cell the methods' values in order, ` / `-separated): every number recomputed.
    `methods` are method file names (None: the paper's method 1), `columns` per table
    column after the first (and after `completed`, if any) the metrics of each method's
    value, in order."""
    rows = [r for _, rows in tables_with(header_start, [page]) for r in rows]
    assert rows, f'{page}: no table {header_start}'
    wrong = []
    for row in rows:
        scenario = None if row[0] == 'paper' else row[0]
        runs = [batch(files_of(scenario, method))[0] for method in methods]
        cells = row[2:] if header_start[1] == 'completed' else row[1:]
        if header_start[1] == 'completed':
            assert row[1] == ' / '.join('yes' for _ in methods), row
        assert len(cells) == len(columns), row
        for cell, metrics in zip(cells, columns):
            values = [scale(getattr(m, key)) if callable(scale) else getattr(m, key)
                      for m in runs for key, scale in metrics]
            wrong += check_cell(f'{page}: {row[0]}', cell, values)
    return wrong


def test_batch_scenario_matrix_is_what_batch_runs_give():
    """docs/batch.md's table of `python -m auv_batch.scenario_matrix` (methods 1 / 2)."""
    def one(key, scale=1):
        return [(key, scale)]

    assert not matrix_check('docs/batch.md', ('scenario', 'completed'), [None, 'method2'],
                            [one('rms_y_e_conv_m'), one('rms_z_e_conv_m'),
                             one('steady_y_max_m'), one('max_overshoot_y_m'),
                             one('max_overshoot_z_m'), one('stern_plane_tv_radps', DEG),
                             one('rudder_tv_radps', DEG)])


def test_results_scenario_matrix_is_what_batch_runs_give():
    """docs/results.md's table: methods 1 / 2 / projected_ilos / projected_clothoid."""
    def one(key, scale=1):
        return [(key, scale)]

    wrong = matrix_check('docs/results.md', ('scenario', 'RMS y_e after convergence, m'),
                         [None, 'method2', 'projected_ilos', 'projected_clothoid'],
                         [one('rms_y_e_conv_m'), one('steady_y_max_m'), one('steady_y_mean_m'),
                          one('max_overshoot_y_m'),
                          [('stern_plane_tv_radps', DEG), ('rudder_tv_radps', DEG)]])
    assert not wrong, '\n'.join(wrong)


def test_path_transition_table_is_what_batch_runs_give():
    """docs/path.md's table of both methods with arcs and with clothoids."""
    rows = [r for _, rows in tables_with(('scenario', 'method', 'transition'), ['docs/path.md'])
            for r in rows]
    assert len(rows) == 12, rows
    wrong = []
    for row in rows:
        files = (files_of(None if row[0] == 'paper' else row[0],
                          {'1': None, '2': 'method2'}[row[1]])
                 + ((os.path.join(CONFIG, 'scenarios', 'clothoid.yaml'),)
                    if row[2] == 'clothoid' else ()))
        m, f = batch(files)
        where = f'docs/path.md: {" ".join(row[:3])}'
        for cell, values in zip(row[3:8], (
                [m.max_overshoot_y_m, m.max_overshoot_z_m],
                [DEG(m.stern_plane_tv_radps), DEG(m.rudder_tv_radps)],
                [m.rms_y_e_conv_m, m.rms_z_e_conv_m], [m.rms_y_e_m, m.rms_z_e_m],
                [f['path_m']])):
            wrong += check_cell(where, cell, values)
    assert not wrong, '\n'.join(wrong)


WHITE_KEYS = ('position.noise', 'depth.noise', 'heading.noise_deg', 'attitude.noise_deg',
              'gyro.noise_deg_s', 'dvl.noise', 'position.rate', 'position.latency')


def test_white_noise_preset_words_are_the_preset():
    """The README's and docs/sensors.md's words for `white_0.1m` are its file's values."""
    plant = read_parameter_file(os.path.join(CONFIG, 'sensors', 'white_0.1m.yaml'))['plant']
    preset = {k[len('sensors.'):]: v for k, v in plant.items()}
    text = page_text('README.md')
    words = re.search(r'With the noise of `white_0.1m` \(([^)]*)\)', text.replace('\n', ' '))
    wrong = check_cell('README', words.group(1), [preset[k] for k in
                                                  ('position.noise', 'heading.noise_deg',
                                                   'dvl.noise', 'position.latency')])
    row = [r for _, rows in tables_with(('file', 'what'), ['docs/sensors.md']) for r in rows
           if r[0] == '`config/sensors/white_0.1m.yaml`']
    wrong += check_cell('docs/sensors.md', row[0][1], [preset[k] for k in WHITE_KEYS])
    assert len(numbers(row[0][1])) == len(WHITE_KEYS), row
    assert not wrong, '\n'.join(wrong)


# ---------------------------------------------------------------- the plant and the vehicle

VALIDATION_ROWS = {
    'steady speed, 1500 rpm, fins 0': ['steady_speed_m_s'],
    'steady roll from K_prop': ['steady_roll_deg'],
    'yaw rate, rudder +4 deg': ['turn_yaw_rate_deg_s'],
    'surge / sway in the turn': ['turn_surge_m_s', 'turn_sway_m_s'],
    'pitch, stern -4 deg, at 1/2/3/3.8 s': [f'pitch_-4deg_at_{t}s_deg'
                                            for t in ('1', '2', '3', '3.8')],
    'pitch, stern +8 deg': [f'pitch_+8deg_at_{t}s_deg' for t in ('1', '2', '3', '3.8')],
    'depth at 3.8 s, -4 deg': ['depth_-4deg_at_3.8s_m'],
}


def test_plant_validation_table_is_what_validation_prints():
    """docs/plant.md's validation table is `python -m auv_dynamics.validation` at the
    default step."""
    from auv_dynamics import validation
    figures = validation.figures(validation.load_vehicle(), validation.default_step())
    rows = [r for _, rows in tables_with(('figure', 'value'), ['docs/plant.md']) for r in rows]
    assert [r[0] for r in rows] == list(VALIDATION_ROWS), rows
    wrong = []
    for row in rows:
        wrong += check_cell(f'docs/plant.md: {row[0]}', row[1],
                            [figures[k] for k in VALIDATION_ROWS[row[0]]])
    assert not wrong, '\n'.join(wrong)


def test_plant_step_halving_words_are_what_validation_prints():
    """docs/plant.md: halving the step changes each figure by less than the bound it
    states (the fin trim by the share it states), and the loose figures' ratio range."""
    from auv_dynamics import validation
    vehicle, step = validation.load_vehicle(), validation.default_step()
    full, half = validation.figures(vehicle, step), validation.figures(vehicle, step / 2)
    change = {k: abs(half[k] - full[k]) / abs(full[k]) * 100 for k in full}
    text = page_text('docs/plant.md').replace('\n', ' ')
    bound, trim, trim_change = re.search(
        r'less than ([\d.]+) % \(the straight run\'s fin trim, ([\d.]+) deg, by ([\d.]+) %\)',
        text).groups()
    assert max(v for k, v in change.items() if k != 'straight_fins_deg') < float(bound)
    assert shown(full['straight_fins_deg'], trim) and shown(change['straight_fins_deg'],
                                                            trim_change)
    low, high = re.search(r'the pitch steps x([\d.]+)-x([\d.]+)', text).groups()
    ratios = [float(validation.against_prestero(k, full[k])[1][1:]) for k in full
              if k.startswith('pitch_')]
    assert (min(ratios), max(ratios)) == (float(low), float(high)), ratios


def symbol_key(symbol):
    """config/remus100.yaml's key of a coefficient as docs/vehicle.md writes it:
    X_u̇ -> X_udot, Y_v|v| -> Y_vv."""
    symbol = unicodedata.normalize('NFD', symbol).replace('\\|', '|')
    symbol = re.sub(r'(\w)\u0307', r'\1dot', symbol)
    return re.sub(r'\|(\w)\|', r'\1', symbol)


def test_vehicle_coefficient_tables_are_config_remus100():
    """The added-mass, drag and lift tables of docs/vehicle.md are config/remus100.yaml's
    values (the one default of every `vehicle.*`)."""
    vehicle = {k[len('vehicle.'):]: v for k, v in
               read_parameter_file(os.path.join(CONFIG, 'remus100.yaml'))['/**'].items()
               if k.startswith('vehicle.')}
    checked, wrong = 0, []
    for _, rows in tables_with(('coefficient', 'value', 'coefficient', 'value'),
                               ['docs/vehicle.md']):
        for row in rows:
            for symbol, cell in ((row[0], row[1]), (row[2], row[3])):
                key = symbol_key(symbol)
                if key not in vehicle:
                    wrong.append(f'{symbol}: no vehicle.{key} in config/remus100.yaml')
                    continue
                checked += 1
                wrong += check_cell(f'docs/vehicle.md: {symbol}', cell, [vehicle[key]])
    hull = {'L': ['length'], 'd': ['diameter'], 'ρ': ['rho'], 'W': ['weight'],
            'x_g, y_g, z_g': ['x_g', 'y_g', 'z_g'], 'I_xx, I_yy, I_zz': ['I_xx', 'I_yy', 'I_zz']}
    for _, rows in tables_with(('symbol', 'value', 'note'), ['docs/vehicle.md']):
        for row in rows:
            if row[0] == 'm':
                wrong += check_cell('docs/vehicle.md: m', row[1],
                                    [vehicle['weight'] / vehicle['g']])
            elif row[0] in hull:
                checked += 1
                wrong += check_cell(f'docs/vehicle.md: {row[0]}', row[1],
                                    [vehicle[k] for k in hull[row[0]]])
    assert not wrong, '\n'.join(wrong)
    assert checked >= 50, checked


# The fin and propeller figures of docs/vehicle.md's prose: (the words before the number,
# the key of config/remus100.yaml or a VehicleParams property).
VEHICLE_WORDS = (('Y_uuδr ', 'Y_uudr'), ('Z_uuδs ', 'Z_uuds'), ('M_uuδs ', 'M_uuds'),
                 ('N_uuδr ', 'N_uudr'), ('moment arm x_fin ', 'x_fin'),
                 ('Fin angle limit: ±', 'fin_angle_max_deg'),
                 ('the project takes ', 'fin_rate_max_deg_s'),
                 ('thrust X_prop = ', 'prop_thrust_nominal'),
                 ('torque K_prop = ', 'prop_torque_nominal'),
                 ('D_p = ', 'prop_diameter'), ('K_T ≈ ', 'K_T'),
                 ('The project takes ', 'prop_rpm_max'), ('rpm and ', 'prop_rpm_rate_max'))


def test_vehicle_fin_and_propeller_words_are_config():
    """The fin lift, fin limits and propeller figures in docs/vehicle.md's prose are
    config/remus100.yaml's (K_T: the one VehicleParams derives from them)."""
    from auv_dynamics.validation import load_vehicle
    text = page_text('docs/vehicle.md').replace('\n  ', ' ')
    section = text.split('## Fins', 1)[1].split('## Values to check against', 1)[0]
    vehicle = load_vehicle()
    wrong = []
    for words, key in VEHICLE_WORDS:
        found = re.search(re.escape(words) + r'([-−+]?\d+(?:\.\d+)?)', section)
        if not found:
            wrong.append(f'docs/vehicle.md: no figure after {words!r}')
            continue
        value = getattr(vehicle, key)
        if not shown(value, found.group(1)):
            wrong.append(f'docs/vehicle.md: {words}{found.group(1)} is not {value!r}')
    assert not wrong, '\n'.join(wrong)


# ---------------------------------------------------------------- the paper's simulation

PAPER_KEYS = {**{f'k{i}': ('path', f'target.k{i}') for i in (1, 2)},
              **{f'k{i}': ('guidance', f'improved.k{i}') for i in (3, 4)},
              **{f'k{i}': ('autopilot', f'basmc.k{i}') for i in range(5, 14)},
              **{f'ε{i}': ('autopilot', f'basmc.eps{i}') for i in (1, 2, 3)},
              'Δ_θ': ('guidance', 'improved.delta_theta'),
              'Δ_ψ': ('guidance', 'improved.delta_psi'),
              'Δ_z': ('guidance', 'improved.delta_z'), 'Δ_y': ('guidance', 'improved.delta_y'),
              'u_rd': ('guidance', 'u_rd')}


def test_paper_simulation_table_is_config_with_the_papers_k13():
    """docs/method.md §6 (the paper's values) is what config/ runs, with the paper's
    k13 = 1 (config/scenarios/paper_method1_exact_gains.yaml; the project's k13 = 2 is a
    decision of section 8), and Table 1 is config/path.yaml's waypoints."""
    from auv_bringup.scenario import load_scenario
    scenario = load_scenario([os.path.join(CONFIG, 'scenarios',
                                           'paper_method1_exact_gains.yaml')])
    rows = {r[0]: r[1] for _, rows in tables_with(('item', 'value'), ['docs/method.md'])
            for r in rows}
    checked, wrong = 0, []
    for item in ('desired relative surge speed', 'gains', 'guidance', 'sliding terms'):
        for name, text in re.findall(r'([\wΔεθψ_]+) = ([\d.]+)', rows[item]):
            node, key = PAPER_KEYS[name]
            checked += 1
            if not shown(scenario.node(node)[key], text):
                wrong.append(f'{name} = {text}: config/ {node}.{key} = {scenario.node(node)[key]}')
    wrong += check_cell('current', rows['current'], scenario.node('plant')['current.velocity'])
    table1 = [r for _, rows in tables_with(('waypoint', '1'), ['docs/method.md']) for r in rows]
    waypoints = scenario.node('path')['path.waypoints']
    for axis, row in enumerate(table1):
        wrong += check_cell(f'Table 1 {row[0]}', ' '.join(row[1:]), waypoints[axis::3])
    assert not wrong, '\n'.join(wrong)
    assert checked == 21 and len(table1) == 3, (checked, table1)


def test_plant_files_table_is_the_scenario_files():
    """autopilot.md's table of the plant files: the plant's values and the autopilot's
    model, from the resolved scenarios."""
    from auv_bringup.scenario import load_scenario
    rows = [r for _, rows in tables_with(('file', "the plant's"), ['docs/autopilot.md'])
            for r in rows]
    assert len(rows) == 2, rows
    wrong = []
    for row in rows:
        files = re.findall(r'(plant_\w+?(?:\.\d)?x)\.yaml', row[0])
        keys = re.findall(r'[YZMN]_uud[rs]|prop_thrust_nominal', row[1])
        loaded = [load_scenario([os.path.join(CONFIG, 'scenarios', f'{f}.yaml')]) for f in files]
        model = loaded[0].node('autopilot')
        if keys == ['prop_thrust_nominal']:
            wrong += check_cell(row[0], row[1], [s.node('plant')['vehicle.prop_thrust_nominal']
                                                 for s in loaded])
        else:
            factors = [float(x) for x in re.findall(r'x([\d.]+)', row[1])]
            for s, factor in zip(loaded, factors):
                for key in keys:
                    if not math.isclose(s.node('plant')[f'vehicle.{key}'],
                                        factor * model[f'vehicle.{key}'], rel_tol=1e-9):
                        wrong.append(f'{row[0]}: {key} not x{factor}')
        wrong += check_cell(row[0], row[2], [model[f'vehicle.{key}'] for key in keys])
    assert not wrong, '\n'.join(wrong)


# ---------------------------------------------------------------- the kinematic loop

LOOP_CASES = {'plain LOS (k3 = k4 = 0)': 'plain LOS',
              'improved, β̂(0) = −0.15, from +10 m': 'improved_ilos, beta_hat(0) = -0.15',
              'projected, β̂(0) = −0.15, from +10 m': 'projected_ilos, beta_hat(0) = -0.15'}
LOOP_COLUMNS = ('y_final', 'z_final', 'y_overshoot', 'z_overshoot')


def loop_case(label):
    if label in LOOP_CASES:
        return LOOP_CASES[label]
    law, start = label.replace('−', '-').split(', ')
    return f'{law}_ilos {start}'


def test_kinematic_loop_table_is_what_kinematic_loop_prints():
    """docs/guidance.md's table is `python -m auv_guidance.kinematic_loop`."""
    from auv_guidance.kinematic_loop import figures
    computed = figures()
    rows = [r for _, rows in tables_with(('case', 'y_e end', 'z_e end'), ['docs/guidance.md'])
            for r in rows]
    assert len(rows) == len(computed) == 9, rows
    wrong = []
    for row in rows:
        values = computed[loop_case(row[0])]
        for key, cell in zip(LOOP_COLUMNS, row[1:]):
            if cell:
                wrong += check_cell(f'docs/guidance.md: {row[0]}', cell, [values[key]])
        if 'beta_hat_final' in values and len(numbers(row[1])) > 1:
            wrong += check_cell(f'docs/guidance.md: {row[0]}', row[1],
                                [values['y_final'], values['beta_hat_final']])
    assert not wrong, '\n'.join(wrong)


# ---------------------------------------------------------------- settings and limits

def test_metric_settings_table_is_metric_settings():
    """docs/compare.md's settings are auv_eval.metrics.MetricSettings' defaults."""
    from auv_eval.metrics import MetricSettings
    defaults = MetricSettings()
    rows = [r for _, rows in tables_with(('setting', 'default'), ['docs/compare.md'])
            for r in rows]
    assert sorted(r[0].strip('`') for r in rows) == sorted(defaults.__dict__), rows
    wrong = []
    for row in rows:
        wrong += check_cell(f'docs/compare.md: {row[0]}', row[1],
                            [getattr(defaults, row[0].strip('`'))])
    assert not wrong, '\n'.join(wrong)


def test_loader_period_bounds_table_is_check_periods():
    """docs/faults.md's table of the periods the loader bounds is scenario.PERIODS."""
    from auv_bringup import scenario
    rows = [r for _, rows in tables_with(('key', 'section', 'lower bound'), ['docs/faults.md'])
            for r in rows]
    sections = {'`/**`': None, 'path': 'path', 'guidance': 'guidance',
                'autopilot': 'autopilot', 'plant': 'plant', 'recorder': 'recorder',
                'runner': 'runner'}
    listed = set()
    for row in rows:
        keys = [k.strip(' `') for k in row[0].split(',')]
        if row[2].startswith('`control_period`'):
            assert keys == ['diagnostics_period'], row
            continue
        assert shown(scenario.MIN_PERIOD, numbers(row[2])[0]), row
        listed |= {(sections[sec.strip()], key) for sec in row[1].split(',') for key in keys
                   if sections[sec.strip()]}
    assert listed == set(scenario.PERIODS), listed


def test_feasibility_limits_table_is_maneuver_limits():
    """docs/path.md's limits of the vehicle at u_rd = 1 m/s are auv_path.feasibility's."""
    from auv_common.params import node_defaults, vehicle_from_parameters
    from auv_path.feasibility import maneuver_limits
    limits = maneuver_limits(vehicle_from_parameters(node_defaults('path'), 'path'), 1.0)
    rows = {r[0]: r[2] for _, rows in tables_with(('limit', 'steady state'), ['docs/path.md'])
            for r in rows}
    assert list(rows) == ['smallest turn radius', 'smallest vertical radius',
                          'steepest climb / dive'], rows
    wrong = check_cell('turn', rows['smallest turn radius'], [limits.turn_radius])
    wrong += check_cell('vertical', rows['smallest vertical radius'], [limits.pitch_radius])
    wrong += check_cell('climb', rows['steepest climb / dive'],
                        [math.degrees(limits.climb), math.degrees(limits.dive)])
    assert not wrong, '\n'.join(wrong)


# ---------------------------------------------------------------- the rest: a source line

def figure_tables():
    """(page, line, header) of every table with at least four decimal numbers."""
    pages = ['README.md'] + sorted(
        os.path.relpath(p, REPO) for p in glob.glob(os.path.join(REPO, 'docs', '*.md')))
    for page in pages:
        text = page_text(page)
        for line, header, rows in tables(text):
            decimals = sum(len(re.findall(r'(?<![\w.])[-−]?\d+\.\d+', ' '.join(r)))
                           for r in rows)
            if decimals >= 4:
                yield page, line, header, text.splitlines()


# A table is "checked" by a test above or in another test file (its header's first
# cells); any other figure table has, in the paragraph before it or the lines after it,
# a source line: the command that rebuilds it, or `Measured` with a date.
CHECKED_ELSEWHERE = {
    ('name', 'default'), ('parameter', 'default'), ('parameter', 'file'),  # test_docs_defaults
    ('figure', 'Prestero'),                                             # test_docs_citations
}
CHECKED_HERE = {PAPER_HEADER[:2], ('sensors', 'law'), ('law', 'fin travel stern / rudder'),
                ('figure', 'value'), ('coefficient', 'value'), ('symbol', 'value'),
                ('case', 'y_e end'), ('setting', 'default'), ('key', 'section'),
                ('limit', 'steady state'), ('scenario', 'completed'),
                ('scenario', 'RMS y_e after convergence, m'), ('scenario', 'method'),
                ('item', 'value'),
                ('waypoint', '1'), ('file', "the plant's")}
# Tables of examples (the messages a verdict prints), not of figures.
EXAMPLES = {('reason', 'from')}
MONTH = ('January|February|March|April|May|June|July|August|September|October|November|'
         'December')
# The command that rebuilds a table, or where and when it was measured (a date).
SOURCE = re.compile(r'`python\s+-m\s+[\w.]+|`make [a-z]+`|^ {4}python -m |python - <<|'
                    r'[Ss]ource:|(?:' + MONTH + r') \d{1,2},? 20\d\d|20\d\d-\d\d-\d\d',
                    re.MULTILINE)


def has_source(lines, line):
    """A source line in the paragraph before the table (line is 1-based) or the six lines
    after it."""
    before, k = [], line - 2
    while k >= 0 and lines[k].strip() == '':
        k -= 1
    while k >= 0 and lines[k].strip() != '' and not lines[k].startswith('#'):
        before.append(lines[k])
        k -= 1
    end = line
    while end < len(lines) and lines[end].startswith('|'):
        end += 1
    return bool(SOURCE.search('\n'.join(before[::-1] + lines[end:end + 6])))


def test_every_figure_table_is_checked_or_says_where_it_came_from():
    wrong = [f'{page}:{line}: {" | ".join(header[:3])}'
             for page, line, header, lines in figure_tables()
             if tuple(header[:2]) not in CHECKED_HERE | CHECKED_ELSEWHERE | EXAMPLES
             and 'source' not in header and not has_source(lines, line)]
    assert not wrong, 'figure tables with neither a test nor a source line:\n' + \
        '\n'.join(wrong)


def test_the_checks_can_fail():
    assert shown(0.3352, '0.34') and not shown(0.3352, '0.33')
    assert shown(55.1, '55') and not shown(55.1, '56') and shown(-1310.0, '−1.31e3')
    assert shown(-0.00001, '0.0000')
    assert check_cell('x', '**0.34** / 0.21 m', [0.3352, 0.1966]) == \
        ["x: '**0.34** / 0.21 m': 0.21 is not 0.1966"]
    assert symbol_key('X_u\u0307') == 'X_udot' and symbol_key('Y_v\\|v\\|') == 'Y_vv'
    lines = ['Some text.', '', '| a | b |', '|---|---|', '| 1.0 | 2.0 |', '']
    assert not has_source(lines, 3)
    assert has_source(['Measured December 20 2026 (2 cores).'] + lines[1:], 3)
    assert has_source(lines + ['Source: Prestero (2001), Table 2.3.'], 3)
    assert not has_source(['Measured here (2 cores).'] + lines[1:], 3)
