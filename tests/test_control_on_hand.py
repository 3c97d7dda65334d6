"""The control core on the simulated hand: the free model's fit, and a demonstrated shift reproduced.

Judged by the cube: the shift skill worked when the cube moved towards the little finger, measured
by its pose, not when the controller's own error went to zero.
"""

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from funnels.memory import FunnelMemory
from funnels.tree.executor import RunOptions, run_sequence
from funnels.tree.loader import load_sequence
from hand.free_motion import calibrate_hand, free_groups, free_motion_samples_at_once
from hand.scenes import CubeScene
from hand.sensors import nominal_ranges
from hand.spec import DEFAULT_HAND, HANDS, Pinch

pytestmark = pytest.mark.sim  # every test here runs the simulated hand

ROOT = Path(__file__).resolve().parents[1]
SHIFT_ACTUATORS = ("thumb.tip", "thumb.scaffold.1", "thumb.scaffold.2", "thumb.scaffold.3",
                   "little.proximal", "little.distal")
RING = tuple(f"ring.strain.{k}" for k in ("proximal", "distal", "twist", "lateral"))


@pytest.fixture(scope="module")
def free(calibration_cache):
    return calibrate_hand(cache_dir=calibration_cache, show_progress=False)


def test_free_model_fits_held_out_free_motion_of_every_finger(free):
    rng = np.random.default_rng(11)
    groups = free_groups(DEFAULT_HAND)[:5]  # the four fingers and the thumb tip
    # random jumps across the whole range need seconds to settle; the grid walk takes small steps
    points = {g: [tuple(rng.uniform(0.05, 0.95, len(g.actuators))) for _ in range(8)] for g in groups}
    truth: dict = {g: [] for g in groups}
    predicted: dict = {g: [] for g in groups}
    for group, a, s in free_motion_samples_at_once(DEFAULT_HAND, groups, points, settle_s=4.0):
        rows = [DEFAULT_HAND.sensors.index(n) for n in group.sensors]
        truth[group].append(s[rows])
        predicted[group].append(free.predict(a)[rows])
    for group in groups:
        t, p = np.array(truth[group]), np.array(predicted[group])
        r2 = 1 - np.sum((t - p) ** 2) / np.sum((t - t.mean(0)) ** 2)
        assert r2 >= 0.99, (group.actuators, r2)


def test_free_model_is_within_2_percent_of_span_on_its_grid_and_in_the_vented_corner(free):
    """Everywhere in the actuation box, vented corner included (v1 missed it by 28 %)."""
    from hand.free_motion import FREE_LEVELS, grid_points

    span = nominal_ranges(DEFAULT_HAND, CubeScene().model)
    rng = np.random.default_rng(5)
    groups = free_groups(DEFAULT_HAND)
    points = {g: grid_points(len(g.actuators), FREE_LEVELS[len(g.actuators)])
              + [tuple(rng.uniform(0.0, 0.05, len(g.actuators))) for _ in range(5)] for g in groups}
    worst = dict.fromkeys(groups, 0.0)
    for group, a, s in free_motion_samples_at_once(DEFAULT_HAND, groups, points):
        rows = [DEFAULT_HAND.sensors.index(n) for n in group.sensors]
        worst[group] = max(worst[group], float(np.max(np.abs(s[rows] - free.predict(a)[rows]) / span[rows])))
    assert max(worst.values()) < 0.02, worst


@pytest.mark.parametrize("name", ["shift.yaml", "cube_reconfiguration.yaml"])
def test_the_contact_the_hand_senses_is_the_simulators_in_every_grasp_the_sequences_use(name, calibration_cache):
    from funnels.tree.rig import build_rig

    sequence = load_sequence(ROOT / "sequences" / name)
    rig = build_rig(sequence, 0, calibration_cache, show_progress=False)
    try:
        sensed = rig.touching(sequence.head.control.contact_threshold)
        assert sensed == set(rig.true_contacts()) - {"palm"}  # the palm has no sensors, as on the RH3
    finally:
        rig.close()


def test_demonstrated_shift_is_reproduced_in_the_pinch_grasp_and_the_cube_moves_towards_the_little_finger(
        calibration_cache, tmp_path):
    """sequences/shift.yaml from its default start: demonstration, probing, stepping — and the cube."""
    sequence = load_sequence(ROOT / "sequences" / "shift.yaml", [f"skills.shift.memory={tmp_path}/m.npz"])
    report = run_sequence(sequence, RunOptions(cache_dir=calibration_cache, echo=lambda line: None))
    shift = report["skills"][0]
    assert shift["status"] == "SUCCESS", shift["reason"]
    assert shift["jacobians_probed"] + shift["jacobians_reused"] <= 5
    moved = shift["object_delta"]["translation_m"]
    # measured by the cube's pose, not the controller's error: towards the little finger by at least the
    # 5 mm that the experiments count (half the demonstrated centimetre: in the demonstration the ring
    # pad slides once its twist is what friction holds, in the funnel it is carried that far)
    assert moved[0] >= 0.005, moved
    assert shift["object_delta"]["tilt_deg"] < 15
    assert moved[2] > -0.01  # never dropped
    assert 0.0 <= report["object_max_drop_m"] < 0.01  # nor sank on the way (world z, over every tick)


def test_the_shift_learnt_at_4_5_cm_palm_up_moves_a_held_out_cube_at_a_held_out_angle(calibration_cache, tmp_path):
    """The generalisation, on a variation no experiment runs: 4.2 cm at 45°, from the frozen 4.5 cm
    memory, judged by the cube (at least 5 mm along the demonstrated +x, tilted at most 15°)."""
    memory = tmp_path / "m.npz"
    path = ROOT / "sequences" / "shift.yaml"
    run_sequence(load_sequence(path, [f"skills.shift.memory={memory}"]),
                 RunOptions(cache_dir=calibration_cache, echo=lambda line: None))
    sequence = load_sequence(path, [f"skills.shift.memory={memory}", "scene.cube_width_m=0.042",
                                    "scene.palm_inclination_deg=45"])
    report = run_sequence(sequence, RunOptions(cache_dir=calibration_cache, frozen=True, echo=lambda line: None))
    shift = report["skills"][0]
    assert shift["status"] == "SUCCESS", shift["reason"]
    assert shift["jacobians_probed"] == 0  # the stored Jacobian carried over
    assert shift["object_delta"]["translation_m"][0] >= 0.005, shift["object_delta"]
    assert shift["object_delta"]["tilt_deg"] <= 15


def test_change_target_moves_the_cube_where_an_absolute_target_is_already_met(calibration_cache, tmp_path):
    """Palm turned 90° (gravity towards the little finger), the shift learnt palm up.

    The absolute target (the paper's) is met by the sagging grasp almost before the cube moves (hand
    v2.2: unmoved; v2.3: 1.7 mm), short of what the experiments count as moved as demonstrated; the
    demonstrated change of Δs, added to the start, makes the funnel move the cube that far.
    Shown at the sequence's earlier threshold, 0.025. At 0.015 (hand v2.1) the sag did not meet the
    absolute target, and the funnel did not meet it either (error 0.026 after 5 Jacobians).
    """
    from funnels.verdict import MIN_MOVE_M

    memory = tmp_path / "m.npz"
    path = ROOT / "sequences" / "shift.yaml"
    loose = "skills.shift.threshold=0.025"
    run_sequence(load_sequence(path, [f"skills.shift.memory={memory}", loose]),
                 RunOptions(cache_dir=calibration_cache, echo=lambda line: None))
    moved = {}
    for mode in ("absolute", "change"):
        sequence = load_sequence(path, [f"skills.shift.memory={memory}", "scene.palm_inclination_deg=90",
                                        f"skills.shift.target_mode={mode}", loose])
        report = run_sequence(sequence, RunOptions(cache_dir=calibration_cache, frozen=True, echo=lambda line: None))
        shift = report["skills"][0]
        assert shift["status"] == "SUCCESS", (mode, shift["reason"])
        moved[mode] = shift.get("object_delta", {"translation_m": [0.0] * 3})["translation_m"][0]
    assert abs(moved["absolute"]) < MIN_MOVE_M / 2, moved  # met by the sag: the cube hardly moved
    assert moved["change"] >= MIN_MOVE_M, moved


def _clamp_only(memory_dir: Path, cache: Path, *overrides: str, echo) -> dict:
    sequence = load_sequence(ROOT / "sequences" / "cube_reconfiguration.yaml",
                             [f"skills.clamp.memory={memory_dir}/clamp.npz", "tree={sequence: [clamp]}", *overrides])
    return run_sequence(sequence, RunOptions(cache_dir=cache, echo=echo))


def test_a_stored_target_is_demonstrated_again_when_its_demonstration_changed_and_kept_in_another_scene(
        calibration_cache, tmp_path, monkeypatch):
    """A stored clamp memory demonstrated from another grasp (its start Δs 0.036 from the pinch's,
    whatever the push; most likely v3's first pinch) made the default 4.5 cm clamp run out of its 5 Jacobians.
    The memory now keeps what each target was demonstrated with: another demonstration, or the same scene
    formed with another grasp, is recorded again, with the stored Jacobians kept; another scene keeps the
    target, since a learnt funnel is meant to generalise to it."""

    lines: list[str] = []
    first = _clamp_only(tmp_path, calibration_cache, echo=lines.append)
    assert first["demonstrations_recorded"] == ["clamp"]
    path = tmp_path / "clamp.npz"
    pushed_1n = FunnelMemory.load(path)
    lines.clear()
    softer = "skills.clamp.demo={push_n: 0.5, axis: y, over_s: 1.5}"
    second = _clamp_only(tmp_path, calibration_cache, softer, echo=lines.append)
    assert second["demonstrations_recorded"] == ["clamp"]
    assert any("push_n 1.0 → 0.5" in line for line in lines), lines
    pushed_half = FunnelMemory.load(path)
    assert len(pushed_half) >= len(pushed_1n) >= 1  # the Jacobians are kept
    assert not np.allclose(pushed_half.targets["clamp"], pushed_1n.targets["clamp"])  # a softer squeeze
    assert json.loads(pushed_half.demonstrations["clamp"])["demo"]["push_n"] == 0.5
    lines.clear()
    third = _clamp_only(tmp_path, calibration_cache, softer, "scene.cube_width_m=0.05", echo=lines.append)
    assert third["demonstrations_recorded"] == []
    assert any("cube_width_m 0.045 → 0.05" in line for line in lines), lines
    np.testing.assert_array_equal(FunnelMemory.load(path).targets["clamp"], pushed_half.targets["clamp"])
    assert third["skills"][0]["memory"]["demonstrated_with"]["scene"]["cube_width_m"] == 0.045
    lines.clear()
    hand = load_sequence(ROOT / "sequences" / "cube_reconfiguration.yaml").head.scene.hand
    pinch = HANDS[hand].pinch
    formed_again = Pinch({**pinch.wide, "thumb.tip": 0.15}, pinch.narrow, pinch.raises_m)  # the hand's pinch changed
    monkeypatch.setitem(HANDS, hand, replace(HANDS[hand], pinch=formed_again))
    fourth = _clamp_only(tmp_path, calibration_cache, softer, echo=lines.append)
    assert fourth["demonstrations_recorded"] == ["clamp"]
    assert any("another grasp" in line and "thumb.tip 0.127 → 0.15" in line for line in lines), lines


def test_a_push_the_narrow_pinch_gives_way_to_fails_the_run_naming_the_field_to_change(calibration_cache, tmp_path):
    """The clamp's 1 N push slips a 3.2 cm cube past the ring pad: exit 1 at once, and the reason names
    skills.clamp.demo.push_n, not the cube's distance after the force had pushed it out of the world."""
    from funnels.cli import main

    report = tmp_path / "r.json"
    code = main(["run", str(ROOT / "sequences" / "cube_reconfiguration.yaml"), "--no-live", "--fresh", "--frozen",
                 "--report", str(report), "--cache", str(calibration_cache), "--set", "scene.cube_width_m=0.032"])
    assert code == 1
    written = json.loads(report.read_text())
    assert written["status"] == "FAILURE" and written["ticks"] == 0
    assert written["reason"].startswith(
        "plant fault: during the demonstration of clamp: object lost: the grasp gave way"), written["reason"]
    assert written["reason"].endswith("(skills.clamp.demo.push_n)"), written["reason"]


def test_a_demonstration_that_drops_the_cube_ends_the_run_as_a_failure_with_its_reason(calibration_cache, tmp_path):
    """Not a traceback: exit 1, a report and a log that say which demonstration lost the cube."""
    from funnels.cli import main

    report, log = tmp_path / "r.json", tmp_path / "l.jsonl"
    # palm down, the operator pulls the cube 5 cm out of the pinch, away from the palm, and lets go
    drop = ["--set", "scene.palm_inclination_deg=180", "--set", "skills.clamp.demo={translate_m: 0.05, axis: z}"]
    code = main(["run", str(ROOT / "sequences" / "cube_reconfiguration.yaml"), "--no-live", "--fresh", "--frozen",
                 "--report", str(report), "--log", str(log), "--cache", str(calibration_cache), *drop])
    assert code == 1
    written = json.loads(report.read_text())
    assert written["status"] == "FAILURE" and written["ticks"] == 0
    assert written["reason"].startswith("plant fault: during the demonstration of clamp: object lost")
    assert main(["inspect", str(log)]) == 0
