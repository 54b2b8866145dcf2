"""What a report lacks when its evidence was not given (study/report.py: left_out)."""
import pytest

from study.report import left_out

pytestmark = pytest.mark.unit


def test_a_report_with_all_its_evidence_says_nothing_is_left_out():
    assert left_out({"paper_scheme_eta1_theta0": object()}, [{"law": "mu_i"}], []) is None


def test_the_paper_only_report_names_each_missing_part_and_the_target_that_runs_it():
    note = left_out(None, None, None)
    assert note.startswith("Left out of this report: ")
    for words in ("column of the paper's scheme", "class by its evidence", "mesh error", "`make figures`",
                  "`make paper`"):
        assert words in note
    assert note.split(". The whole study")[0].count("; ") == 2    # three parts: the column, the classes, the error bars


@pytest.mark.parametrize("scheme, peers, ladders, present, absent", [
    ({"run": object()}, None, [], "independent code's evidence", "column of the paper's scheme"),
    (None, [{"law": "mu_i"}], [], "column of the paper's scheme", "class by its evidence"),
    ({"run": object()}, [{"law": "mu_i"}], None, "mesh error", "paper's scheme"),
])
def test_only_the_parts_not_given_are_named(scheme, peers, ladders, present, absent):
    note = left_out(scheme, peers, ladders)
    assert present in note and absent not in note
