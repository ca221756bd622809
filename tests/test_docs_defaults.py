"""The docs' tables of parameters say what the schemas and config/ say.

A node's table (between `<!-- parameters: node pattern ... -->` and `<!-- /parameters -->`)
is made by auv_bringup.docs_tables from the node's Schema and the resolved defaults of
config/: each page's tables must be what it makes now, and every parameter of every
schema (but the vehicle's, docs/vehicle.md) is on some page. The hand-written tables of
the method files' parameters (faults.md, field.md: a `file` column naming the node) are
read row by row and each value compared with the resolved defaults of its node."""

import fnmatch
import glob
import math
import os
import re

import pytest

from auv_bringup import docs_tables
from auv_bringup.scenario import NODES, load_scenario
from auv_common.params import ConfigError, parse_yaml

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DOCS = os.path.join(REPO, 'docs')
# (page, index of the hand-written defaults table on it) -> (node, prefix of its names);
# node None: its `file` column names the node.
TABLES = {('faults.md', 0): (None, ''), ('field.md', 0): (None, '')}
FILE_NODES = {'run.yaml (`/**`)': 'guidance', 'autopilot.yaml': 'autopilot',
              'plant.yaml': 'plant', 'path.yaml': 'path', 'recording.yaml': 'recorder',
              'run.yaml (`runner`)': 'runner'}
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
                if any(c in names_cell for c in '*{…'):
                    continue   # a pattern of names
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
    assert count >= 20, count   # the tables were read (not silently skipped)


def test_the_table_reader_sees_a_wrong_default(tmp_path, monkeypatch):
    """The check can fail: the plant's old 0.01 s RK4 step in a method file's table is
    caught."""
    page = tmp_path / 'faults.md'
    page.write_text('| parameter | file | default | meaning |\n|---|---|---|---|\n'
                    '| `integration_step` | plant.yaml | 0.01 | RK4 step, s |\n'
                    '| `mode` | plant.yaml | lockstep | |\n')
    monkeypatch.setattr(__import__(__name__), 'DOCS', str(tmp_path))
    rows = rows_to_check()['faults.md']
    assert [(k, d, c) for _, checks in rows for k, _, d, c in checks] == \
        [('integration_step', 0.01, 0.02), ('mode', 'lockstep', 'lockstep')]
    assert not same(0.01, 0.02) and same('lockstep', 'lockstep') and same(0, 0.0)
    with pytest.raises(ConfigError):
        value_of('[1, 2')


def test_every_generated_table_is_what_the_schemas_and_config_make_now():
    assert docs_tables.check(DOCS) == []


def test_every_node_has_its_table_and_every_parameter_its_row():
    """Each node of a scenario has a schema and a table on some page; each parameter of
    each schema is on some page (the vehicle's: docs/vehicle.md): a parameter added to a
    schema shows once `make docs` has run."""
    assert set(docs_tables.SCHEMAS) == set(NODES)
    shown = docs_tables.shown(DOCS)
    assert sorted(set(NODES) - {node for node, _ in shown}) == []
    names = {name for _, name in shown}
    missing = sorted(f'{node}: {name}' for node, schema in docs_tables.SCHEMAS.items()
                     for name in schema if name not in names and not any(
                         fnmatch.fnmatchcase(name, p) for p in docs_tables.ELSEWHERE))
    assert missing == []
    assert len(names) > 250   # the tables were read: every gain, every sensor parameter


def copy_of_docs(tmp_path):
    for page, text in docs_tables.pages(DOCS).items():
        (tmp_path / page).write_text(text, encoding='utf-8')
    return str(tmp_path)


def test_a_changed_default_names_its_page_and_row(tmp_path, monkeypatch, capsys):
    """improved.k4 at 0.06 in config/: --check names docs/guidance.md and the row with
    the old and the new text, exit 1; --write makes the page say 0.06, --check then
    passes."""
    docs = copy_of_docs(tmp_path)
    defaults = load_scenario(None).node
    changed = lambda node: {**defaults(node), **({'improved.k4': 0.06}   # noqa: E731
                                                 if node == 'guidance' else {})}
    monkeypatch.setattr(docs_tables, 'DOCS', docs)
    monkeypatch.setattr(docs_tables, 'resolved_defaults', lambda: changed)
    found = docs_tables.check()
    assert len(found) == 1 and found[0].startswith('docs/guidance.md: the table '
                                                   '<!-- parameters: guidance law ')
    assert "docs has '| `improved.k4` | 0.05 | 1/m | >= 0 |" in found[0]
    assert "make '| `improved.k4` | 0.06 | 1/m | >= 0 |" in found[0]
    assert docs_tables.main(['--check']) == 1
    assert 'docs/guidance.md' in capsys.readouterr().err
    assert docs_tables.write() == ['guidance.md']
    assert '| `improved.k4` | 0.06 | 1/m | >= 0 |' in (tmp_path / 'guidance.md').read_text()
    assert docs_tables.check() == [] and docs_tables.main(['--check']) == 0


def test_a_row_removed_by_hand_or_a_bad_marker_is_named(tmp_path):
    defaults = load_scenario(None).node
    page = ('intro\n\n<!-- parameters: live_view port host -->\n\n'
            '| name | default | unit | bounds | description |\n|---|---|---|---|---|\n'
            '| `port` | 8765 |  | in [0, 65535] | TCP port of the WebSocket server '
            '(0: any free port, logged) |\n\n<!-- /parameters -->\nafter\n')
    (tmp_path / 'graph.md').write_text(page)
    found = docs_tables.check(str(tmp_path), defaults)
    assert len(found) == 1 and found[0].startswith(
        "docs/graph.md: the table <!-- parameters: live_view port host -->, row 4: docs has "
        "'(no row)', the schema and config/ make '| `host` | 127.0.0.1 |  |  | address ")
    assert docs_tables.write(str(tmp_path), defaults) == ['graph.md']
    text = (tmp_path / 'graph.md').read_text()
    assert text.startswith('intro\n') and text.endswith('<!-- /parameters -->\nafter\n')
    assert docs_tables.check(str(tmp_path), defaults) == []
    (tmp_path / 'graph.md').write_text(text.replace('|\n\n<!-- /parameters', '|\n<!-- /parameters'))
    assert docs_tables.check(str(tmp_path), defaults) == [
        'docs/graph.md: the table <!-- parameters: live_view port host -->: one blank line '
        'before and after the table']
    for words, line in (('nowhere port', "no schema of a node 'nowhere'"),
                        ('live_view prot', "'prot' names no parameter")):
        (tmp_path / 'graph.md').write_text(f'<!-- parameters: {words} -->\n<!-- /parameters -->\n')
        with pytest.raises(docs_tables.TableError, match=line):
            docs_tables.check(str(tmp_path), defaults)
    (tmp_path / 'graph.md').write_text('<!-- parameters: live_view port -->\n'
                                       '<!-- /parameters -->\n')
    with pytest.raises(docs_tables.TableError, match='live_view has no default of port in '
                                                     'config/'):
        docs_tables.check(str(tmp_path), lambda node: {})
