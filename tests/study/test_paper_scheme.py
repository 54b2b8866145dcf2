"""The paper's scheme on the paper's scenarios and the classes of a failing claim's evidence (study/paper_scheme.py)."""
import pytest

from solver.collapse.scenario import Scenario
from solver.errors import ParameterError
from study import paper_scheme
from study.claims import CLAIMS

pytestmark = pytest.mark.unit

CLAIM = {claim.key: claim for claim in CLAIMS}
SCENARIOS = {"mu_i_theta0": Scenario(name="mu_i_theta0", law="mu_i"),
             "eta1_theta0": Scenario(name="eta1_theta0", law="constant", eta=1.0, h_min=0.005, h_max=0.015)}
SECTION = {"settings": {"numerics": "paper", "pressure_relaxation": 0.3}, "scenarios": ["mu_i_theta0", "eta1_theta0"]}


def test_each_run_is_its_scenario_with_the_papers_scheme_and_the_same_physics():
    runs, of = paper_scheme.paper_scheme_runs(SECTION, SCENARIOS)
    assert of == {"paper_scheme_mu_i_theta0": "mu_i_theta0", "paper_scheme_eta1_theta0": "eta1_theta0"}
    run = runs["paper_scheme_eta1_theta0"]
    assert (run.stopping, run.multiplier_points, run.min_iterations, run.dt_control, run.pressure_relaxation) == (
        "increments", "vertices", 60, "fixed", 0.3)
    assert (run.law, run.eta, run.h_min, run.h_max) == ("constant", 1.0, 0.005, 0.015)     # the scenario's own


@pytest.mark.parametrize("section, words", [
    ({"settings": {}}, ["settings and scenarios"]),
    ({"settings": {}, "scenarios": []}, ["non-empty list"]),
    ({"settings": {}, "scenarios": ["eta10_theta0"]}, ["eta10_theta0", "must name a scenario"]),
    ({"settings": {"residual_tol": 1e-4, "numerics": "paper"}, "scenarios": ["mu_i_theta0"]},
     ["settings: residual_tol", "unused by stopping = 'increments'"]),
])
def test_a_bad_section_is_refused_naming_the_key(section, words):
    with pytest.raises(ParameterError) as err:
        paper_scheme.paper_scheme_runs(section, SCENARIOS)
    for word in words:
        assert word in str(err.value)


PEER = [dict(case="b", law=law, source=source, runout_a_ratio=ratio, wall_height=wall)
        for law, source, ratio, wall in (("mui", "ours", 0.0, 0.999), ("mui", "level 7", 0.0, 0.998),
                                         ("mui", "level 8", 0.0, 0.999), ("eta1", "ours", -0.204, 0.998),
                                         ("eta1", "level 7", -0.17, 0.999), ("eta1", "level 8", -0.208, 0.999))]


def test_a_failing_claim_is_classified_by_the_papers_scheme_first_then_the_peer():
    eta1 = CLAIM["eta1_runout"]
    assert paper_scheme.classify(eta1, "pass", PEER)[0] == paper_scheme.SCHEME_PROPERTY
    kind, reason = paper_scheme.classify(eta1, "fail", PEER)
    assert kind == paper_scheme.NOT_REPRODUCED and "level 8" in reason and "-20.8 %" in reason
    assert paper_scheme.classify(CLAIM["height_loss"], "fail", PEER)[0] == paper_scheme.NOT_REPRODUCED
    # a peer that gives the paper's value: not explained; a claim no peer speaks to: not explained
    agreeing = [dict(r, runout_a_ratio=-0.05) if r["law"] == "eta1" and r["source"] == "level 8" else r for r in PEER]
    assert paper_scheme.classify(eta1, "fail", agreeing)[0] == paper_scheme.NOT_EXPLAINED
    kind, reason = paper_scheme.classify(CLAIM["equilibrium_time"], "not run", PEER)
    assert kind == paper_scheme.NOT_EXPLAINED and "no independent code" in reason


def test_a_peer_table_without_its_columns_is_refused(tmp_path):
    path = tmp_path / "table.csv"
    path.write_text("case,law,source\nb,mui,ours\n")
    with pytest.raises(ParameterError, match="runout_a_ratio, wall_height"):
        paper_scheme.read_peer_table(path)
    with pytest.raises(ParameterError, match="cannot be read"):
        paper_scheme.read_peer_table(tmp_path / "absent.csv")
