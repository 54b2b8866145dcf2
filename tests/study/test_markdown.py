"""The study's Markdown tables: the cell and per-cent formats (study.markdown)."""
import pytest

from study import markdown


@pytest.mark.unit
def test_cells_rows_and_per_cent():
    assert markdown.cell("max |u| < 0.01") == "max \\|u\\| < 0.01"
    assert markdown.header("a", "b") == ["| a | b |", "|---|---|"]
    assert markdown.row(1, "x") == "| 1 | x |"
    assert markdown.percent(0.0123) == "+1.2 %"
    assert markdown.percent(-0.0123, 3) == "-1.230 %"
    assert markdown.percent(0.0123, 2, signed=False) == "1.23 %"
    assert markdown.percent(float("nan")) == markdown.percent(None) == "n/a"
