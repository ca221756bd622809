"""The CSV file of a batch of runs (runs.csv of a sweep, matrix.csv of a scenario matrix):
rows written as they come (a killed batch keeps what it ran) and read back."""

import csv


def write_rows(csv_path, header, rows, bar):
    """Write each row of the iterable `rows` to the CSV file `csv_path` (columns
    `header`) as it comes, flushed (a killed sweep keeps what it ran), show it on the
    Progress `bar`, and yield it."""
    with open(csv_path, 'w', newline='', encoding='utf-8') as stream:
        writer = csv.DictWriter(stream, fieldnames=header, extrasaction='raise')
        writer.writeheader()
        for row in rows:
            writer.writerow({k: row.get(k, '') for k in header})
            stream.flush()
            bar.update(row)
            yield row


def _value(cell):
    """A CSV cell as a float when it is a number, else the text."""
    try:
        return float(cell)
    except ValueError:
        return cell


def read_rows(csv_path, text=('method', 'status', 'failure', 'error', 'engine')):
    """The rows of runs.csv: the `text` columns as strings, numbers as floats, the rest
    as strings."""
    with open(csv_path, newline='', encoding='utf-8') as stream:
        return [{k: (v if k in text else _value(v))
                 for k, v in row.items()} for row in csv.DictReader(stream)]
