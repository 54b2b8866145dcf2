"""benchmarks/study_cost.py: the cost of a study run part by part, from Snakemake's benchmark records."""
import importlib.util
import os

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SPEC = importlib.util.spec_from_file_location("study_cost", os.path.join(ROOT, "benchmarks", "study_cost.py"))
study_cost = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(study_cost)

HEADER = "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"


def _record(logs, path, wall, cpu, end):
    full = logs / path
    full.parent.mkdir(parents=True, exist_ok=True)
    full.write_text(HEADER + f"{wall}\t0:00:00\t100.0\t200.0\t1\t1\t0\t0\t90\t{cpu}\n")
    os.utime(full, (end, end))


@pytest.mark.unit
def test_records_are_summed_by_part_with_the_span_of_each(tmp_path):
    logs = tmp_path / "logs"
    _record(logs, "simulate_collapse/mu_i_theta0.tsv", 100.0, 95.0, end=1100.0)       # 1000 -> 1100
    _record(logs, "paper_figure/fig02_mu_i_speed_theta0.tsv", 5.0, 4.0, end=1200.0)    # 1195 -> 1200
    _record(logs, "simulate_sweep_run/eta1_h6p6mm.tsv", 50.0, 48.0, end=1050.0)       # 1000 -> 1050
    _record(logs, "speed_vs_error.tsv", 2.0, 2.0, end=1300.0)
    _record(logs, "simulate_hard_case/hard_mu_i.tsv", 30.0, 29.0, end=1400.0)
    rows = {row["part"]: row for row in study_cost.summary(study_cost.read_records(logs))}
    assert sorted(rows) == ["all", "hard_cases", "paper", "speed_vs_error"]
    assert rows["paper"]["jobs"] == 2 and rows["paper"]["wall_sum"] == pytest.approx(105.0)
    assert rows["paper"]["cpu_sum"] == pytest.approx(99.0) and rows["paper"]["span"] == pytest.approx(200.0)
    assert rows["speed_vs_error"]["wall_sum"] == pytest.approx(52.0) and rows["speed_vs_error"]["span"] == 300.0
    assert rows["all"]["jobs"] == 5 and rows["all"]["span"] == pytest.approx(400.0)      # 1000 -> 1400
    assert rows["all"]["longest_job"] == os.path.join("simulate_collapse", "mu_i_theta0.tsv")


@pytest.mark.unit
@pytest.mark.parametrize("record, part", [
    ("mesh_column/mu_i_theta0.tsv", "paper"), ("reproduction_report.tsv", "paper"),
    ("simulate_validation/validation_lagree2011_a142_0.tsv", "validation"), ("validation.tsv", "validation"),
    ("simulate_peer/peer_basilisk_noslip_mui.tsv", "validation"), ("peer_deposits.tsv", "validation"),
    ("hard_cases.tsv", "hard_cases"), ("benchmark_alg_core.tsv", "benchmarks"),
    ("profile_collapse/mu_i.tsv", "benchmarks"), ("simulate_paper_scheme/paper_mu_i_theta0.tsv", "paper_scheme"),
    ("simulate_collapse/eta1_theta0.tsv", "paper"), ("simulate_ladder_run/ladder_mu_i_h1p65mm.tsv", "mesh_ladders"),
    ("mesh_ladder_maps.tsv", "mesh_ladders"), ("verification_layers.tsv", "paper"),
])
def test_a_record_belongs_to_the_part_whose_rule_file_has_its_rule(record, part):
    assert study_cost.part_of(record) == part


@pytest.mark.unit
def test_every_file_of_rules_is_a_part_or_the_papers_and_every_named_rule_exists():
    files = {name[:-len(".smk")] for name in os.listdir(study_cost.RULES) if name.endswith(".smk")}
    assert files == set(study_cost.FILE_PARTS) | set(study_cost.PAPER_FILES)
    assert set(study_cost.PARTS) == {"paper", *study_cost.FILE_PARTS, *study_cost.RULE_PARTS.values()}
    rules = {rule for name in files for rule in study_cost.rules_of(name)}
    assert set(study_cost.RULE_PARTS) <= rules
