"""The docs' tables of parameters, derived from the nodes' schemas and config/.

A table on a docs page sits between two markers,

    <!-- parameters: guidance law u_rd improved.* -->
    | name | default | unit | bounds | description |
    ...
    <!-- /parameters -->

and its rows are made here, one per parameter: the name, its default (the resolved
defaults of config/, auv_bringup.scenario.load_scenario().node(node)), its unit and bound
and its description (the node's Schema, auv_common.schema). The words after the node are
glob patterns of the names to show, in the order of the patterns (the schema's order
among the names of one pattern; a word that starts with `!` leaves names out; no word:
every name).

    python -m auv_bringup.docs_tables --check   # exit 1 naming the page and the first
                                                # row that differs (tests/test_docs_defaults.py)
    python -m auv_bringup.docs_tables --write   # rewrite the tables (make docs)

It lives in auv_bringup, the one package that sees every node's schema and the scenario
loader (auv_common, below the nodes, cannot import them).
"""

import argparse
import fnmatch
import glob
import os
import re
import sys

from auv_bag import playback, recorder_node
from auv_common.cli import description
from auv_common.params import ConfigError
from auv_bringup import live_view_node, scenario
from auv_controller import autopilot_node
from auv_dynamics import plant_node
from auv_guidance import guidance_node
from auv_ident import maneuvers_node
from auv_path import path_node

# The Schema of every node of the scenario (auv_bringup.scenario.NODES).
SCHEMAS = {'plant': plant_node.PARAMETERS, 'path': path_node.PARAMETERS,
           'guidance': guidance_node.PARAMETERS, 'autopilot': autopilot_node.PARAMETERS,
           'recorder': recorder_node.PARAMETERS, 'replay': playback.PARAMETERS,
           'runner': scenario.RUNNER, 'maneuvers': maneuvers_node.PARAMETERS,
           'live_view': live_view_node.PARAMETERS}
# Parameters no table shows, and where the docs describe them instead.
ELSEWHERE = {'vehicle.*': 'docs/vehicle.md (config/remus100.yaml: the vehicle)'}
HEADER = ('| name | default | unit | bounds | description |\n'
          '|---|---|---|---|---|')
MARKER = re.compile(r'^<!-- parameters: (?P<words>[^>]*?) -->\n(?P<table>.*?)'
                    r'^<!-- /parameters -->$', re.M | re.S)
# The repository's docs/ (src/auv_bringup/auv_bringup/ is three folders below the
# repository; a symlink install links back to it, a copied install needs --docs).
DOCS = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.realpath(__file__))))), 'docs')


class TableError(Exception):
    """A marker the generator cannot fill (unknown node, a pattern that names nothing, a
    parameter without its default in config/)."""


def value_text(value):
    """A default as config/ writes it: true/false, '' for an empty string, [a, b]."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(value_text(v) for v in value) + ']'
    if isinstance(value, str):
        return value or "''"
    return repr(value)


def cell(text):
    """Text a table cell can hold: a `|` escaped, no line break."""
    return ' '.join(str(text).split()).replace('|', '\\|')


def selected(schema, words, where):
    """The names of `schema` the marker's words select: those of the first pattern, then
    the next's..., each in the schema's order (`!pattern`: left out)."""
    takes = [w for w in words if not w.startswith('!')]
    leaves = [w[1:] for w in words if w.startswith('!')]
    for pattern in takes + leaves:
        if not any(fnmatch.fnmatchcase(name, pattern) for name in schema):
            raise TableError(f'{where}: {pattern!r} names no parameter')
    kept = [name for name in schema
            if not any(fnmatch.fnmatchcase(name, p) for p in leaves)]
    if not takes:
        return kept
    ordered = []
    for pattern in takes:
        ordered += [name for name in kept
                    if fnmatch.fnmatchcase(name, pattern) and name not in ordered]
    return ordered


def table(words, defaults_of, where='docs'):
    """The text of the table of the marker's words ('node pattern ...'): the header and
    one row per selected parameter. `defaults_of(node)`: the node's resolved defaults."""
    node, *patterns = words.split()
    if node not in SCHEMAS:
        raise TableError(f'{where}: no schema of a node {node!r} (one of '
                         f'{", ".join(SCHEMAS)})')
    schema, defaults = SCHEMAS[node], defaults_of(node)
    rows = []
    for name in selected(schema, patterns, where):
        spec = schema[name]
        if name not in defaults:
            raise TableError(f'{where}: {node} has no default of {name} in config/')
        default = value_text(defaults[name])
        rows.append(f'| `{name}` | {cell(default)} | {cell(spec.unit)} | '
                    f'{cell(spec.bound())} | {cell(spec.description)} |')
    return '\n'.join([HEADER, *rows]) + '\n'


def resolved_defaults():
    """defaults_of(node) of config/ as it is (the scenario of no file)."""
    loaded = scenario.load_scenario(None)
    return loaded.node


def generated(text, defaults_of, where='docs'):
    """The page `text` with each marker's table made anew."""
    return MARKER.sub(lambda m: f'<!-- parameters: {m["words"]} -->\n\n'
                                f'{table(m["words"], defaults_of, where)}\n'
                                '<!-- /parameters -->', text)


def markers(text):
    """[(words, table text)] of the page's markers."""
    return [(m['words'], m['table']) for m in MARKER.finditer(text)]


def first_difference(page, text, new):
    """'docs/<page>: the table <!-- parameters: words -->, row N: docs has ..., the
    schema and config/ make ...' of the first row that differs (row 1: the header), or
    None."""
    for (words, old), (_, made) in zip(markers(text), markers(new)):
        where = f'docs/{page}: the table <!-- parameters: {words} -->'
        old_rows, new_rows = old.strip('\n').splitlines(), made.strip('\n').splitlines()
        for i in range(max(len(old_rows), len(new_rows))):
            a = old_rows[i] if i < len(old_rows) else '(no row)'
            b = new_rows[i] if i < len(new_rows) else '(no row)'
            if a != b:
                return (f'{where}, row {i + 1}: docs has {a!r}, the schema and config/ '
                        f'make {b!r}')
        if old != made:
            return f'{where}: one blank line before and after the table'
    return None


def pages(docs=None):
    """{page name: its text} of the docs pages."""
    docs = docs or DOCS
    return {os.path.basename(path): open(path, encoding='utf-8').read()
            for path in sorted(glob.glob(os.path.join(docs, '*.md')))}


def check(docs=None, defaults_of=None):
    """The first difference of every page (a list of lines, empty: the tables are what
    the schemas and config/ make)."""
    defaults_of = defaults_of or resolved_defaults()
    found = []
    for page, text in pages(docs).items():
        difference = first_difference(page, text, generated(text, defaults_of, f'docs/{page}'))
        if difference:
            found.append(difference)
    return found


def write(docs=None, defaults_of=None):
    """Rewrite the tables of every page; the pages changed."""
    docs = docs or DOCS
    defaults_of = defaults_of or resolved_defaults()
    changed = []
    for page, text in pages(docs).items():
        new = generated(text, defaults_of, f'docs/{page}')
        if new != text:
            with open(os.path.join(docs, page), 'w', encoding='utf-8') as f:
                f.write(new)
            changed.append(page)
    return changed


def shown(docs=None):
    """{(node, name)} of every parameter some table shows."""
    found = set()
    for page, text in pages(docs).items():
        for words, _ in markers(text):
            node, *patterns = words.split()
            if node in SCHEMAS:
                found |= {(node, n) for n in selected(SCHEMAS[node], patterns, page)}
    return found


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog='python -m auv_bringup.docs_tables',
        description=description(__doc__),
        epilog='A table of docs/*.md sits between <!-- parameters: node pattern ... --> and '
               '<!-- /parameters -->; after changing a parameter, run --write (make docs).')
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument('--check', action='store_true',
                      help='exit 1 naming the first row that differs on each page')
    mode.add_argument('--write', action='store_true', help='rewrite the tables')
    parser.add_argument('--docs', default=DOCS,
                        help="the docs folder (default: the repository's, %(default)s)")
    args = parser.parse_args(argv)
    if not os.path.isdir(args.docs):
        print(f'docs_tables: no docs folder {args.docs} (give it with --docs)', file=sys.stderr)
        return 2
    try:
        if args.write:
            changed = write(args.docs)
            print('rewritten: ' + (', '.join(f'docs/{p}' for p in changed) or 'none '
                                   '(every table was up to date)'))
            return 0
        differences = check(args.docs)
    except (TableError, ConfigError) as error:
        print(f'docs_tables: {error}', file=sys.stderr)
        return 2
    for line in differences:
        print(line, file=sys.stderr)
    if differences:
        print('run: python -m auv_bringup.docs_tables --write (make docs)', file=sys.stderr)
        return 1
    print('the docs tables are what the schemas and config/ make')
    return 0


if __name__ == '__main__':
    sys.exit(main())
