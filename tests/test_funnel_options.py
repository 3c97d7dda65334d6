"""A funnel's options on analytic plants: step rules, demonstrations by actuation, shared memories, holds,
and a run judged by the object (`expect:`)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from funnels.cli import main
from funnels.controller import buss_step, column_scaled_step, damped_least_squares_step, step_for
from funnels.demo import run_actuation_demo
from funnels.memory import FunnelMemory
from funnels.plant import linear_plant
from funnels.tree.executor import RunOptions, run_sequence
from funnels.tree.loader import SequenceError, load_sequence
from funnels.tree.schema import Expectations, Step
from funnels.verdict import judge

J_LINEAR = [[1.0, 0.2], [0.3, 1.0], [0.5, 0.5]]
SCENE = {"task": "linear", "sensors": ["ring.strain.a", "ring.strain.b", "thumb.strain.a"], "actuators": ["p", "q"],
         "jacobian": J_LINEAR, "start": [0.1, 0.1]}


def write(tmp_path: Path, skills: dict, tree, **extra) -> Path:
    doc = {"sequence": "t", "scene": SCENE, "control": {"rate_hz": 5, "max_ticks": 2000}, "skills": skills,
           "tree": tree, **extra}
    path = tmp_path / "t.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def run(path: Path, **options) -> dict:
    return run_sequence(load_sequence(path), RunOptions(echo=lambda line: None, **options))


# ------------------------------------------------------------------------------------------ step rules
def test_on_a_diagonal_jacobian_the_column_scaled_step_is_the_exact_inverse_and_the_transpose_step_is_not():
    """Δa_j ∝ ‖J_j‖² under the transpose step: an actuator three times as strong takes nine times the share.
    With unit columns each actuator moves by how well it points along the error, scaled back by its strength."""
    J, e = np.diag([3.0, 1.0]), np.array([0.3, 0.1])
    np.testing.assert_allclose(column_scaled_step(J, e), -np.linalg.solve(J, e), atol=1e-12)
    plain = buss_step(J, e)
    assert plain[0] / plain[1] == pytest.approx(9.0 * 0.3 / 0.1 / 3.0)  # 9× the weak one's share, per unit error
    assert np.linalg.norm(J @ plain + e) > 0.01  # it does not remove the error in one step


def test_damped_least_squares_tends_to_the_inverse_and_shortens_the_step_with_more_damping():
    J = np.array([[1.0, 0.2], [0.3, 1.0]])
    e = np.array([0.2, -0.1])
    np.testing.assert_allclose(damped_least_squares_step(J, e, 1e-6), -np.linalg.solve(J, e), atol=1e-9)
    lengths = [np.linalg.norm(damped_least_squares_step(J, e, d)) for d in (0.01, 0.3, 1.0, 3.0)]
    assert lengths == sorted(lengths, reverse=True)
    with pytest.raises(ValueError, match="step rule"):
        step_for("newton", J, e, 0.1)


@pytest.mark.parametrize("rule", ["transpose", "columns", "damped"])
def test_every_step_rule_reaches_the_target_on_a_plant_with_one_weak_actuator(rule, tmp_path):
    """q acts a tenth as strongly as p; the target needs both. Each rule converges within the budget."""
    scene = {**SCENE, "jacobian": [[1.0, 0.02], [0.2, 0.1], [0.5, 0.05]]}
    skill = {"type": "funnel", "target": {"ring.strain.a": 0.5, "ring.strain.b": 0.15},
             "target_dims": ["ring.strain.*"], "actuators": ["p", "q"], "threshold": 0.01, "step": rule,
             "max_step": 0.2}
    doc = {"sequence": "t", "scene": scene, "control": {"rate_hz": 5, "max_ticks": 2000}, "skills": {"reach": skill},
           "tree": "reach"}
    path = tmp_path / "t.yaml"
    path.write_text(yaml.safe_dump(doc))
    report = run(path)
    reach = report["skills"][0]
    assert reach["status"] == "SUCCESS", reach["reason"]
    assert reach["jacobians_probed"] + reach["jacobians_reused"] <= 5


# -------------------------------------------------------------------------- demonstrations by actuation
def test_an_actuation_demo_drives_the_plant_and_records_the_readings_after_its_lead_in():
    plant = linear_plant(np.array(J_LINEAR), start=np.array([0.1, 0.1]), actuators=("p", "q"))
    lead_in, drive = [Step(set={"p": 0.2}, over_s=1.0)], [Step(set={"p": 0.5, "q": 0.4}, over_s=2.0, hold_s=0.4)]
    demo = run_actuation_demo(plant, lead_in, drive, rate_hz=5.0)
    np.testing.assert_allclose(demo.start_actuation, [0.2, 0.1])
    np.testing.assert_allclose(demo.end_actuation, [0.5, 0.4])
    assert len(demo.readings) == 10 + 2  # a reading every control period of the ramp and the hold
    np.testing.assert_allclose(demo.readings[-1], np.array(J_LINEAR) @ [0.5, 0.4])


@pytest.mark.parametrize("mode", ["absolute", "change"])
def test_a_funnel_taught_by_actuation_brings_the_plant_back_to_where_the_operator_drove_it(mode, tmp_path):
    """On an exact plant Δs fixes the actuation: the funnel's exit is the demonstrated end. With `change`, the
    change is counted from the lead-in's end, and the run starts there too (the lead-in skill runs first)."""
    lead = [{"set": {"p": 0.2}, "over_s": 1.0}]
    skills = {"first": {"type": "open_loop", "steps": lead},
              "reach": {"type": "funnel", "demo": {"lead_in": lead, "drive": [{"set": {"p": 0.5, "q": 0.4},
                                                                                  "over_s": 2.0}]},
                        "target_dims": ["ring.strain.*"], "actuators": ["p", "q"], "threshold": 0.005,
                        "target_mode": mode, "memory": "m.npz"}}
    report = run(write(tmp_path, skills, {"sequence": ["first", "reach"]}), log=tmp_path / "run.jsonl")
    assert report["status"] == "SUCCESS", report["reason"]
    assert report["demonstrations_recorded"] == ["reach"]
    last = [json.loads(line) for line in (tmp_path / "run.jsonl").read_text().splitlines()][-2]
    np.testing.assert_allclose(last["actuation"], [0.5, 0.4], atol=0.01)
    again = run(write(tmp_path, skills, {"sequence": ["first", "reach"]}))
    assert again["demonstrations_recorded"] == []  # cached with the memory
    skills["reach"]["demo"]["drive"][0]["set"]["q"] = 0.3
    changed = run(write(tmp_path, skills, {"sequence": ["first", "reach"]}))
    assert changed["demonstrations_recorded"] == ["reach"]  # the path changed: recorded again


def test_an_actuation_demo_naming_an_unknown_actuator_names_its_line_and_field(tmp_path, capsys):
    skills = {"reach": {"type": "funnel", "demo": {"drive": [{"set": {"p": 0.5, "r": 0.4}}]},
                        "target_dims": ["ring.strain.*"], "actuators": ["p", "q"]}}
    assert main(["validate", str(write(tmp_path, skills, "reach"))]) == 2
    err = capsys.readouterr().err
    assert "skills.reach.demo.drive.0.set.r: unknown actuator 'r'" in err and "t.yaml:" in err, err


def test_a_demo_of_both_kinds_at_once_is_refused_with_its_field(tmp_path, capsys):
    skills = {"reach": {"type": "funnel", "demo": {"drive": [{"set": {"p": 0.5}}], "translate_m": 0.01},
                        "target_dims": ["ring.strain.*"], "actuators": ["p", "q"]}}
    assert main(["validate", str(write(tmp_path, skills, "reach"))]) == 2
    assert "skills.reach.demo.translate_m: unknown field" in capsys.readouterr().err


# ---------------------------------------------------------------------------------------- holds, memory
def test_a_step_that_sets_nothing_holds_the_actuation_for_its_hold_and_an_empty_step_is_refused(tmp_path, capsys):
    skills = {"move": {"type": "open_loop", "steps": [{"set": {"p": 0.4}, "over_s": 0.4}, {"hold_s": 1.0}]}}
    log = tmp_path / "run.jsonl"
    report = run(write(tmp_path, skills, "move"), log=log)
    assert report["skills"][0]["ticks"] == 2 + 5
    ticks = [json.loads(line) for line in log.read_text().splitlines() if '"tick"' in line]
    assert [t["actuation"][0] for t in ticks[2:7]] == [0.4] * 5
    skills["move"]["steps"].append({})
    assert main(["validate", str(write(tmp_path, skills, "move"))]) == 2
    assert "skills.move.steps.2: a step sets actuators, or holds" in capsys.readouterr().err


def test_funnels_that_name_one_memory_file_share_one_funnel_and_the_second_reuses_the_first_ones_jacobian(tmp_path):
    """Waypoints of one motion: the second funnel starts where the first ended and, near there, reuses its
    Jacobian instead of probing again. The file, written once, holds the one Jacobian."""
    def funnel(target: dict) -> dict:
        return {"type": "funnel", "target": target, "target_dims": ["ring.strain.*"], "actuators": ["p", "q"],
                "threshold": 0.01, "memory": "shared.npz"}

    skills = {"half": funnel({"ring.strain.a": 0.35, "ring.strain.b": 0.35}),
              "whole": funnel({"ring.strain.a": 0.42, "ring.strain.b": 0.43})}
    report = run(write(tmp_path, skills, {"sequence": ["half", "whole"]}))
    assert report["status"] == "SUCCESS", report["reason"]
    half, whole = report["skills"]
    assert half["jacobians_probed"] == 1 and whole["jacobians_probed"] == 0 and whole["jacobians_reused"] == 1
    memory = FunnelMemory.load(tmp_path / "shared.npz")
    assert len(memory) == 1 and memory.skill == ["half"]


# ---------------------------------------------------------------------------------------------- verdict
REPORT = {"status": "SUCCESS", "object_max_drop_m": 0.004, "skills": [
    {"name": "spin", "object_delta": {"yaw_deg": 81.0, "tilt_deg": 7.0, "translation_m": [0.004, -0.002, -0.003]},
     "contacts_after_n": {"thumb": 1.2, "ring": 0.9}},
    {"name": "gait", "object_delta": {"yaw_deg": 1.0, "tilt_deg": 2.0, "translation_m": [0.0, 0.0, 0.0]},
     "contacts_after_n": {"thumb": 0.7, "little": 0.4}}]}


def test_the_verdict_checks_each_expectation_against_the_objects_motion_and_contacts():
    expect = Expectations.model_validate({"max_drop_m": 0.01, "skills": {
        "spin": {"turn_deg": [75, 105], "max_tilt_deg": 15, "moved_m": {"x": [-0.01, 0.01]}},
        "gait": {"touching": ["little"], "not_touching": ["ring"]}}})
    verdict = judge(REPORT, expect)
    assert verdict["status"] == "SUCCESS" and len(verdict["checks"]) == 6, verdict
    short = Expectations.model_validate({"skills": {"spin": {"turn_deg": [85, 95]}, "gait": {"touching": ["ring"]}}})
    verdict = judge(REPORT, short)
    assert verdict["status"] == "FAILURE"
    assert [c["met"] for c in verdict["checks"]] == [False, False]
    assert "spin: turn about the palm normal" in verdict["reason"] and "gait: ring touches" in verdict["reason"]
    assert judge({**REPORT, "status": "FAILURE"}, expect)["status"] == "FAILURE"  # the tree's own failure stands
    assert judge({"status": "SUCCESS", "skills": []}, short)["status"] == "FAILURE"  # a skill that never ran


def test_a_run_whose_tree_succeeded_but_whose_object_did_not_do_as_expected_exits_1(tmp_path, capsys):
    """The linear plant has no object: an expectation of its motion cannot be met, whatever the error did."""
    reach = {"type": "funnel", "target": {"ring.strain.a": 0.5, "ring.strain.b": 0.6}, "target_dims": ["ring.strain.*"],
             "actuators": ["p", "q"], "threshold": 0.02}
    path = write(tmp_path, {"reach": reach}, "reach", expect={"skills": {"reach": {"moved_m": {"x": [0.01, 0.1]}}}})
    report = tmp_path / "r.json"
    assert main(["run", str(path), "--no-live", "--report", str(report)]) == 1
    written = json.loads(report.read_text())
    assert written["status"] == "SUCCESS" and written["verdict"]["status"] == "FAILURE", written["verdict"]
    assert json.loads(capsys.readouterr().out.splitlines()[-1])["verdict"]["status"] == "FAILURE"


@pytest.mark.parametrize(("expect", "message"), [
    ({"skills": {"spn": {"max_tilt_deg": 10}}}, "expect.skills.spn: unknown skill 'spn'"),
    ({"skills": {"reach": {"touching": ["pinky"]}}}, "expect.skills.reach.touching.0: unknown finger 'pinky'"),
    ({"skills": {"reach": {"turn_deg": [90, 80]}}}, "low ≤ high"),
    ({"max_drop": 0.01}, "expect.max_drop: unknown field"),
])
def test_an_expectation_the_file_cannot_mean_is_refused_with_its_field(expect, message, tmp_path):
    reach = {"type": "funnel", "target": {"ring.strain.a": 0.5, "ring.strain.b": 0.6}, "target_dims": ["ring.strain.*"],
             "actuators": ["p", "q"]}
    with pytest.raises(SequenceError) as refused:
        load_sequence(write(tmp_path, {"reach": reach}, "reach", expect=expect))
    assert any(message in e for e in refused.value.errors), refused.value.errors
