"""The writer of docs/speed.md's generated blocks (auv_batch.bench_batch): the markers
stay, only the lines between them change, a page without a block's markers is refused
in one line and left as it was. No timing is measured or asserted here."""

import os

import pytest

from auv_batch.bench_batch import END, PAGE, start_marker, write_block, write_docs

PAGE_TEXT = ('# Speed\n\nProse before.\n\n<!-- bench: batch -->\nold figures\nmore old\n'
             '<!-- /bench -->\n\nProse between.\n\n<!-- bench: sweep -->\n<!-- /bench -->\n'
             'Prose after.\n')


def test_a_block_is_replaced_between_its_markers_and_nothing_else_changes():
    text = write_block(PAGE_TEXT, 'batch', ['| a | b |', '|---|---|', '| 1 | 2 |'])
    assert text == ('# Speed\n\nProse before.\n\n<!-- bench: batch -->\n| a | b |\n'
                    '|---|---|\n| 1 | 2 |\n<!-- /bench -->\n\nProse between.\n\n'
                    '<!-- bench: sweep -->\n<!-- /bench -->\nProse after.\n')
    # written again with other lines: the same markers, the new lines only
    again = write_block(text, 'batch', ['new'])
    assert again == PAGE_TEXT.replace('old figures\nmore old\n', 'new\n')
    assert write_block(again, 'batch', ['new']) == again


def test_an_empty_block_gets_its_lines():
    text = write_block(PAGE_TEXT, 'sweep', ['runs a minute: 1'])
    assert '<!-- bench: sweep -->\nruns a minute: 1\n<!-- /bench -->\nProse after.' in text
    assert 'old figures\nmore old\n' in text   # the other block untouched


@pytest.mark.parametrize('text, says', [
    ('# Speed\n\nno markers at all\n', 'found 0'),
    (PAGE_TEXT + '<!-- bench: batch -->\n<!-- /bench -->\n', 'found 2'),
    ('# Speed\n<!-- bench: batch -->\nno end\n', 'has no "<!-- /bench -->" after it'),
])
def test_a_page_without_the_markers_is_refused_in_one_line(text, says):
    with pytest.raises(ValueError) as error:
        write_block(text, 'batch', ['x'], page='docs/speed.md')
    message = str(error.value)
    assert message.startswith('docs/speed.md: ')
    assert says in message
    assert '\n' not in message


def test_write_docs_writes_nothing_when_one_block_is_missing(tmp_path):
    page = tmp_path / 'speed.md'
    page.write_text(PAGE_TEXT, encoding='utf-8')
    with pytest.raises(ValueError, match='bench: limit'):
        write_docs(str(page), {'batch': ['new'], 'limit': ['x']})
    assert page.read_text(encoding='utf-8') == PAGE_TEXT
    write_docs(str(page), {'batch': ['new'], 'sweep': ['s']})
    assert page.read_text(encoding='utf-8') == (
        PAGE_TEXT.replace('old figures\nmore old\n', 'new\n')
        .replace('<!-- bench: sweep -->\n', '<!-- bench: sweep -->\ns\n'))


def test_the_speed_page_has_every_block_make_bench_writes():
    with open(PAGE, encoding='utf-8') as page:
        text = page.read()
    assert os.path.basename(PAGE) == 'speed.md'
    for name in ('batch', 'sweep', 'limit'):
        assert text.count(start_marker(name)) == 1
        assert END in text[text.index(start_marker(name)):]
