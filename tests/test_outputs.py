"""Files the program writes: a user's file in their place is never replaced (exit 2, byte for byte kept),
unless the user named it as the output; and the run log records where each funnel exits."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from funnels.calibration import cache_path, calibrate
from funnels.cli import main
from funnels.deformation import FreeGroup
from funnels.experiments import experiment_outputs
from funnels.files import ForeignFileError
from funnels.plotting import funnel_ticks
from funnels.tree.executor import RunOptions, run_sequence
from funnels.tree.loader import load_sequence
from funnels.tree.status import RunLog

ROOT = Path(__file__).resolve().parents[1]
USERS_NOTES = b"my own notes, not a memory\n"


def _linear_copy(tmp_path: Path) -> Path:
    """sequences/linear_demo.yaml with its `reach` funnel's memory at memories/reach.npz beside it."""
    doc = yaml.safe_load((ROOT / "sequences" / "linear_demo.yaml").read_text())
    doc["skills"]["reach"]["memory"] = "memories/reach.npz"
    path = tmp_path / "linear.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


@pytest.mark.parametrize("fresh", [True, False])
def test_a_users_file_at_a_memory_path_is_kept_byte_for_byte_and_the_run_exits_2_naming_it(fresh, tmp_path, capsys):
    sequence = _linear_copy(tmp_path)
    notes = tmp_path / "memories" / "reach.npz"
    notes.parent.mkdir()
    notes.write_bytes(USERS_NOTES)
    report = tmp_path / "report.json"
    argv = ["run", str(sequence), "--no-live", "--report", str(report), *(["--fresh"] if fresh else [])]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert str(notes) in err and "skills.reach.memory" in err and "Move it" in err, err
    assert "delete" not in err  # the advice loses no data
    assert notes.read_bytes() == USERS_NOTES and not report.exists()  # nothing run, nothing written


def test_a_memory_of_ours_is_replaced_by_fresh_and_a_named_report_replaces_any_file(tmp_path):
    sequence = _linear_copy(tmp_path)
    report = tmp_path / "report.json"
    assert main(["run", str(sequence), "--no-live"]) == 0
    memory = tmp_path / "memories" / "reach.npz"
    learnt = memory.read_bytes()
    report.write_bytes(USERS_NOTES)  # named on the command line as the output: the user asked for it
    assert main(["run", str(sequence), "--no-live", "--fresh", "--report", str(report)]) == 0
    fresh = json.loads(report.read_text())
    assert fresh["status"] == "SUCCESS"
    assert next(s for s in fresh["skills"] if s["name"] == "reach")["jacobians_probed"] >= 1  # learnt afresh
    with np.load(memory) as data:  # the stored memory was replaced by the new one
        assert str(data["kind"]) == "funnel_memory" and len(data["skill"]) >= 1
    assert learnt[:2] == b"PK"


def test_demo_refuses_a_users_file_where_the_memory_goes_before_forming_the_scene(tmp_path, capsys):
    sequence = tmp_path / "shift.yaml"
    sequence.write_text((ROOT / "sequences" / "shift.yaml").read_text())
    notes = tmp_path / "memories" / "shift.npz"
    notes.parent.mkdir()
    notes.write_bytes(USERS_NOTES)
    assert main(["demo", str(sequence), "shift", "--cache", str(tmp_path / "cache")]) == 2
    assert str(notes) in capsys.readouterr().err and notes.read_bytes() == USERS_NOTES
    assert not (tmp_path / "cache").exists()  # refused before any calibration


@pytest.mark.parametrize("experiment", ["object-size", "robustness", "table-sliding", "estimators"])
def test_an_experiment_refuses_a_users_file_in_any_of_its_outputs_before_any_work(experiment, tmp_path, capsys):
    sequence = "sequences/table_sliding.yaml" if experiment == "table-sliding" else "sequences/shift.yaml"
    out = tmp_path / "out"
    for path, _, what in experiment_outputs(experiment, out):
        out.mkdir(exist_ok=True)
        for other in out.iterdir():
            other.unlink()
        path.write_bytes(USERS_NOTES)
        argv = ["experiment", experiment, str(ROOT / sequence), "--out", str(out), "--workers", "1",
                "--cache", str(tmp_path / "cache")]
        if experiment in ("robustness", "estimators"):
            argv += ["--seeds", "1"]
        assert main(argv) == 2, what
        assert str(path) in capsys.readouterr().err, what
        assert path.read_bytes() == USERS_NOTES, what
        assert sorted(p.name for p in out.iterdir()) == [path.name], what  # nothing else written
        assert not (tmp_path / "cache").exists(), what  # refused before the calibration


def test_plot_replaces_only_its_own_picture_at_the_default_path_and_any_file_named_with_out(tmp_path, capsys):
    log = tmp_path / "run.jsonl"
    run_sequence(load_sequence(ROOT / "sequences" / "linear_demo.yaml"), RunOptions(echo=lambda line: None, log=log))
    default = tmp_path / "run.png"
    default.write_bytes(USERS_NOTES)
    assert main(["plot", str(log)]) == 2
    assert str(default) in capsys.readouterr().err and default.read_bytes() == USERS_NOTES
    default.unlink()
    assert main(["plot", str(log)]) == 0 and main(["plot", str(log)]) == 0  # our own plot: replaced
    named = tmp_path / "named.png"
    named.write_bytes(USERS_NOTES)
    assert main(["plot", str(log), "--out", str(named)]) == 0 and named.read_bytes()[:4] == b"\x89PNG"


def test_the_calibration_never_replaces_a_users_file_under_its_cache_name(tmp_path):
    group = FreeGroup(("p",), ("s",))
    stray = cache_path(tmp_path, "abc")
    stray.write_bytes(USERS_NOTES)
    calls = []

    def sample(groups):
        calls.append(1)
        for k in range(20):
            yield group, np.array([k / 19]), np.array([2.0 * k / 19])

    with pytest.raises(ForeignFileError, match=re.escape(str(stray))):
        calibrate(("p",), ("s",), [group], sample, lambda g: 20, "abc", tmp_path, show_progress=False)
    assert stray.read_bytes() == USERS_NOTES and not calls
    stray.unlink()
    model, samples = calibrate(("p",), ("s",), [group], sample, lambda g: 20, "abc", tmp_path, show_progress=False)
    assert samples and abs(model.predict(np.array([0.5]))[0] - 1.0) < 0.1


def test_the_log_records_each_funnels_exit_and_plot_ends_there_at_the_reports_error(tmp_path, capsys):
    log = tmp_path / "run.jsonl"
    report = run_sequence(load_sequence(ROOT / "sequences" / "linear_demo.yaml"),
                          RunOptions(echo=lambda line: None, log=log))
    assert report["status"] == "SUCCESS"
    reach = next(s for s in report["skills"] if s["name"] == "reach")
    reported = float(re.match(r"error ([0-9.]+) <", reach["reason"]).group(1))
    traced = funnel_ticks(RunLog.read(log))["reach"]
    last = traced[-1]
    assert last["error"] < reach["threshold"] and round(last["error"], 4) == reported
    assert last["status"] == "SUCCESS"
    assert last["tick"] == reach["ticks"] + min(t["tick"] for t in traced) - 1  # the tick it finished on
    # inspect shows the exit value at that tick
    assert main(["inspect", str(log), "--tick", str(last["tick"])]) == 0
    shown = capsys.readouterr().out
    assert f"reach: SUCCESS, error {last['error']:.4f}" in shown and "(its exit)" in shown
    assert "ring.strain.a: Δs" in shown
