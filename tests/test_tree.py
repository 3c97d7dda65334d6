"""The behaviour tree on analytic plants: statuses and transitions, the log, the CLI, bad input."""

from __future__ import annotations

import contextlib
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import jsonschema
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from funnels.cli import main
from funnels.task import registered_tasks
from funnels.tree.executor import RunOptions, run_sequence
from funnels.tree.loader import SequenceError, load_sequence
from funnels.tree.schema import json_schema

ROOT = Path(__file__).resolve().parents[1]
BAD = sorted((ROOT / "tests" / "data" / "bad").glob("*.yaml"))
GOOD = sorted((ROOT / "sequences").glob("*.yaml"))

LINEAR_SCENE = {
    "task": "linear", "sensors": ["ring.strain.a", "ring.strain.b", "thumb.strain.a"], "actuators": ["p", "q"],
    "jacobian": [[1.0, 0.2], [0.3, 1.0], [0.5, 0.5]], "start": [0.1, 0.1],
}
REACH = {"type": "funnel", "target": {"ring.strain.a": 0.5, "ring.strain.b": 0.6}, "target_dims": ["ring.strain.*"],
         "actuators": ["p", "q"], "threshold": 0.02}
LOWER = {"type": "funnel", "target": {"ring.strain.a": 0.3, "ring.strain.b": 0.35}, "target_dims": ["ring.strain.*"],
         "actuators": ["p", "q"], "threshold": 0.02}
IMPOSSIBLE = {"type": "funnel", "target": {"thumb.strain.a": 3.0}, "target_dims": ["thumb.strain.a"],
              "actuators": ["p", "q"], "threshold": 0.02}


def write(tmp_path: Path, skills: dict, tree, name: str = "t", **extra) -> Path:
    doc = {"sequence": name, "scene": LINEAR_SCENE, "control": {"rate_hz": 5, "max_ticks": 2000},
           "skills": skills, "tree": tree, **extra}
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def run(path: Path, **options) -> dict:
    return run_sequence(load_sequence(path), RunOptions(echo=lambda line: None, **options))


def statuses(report: dict) -> list[tuple[str, str]]:
    return [(s["name"], s["status"]) for s in report["skills"]]


def test_two_funnels_in_sequence_succeed_in_order(tmp_path):
    report = run(write(tmp_path, {"reach": REACH, "lower": LOWER}, {"sequence": ["reach", "lower"]}))
    assert report["status"] == "SUCCESS"
    assert statuses(report) == [("reach", "SUCCESS"), ("lower", "SUCCESS")]
    assert all(s["final_error"] < s["threshold"] for s in report["skills"])


def test_failed_entry_condition_fails_the_funnel_with_its_reason_and_stops_the_sequence(tmp_path):
    needs_thumb = {**REACH, "entry": {"contact": ["thumb"]}}  # thumb.strain.a is 0.1 at the start: below 1 %?
    report = run(write(tmp_path, {"a": needs_thumb, "b": LOWER}, {"sequence": ["a", "b"]},
                       control={"rate_hz": 5, "contact_threshold": 0.5}))
    assert report["status"] == "FAILURE"
    assert statuses(report) == [("a", "FAILURE")]
    assert report["skills"][0]["reason"] == "entry condition failed: no contact on thumb"


def test_fallback_runs_its_second_branch_after_the_first_fails(tmp_path):
    report = run(write(tmp_path, {"impossible": IMPOSSIBLE, "reach": REACH}, {"fallback": ["impossible", "reach"]}))
    assert report["status"] == "SUCCESS"
    assert statuses(report) == [("impossible", "FAILURE"), ("reach", "SUCCESS")]
    assert "no progress after 5 Jacobians" in report["skills"][0]["reason"]


def test_retry_reruns_a_funnel_that_then_succeeds_from_its_refined_memory(tmp_path):
    # max_ticks 10 is too short for probing (9 ticks: rest, then explore and return for each
    # actuator, each settled over 2 periods) and converging; the second attempt reuses the Jacobian
    # the first one stored and gets there.
    tight = {**REACH, "max_ticks": 10, "threshold": 0.05}
    report = run(write(tmp_path, {"reach": tight}, {"retry": "reach", "times": 3}))
    assert report["status"] == "SUCCESS"
    assert statuses(report) == [("reach", "FAILURE"), ("reach", "SUCCESS")]
    first, second = report["skills"]
    assert "out of ticks" in first["reason"]
    assert first["jacobians_probed"] == 1 and second["jacobians_probed"] == 0 and second["jacobians_reused"] == 1


def test_timeout_fails_after_exactly_n_ticks(tmp_path):
    slow = {"type": "open_loop", "steps": [{"set": {"p": 0.9}, "over_s": 10.0}]}
    report = run(write(tmp_path, {"slow": slow}, {"timeout": "slow", "ticks": 7}))
    assert report["status"] == "FAILURE" and report["ticks"] == 7
    assert report["skills"][0]["status"] == "INTERRUPTED" and report["skills"][0]["ticks"] == 7


def test_parallel_of_a_tracking_funnel_and_a_trajectory_succeeds_when_the_trajectory_ends(tmp_path):
    track = {"type": "funnel", "target": {"ring.strain.a": 0.4}, "target_dims": ["ring.strain.a"],
             "actuators": ["p"], "threshold": 0.02, "track": True}
    move = {"type": "open_loop", "steps": [{"set": {"q": 0.8}, "over_s": 6.0}]}
    report = run(write(tmp_path, {"track": track, "move": move},
                       {"parallel": ["track", "move"], "policy": "success_on_one"}))
    # 30 ramp set-points, each held one period; the trajectory reports its end on the tick after the last
    assert report["status"] == "SUCCESS" and report["ticks"] == 31
    by_name = {s["name"]: s for s in report["skills"]}
    assert by_name["move"]["status"] == "SUCCESS" and by_name["track"]["status"] == "INTERRUPTED"
    assert by_name["track"]["final_error"] < 0.05  # it held ring.strain.a while q moved it away


def test_inspect_at_tick_n_reproduces_the_live_view(tmp_path, capsys):
    path = write(tmp_path, {"impossible": IMPOSSIBLE, "reach": REACH}, {"fallback": ["impossible", "reach"]})
    views: dict[int, str] = {}
    run(path, log=tmp_path / "run.jsonl", on_view=lambda tick, text: views.__setitem__(tick, text))
    for tick in (1, 20, max(views)):
        capsys.readouterr()
        assert main(["inspect", str(tmp_path / "run.jsonl"), "--tick", str(tick)]) == 0
        assert capsys.readouterr().out.rstrip("\n") == views[tick]


def test_same_seed_same_ticks_statuses_and_report(tmp_path):
    path = write(tmp_path, {"impossible": IMPOSSIBLE, "reach": REACH}, {"fallback": ["impossible", "reach"]})
    a = run(path, log=tmp_path / "a.jsonl", frozen=True)
    b = run(path, log=tmp_path / "b.jsonl", frozen=True)
    a.pop("wall_time_s"), b.pop("wall_time_s")
    assert a == b
    assert (tmp_path / "a.jsonl").read_text() == (tmp_path / "b.jsonl").read_text()


@pytest.mark.parametrize("path", BAD, ids=lambda p: p.name)
def test_bad_file_is_rejected_with_its_line_and_field(path, capsys):
    expected = path.read_text().splitlines()[0].removeprefix("# expect: ").split(" ; ")[0]
    line, field = expected.split(" ", 1)
    assert main(["validate", str(path)]) == 2
    first = capsys.readouterr().err.splitlines()[0]
    _, got_line, got_field, _ = first.rsplit(":", 3)[0], *first.split(":")[1:3], None
    assert (got_line, got_field.strip()) == (line, field), first


MANY = sorted((ROOT / "tests" / "data" / "many").glob("*.yaml"))


@pytest.mark.parametrize("path", MANY, ids=lambda p: p.name)
def test_validate_reports_every_error_in_one_pass(path, capsys):
    """Schema, tree and name errors together: one run lists each, at its line and field, and no other."""
    expected = {tuple(item.split(" ", 1)) for item in
                path.read_text().splitlines()[1].removeprefix("# expect: ").split(" ; ")}
    assert main(["validate", str(path)]) == 2
    got = {tuple(line.split(":")[1:3]) for line in capsys.readouterr().err.splitlines()}
    assert {(line, field.strip()) for line, field in got} == expected


def test_good_files_validate(capsys):
    assert main(["validate", *map(str, GOOD)]) == 0


def _as_json(path: Path):
    return json.loads(json.dumps(yaml.safe_load(path.read_text())))


def test_json_schema_accepts_every_sequence_and_rejects_what_a_schema_can_know():
    schema = json_schema([task.scene_model for task in registered_tasks().values()])
    jsonschema.Draft202012Validator.check_schema(schema)
    for path in GOOD:
        jsonschema.validate(_as_json(path), schema)
    for path in BAD:
        header = path.read_text().splitlines()[0]
        if "schema-accepts" in header:
            continue  # names, cross-references: `funnels validate` checks those (test above)
        try:
            document = _as_json(path)
        except yaml.YAMLError:
            continue  # not even YAML
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(document, schema)


def test_show_writes_an_svg_of_the_tree_or_says_graphviz_is_missing(tmp_path, capsys):
    """With Graphviz (as .ci/run installs it) an SVG of the tree; without, exit 2 naming what to install."""
    import shutil

    out = tmp_path / "tree.svg"
    status = main(["show", str(ROOT / "sequences" / "linear_demo.yaml"), "--format", "svg", "--out", str(out)])
    if shutil.which("dot") is None:
        assert status == 2 and "apt-get install graphviz" in capsys.readouterr().err and not out.exists()
        return
    assert status == 0
    text = out.read_text()
    assert text.lstrip().startswith("<?xml") and "<svg" in text and "reach" in text and "relax" in text


def test_version_is_the_installed_distributions(capsys):
    from importlib.metadata import version

    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0 and capsys.readouterr().out.strip() == f"funnels {version('funnels')}"


@pytest.mark.parametrize(("argv", "argument", "why"), [
    (["scene", "{seq}", "--hold-s", "-5"], "--hold-s", "finite duration"),
    (["scene", "{seq}", "--hold-s", "nan"], "--hold-s", "finite duration"),
    (["scene", "{seq}", "--hold-s", "inf"], "--hold-s", "finite duration"),
    (["run", "{seq}", "--seed", "-1"], "--seed", "less than 0"),
    (["run", "{seq}", "--seed", "1.5"], "--seed", "not a whole number"),
    (["run", "{seq}", "--log", "{tmp}"], "--log", "is a folder"),
    (["run", "{seq}", "--report", "{seq}/r.json"], "--report", "is a file, not a folder"),
    (["experiment", "inclination", "{seq}", "--out", "{seq}"], "--out", "is a file; give a folder"),
    (["experiment", "robustness", "{seq}", "--seeds", "0"], "--seeds", "less than 1"),
    (["scene", "{seq}", "--png", "{tmp}/s.png", "--width", "0"], "--width", "less than 16"),
    (["inspect", "{tmp}/l.jsonl", "--tick", "-3"], "--tick", "less than 0"),
])
def test_an_argument_no_run_could_use_exits_2_before_any_work(argv, argument, why, tmp_path, capsys):
    sequence = write(tmp_path, {"reach": REACH}, "reach")
    argv = [a.format(seq=sequence, tmp=tmp_path) for a in argv]
    with pytest.raises(SystemExit) as done:
        main(argv)
    err = capsys.readouterr().err
    assert done.value.code == 2 and f"argument {argument}:" in err and why in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == [Path(sequence).name]  # nothing written


yaml_values = st.recursive(
    st.none() | st.booleans() | st.integers(-5, 5) | st.floats(-2, 2, allow_nan=False) | st.text(max_size=8),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(
        st.sampled_from(["sequence", "scene", "skills", "tree", "type", "funnel", "steps", "set", "fallback",
                         "retry", "times", "ticks", "timeout", "demo", "target", "include", "subtree", "x"]),
        children, max_size=4),
    max_leaves=12)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(document=yaml_values)
def test_loader_raises_only_its_validation_error_on_random_documents(tmp_path, document):
    path = tmp_path / "random.yaml"
    path.write_text(yaml.safe_dump(document))
    try:
        load_sequence(path)
    except SequenceError as error:
        assert all(line.startswith(str(path)) for line in error.errors)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_loader_raises_only_its_validation_error_on_mutated_good_files(tmp_path, data):
    text = data.draw(st.sampled_from(GOOD)).read_text()
    lines = text.splitlines()
    i = data.draw(st.integers(0, len(lines) - 1))
    mutation = data.draw(st.sampled_from(["delete", "duplicate", "garble", "indent", "value"]))
    if mutation == "delete":
        del lines[i]
    elif mutation == "duplicate":
        lines.insert(i, lines[i])
    elif mutation == "garble":
        junk = data.draw(st.sampled_from(["{", "]", ":", "- x", "&a", "*b", "!!python/object:os.system"]))
        lines[i] = lines[i][: data.draw(st.integers(0, len(lines[i])))] + junk
    elif mutation == "indent":
        lines[i] = "  " + lines[i]
    else:
        lines[i] = lines[i].split(":")[0] + ": " + data.draw(st.sampled_from(["-1", "1e9", "[]", "{}", "nan", "'x'"]))
    path = tmp_path / "mutated.yaml"
    path.write_text("\n".join(lines) + "\n")
    with contextlib.suppress(SequenceError):  # anything else escaping fails the test
        load_sequence(path)


def test_sigint_during_run_leaves_a_complete_log_and_an_interrupted_report(tmp_path):
    long = {"type": "open_loop", "steps": [{"set": {"p": 0.1 + 0.01 * (k % 50)}, "over_s": 1.0, "hold_s": 60.0}
                                           for k in range(60)]}
    path = write(tmp_path, {"long": long}, "long", control={"rate_hz": 5, "max_ticks": 1_000_000})
    log, report = tmp_path / "run.jsonl", tmp_path / "report.json"
    process = subprocess.Popen([sys.executable, "-m", "funnels.cli", "run", str(path), "--no-live", "--log", str(log),
                                "--report", str(report)], stdout=subprocess.PIPE, text=True, cwd=tmp_path,
                               env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert process.stdout is not None
    process.stdout.readline()  # the first progress line: the tree is running
    time.sleep(0.2)
    process.send_signal(signal.SIGINT)
    assert process.wait(timeout=60) == 130
    result = json.loads(report.read_text())
    assert result["status"] == "INTERRUPTED" and result["skills"][0]["status"] == "INTERRUPTED"
    records = [json.loads(line) for line in log.read_text().splitlines()]
    end = {"record": "end", "status": "INTERRUPTED", "reason": "interrupted (SIGINT)", "ticks": result["ticks"]}
    assert records[0]["record"] == "tree" and {k: records[-1][k] for k in end} == end
    assert records[-1]["summary"]["skills"][0]["status"] == "INTERRUPTED"  # what the report says
    assert [r["tick"] for r in records[1:-1]] == list(range(1, result["ticks"] + 1))


def test_show_draws_the_same_tree_the_run_logs(tmp_path):
    from funnels.tree.build import describe_tree

    path = ROOT / "sequences" / "linear_demo.yaml"
    log = tmp_path / "run.jsonl"
    run_sequence(load_sequence(path), RunOptions(echo=lambda line: None, log=log, frozen=True))
    logged = json.loads(log.read_text().splitlines()[0])["nodes"]
    assert describe_tree(load_sequence(path)) == logged


def test_a_skills_object_delta_covers_only_its_own_ticks(tmp_path):
    """Stopping the whole tree at the end must not move the end of skills that finished earlier."""
    import numpy as np
    from scipy.spatial.transform import Rotation

    from funnels.tree.rig import build_rig

    slow = {"type": "open_loop", "steps": [{"set": {"p": 0.9}, "over_s": 60.0}]}
    path = write(tmp_path, {"reach": REACH, "lower": LOWER, "slow": slow}, {"sequence": ["reach", "lower", "slow"]},
                 control={"rate_hz": 5, "max_ticks": 60})  # the tick limit stops the tree during `slow`
    sequence = load_sequence(path)
    rig = build_rig(sequence, seed=0)
    rig.object_pose = lambda: (np.array([0.001 * rig.clock, 0.0, 0.0]), Rotation.identity())  # 1 mm a tick
    report = run_sequence(sequence, RunOptions(echo=lambda line: None, frozen=True), rig=rig)
    assert report["status"] == "FAILURE" and "tick limit" in report["reason"]
    reach, lower, slow = report["skills"]
    assert slow["status"] == "INTERRUPTED"
    assert reach["object_delta"]["translation_m"][0] == pytest.approx(0.001 * (reach["ticks"] - 1))
    assert lower["object_delta"]["translation_m"][0] == pytest.approx(0.001 * (lower["ticks"] - 1))


def test_object_delta_reports_the_turn_about_the_palm_normal_and_the_tilt():
    import numpy as np
    from scipy.spatial.transform import Rotation

    from funnels.tree.executor import _delta
    from funnels.tree.leaves import Execution

    start = Rotation.from_euler("z", 10, degrees=True)
    end = Rotation.from_euler("x", 20, degrees=True) * Rotation.from_euler("z", 90, degrees=True) * start
    run = Execution("spin", "funnel", start_pose=(np.zeros(3), start), end_pose=(np.array([0.01, 0, 0]), end))
    delta = _delta(run)
    assert delta["yaw_deg"] == pytest.approx(90.0, abs=0.01)
    assert delta["tilt_deg"] == pytest.approx(20.0, abs=0.01)
    assert delta["translation_m"] == [0.01, 0.0, 0.0]


def test_the_report_says_which_memory_each_funnel_started_from(tmp_path):
    import hashlib

    path = write(tmp_path, {"reach": REACH}, "reach")
    first = run(path)["skills"][0]
    assert first["memory"]["loaded"] is False and first["jacobians_probed"] == 1 and first["probe_time_s"] > 0
    stored = Path(first["memory"]["path"])
    digest = hashlib.sha256(stored.read_bytes()).hexdigest()
    second = run(path)["skills"][0]
    assert second["memory"] == {"path": str(stored), "loaded": True, "tuples": 1, "sha256": digest,
                                "normaliser_nominal_fallback": [],
                                "demonstrated_with": None}  # an explicit target: no demonstration
    assert second["jacobians_probed"] == 0 and second["status"] == "SUCCESS"


@pytest.mark.parametrize(("name", "message"), [("alias_bomb.yaml", "once aliases are expanded"),
                                               ("recursive_alias.yaml", "alias that contains itself")])
def test_hostile_yaml_is_refused_before_anything_expands_it(name, message, capsys):
    path = ROOT / "tests" / "data" / "hostile" / name
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.startswith(f"{path}:")


@pytest.mark.parametrize(("content", "line"), [(b"\xff\xfe\x00s\x00", 1), (b"sequence: s\n# caf\xe9\n", 2)])
def test_a_file_that_is_not_utf8_text_names_the_line_and_exits_2(content, line, tmp_path, capsys):
    path = tmp_path / "latin.yaml"
    path.write_bytes(content)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{path}:{line}: (file): not UTF-8 text") and "Traceback" not in err, err


def test_an_include_of_a_device_or_an_oversized_file_is_refused_without_reading_it(tmp_path, capsys):
    device = tmp_path / "device.yaml"
    device.write_text("sequence: s\nscene: {task: cube}\nskills: {}\ntree: {include: /dev/zero}\n")
    assert main(["validate", str(device)]) == 2  # /dev/zero never ends: read whole it would fill the memory
    assert "/dev/zero:1: (file): not a regular file" in capsys.readouterr().err
    big = tmp_path / "big.yaml"
    big.write_text("# " + "x" * 1_100_000 + "\n")
    assert main(["validate", str(big)]) == 2
    assert f"{big}:1: (file): larger than 1000 kB" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["inspect", "plot"])
def test_inspect_and_plot_refuse_a_device_instead_of_reading_it_for_ever(command, capsys):
    assert main([command, "/dev/zero"]) == 2
    assert "/dev/zero: not a regular file" in capsys.readouterr().err


def test_a_calibration_cache_that_is_a_file_exits_2_before_any_work(tmp_path, monkeypatch, capsys):
    sequence, stray = write(tmp_path, {"reach": REACH}, "reach"), tmp_path / "cache"
    stray.write_text("not a folder")
    assert main(["run", str(sequence), "--no-live", "--cache", str(stray), "--report", str(tmp_path / "r.json")]) == 2
    assert f"--cache {stray} is a file" in capsys.readouterr().err and not (tmp_path / "r.json").exists()
    monkeypatch.setenv("FUNNELS_CACHE", str(stray))
    assert main(["run", str(sequence), "--no-live"]) == 2
    assert f"$FUNNELS_CACHE {stray} is a file" in capsys.readouterr().err


@pytest.mark.parametrize(("override", "field"), [
    ("skills.shift.threshold=.nan", "skills.shift.threshold"), ("control.rate_hz=.inf", "control.rate_hz"),
    ("scene.cube_offset_m=[.nan, 0, 0]", "scene.cube_offset_m.0"), ("scene.cube_yaw_deg=-.inf", "scene.cube_yaw_deg"),
    ("skills.shift.target={ring.strain.twist: .nan}", "skills.shift.target.ring.strain.twist")])
def test_nan_and_infinity_are_no_number_any_field_takes(override, field):
    with pytest.raises(SequenceError) as raised:
        load_sequence(ROOT / "sequences" / "shift.yaml", [override])
    assert raised.value.errors == [f"--set {override}: {field}: Input should be a finite number"]


def test_a_cube_start_moved_beyond_3_cm_is_refused_as_no_perturbation():
    with pytest.raises(SequenceError) as raised:
        load_sequence(ROOT / "sequences" / "shift.yaml", ["scene.cube_offset_m=[0, 0.5, 0]"])
    assert "scene.cube_offset_m.1: Input should be less than or equal to 0.03" in raised.value.errors[0]


@pytest.mark.parametrize("override", ["sequence=../../escaped", "sequence=/tmp/abs", "sequence=.hidden",
                                      "skills={../up: {type: open_loop, steps: [{set: {p: 0.1}}]}}"])
def test_names_that_would_be_paths_are_refused_since_they_name_memory_files(override, tmp_path):
    sequence = write(tmp_path, {"reach": REACH}, "reach")
    with pytest.raises(SequenceError) as raised:
        load_sequence(sequence, [override])
    assert "is not a name" in "\n".join(raised.value.errors), raised.value.errors
    assert main(["run", str(sequence), "--no-live", "--set", override]) == 2
    assert sorted(p.name for p in tmp_path.rglob("*")) == [sequence.name]  # refused before anything was written


@pytest.mark.parametrize("argv", [["run", "{seq}", "--no-live", "--report", "{seq}"],
                                  ["run", "{seq}", "--no-live", "--log", "{seq}"],
                                  ["show", "{seq}", "--format", "dot", "--out", "{seq}"]])
def test_an_output_that_would_overwrite_the_commands_own_input_exits_2_and_leaves_it(argv, tmp_path, capsys):
    sequence = write(tmp_path, {"reach": REACH}, "reach")
    before = sequence.read_text()
    assert main([a.format(seq=sequence) for a in argv]) == 2
    assert "is the command's own input" in capsys.readouterr().err and sequence.read_text() == before


BOMB = ("{a: &a [1,1,1,1,1,1,1,1,1], b: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a], c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b], "
        "d: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c], e: [*d,*d,*d,*d,*d,*d,*d,*d,*d]}")


@pytest.mark.parametrize(("value", "message"), [("[" * 3000 + "]" * 3000, "value nested deeper"),
                                                (BOMB, "value more than 20000 nodes"),
                                                ("[1,", "value is not valid YAML")])
def test_a_set_value_gets_the_files_bounds_an_error_not_a_traceback(value, message, tmp_path, capsys):
    sequence = write(tmp_path, {"reach": REACH}, "reach")
    assert main(["validate", str(sequence), "--set", f"tree={value}"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("--set tree=") and message in err and "Traceback" not in err, err[-300:]


def test_inspect_names_a_log_line_that_is_not_utf8_text(tmp_path, capsys):
    log = tmp_path / "l.jsonl"
    run(write(tmp_path, {"reach": REACH}, "reach"), log=log, frozen=True)
    log.write_bytes(log.read_bytes() + b"\xff\xfe\n")
    assert main(["inspect", str(log)]) == 2
    lines = len(log.read_bytes().splitlines())
    assert f"{log}:{lines}: not UTF-8 text" in capsys.readouterr().err


def test_nesting_deeper_than_the_parser_follows_is_an_error_not_a_traceback(tmp_path, capsys):
    deep = tmp_path / "deep.yaml"
    deep.write_text("tree: " + "[" * 3000 + "]" * 3000 + "\n")
    assert main(["validate", str(deep)]) == 2
    assert "nested deeper" in capsys.readouterr().err
    shallow_but_too_deep = tmp_path / "deep2.yaml"
    shallow_but_too_deep.write_text("tree: " + "[" * 80 + "]" * 80 + "\n")
    assert main(["validate", str(shallow_but_too_deep)]) == 2
    assert "nested deeper than 64 levels" in capsys.readouterr().err


def test_unknown_names_get_a_suggestion_and_set_errors_name_the_set_argument(capsys):
    shift = str(ROOT / "sequences" / "shift.yaml")
    assert main(["validate", shift, "--set", "skills.shift.actuators=[thumb.scafold.2]", "--set", "tree=shfit"]) == 2
    err = capsys.readouterr().err
    assert "--set skills.shift.actuators=[thumb.scafold.2]: skills.shift.actuators.0: unknown actuator " \
           "'thumb.scafold.2' (did you mean 'thumb.scaffold.2'?)" in err
    assert "--set tree=shfit: tree: unknown skill or subtree 'shfit' (did you mean 'shift'?)" in err
    assert main(["validate", shift, "--set", "skills.shfit.threshold=0.1"]) == 2
    err = capsys.readouterr().err
    assert "--set skills.shfit.threshold=0.1: skills.shfit: a skill needs a type" in err
    assert "Unable to extract tag" not in err


def test_inspect_counts_the_ticks_a_skill_reports_and_keeps_a_failure_a_failure(tmp_path, capsys):
    path = write(tmp_path, {"impossible": {**IMPOSSIBLE, "max_jacobians": 1}, "reach": REACH, "never": LOWER},
                 {"sequence": [{"fallback": ["impossible", "reach"]}, {"fallback": ["reach", "never"]}]})
    log = tmp_path / "run.jsonl"
    run(path, log=log, frozen=True)
    assert main(["inspect", str(log)]) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("  ")]
    impossible, first_reach, second_reach, never = lines
    assert "last: FAILURE" in impossible  # not the INVALID its parent left it in
    assert "never ran" in never
    counted = [re.search(r"ran (\d+) ticks; last: SUCCESS .* after (\d+) ticks", line) for line in (first_reach,
                                                                                            second_reach)]
    assert all(counted) and all(m.group(1) == m.group(2) for m in counted), lines  # "ran N" = the skill's own
    assert counted[1].group(1) == "1"  # the second reach succeeded at once, from the stored Jacobian


def _reach_whose_plant_raises_after_1_s(tmp_path: Path, error: Exception):
    """The reach sequence and a linear rig whose plant raises `error` once 1 s has been simulated."""
    from funnels.tree.rig import build_rig

    sequence = load_sequence(write(tmp_path, {"reach": REACH}, "reach"))
    rig = build_rig(sequence, seed=0)
    advance = rig.plant.advance

    def breaks(seconds):
        advance(seconds)
        if rig.plant.time_s > 1.0:
            raise error

    rig.plant.advance = breaks
    return sequence, rig


def test_an_exception_mid_run_still_leaves_the_log_and_an_error_report_and_no_temporary_files(tmp_path):
    sequence, rig = _reach_whose_plant_raises_after_1_s(tmp_path, RuntimeError("the bridge to the hand went away"))
    out = tmp_path / "out"
    report = run_sequence(sequence, RunOptions(echo=lambda line: None, log=out / "l.jsonl", report=out / "r.json"),
                          rig=rig)
    assert report["status"] == "ERROR" and "the bridge to the hand went away" in report["reason"]
    assert json.loads((out / "r.json").read_text())["status"] == "ERROR"
    assert report["skills"][0]["status"] == "ERROR"
    end = json.loads((out / "l.jsonl").read_text().splitlines()[-1])
    assert end["record"] == "end" and end["status"] == "ERROR"
    assert sorted(p.name for p in out.iterdir()) == ["l.jsonl", "r.json"]  # nothing half-written
    assert not (tmp_path / "memories").exists()  # a broken run keeps no funnel


def test_the_live_view_colours_each_status_as_py_trees_unicode_tree_does():
    from py_trees import console, display
    from py_trees.common import Status

    from funnels.tree.status import STATUS_COLOURS, SYMBOLS, coloured

    for status in ("SUCCESS", "FAILURE", "INVALID", "RUNNING"):
        assert display.unicode_symbols[Status(status)].startswith(getattr(console, STATUS_COLOURS[status]))
    view = "\n".join(f"{'    ' * (k % 2)}{symbol} node{k} [funnel] — {SYMBOLS['unicode']['RUNNING']} in a message"
                     for k, symbol in enumerate(SYMBOLS["unicode"].values()))
    text = coloured(view)
    styled = {text.plain[span.start:span.end].strip(): span.style for span in text.spans}
    assert styled == {symbol: STATUS_COLOURS[status] for status, symbol in SYMBOLS["unicode"].items()}


def test_a_plant_fault_mid_run_shows_in_the_progress_lines_and_in_inspect(tmp_path, capsys):
    from funnels.plant import PlantFault

    sequence, rig = _reach_whose_plant_raises_after_1_s(tmp_path, PlantFault("the cube fell off the palm"))
    lines: list[str] = []
    log = tmp_path / "l.jsonl"
    report = run_sequence(sequence, RunOptions(echo=lines.append, log=log), rig=rig)
    assert report["status"] == "FAILURE" and lines[-1] == "run ended: FAILURE — plant fault: the cube fell off the palm"
    assert main(["inspect", str(log)]) == 0
    out = capsys.readouterr().out
    reach = next(line for line in out.splitlines() if line.strip().startswith("reach"))
    assert "stopped while RUNNING" in reach and "plant fault: the cube fell off the palm" in reach, out


BAD_LOG_LINES = ['{"record": "tick", "nodes": []}', '{"record": "tree"}', '[1, 2]', '{"record": "tick", "tick": 1, '
                 '"nodes": [{"id": "0", "status": "DONE", "message": ""}]}', '{"record": "end", "status": "x"}']


@pytest.mark.parametrize("bad", BAD_LOG_LINES)
def test_inspect_names_the_line_of_a_log_record_it_cannot_read(bad, tmp_path, capsys):
    log = tmp_path / "l.jsonl"
    run(write(tmp_path, {"reach": REACH}, "reach"), log=log, frozen=True)
    lines = log.read_text().splitlines()
    lines.insert(2, bad)
    log.write_text("\n".join(lines) + "\n")
    assert main(["inspect", str(log)]) == 2
    err = capsys.readouterr().err
    assert f"{log}:3:" in err and "Traceback" not in err, err


def test_plot_draws_a_row_per_funnel_and_refuses_a_log_without_one(tmp_path, capsys):
    import struct

    log = tmp_path / "run.jsonl"
    run(ROOT / "sequences" / "linear_demo.yaml", log=log, frozen=True)
    assert main(["plot", str(log), "--out", str(tmp_path / "run.png"), "--width", "1200"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["funnels"] == ["impossible", "reach"]  # the two funnels, in the order they ran
    png = (tmp_path / "run.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and struct.unpack(">II", png[16:24]) == (1200, 2 * 260 + 60)
    only_open_loop = write(tmp_path, {"g": {"type": "open_loop", "steps": [{"set": {"p": 0.5}}]}}, "g")
    run(only_open_loop, log=tmp_path / "g.jsonl", frozen=True)
    assert main(["plot", str(tmp_path / "g.jsonl")]) == 2
    assert "no funnel skill ran" in capsys.readouterr().err and not (tmp_path / "g.png").exists()


def test_every_command_line_option_says_what_it_does_and_every_experiment_is_listed():
    import argparse

    from funnels.cli import EXPERIMENT_NAMES, build_parser
    from funnels.experiments import EXPERIMENTS

    undocumented = []

    def walk(parser: argparse.ArgumentParser, name: str) -> None:
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for command, sub in action.choices.items():
                    walk(sub, command)
            elif not action.help:
                undocumented.append(f"{name} {'/'.join(action.option_strings) or action.dest}")

    walk(build_parser(), "funnels")
    assert undocumented == []
    assert (*EXPERIMENTS, "table-sliding", "robustness", "estimators") == EXPERIMENT_NAMES


def test_no_doc_cites_a_file_that_is_not_in_the_repository():
    cited = re.compile(r"`((?:docs|sequences|scripts|benchmarks|hand|funnels|tests)/[\w./-]+\.\w+)`")
    docs = [d for d in (ROOT / "docs").glob("*.md") if d.name != "design-notes.md"]  # it cites the notebook's commit
    missing = [(doc.name, path) for doc in [ROOT / "README.md", *docs]
               for path in cited.findall(doc.read_text())
               if not re.search(r"\*|[A-Z]{3,}", path) and not (ROOT / path).exists()]  # not NAME, *.csv
    assert missing == []


def test_record_writes_a_480_by_360_gif_with_the_tick_skill_and_error_drawn_on_each_frame(tmp_path):
    import numpy as np
    from PIL import Image

    from funnels.tree.rig import build_rig

    path = write(tmp_path, {"reach": REACH}, "reach")
    sequence = load_sequence(path)
    rig = build_rig(sequence, seed=0)
    sizes = []

    def grey(width: int, height: int) -> np.ndarray:
        sizes.append((width, height))
        return np.full((height, width, 3), 128, np.uint8)

    rig.frame = grey
    gif = tmp_path / "run.gif"
    run_sequence(sequence, RunOptions(echo=lambda line: None, record=gif, frozen=True), rig=rig)
    assert set(sizes) == {(480, 360)}
    with Image.open(gif) as picture:
        assert picture.size == (480, 360) and picture.n_frames > 1
        first = np.asarray(picture.convert("RGB"))
    band, below = first[:20], first[40:]
    assert (band > 200).any() and (band < 60).any()  # white text on the dark band
    assert (below == below[0, 0]).all()  # the picture itself untouched


def test_the_caption_names_the_tick_the_funnel_and_its_error_against_the_threshold():
    from funnels.tree.executor import _caption

    funnel = {"tick": 12, "time_s": 2.4, "nodes": [], "active": "shift", "error": 0.0352, "threshold": 0.04}
    assert _caption(funnel, ["shift"]) == "tick 12  t 2.4 s   shift   error 0.035 / 0.04"
    assert _caption({"tick": 3, "time_s": 0.6, "nodes": []}, ["gait"]) == "tick 3  t 0.6 s   gait"


def test_a_run_prepares_only_the_skills_its_tree_uses():
    """A skill the file declares but the tree leaves out is neither demonstrated nor built (the cube
    reconfiguration run without its spin does not record the spin's demonstration); a condition brings
    in the funnel whose error it reads."""
    from funnels.tree.build import skills_the_tree_uses

    path = ROOT / "sequences" / "linear_demo.yaml"
    used = {tree: skills_the_tree_uses(load_sequence(path, [f"tree={tree}"] if tree else []))
            for tree in ("", "{sequence: [relax]}", "{sequence: [reached, relax]}")}
    assert used[""] == {"impossible", "reach", "reached", "relax"}
    assert used["{sequence: [relax]}"] == {"relax"}
    assert used["{sequence: [reached, relax]}"] == {"reached", "reach", "relax"}
    report = run_sequence(load_sequence(path, ["tree={sequence: [reach]}"]), RunOptions(echo=lambda line: None))
    assert report["status"] == "SUCCESS" and [s["name"] for s in report["skills"]] == ["reach"]
