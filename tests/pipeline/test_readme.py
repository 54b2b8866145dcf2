"""The API examples of the README and the docs run as written and print the numbers of the tables beside them."""
import contextlib
import io
import os
import re

import pytest

pytestmark = pytest.mark.verification

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
README = os.path.join(ROOT, "README.md")
VALIDATION = os.path.join(ROOT, "docs", "validation.md")


def section_after(path, heading):
    """The text of ``path`` from ``heading`` (a whole line) to the next heading of the same or a higher level."""
    text = open(path, encoding="utf-8").read()
    match = re.search(rf"^{re.escape(heading)}\s*$", text, re.M)
    assert match, f"{os.path.relpath(path, ROOT)}: no heading {heading!r}"
    level = len(heading) - len(heading.lstrip("#"))
    rest = text[match.end():]
    end = re.search(rf"^#{{1,{level}}} ", rest, re.M)
    return rest[:end.start()] if end else rest


def run_first_example(section, name):
    """Run the first ```python block of ``section``; return what it printed."""
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, name, "exec"), {})
    return out.getvalue()


def number(cell):
    """A table cell's number: the typographic minus of the tables read as '-'."""
    return float(cell.strip().replace("\u2212", "-").split()[0])


def table_rows(section):
    """``{first cell: [cells]}`` of the Markdown tables in ``section``."""
    rows = {}
    for line in section.splitlines():
        if line.startswith("|") and not line.startswith("|---"):
            cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
            rows[cells[0]] = cells
    return rows


def cavity_table():
    """The cavity page's table, min u_x by Bi (``"2"``) and column header (``"ALG 16 x 16"``)."""
    rows = table_rows(section_after(VALIDATION, "### The Bingham lid-driven cavity"))
    header = rows.pop("Bi")
    return {bi: dict(zip(header, cells)) for bi, cells in rows.items()}


def test_readme_example_runs_and_prints_its_table():
    section = section_after(README, "## Using the solver on your own mesh")
    printed = run_first_example(section, "README.md")
    iterations, fraction, minimum = re.search(
        r"(\d+) iterations, unyielded fraction ([\d.]+), min u_x (-[\d.]+) m/s", printed).groups()
    # Bingham number 2 lid-driven cavity: a plug of unyielded material exists
    assert 0.05 < float(fraction) < 0.6
    row = table_rows(section)["this example: the ALG, 16 x 16"]
    assert float(minimum) == number(row[1]) and int(iterations) == int(row[2])
    # the same solve in the cavity page's table: min u_x (iterations)
    alg = cavity_table()["2"]["ALG 16 x 16"]
    assert number(alg) == number(row[1]) and f"({int(iterations)})" in alg
    assert f"It prints `{printed.strip()}`" in section


def test_cavity_example_runs_and_prints_its_table():
    """The cavity section's example: ALG and regularised profiles on 16 x 16 at Bi = 2 (measured 5.0e-4 m/s apart)."""
    printed = run_first_example(section_after(VALIDATION, "### The Bingham lid-driven cavity"), "docs/validation.md")
    alg, reference, difference = re.search(
        r"min u_x (-[\d.]+) \(ALG, \d+ iterations\), (-[\d.]+) \(regularised\), max \|difference\| ([\d.e+-]+) m/s",
        printed).groups()
    table = cavity_table()["2"]
    assert float(alg) == number(table["ALG 16 x 16"]) and float(reference) == number(table["regularised 16 x 16"])
    assert float(difference) < 1e-3
