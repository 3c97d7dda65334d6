"""The experiments' machinery: variations, learning then reuse, worker-independent results."""

from pathlib import Path

from funnels.experiments import run_experiment, variations

DATA = Path(__file__).resolve().parent / "data"


def test_disabled_variations_cover_singles_pairs_and_triples():
    labels = [v.label for v in variations("disabled", DATA / "linear_reach.yaml")]
    assert labels == ["p", "q", "r", "p + q", "p + r", "q + r", "p + q + r"]


def test_results_are_the_same_for_one_and_two_workers(tmp_path):
    one = run_experiment("disabled", DATA / "linear_reach.yaml", tmp_path / "one", workers=1)
    two = run_experiment("disabled", DATA / "linear_reach.yaml", tmp_path / "two", workers=2)
    assert (tmp_path / "one" / "disabled.csv").read_text() == (tmp_path / "two" / "disabled.csv").read_text()
    assert [r["status"] for r in one] == [r["status"] for r in two]
    by_label = {r["variation"]: r for r in one}
    # without r, p and q still reach the target (p = 0.46, q = 0.36); without p or q it needs r > 1
    assert by_label["r"]["status"] == "SUCCESS" and by_label["r"]["jacobians_probed"] == 0  # the learnt J did
    assert by_label["p"]["status"] == "FAILURE" and by_label["p + q + r"]["status"] == "FAILURE"
    assert by_label["p"]["jacobians"] == 5 and by_label["p"]["jacobians_probed"] >= 1  # it probed anew
    assert (tmp_path / "one" / "disabled.png").stat().st_size > 10_000
