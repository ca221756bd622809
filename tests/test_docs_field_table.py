"""The field table printed in docs/field.md and the README is what
`python -m auv_batch.field_table` computes today (batch, deterministic): a change of a
law, the plant or the sensor model that moves a figure fails here until the page is
brought up to date."""

import os
import re

import pytest

from auv_batch.field_table import field_figures, figure_cells

ROOT = os.path.join(os.path.dirname(__file__), '..')
CONFIG = os.path.join(ROOT, 'config')
PAPER1 = os.path.join(CONFIG, 'scenarios', 'paper_method1.yaml')
SENSORS = {'none': 'off', '0.1 m, 0.1 s': 'white_0.1m', '0.5 m, 0.2 s': 'white_0.5m'}
LAWS = {'method 1': None, 'method 2': 'method2', 'field': 'field'}
_figures = {}


def figures(sensors, law):
    """field_figures of one cell of the table (computed once per test session)."""
    key = (sensors, law)
    if key not in _figures:
        files = [PAPER1] + ([os.path.join(CONFIG, 'methods', f'{law}.yaml')] if law else [])
        files.append(os.path.join(CONFIG, 'sensors', f'{sensors}.yaml'))
        _figures[key] = field_figures(files)
    return _figures[key]


def field_md_rows():
    """(sensors label, law label, fin cell, steps cell, distance cell) of docs/field.md's
    table, bold marks removed."""
    text = open(os.path.join(ROOT, 'docs', 'field.md'), encoding='utf-8').read()
    rows = []
    for line in text.splitlines():
        cells = [c.strip().strip('*') for c in line.strip().strip('|').split('|')]
        if len(cells) == 6 and cells[0] in SENSORS and cells[1] in LAWS:
            rows.append(tuple(cells[:5]))
    return rows


def test_docs_field_md_has_the_whole_table():
    assert len(field_md_rows()) == 9, field_md_rows()


@pytest.mark.parametrize('row', field_md_rows(), ids=lambda r: f'{r[0]}-{r[1]}')
def test_docs_field_md_row_is_what_field_table_computes(row):
    sensors, law, *printed = row
    assert tuple(printed) == figure_cells(figures(SENSORS[sensors], LAWS[law])), row


def test_readme_field_rows_are_the_0_1_m_case_rounded():
    text = open(os.path.join(ROOT, 'README.md'), encoding='utf-8').read()
    rows = {'method 1 (the paper)': None, 'method 2 (PID)': 'method2', '`field.yaml`': 'field'}
    for label, law in rows.items():
        line = next(line for line in text.splitlines() if line.startswith(f'| {label} |'))
        cells = [c.strip().strip('*') for c in line.strip().strip('|').split('|')]
        f = figures('white_0.1m', law)
        stern, rudder = re.fullmatch(r'([0-9.]+) / ([0-9.]+) deg/s', cells[1]).groups()
        assert (float(stern), float(rudder)) == (round(f['stern_deg_s'], 1),
                                                 round(f['rudder_deg_s'], 1)), line
        assert int(cells[2]) == f['prop_steps'], line
        assert cells[3] == f'{f["distance_m"]:.2f} m', line
