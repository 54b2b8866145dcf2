"""Final deposits against an independent code (study/peer_deposits.py): the front measures, the peer's files
read and checked, the run set of a case."""
import math

import numpy as np
import pytest

from solver.errors import ParameterError
from study import peer_deposits
from study.peer_deposits import read_deposit, runout_a, runout_b

pytestmark = pytest.mark.unit

BASILISK = "config/reference/basilisk_noslip/{law}_level{level}.dat"
#: The peer's README (config/reference/basilisk_noslip/README.md): runouts A / B from r0 (m), levels 7 and 8.
README_RUNOUTS = {"mui": ((0.231, 0.220), (0.274, 0.247)), "eta1": ((0.192, 0.171), (0.217, 0.193)),
                  "eta0p1": ((0.253, 0.238), (0.293, 0.269)), "eta10": ((0.152, 0.134), (0.149, 0.135))}


def test_the_measures_of_a_wedge_are_its_exact_runouts():
    """h = H (1 - x / L) on [0, L], sampled every 0.1 mm: A where h = 2.8 mm, x = L (1 - t / H), and B where
    the area H (x - x^2 / 2L) is 99.5 % of H L / 2, x = L (1 - sqrt(0.005)), both within a sample."""
    H, L, r0 = 0.14, 0.5, 0.2
    x = np.arange(0.0, 0.6, 1e-4) + 0.5e-4
    h = np.clip(H * (1.0 - x / L), 0.0, None)
    assert runout_a(x, h, r0) == pytest.approx(L * (1 - peer_deposits.FRONT_THICKNESS / H) - r0, abs=1e-4)
    assert runout_b(x, h, r0) == pytest.approx(L * (1 - math.sqrt(1 - peer_deposits.VOLUME_FRACTION)) - r0, abs=1e-4)
    assert math.isnan(runout_a(x, 0 * h, r0)) and math.isnan(runout_b(x, 0 * h, r0))


def test_the_shipped_peer_files_give_the_runouts_of_their_readme():
    """A to the millimetre of the README's table; B 1-3 mm beyond it (the README does not say how it
    discretised "the x holding 99.5 %"; ours interpolates the cumulative area between the cells' edges)."""
    for law, levels in README_RUNOUTS.items():
        for level, (a, b) in zip((7, 8), levels):
            x, h = read_deposit(BASILISK.format(law=law, level=level), 0.14)
            assert runout_a(x, h, 0.2) == pytest.approx(a, abs=6e-4), (law, level)
            assert 0.0 <= runout_b(x, h, 0.2) - b <= 3.5e-3, (law, level)
            assert h.sum() * (x[1] - x[0]) == pytest.approx(0.2 * 0.14, rel=1e-3)    # the column's area (cells)


@pytest.mark.parametrize("text, words", [
    ("0.1 0.5\n0.2 abc\n", ["line 2", "two numbers"]),
    ("0.1 0.5 0.7\n", ["line 1", "two numbers"]),
    ("0.1 nan\n", ["line 1", "finite"]),
    ("0.1 -0.01\n", ["line 1", "h >= 0"]),
    ("0.2 0.5\n0.1 0.5\n", ["line 2", "x must increase"]),
    ("0.1 0.5\n0.2 0.4\n", ["at least 10 rows"]),
])
def test_a_malformed_peer_file_is_refused_naming_the_line_and_the_rule(tmp_path, text, words):
    path = tmp_path / "peer.dat"
    path.write_text(text + "".join(f"{1 + 0.1 * k} 0.1\n" for k in range(12)) if "10 rows" not in words[0] else text)
    with pytest.raises(ParameterError) as err:
        read_deposit(path, 0.14)
    for word in words:
        assert word in str(err.value)


def test_a_missing_or_binary_peer_file_is_refused(tmp_path):
    with pytest.raises(ParameterError, match="cannot be read"):
        read_deposit(tmp_path / "absent.dat", 1.0)
    (tmp_path / "binary.dat").write_bytes(b"\xff\xfe\x00\x01" * 10)
    with pytest.raises(ParameterError, match="cannot be read"):
        read_deposit(tmp_path / "binary.dat", 1.0)


def test_the_round_off_of_the_peer_below_zero_is_read_as_zero(tmp_path):
    path = tmp_path / "peer.dat"
    path.write_text("".join(f"{0.1 * k} 0.1\n" for k in range(1, 12)) + "1.2 -3.17822e-23\n")
    x, h = read_deposit(path, 2.0)
    assert h[-1] == 0.0 and x[-1] == pytest.approx(2.4)


def test_a_case_runs_each_law_over_its_base_and_reads_every_level():
    section = {"basilisk": dict(peer="Basilisk, no-slip", reference=BASILISK, length_unit=0.14, levels=[7, 8],
                                reference_law="mui", base=dict(bed="adherence", mu_w=0.0, gate=False, bed_length=0.56),
                                laws=dict(mui=dict(law="mu_i"), eta1=dict(law="constant", eta=1.0)))}
    runs, cases = peer_deposits.peer_runs(section)
    assert set(runs) == {"peer_basilisk_mui", "peer_basilisk_eta1"}
    eta1 = runs["peer_basilisk_eta1"]
    assert (eta1.law, eta1.eta, eta1.bed, eta1.mu_w, eta1.gate, eta1.bed_length) == ("constant", 1.0, "adherence",
                                                                                      0.0, False, 0.56)
    assert sorted(cases["basilisk"]["laws"]["mui"]["deposits"]) == [7, 8]
    assert len(peer_deposits.reference_paths(section)) == 4
    with pytest.raises(ParameterError, match="reference_law"):
        peer_deposits.peer_runs({"basilisk": {**section["basilisk"], "reference_law": "eta10"}})
    with pytest.raises(ParameterError, match="laws: eta1: scenario .peer_basilisk_eta1.: eta = -1.0"):
        peer_deposits.peer_runs({"basilisk": {**section["basilisk"],
                                              "laws": dict(mui=dict(law="mu_i"), eta1=dict(law="constant", eta=-1.0))}})
