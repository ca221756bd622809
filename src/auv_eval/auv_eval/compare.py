"""Compare recorded runs from their bags alone:
``python -m auv_eval.compare BAG_DIR [BAG_DIR ...] --out DIR``.

Writes DIR/report.md (per-run tables, a side-by-side table of every metric with the
better run marked, the actuators at their limits, the switch and line-segment tables,
the figures), DIR/metrics.json
and DIR/figures/fig4_path.png ... fig8_speeds.png. The metrics are defined in
docs/compare.md (auv_eval.metrics); the bags are read with auv_bag.bag_reader.
"""

import argparse
import json
import math
import os
import sys
from dataclasses import asdict

from auv_bag.bag_reader import BagError, read_run
from auv_common import heartbeat
from auv_eval.compute import compute_metrics, truth_view
from auv_eval.metrics import DEFAULT_SETTINGS, METRIC_TABLE, format_value
from auv_eval.saturation import ACTUATOR_JOINTS


def _cell(text):
    """Text safe inside a Markdown table cell."""
    return str(text).replace('|', '\\|')


def best_runs(values, better):
    """Indices of the best values under `better` ('lower', 'abs', 'higher'); [] when
    fewer than two are known or all are equal."""
    known = [(i, v) for i, v in enumerate(values)
             if v is not None and not (isinstance(v, float) and math.isnan(v))]
    if better is None or len(known) < 2:
        return []
    key = {'lower': lambda v: v, 'abs': abs, 'higher': lambda v: -v}[better]
    scores = [key(v) for _i, v in known]
    best = min(scores)
    if all(abs(s - best) <= 1e-12 * max(1.0, abs(best)) for s in scores):
        return []
    return [i for (i, _v), s in zip(known, scores) if abs(s - best) <= 1e-12 * max(1.0, abs(best))]


def _unique_names(runs):
    seen = {}
    for run in runs:
        n = seen.get(run.name, 0)
        seen[run.name] = n + 1
        if n:
            run.name = f'{run.name}#{n + 1}'


def _json_safe(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


def render_report(runs, metrics, figure_files, settings):
    """The Markdown report (text)."""
    lines = ['# Comparison of runs', '',
             'Computed from the bags alone (auv_eval.compare); definitions in '
             'docs/compare.md. Bands and windows: convergence |P_e1| <= '
             f'{settings.converge_band_m} m held {settings.converge_hold_s} s, settling band '
             f'{settings.settle_band_m} m (cross-track), overshoot window '
             f'{settings.overshoot_window_s} s, steady errors over the last '
             f'{100 * settings.steady_fraction:.0f} % of each line segment.', '',
             '## Runs', '', '| run | bag | messages read | problems |', '|---|---|---|---|']
    for run in runs:
        problems = _cell('; '.join(run.problems)) if run.problems else 'none'
        lines.append(f'| {run.name} | `{run.bag_dir}` | {run.messages_read} | {problems} |')
    lines += ['', '## Side by side', '',
              'Best value in **bold** (lower is better, or smaller magnitude for means of '
              'signed errors; path completed: higher).', '',
              '| metric | unit | ' + ' | '.join(m.name for m in metrics) + ' | better |',
              '|---|---|' + '---|' * len(metrics) + '---|']
    for key, label, unit, scale, better in METRIC_TABLE:
        values = [getattr(m, key) for m in metrics]
        best = best_runs(values, better)
        cells = [f'**{format_value(v, scale)}**' if i in best else format_value(v, scale)
                 for i, v in enumerate(values)]
        winner = ', '.join(metrics[i].name for i in best) if best else '-'
        lines.append(f'| {_cell(label)} | {unit} | ' + ' | '.join(cells) + f' | {winner} |')
    lines += saturation_table(metrics, settings)
    for m in metrics:
        lines += run_section(m)
    lines += ['', '## Figures', '']
    for name, _path in figure_files:
        lines += [f'![{name}](figures/{name})', '']
    return '\n'.join(lines) + '\n'


def run_section(m):
    """The report's section of one run (RunMetrics m): every metric of METRIC_TABLE,
    its segment switches, its line segments and what could not be computed (Markdown
    lines; also what `python -m auv_batch.batch` prints for its run)."""
    lines = ['', f'## Run {m.name}', '', '| metric | value | unit |', '|---|---|---|']
    for key, label, unit, scale, _better in METRIC_TABLE:
        lines.append(f'| {_cell(label)} | {format_value(getattr(m, key), scale)} | {unit} |')
    if m.switches:
        lines += ['', f'Segment switches of {m.name}:', '',
                  '| t (s) | segments | before y (m) | peak y (m) | overshoot y (m) | '
                  'before z (m) | peak z (m) | overshoot z (m) | settling (s) |',
                  '|---|---|---|---|---|---|---|---|---|']
        for s in m.switches:
            settle = ('not settled' if math.isnan(s['settling_s'])
                      else format_value(s['settling_s']))
            lines.append(
                f"| {format_value(s['t_s'])} | {s['from_segment']} -> {s['to_segment']} | "
                f"{format_value(s['y_before_m'])} | {format_value(s['y_peak_m'])} | "
                f"{format_value(s['overshoot_y_m'])} | {format_value(s['z_before_m'])} | "
                f"{format_value(s['z_peak_m'])} | {format_value(s['overshoot_z_m'])} | "
                f"{settle} |")
    if m.line_segments:
        lines += ['', f'Steady errors on the line segments of {m.name}:', '',
                  '| segment | from t (s) | to t (s) | mean abs y_e (m) | max abs y_e (m) | '
                  'mean abs z_e (m) | max abs z_e (m) |', '|---|---|---|---|---|---|---|']
        for d in m.line_segments:
            lines.append(f"| {d['segment']} | {format_value(d['t_from_s'])} | "
                         f"{format_value(d['t_to_s'])} | "
                         f"{format_value(d['y_mean_m'])} | {format_value(d['y_max_m'])} | "
                         f"{format_value(d['z_mean_m'])} | {format_value(d['z_max_m'])} |")
    if m.notes:
        lines += ['', 'Not computed: ' + '; '.join(m.notes) + '.']
    return lines


def saturation_table(metrics, settings):
    """The report's section on the actuators' limits: one row per run and actuator."""
    lines = ['', '## Actuators at their limits', '',
             'Per actuator (docs/compare.md): share of instants whose command is at a '
             'magnitude limit (whole run, after convergence), the longest burst at one '
             'limit, the share of periods the actual actuator moved at its rate limit, the '
             'returns to a limit (at a limit, away by at least '
             f'{100 * settings.limit_cycle_depth:.0f} % of the range, at a limit again within '
             f'{settings.limit_cycle_window_s:g} s) and the share of the run in limit '
             f'cycles (chains of at least {settings.limit_cycle_min_returns} returns).', '',
             '| run | actuator | at a limit (%) | after convergence (%) | longest burst (s) | '
             'rate-limited (%) | returns to a limit | in a limit cycle (%) |',
             '|---|---|---|---|---|---|---|---|']
    for m in metrics:
        for joint in ACTUATOR_JOINTS:
            def value(key, scale=1.0):
                return format_value(getattr(m, f'{joint}_{key}'), scale)
            lines.append(f'| {m.name} | {joint} | {value("sat_share", 100.0)} | '
                         f'{value("sat_share_conv", 100.0)} | {value("sat_burst_max_s")} | '
                         f'{value("rate_limited_share", 100.0)} | {value("limit_returns")} | '
                         f'{value("limit_cycle_share", 100.0)} |')
    return lines


def compare(bag_dirs, out_dir, settings=DEFAULT_SETTINGS, progress=False):
    """Read every bag, compute the metrics, draw the figures, write report.md and
    metrics.json into out_dir. Returns (report path, [RunMetrics]). Raises BagError for
    a bag that cannot be read at all, ValueError for no bags. `progress`: every 10 s a
    line on stderr naming the step (auv_common.heartbeat; none for a shorter compare)."""
    if not bag_dirs:
        raise ValueError('compare: no bag folders given')
    if not progress:
        return _compare(bag_dirs, out_dir, settings, lambda _text: None)
    doing = ['starting']
    with heartbeat.Heartbeat('compare', lambda: doing[0], announce=False) as beat:
        def step(text):
            doing[0] = text
            beat.tick()
        return _compare(bag_dirs, out_dir, settings, step)


def _compare(bag_dirs, out_dir, settings, step):
    n = len(bag_dirs)
    runs = []
    for i, bag in enumerate(bag_dirs, 1):
        step(f'reading bag {i} of {n}: {bag}')
        runs.append(read_run(bag))
    _unique_names(runs)
    metrics = []
    for i, run in enumerate(runs, 1):
        step(f'computing the metrics of run {i} of {n}: {run.name}')
        metrics.append(compute_metrics(run, settings))
    step(f'drawing the figures of {n} runs')
    os.makedirs(out_dir, exist_ok=True)
    from auv_eval.figures import draw_all  # noqa: PLC0415 (matplotlib: not for --help)
    # the figures show what the metrics judge: the truth of a run with the sensor model
    figure_files = draw_all([truth_view(run) for run in runs],
                            os.path.join(out_dir, 'figures'), settings)
    step('writing report.md and metrics.json')
    report_path = os.path.join(out_dir, 'report.md')
    with open(report_path, 'w', encoding='utf-8') as stream:
        stream.write(render_report(runs, metrics, figure_files, settings))
    payload = {
        'settings': asdict(settings),
        'runs': [dict(asdict(m), bag_dir=run.bag_dir, messages_read=run.messages_read,
                      skipped={t: {'count': n, 'first_reason': why}
                               for t, (n, why) in run.skipped.items()})
                 for m, run in zip(metrics, runs)],
        'figures': {name: os.path.relpath(path, out_dir) for name, path in figure_files},
    }
    with open(os.path.join(out_dir, 'metrics.json'), 'w', encoding='utf-8') as stream:
        json.dump(_json_safe(payload), stream, indent=1)
    return report_path, metrics


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog='python -m auv_eval.compare',
        description='Compare recorded runs from their bags: report.md (the metrics of '
                    'docs/compare.md side by side), metrics.json and figures/ in --out.',
        epilog='Example: python -m auv_eval.compare runs/latest/method1/bag '
               'runs/latest/method2/bag --out runs/cmp')
    parser.add_argument('bags', nargs='+', metavar='BAG_DIR',
                        help='rosbag2 folders (MCAP): a run folder\'s bag/')
    parser.add_argument('--out', required=True, metavar='DIR', help='output folder')
    args = parser.parse_args(argv)
    try:
        report, metrics = compare(args.bags, args.out, progress=True)
    except (BagError, ValueError) as error:
        print(f'compare: error: {error}', file=sys.stderr)
        return 2
    for m in metrics:
        for problem in m.bag_problems:
            print(f'compare: warning: {m.name}: {problem}', file=sys.stderr)
        print(f'{m.name}: RMS y_e {format_value(m.rms_y_e_conv_m)} m, '
              f'z_e {format_value(m.rms_z_e_conv_m)} m '
              f'after convergence at {format_value(m.t_converge_s)} s')
    print(f'report: {os.path.abspath(report)}')
    print(f'metrics: {os.path.abspath(os.path.join(args.out, "metrics.json"))}')
    print(f'figures: {os.path.abspath(os.path.join(args.out, "figures"))}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
