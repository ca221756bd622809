"""The docs' tables of defaults say what config/ says: config/ is the one place of every
default; a docs/ table that gives another value is wrong. Every table of docs/ whose
columns start `name | default` (or `parameter | default`, `parameter | file | default`)
is read, row by row, and each value is compared with the resolved defaults of its node."""

import glob
import math
import os
import re

import pytest

from auv_bringup.scenario import load_scenario
from auv_common.params import ConfigError, parse_yaml

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DOCS = os.path.join(REPO, 'docs')
# (page, index of the defaults table on it) -> (node, prefix of its names).
TABLES = {('autopilot.md', 0): ('autopilot', ''),        # the adaptive thrust map
          ('autopilot.md', 1): ('autopilot', 'basmc_aware.'),
          ('autopilot.md', 2): ('autopilot', ''),
          ('guidance.md', 0): ('guidance', ''), ('path.md', 0): ('path', ''),
          ('plant.md', 0): ('plant', ''), ('recording.md', 0): ('recorder', ''),
          ('sensors.md', 0): ('plant', ''),
          ('ident.md', 0): ('maneuvers', ''),
          ('faults.md', 0): (None, ''),           # its `file` column names the node
          ('field.md', 0): (None, ''),
          ('graph.md', 0): ('live_view', '')}
FILE_NODES = {'run.yaml (`/**`)': 'guidance', 'autopilot.yaml': 'autopilot',
              'plant.yaml': 'plant', 'path.yaml': 'path', 'recording.yaml': 'recorder',
              'run.yaml (`runner`)': 'runner'}
# Default cells that describe instead of giving a value (checked elsewhere or by pattern).
DESCRIBED = {'Table 1', 'see file', 'paper', 'above', 'below', 'config/remus100.yaml',
             'remus100.yaml, run.yaml', '[helix, line×5]'}
HEADERS = (['name', 'default'], ['parameter', 'default'], ['parameter', 'file', 'default'])


def cells(line):
    return [c.strip() for c in line.strip().strip('|').split('|')]


def defaults_tables(text):
    """[[row cells, ...], ...] of the tables whose header is one of HEADERS."""
    tables, lines = [], text.splitlines()
    for i, line in enumerate(lines):
        if line.startswith('|') and cells(line)[:-1] in HEADERS:
            rows = []
            for row in lines[i + 2:]:
                if not row.startswith('|'):
                    break
                rows.append(cells(row))
            tables.append((cells(line), rows))
    return tables


def split_top(text):
    """Split at the commas that are not inside brackets."""
    parts, depth, current = [], 0, ''
    for char in text:
        depth += {'[': 1, ']': -1}.get(char, 0)
        if char == ',' and depth == 0:
            parts.append(current.strip())
            current = ''
        else:
            current += char
    return parts + [current.strip()]


def value_of(text):
    """The value a default cell gives: a list, or the first word (the unit follows)."""
    text = text.replace('`', '').strip()
    if not text.startswith('['):
        text = text.split()[0]
    return parse_yaml(text, 'docs')


def same(doc, config):
    if isinstance(config, list):
        return isinstance(doc, list) and len(doc) == len(config) and \
            all(same(d, c) for d, c in zip(doc, config))
    if isinstance(config, bool) or isinstance(doc, bool):
        return doc is config
    if isinstance(config, (int, float)):
        return isinstance(doc, (int, float)) and math.isclose(doc, config, rel_tol=1e-12)
    return doc == config


def rows_to_check():
    """(page, row text, [(key, node, value the docs give)]) of every checked row."""
    scenario = load_scenario(None)
    found = {}
    for path in sorted(glob.glob(os.path.join(DOCS, '*.md'))):
        page = os.path.basename(path)
        for index, (header, rows) in enumerate(defaults_tables(open(path, encoding='utf-8')
                                                              .read())):
            assert (page, index) in TABLES, f'docs/{page}: a defaults table this test ' \
                'does not know: add it to TABLES'
            node, prefix = TABLES[(page, index)]
            column = header.index('default')
            for row in rows:
                names_cell, default = row[0], row[column]
                if node is None:
                    node_of_row = FILE_NODES[row[1]]
                else:
                    node_of_row = node
                names = [n.strip().strip('`').strip() for n in
                         re.sub(r'\(.*?\)', '', names_cell).replace('`', '').split(',')]
                if any(c in names_cell for c in '*{…') or default in DESCRIBED:
                    continue   # a pattern of names, or a description of the default
                values = split_top(default.replace('`', ''))
                if len(values) == 1:
                    values = values * len(names)
                assert len(values) == len(names), f'docs/{page}: {row}: {len(names)} ' \
                    f'names, {len(values)} defaults'
                resolved = (scenario.runner if node_of_row == 'runner'
                            else scenario.node(node_of_row))
                checks = []
                for name, text in zip(names, values):
                    key = name if name in resolved else prefix + name
                    assert key in resolved, f'docs/{page}: {name}: no such parameter of ' \
                        f'{node_of_row} in config/'
                    checks.append((key, node_of_row, value_of(text), resolved[key]))
                found.setdefault(page, []).append((names_cell, checks))
    return found


def test_every_default_the_docs_give_is_the_one_of_config():
    wrong = []
    count = 0
    for page, rows in rows_to_check().items():
        for _names_cell, checks in rows:
            for key, node, doc, config in checks:
                count += 1
                if not same(doc, config):
                    wrong.append(f'docs/{page}: {key} ({node}): docs {doc!r}, config/ {config!r}')
    assert not wrong, '\n'.join(wrong)
    assert count >= 100, count   # the tables were read (not silently skipped)


def test_the_table_reader_sees_a_wrong_default(tmp_path, monkeypatch):
    """The check can fail: docs/plant.md's old 0.01 s RK4 step is caught."""
    page = tmp_path / 'plant.md'
    page.write_text('| name | default | meaning |\n|---|---|---|\n'
                    '| `integration_step` | 0.01 | RK4 step, s |\n'
                    '| `mode` | lockstep | |\n')
    monkeypatch.setattr(__import__(__name__), 'DOCS', str(tmp_path))
    rows = rows_to_check()['plant.md']
    assert [(k, d, c) for _, checks in rows for k, _, d, c in checks] == \
        [('integration_step', 0.01, 0.02), ('mode', 'lockstep', 'lockstep')]
    assert not same(0.01, 0.02) and same('lockstep', 'lockstep') and same(0, 0.0)
    with pytest.raises(ConfigError):
        value_of('[1, 2')


def test_the_docs_tables_name_every_gain_of_the_schemas():
    """Every gain of every registered guidance law (the guidance node's schema) has its row
    in docs/guidance.md, and so has every gain of the actuator-aware BASMC in
    docs/autopilot.md (the BASMC's and the PID's are the paper's Table 1 and
    docs/method.md's): a law registered with its section shows on the page."""
    from auv_common.schema import Schema
    from auv_controller.basmc_aware import AwareGains
    from auv_guidance.guidance_node import law_schema
    rows = rows_to_check()
    named = {page: {key for _, checks in page_rows for key, *_ in checks}
             for page, page_rows in rows.items()}
    assert sorted(set(law_schema()) - named['guidance.md']) == []
    aware = set(Schema.of(AwareGains, 'basmc_aware.')) - {'control_period'}   # the graph's
    assert sorted(aware - named['autopilot.md']) == []
