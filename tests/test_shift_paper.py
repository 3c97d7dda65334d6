"""The shift as the paper declares it (`sequences/shift_paper.yaml`: six actuators, the ring's four strains, the
memory keyed on T2, T3 and the ring and thumb strains), judged by the cube. The full sweeps are commands whose
CSVs are in docs/results/paper/; these are a few cases of each, some off the experiments' grids."""

from __future__ import annotations

from pathlib import Path

import pytest

from funnels.tree.executor import RunOptions, run_sequence
from funnels.tree.loader import load_sequence

pytestmark = pytest.mark.sim  # every test here runs the simulated hand

FILE = Path(__file__).resolve().parents[1] / "sequences" / "shift_paper.yaml"


@pytest.fixture(scope="module")
def learnt(tmp_path_factory, calibration_cache) -> tuple[Path, dict]:
    """Learnt at 4.5 cm palm up from an empty memory."""
    memory = tmp_path_factory.mktemp("paper") / "shift.npz"
    sequence = load_sequence(FILE, [f"skills.shift.memory={memory}"])
    report = run_sequence(sequence, RunOptions(cache_dir=calibration_cache, echo=lambda line: None))
    return memory, report


def _moved_as_demonstrated(shift: dict) -> bool:
    delta = shift["object_delta"]
    return delta["translation_m"][0] >= 0.005 and delta["tilt_deg"] < 15.0


def test_the_papers_shift_learns_from_an_empty_memory_with_its_six_actuators(learnt):
    memory, report = learnt
    shift = report["skills"][0]
    assert shift["status"] == "SUCCESS", shift["reason"]
    assert 1 <= shift["jacobians_probed"] + shift["jacobians_reused"] <= 5
    assert _moved_as_demonstrated(shift), shift["object_delta"]
    from funnels.memory import FunnelMemory

    stored = FunnelMemory.load(memory)
    moved = stored.J[0].any(axis=0)  # a probe measures every actuator the skill names
    assert [a for a, m in zip(stored.actuators, moved, strict=True) if m] == [
        "little.proximal", "little.distal", "thumb.tip", "thumb.scaffold.1", "thumb.scaffold.2", "thumb.scaffold.3"]


@pytest.mark.parametrize("override", ["scene.cube_width_m=0.034", "scene.cube_width_m=0.057",
                                      "scene.palm_inclination_deg=135", "scene.disabled_actuators=[little.distal]"])
def test_the_4_5_cm_memory_shifts_a_held_out_cube_or_with_an_actuator_disabled(override, learnt, calibration_cache):
    memory, _ = learnt
    sequence = load_sequence(FILE, [f"skills.shift.memory={memory}", override])
    report = run_sequence(sequence, RunOptions(cache_dir=calibration_cache, frozen=True, echo=lambda line: None))
    shift = report["skills"][0]
    assert shift["status"] == "SUCCESS", shift["reason"]
    assert _moved_as_demonstrated(shift), shift["object_delta"]


def test_without_the_thumbs_swing_the_cube_is_not_shifted_and_the_run_says_so(learnt, calibration_cache):
    """The swing is the one actuator the shift cannot do without (every failing disabled set lacks it)."""
    memory, _ = learnt
    sequence = load_sequence(FILE, [f"skills.shift.memory={memory}", "scene.disabled_actuators=[thumb.scaffold.2]"])
    report = run_sequence(sequence, RunOptions(cache_dir=calibration_cache, frozen=True, echo=lambda line: None))
    shift = report["skills"][0]
    assert shift["status"] == "FAILURE" and "Jacobians" in shift["reason"], shift["reason"]
    assert not _moved_as_demonstrated(shift), shift["object_delta"]
