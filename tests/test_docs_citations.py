"""Every file the README, docs/, the code and config/ cite exists, and the vehicle page's
table of the thesis's figures is the one `auv_dynamics.validation` prints.

A citation is a Markdown link `[text](target)` of README.md or docs/*.md (relative to the
page; web links and anchors aside), or a repository path written out in prose, code or
config: one starting with README.md, docs/, config/, src/, tests/ or scripts/ (globs
and brace lists like `config/scenarios/*.yaml` are not file names and are left out)."""

import glob
import os
import re

import pytest

from auv_dynamics import validation

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LINK = re.compile(r'\[[^\]]*\]\(([^)\s]+)\)')
PATH = re.compile(r'(?<![\w./-])((?:docs|config|src|tests|scripts)/[\w./+-]*\w)')
# Files a run or the user makes, named as examples; never in the repository (and
# placeholders in capitals: config/methods/NEW.yaml, config/scenarios/X.yaml).
MADE = ('config/scenarios/my_',)
PLACEHOLDER = re.compile(r'/[A-Z_]+\.\w+$')
# Specs that lived outside the repository once; the pages that replace them are
# docs/method.md and docs/vehicle.md.
GONE = ('PAPER.md', 'REMUS100.md')


def texts():
    """(relative path, text) of every file that may cite another."""
    found = [os.path.join(REPO, 'README.md')]
    found += glob.glob(os.path.join(REPO, 'docs', '**', '*.md'), recursive=True)
    for pattern in ('src/**/*.py', 'src/**/*.xml', 'config/**/*.yaml', 'tests/*.py',
                    'scripts/*', 'Makefile'):
        found += glob.glob(os.path.join(REPO, pattern), recursive=True)
    for path in sorted(set(found)):
        if os.path.isfile(path) and path != os.path.abspath(__file__):
            yield os.path.relpath(path, REPO), open(path, encoding='utf-8').read()


def missing_citations(rel, text):
    """The cited paths of one file that do not exist."""
    missing = []
    if rel.endswith('.md'):
        for target in LINK.findall(text):
            target = target.split('#')[0]
            if not target or re.match(r'[a-z]+:', target):
                continue
            if not os.path.exists(os.path.join(REPO, os.path.dirname(rel), target)):
                missing.append(target)
    for path in PATH.findall(text):
        path = path.rstrip('.')
        if any(c in path for c in '*{<') or path.startswith(MADE) or PLACEHOLDER.search(path):
            continue
        if not os.path.exists(os.path.join(REPO, path)):
            missing.append(path)
    return missing


def test_every_cited_file_exists():
    wrong = [f'{rel}: {path}' for rel, text in texts() for path in missing_citations(rel, text)]
    assert not wrong, 'cited but missing:\n' + '\n'.join(wrong)


def test_no_citation_of_the_specs_outside_the_repository():
    wrong = [f'{rel}: {name}' for rel, text in texts() for name in GONE if name in text]
    assert not wrong, wrong


def test_the_check_can_fail(tmp_path):
    assert missing_citations('docs/x.md', 'see [the plant](plant.md), [gone](nothere.md)') \
        == ['nothere.md']
    assert missing_citations('src/a.py', '"""as in docs/method.md and docs/nothere.md."""') \
        == ['docs/nothere.md']
    assert missing_citations('README.md', '`config/scenarios/*.yaml` [web](https://x.org/a)') == []


def vehicle_table():
    """{figure: (low, high, tight)} of docs/vehicle.md's "Values to check against"."""
    text = open(os.path.join(REPO, 'docs', 'vehicle.md'), encoding='utf-8').read()
    section = text.split('## Values to check against', 1)[1].split('\n## ', 1)[0]
    rows = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip('|').split('|')]
        if not line.startswith('|') or cells[0] in ('figure', '---'):
            continue
        numbers = [float(x) for x in cells[1].split(' to ')]
        rows[cells[0]] = (numbers[0], numbers[-1], cells[2].startswith('tight'))
    return rows


def test_vehicle_page_has_the_validation_figures():
    assert vehicle_table() == validation.PRESTERO
    assert len(validation.PRESTERO) == 14


def test_plant_meets_the_tight_figures_and_signs_of_the_thesis():
    """The plant's figures at the default step beside the thesis's: every tight one is
    'ok', no loose one has the wrong sign, and each loose one is within 0.5x-3x."""
    figures = validation.figures(validation.load_vehicle(), validation.default_step())
    for name, (low, high, tight) in validation.PRESTERO.items():
        thesis, verdict = validation.against_prestero(name, figures[name])
        assert thesis, name
        if tight:
            assert verdict == 'ok', (name, figures[name], low, high)
        else:
            assert verdict.startswith('x') and 0.5 <= float(verdict[1:]) <= 3.0, (name, verdict)


def test_prestero_verdict_can_fail():
    assert validation.against_prestero('steady_speed_m_s', 1.40) == ('1.544', 'OFF')
    assert validation.against_prestero('turn_surge_m_s', 1.39) == ('1.38..1.4', 'ok')
    assert validation.against_prestero('pitch_+8deg_at_3.8s_deg', 10.0)[1] == 'SIGN'
    assert validation.against_prestero('pitch_-4deg_at_3.8s_deg', 20.0)[1] == 'x0.82'
    assert validation.against_prestero('straight_fins_deg', 0.0) == ('', '')


if __name__ == '__main__':
    pytest.main([__file__])


def test_every_docs_page_is_in_the_index_and_the_readme_is_short():
    """docs/README.md lists every page of docs/ (a new page joins it); the README stays
    a ten-minute read (under 12 KB) and points at the index and the real-vehicle page."""
    index = open(os.path.join(REPO, 'docs', 'README.md'), encoding='utf-8').read()
    linked = set(LINK.findall(index))
    pages = sorted(os.path.basename(p) for p in glob.glob(os.path.join(REPO, 'docs', '*.md'))
                   if os.path.basename(p) != 'README.md')
    assert [p for p in pages if p not in linked] == []
    readme = open(os.path.join(REPO, 'README.md'), encoding='utf-8').read()
    assert len(readme.encode('utf-8')) < 12 * 1024
    for target in ('docs/README.md', 'docs/real_vehicle.md', 'docs/images/graph.png',
                   'docs/method.md', 'docs/vehicle.md'):
        assert f']({target})' in readme, target


WORK_ITEM = re.compile(r"\b(?:issues?|CI runs?|work items?)\s*#?\d+|\bthe issues?'s?\b",
                       re.IGNORECASE)


def work_item_citations(text):
    """The places of a page that cite an internal work item ('issue 18', 'CI run 14',
    'the issue's table'): a reader of the repository has no list of them."""
    return [m.group(0) for m in WORK_ITEM.finditer(text)]


def test_no_page_cites_an_internal_work_item():
    pages = [os.path.join(REPO, 'README.md')] + glob.glob(os.path.join(REPO, 'docs', '*.md'))
    wrong = [f'{os.path.relpath(p, REPO)}: {hit}' for p in sorted(pages)
             for hit in work_item_citations(open(p, encoding='utf-8').read())]
    assert not wrong, wrong


def test_the_work_item_check_can_fail():
    assert work_item_citations('Targets (issue 18): 3 deg/s; the issue\'s table; CI run 14') \
        == ['issue 18', "the issue's", 'CI run 14']
    assert work_item_citations('a known issue with the DDS heartbeat') == []


def heading_anchors(text):
    """The anchors GitHub gives the headings of a page: the heading's text as shown (a
    link's text, not its target), lower case, punctuation but '-' and '_' dropped, spaces
    made '-'."""
    found = []
    for line in text.splitlines():
        if line.startswith('#'):
            shown = re.sub(r'\[([^\]]*)\]\([^)]*\)', r'\1', line.lstrip('#').strip())
            found.append(re.sub(r'[^\w\- ]', '', shown.lower()).replace(' ', '-'))
    return found


def broken_anchors(rel, text, pages):
    """The `[text](page#anchor)` links of one page whose anchor is no heading there."""
    wrong = []
    for target, anchor in re.findall(r'\]\(([^)\s#]*)#([^)\s]+)\)', text):
        page = os.path.normpath(os.path.join(os.path.dirname(rel), target)) if target else rel
        if page in pages and anchor not in heading_anchors(pages[page]):
            wrong.append(f'{target}#{anchor}')
    return wrong


def test_every_anchor_of_a_link_is_a_heading():
    pages = {os.path.relpath(p, REPO): open(p, encoding='utf-8').read()
             for p in [os.path.join(REPO, 'README.md')] +
             glob.glob(os.path.join(REPO, 'docs', '*.md'))}
    wrong = [f'{rel}: {a}' for rel, text in sorted(pages.items())
             for a in broken_anchors(rel, text, pages)]
    assert not wrong, wrong


def test_the_anchor_check_can_fail():
    pages = {'docs/a.md': '# The view for RViz (REP-103)\n## [method.md](method.md) §5\n'}
    assert heading_anchors(pages['docs/a.md']) == ['the-view-for-rviz-rep-103', 'methodmd-5']
    assert broken_anchors('docs/b.md', '[v](a.md#the-view-for-rviz-rep-103) [w](a.md#gone)',
                          pages) == ['a.md#gone']


SECTION = re.compile(r'(?<![\w/])(?:docs/)?([a-z_]+\.md)\)?[,;]?\s*\(?["“]([A-Z][^"”\n]{2,80})["”]')


def missing_sections(text, headings):
    """The `page.md, "Section"` citations of a text whose page has no heading that holds
    that section name (a comment's line breaks and `#` marks are read as spaces);
    `headings` maps a page of docs/ to its headings."""
    flat = re.sub(r'\s*\n\s*(?:#\s*)?', ' ', text)
    return [f'{page}, "{name}"' for page, name in SECTION.findall(flat)
            if page in headings and not any(name in h for h in headings[page])]


def test_every_cited_section_is_a_heading():
    headings = {os.path.basename(p): [line.lstrip('#').strip()
                                      for line in open(p, encoding='utf-8')
                                      if line.startswith('#')]
                for p in glob.glob(os.path.join(REPO, 'docs', '*.md'))}
    wrong = [f'{rel}: {hit}' for rel, text in texts() for hit in missing_sections(text, headings)]
    assert not wrong, wrong


def test_the_section_check_can_fail():
    headings = {'faults.md': ['One run, one graph', 'Stamps']}
    text = '"""See docs/faults.md, "One run,\n    one graph" and docs/faults.md, "Gone".\n' \
           '# docs/faults.md "Stamps"; [f](faults.md), "Stamps"'
    assert missing_sections(text, headings) == ['faults.md, "Gone"']


PYTHON_NAME = re.compile(r'(?<![\w/.-])(auv_[a-z_]+(?:\.[A-Za-z_]\w*)+)')


def resolves(name):
    """Is the dotted name a module of the workspace, or an attribute of one?"""
    import importlib
    parts = name.split('.')
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module('.'.join(parts[:i]))
        except ImportError:
            continue
        for attribute in parts[i:]:
            if not hasattr(obj, attribute):
                return False
            obj = getattr(obj, attribute)
        return True
    return False


def test_every_python_name_the_docs_give_exists():
    """`auv_eval.compute.compute_metrics`, `auv_path.feasibility.maneuver_limits`, ...: a
    module or function the README or docs/ name is there (a module split or a rename
    fails here until the page follows)."""
    names = {}
    for path in [os.path.join(REPO, 'README.md')] + glob.glob(os.path.join(REPO, 'docs', '*.md')):
        for name in PYTHON_NAME.findall(open(path, encoding='utf-8').read()):
            if not name.endswith(('.py', '.yaml', '.md', '.json')):
                names.setdefault(name.rstrip('.'), os.path.relpath(path, REPO))
    wrong = [f'{page}: {name}' for name, page in sorted(names.items()) if not resolves(name)]
    assert not wrong, wrong
    assert len(names) > 100, len(names)


def test_the_name_check_can_fail():
    assert resolves('auv_path.feasibility.maneuver_limits')
    assert not resolves('auv_path.feasibility.no_such_function')
    assert not resolves('auv_nope.module')


def doc_commands(text):
    """{module: {flags}} of the `python -m auv_...` commands of a page: in backquotes (a
    span may break across lines) and in indented code lines (`\\` continuations joined)."""
    text = text.replace('\\\n', ' ')
    pieces = [span.replace('\n', ' ') for span in re.findall(r'`([^`]+)`', text)]
    pieces += [line for line in text.splitlines() if line.startswith('    ')]
    found = {}
    for piece in pieces:
        for module, rest in re.findall(r'python -m (auv_[\w.]+)([^#|;]*)', piece):
            flags = re.findall(r'(?<![\w-])(--[a-z][\w-]*)', rest.split('python -m')[0])
            found.setdefault(module, set()).update(flags)
    return found


def command_help(module):
    """The --help text of a command, from its main() in this process."""
    import contextlib
    import importlib
    import io
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        try:
            importlib.import_module(module).main(['--help'])
        except SystemExit:
            pass
    return out.getvalue()


def test_every_option_the_docs_give_a_command_has():
    commands = {}
    for path in [os.path.join(REPO, 'README.md')] + glob.glob(os.path.join(REPO, 'docs', '*.md')):
        for module, flags in doc_commands(open(path, encoding='utf-8').read()).items():
            commands.setdefault(module, set()).update(flags)
    wrong = []
    for module, flags in sorted(commands.items()):
        text = command_help(module)
        assert 'usage' in text, f'{module}: no --help'
        wrong += [f'python -m {module} {flag}' for flag in sorted(flags)
                  if not re.search(re.escape(flag) + r'(?![\w-])', text)]
    assert not wrong, 'options the docs give that the command does not know: ' + str(wrong)
    assert len(commands) >= 12, sorted(commands)


def test_the_option_check_can_fail():
    text = ('run `python -m auv_batch.batch\n--fast x.yaml` and\n\n'
            '    python -m auv_bag.reindex B \\\n        --out C\n')
    assert doc_commands(text) == {'auv_batch.batch': {'--fast'}, 'auv_bag.reindex': {'--out'}}
    assert '--fast' in command_help('auv_batch.batch')
