"""Table-top sliding on the Franka Panda (the paper's Fig. 7): judged by the object and the wrist force."""

from pathlib import Path

import numpy as np
import pytest

from funnels.experiments import run_table_sliding

pytestmark = pytest.mark.sim  # every test here runs the simulated hand

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def runs(tmp_path_factory, calibration_cache):
    out = tmp_path_factory.mktemp("table")
    rows = run_table_sliding(ROOT / "sequences" / "table_sliding.yaml",
                             ROOT / "sequences" / "table_sliding_open_loop.yaml", out, workers=2,
                             cache_dir=calibration_cache)
    return {(r["sequence"], r["object"]): r for r in rows}


@pytest.mark.parametrize("obj", ["low", "mid", "tall"])
def test_feedback_slides_the_object_fifty_cm_with_the_force_in_a_two_newton_band(runs, obj):
    run = runs[("table_sliding", obj)]
    assert run["status"] == "SUCCESS", run["reason"]
    assert run["press_jacobians_probed"] == 1  # press: one probed Jacobian of arm.z ...
    assert run["hold_jacobians_probed"] == 0  # ... and the slide keeps the force with that same one
    slide = run["slide"]
    assert slide["distance_m"] >= 0.45  # commanded 50 cm (the paper's Fig. 7)
    force = slide["force_n"]
    assert force["target"] > 0.5  # the hand really presses
    assert force["target"] - 1.0 <= force["min"] and force["max"] <= force["target"] + 1.0, force
    assert slide["max_penetration_m"] <= 0.005  # never through the table


def test_the_slide_could_have_probed_a_jacobian_it_did_not_need():
    """`hold_jacobians_probed == 0` above means something only if a stall during the slide would
    have started a probe: the hold's patience must be shorter than the slide."""
    from funnels.tree.loader import load_sequence

    sequence = load_sequence(ROOT / "sequences" / "table_sliding.yaml")
    hold, sideways = sequence.skills["hold"], sequence.skills["sideways"]
    slide_ticks = sum(step.over_s + step.hold_s for step in sideways.steps) * sequence.head.control.rate_hz
    assert hold.track and hold.patience is not None and hold.patience <= slide_ticks / 4


def test_without_feedback_the_force_leaves_the_band_for_every_object(runs):
    for obj in ("low", "mid", "tall"):
        force = runs[("table_sliding_open_loop", obj)]["slide"]["force_n"]
        assert force["min"] < force["target"] - 1.0 or force["max"] > force["target"] + 1.0, (obj, force)


def test_the_sweeps_judge_a_slide_by_its_force_band_as_fig_7_does(runs):
    """The table task's verdict for a tracking funnel (what the robustness and estimators sweeps count): each
    feedback slide held, each open-loop one not."""
    from hand.tasks import judge_slide

    for obj in ("low", "mid", "tall"):
        assert judge_slide(runs[("table_sliding", obj)]["slide"])[0] == "SUCCESS", obj
        status, reason = judge_slide(runs[("table_sliding_open_loop", obj)]["slide"])
        assert status == "FAILURE" and "± 1 N" in reason, (obj, reason)


def _slide_report(seed: int, cache: Path, tmp: Path, overrides: tuple[str, ...] = ()) -> dict:
    from funnels.tree.executor import RunOptions, run_sequence
    from funnels.tree.loader import load_sequence

    memories = [f"skills.press.memory={tmp}/press.npz", *overrides]
    sequence = load_sequence(ROOT / "sequences" / "table_sliding.yaml", memories)
    report = run_sequence(sequence, RunOptions(seed=seed, cache_dir=cache, fresh=True, frozen=True,
                                               echo=lambda line: None))
    report.pop("wall_time_s")
    return report


def test_the_seed_moves_the_objects_start_and_the_same_seed_gives_the_same_report(calibration_cache, tmp_path):
    first, again, nominal = (_slide_report(s, calibration_cache, tmp_path) for s in (1, 1, 0))
    assert first == again
    assert first["slide"] != nominal["slide"]  # the object started elsewhere, so it slid differently


def test_seeded_offsets_are_zero_for_seed_0_bounded_and_reproducible():
    from hand.tasks import seeded_offset

    assert seeded_offset(0, 0.002).tolist() == [0.0, 0.0, 0.0]
    offsets = np.array([seeded_offset(s, 0.002) for s in range(1, 50)])
    assert np.abs(offsets).max() <= 0.002 and offsets[:, :2].std() > 0.0005
    assert seeded_offset(7, 0.002).tolist() == seeded_offset(7, 0.002).tolist()


def test_on_hand_v5_the_slide_keeps_the_force_in_its_band_too(calibration_cache, tmp_path):
    """The reconfiguration's hand (side chambers, softer pads) slides as v3 does: the table scene takes `hand`."""
    from hand.tasks import judge_slide

    report = _slide_report(0, calibration_cache, tmp_path, ("scene.hand=v5",))
    assert judge_slide(report["slide"])[0] == "SUCCESS"
    assert report["slide"]["distance_m"] >= 0.45 and report["slide"]["contact_lost_ticks"] == 0
