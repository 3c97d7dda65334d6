"""The seam between control and plants: tasks by entry point, and funnels/ blind to hand/."""

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from funnels.cli import main
from funnels.plant import AnalyticPlant, Plant, linear_plant
from funnels.task import registered_tasks
from funnels.tree.executor import RunOptions, run_sequence
from funnels.tree.loader import SequenceError, load_sequence

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "tests" / "data" / "tiny_task"


def _imported_modules(path: Path) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def test_funnels_never_imports_hand_or_pybullet_anywhere_not_even_lazily():
    offenders = {}
    for path in sorted((ROOT / "funnels").rglob("*.py")):
        bad = {m for m in _imported_modules(path) if m.split(".")[0] in ("hand", "pybullet", "pybullet_utils")}
        if bad:
            offenders[str(path.relative_to(ROOT))] = bad
    assert not offenders, offenders


def test_importing_funnels_and_validating_a_hand_sequence_loads_no_physics():
    code = ("import sys; from funnels.tree.loader import load_sequence; "
            "load_sequence('sequences/cube_reconfiguration.yaml'); print('pybullet' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_the_hand_and_linear_tasks_are_registered_by_entry_point():
    tasks = registered_tasks()
    assert {"cube", "table", "linear"} <= set(tasks)
    assert type(tasks["linear"]).__module__.startswith("funnels.")
    assert all(type(tasks[n]).__module__.startswith("hand.") for n in ("cube", "table"))


def _tiny(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(TINY)}  # a distribution on the path: its entry point registers `pad`
    return subprocess.run([sys.executable, "-m", "funnels.cli", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=120)


def test_a_task_installed_from_outside_both_packages_validates_shows_and_runs(tmp_path):
    sequence = str(TINY / "pad.yaml")
    assert _tiny("validate", sequence, cwd=tmp_path).returncode == 0
    shown = _tiny("show", sequence, cwd=tmp_path)
    assert shown.returncode == 0 and "squeeze" in shown.stdout
    report = tmp_path / "r.json"
    run = _tiny("run", sequence, "--no-live", "--frozen", "--report", str(report), cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    result = json.loads(report.read_text())
    assert result["status"] == "SUCCESS" and result["skills"][0]["final_error"] < 0.01
    bad = _tiny("validate", sequence, "--set", "scene.cube_width_m=0.03", cwd=tmp_path)
    assert bad.returncode == 2 and "--set scene.cube_width_m=0.03: scene.cube_width_m" in bad.stderr


def test_a_scene_field_the_task_does_not_use_names_the_set_argument(capsys):
    table = str(ROOT / "sequences" / "table_sliding.yaml")
    assert main(["validate", table, "--set", "scene.palm_inclination_deg=30"]) == 2
    err = capsys.readouterr().err
    assert "--set scene.palm_inclination_deg=30: scene.palm_inclination_deg: not a field of the table task" in err
    assert "table_sliding.yaml" not in err  # not blamed on a line of the file


def test_a_set_error_names_the_set_argument_not_the_files_line():
    with pytest.raises(SequenceError) as raised:
        load_sequence(ROOT / "sequences" / "shift.yaml", ["skills.shift.threshold=-1"])
    assert raised.value.errors[0].startswith("--set skills.shift.threshold=-1: skills.shift.threshold:")


@pytest.mark.parametrize(("written", "kept"), [(-90.0, 270.0), (450.0, 90.0), (-720.0, 0.0), (359.5, 359.5),
                                               (-1e-20, 0.0)])
def test_any_palm_inclination_is_an_angle_kept_modulo_one_turn(written, kept):
    sequence = load_sequence(ROOT / "sequences" / "shift.yaml", [f"scene.palm_inclination_deg={written}"])
    assert sequence.head.scene.palm_inclination_deg == pytest.approx(kept)
    assert 0.0 <= sequence.head.scene.palm_inclination_deg < 360.0


@pytest.mark.parametrize("written", ["nan", "inf", "-inf", "up"])
def test_a_palm_inclination_that_is_no_angle_exits_2_naming_the_field(written, capsys):
    shift = str(ROOT / "sequences" / "shift.yaml")
    assert main(["validate", shift, "--set", f"scene.palm_inclination_deg={written}"]) == 2
    assert f"--set scene.palm_inclination_deg={written}: scene.palm_inclination_deg:" in capsys.readouterr().err


def test_a_negative_inclination_puts_gravity_where_its_angle_in_one_turn_does():
    from hand.simulation import HandSimulation

    sims = [HandSimulation(palm_inclination_deg=d) for d in (-90.0, 270.0)]
    try:
        frames = [s.palm_pose_world()[1].inv().apply([0.0, 0.0, -9.81]) for s in sims]
        assert np.allclose(frames[0], frames[1], atol=1e-12)
        assert abs(frames[0][2]) < 1e-9  # the palm on its side: gravity along the palm, not into it
    finally:
        for s in sims:
            s.close()


def test_record_on_a_task_that_cannot_render_exits_2_and_writes_nothing(tmp_path, capsys):
    gif = tmp_path / "run.gif"
    assert main(["run", str(ROOT / "sequences" / "linear_demo.yaml"), "--no-live", "--record", str(gif)]) == 2
    assert "cannot render" in capsys.readouterr().err and not gif.exists()


def test_plants_follow_the_protocol_reset_returns_the_first_reading_and_bounds_are_declared():
    plant = linear_plant(np.array([[1.0, 2.0]]), start=np.array([0.5, 0.25]))
    assert isinstance(plant, Plant)
    plant.command(np.array([1.0, 1.0]))
    assert plant.reset(seed=3) == pytest.approx([1.0])  # back at the start: 0.5 + 2·0.25
    low, high = plant.bounds
    assert low.tolist() == [0.0, 0.0] and high.tolist() == [1.0, 1.0]
    assert isinstance(AnalyticPlant(("a",), ("s",), lambda a: a), Plant)


def test_executor_closes_the_plant_it_built(tmp_path, monkeypatch):
    closed = []
    monkeypatch.setattr(AnalyticPlant, "close", lambda self: closed.append(self))
    sequence = load_sequence(ROOT / "sequences" / "linear_demo.yaml")
    run_sequence(sequence, RunOptions(echo=lambda line: None, frozen=True))
    assert len(closed) == 1


def test_the_architecture_docs_example_task_is_the_one_the_tests_install():
    doc = (ROOT / "docs" / "architecture.md").read_text()
    example = doc.split("## Adding a task", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    source = (TINY / "tiny_task.py").read_text()
    assert example.strip() == source.split('"""', 2)[2].strip()


def test_every_scene_field_of_every_task_is_documented():
    doc = (ROOT / "docs" / "sequences.md").read_text()
    missing = [f"{name}.{field}" for name, task in registered_tasks().items()
               for field in task.scene_model.model_fields if field != "task" and f"`{field}`" not in doc]
    assert not missing, missing


def test_every_field_of_a_sequence_file_is_named_in_the_reference():
    """docs/sequences.md cannot drift from the schema: each field appears in its code."""
    import re

    from funnels.tree import schema

    doc = (ROOT / "docs" / "sequences.md").read_text()
    fenced = re.findall(r"```[a-z]*\n(.*?)```", doc, flags=re.S)
    inline = re.findall(r"`([^`\n]+)`", re.sub(r"```.*?```", "", doc, flags=re.S))
    named = {word for span in fenced + inline for word in re.findall(r"[a-z_0-9]+", span)}
    models = (schema.SequenceHead, schema.Control, schema.Demo, schema.ActuationDemo, schema.Entry, schema.FunnelSpec,
              schema.Step, schema.OpenLoopSpec, schema.ErrorBelow, schema.ConditionSpec, schema.Expectations,
              schema.SkillExpectation, *schema.NODE_KINDS.values())
    missing = [f"{m.__name__}.{f}" for m in models for f in m.model_fields if f not in named]
    assert not missing, missing


def test_the_cube_reports_how_far_it_sank_below_its_start_over_the_whole_run():
    from hand.tasks import DropStats

    heights = iter([0.100, 0.098, 0.093, 0.097, 0.104])
    stats = DropStats(lambda: next(heights))
    assert stats.summary() == {}  # no tick ran: nothing to report
    for _ in range(5):
        stats.observe({}, frozenset())
    assert stats.summary() == {"object_max_drop_m": 0.007}  # the lowest point, not the last


def test_a_frozen_run_says_when_the_memory_it_was_given_is_not_there(tmp_path):
    """A memory path is relative to the sequence file: one typed relative to the working directory is not
    found, and a frozen run would then learn from nothing and keep nothing, silently."""
    missing = tmp_path / "no-such" / "memory.npz"
    sequence = load_sequence(ROOT / "sequences" / "linear_demo.yaml", [f"skills.reach.memory={missing}"])
    lines: list[str] = []
    report = run_sequence(sequence, RunOptions(echo=lines.append, frozen=True))
    assert report["status"] == "SUCCESS"
    assert any("no memory for reach" in line and str(missing) in line for line in lines), lines
    assert not missing.exists()  # and frozen: nothing written
    lines.clear()
    sequence = load_sequence(ROOT / "sequences" / "linear_demo.yaml", [f"skills.reach.memory={missing}"])
    run_sequence(sequence, RunOptions(echo=lines.append, frozen=True, fresh=True))
    assert not any("no memory" in line for line in lines)  # fresh: an empty memory is what was asked for


def test_funnels_modules_import_one_another_without_a_loop_even_at_the_type_level():
    """Every `import funnels.…` in the package, those under TYPE_CHECKING included, forms no cycle."""
    import ast

    graph: dict[str, set[str]] = {}
    for path in (ROOT / "funnels").rglob("*.py"):
        name = ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
        imported = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("funnels"):
                imported.add(node.module)
            elif isinstance(node, ast.Import):
                imported |= {alias.name for alias in node.names if alias.name.startswith("funnels")}
        graph[name] = imported
    done: set[str] = set()

    def visit(module: str, trail: tuple[str, ...]) -> None:
        assert module not in trail, " -> ".join((*trail[trail.index(module):], module))
        if module in done:
            return
        for dependency in sorted(graph.get(module, ())):
            visit(dependency, (*trail, module))
        done.add(module)

    for module in sorted(graph):
        visit(module, ())


def test_a_scene_that_names_no_task_is_an_error_naming_the_field_when_several_are_installed(tmp_path, capsys):
    from funnels.cli import main

    path = tmp_path / "no_task.yaml"
    path.write_text("sequence: x\nscene: {cube_width_m: 0.045}\nskills:\n  g: {type: open_loop, steps: [{hold_s: 1}]}\n"
                    "tree: g\n")
    assert main(["validate", str(path)]) == 2
    assert "scene.task: required field missing: the task the scene is of, one of cube, linear, table" in \
        capsys.readouterr().err


def test_the_table_task_judges_its_press_by_the_force_on_the_object_not_by_motion_in_the_hand():
    """The press moves the hand onto the object, so the object shifts in the hand's frame by centimetres: the
    in-hand judge would call that leaving the grasp. The table's judge asks whether the fingers press it."""
    sequence = load_sequence(ROOT / "sequences" / "table_sliding.yaml")
    press = {"name": "press", "kind": "funnel", "status": "SUCCESS", "reason": "error 0.0069 < 0.04",
             "object_delta": {"translation_m": [0.002, 0.030, -0.034], "tilt_deg": 0.7},
             "contacts_after_n": {"middle": 0.57, "ring": 1.14}}
    assert registered_tasks()["cube"].judge_skill(sequence, press, {})[0] == "FAILURE"  # the in-hand judge
    status, reason = sequence.task.judge_skill(sequence, press, {})
    assert status == "SUCCESS" and "1.71 N" in reason
    press["contacts_after_n"] = {"palm": 2.0, "ring": 0.1}  # the palm on it, the fingers hardly
    assert sequence.task.judge_skill(sequence, press, {})[0] == "FAILURE"
    hold = {"name": "hold", "kind": "funnel", "status": "INTERRUPTED", "reason": "stopped by its parent"}
    slide = {"distance_m": 0.486, "contact_lost_ticks": 0, "force_n": {"target": 1.30, "min": 1.22, "max": 1.50}}
    assert sequence.task.judge_skill(sequence, hold, {"slide": slide})[0] == "SUCCESS"
    for spoilt in ({"force_n": {"target": 1.30, "min": 0.2, "max": 1.5}}, {"distance_m": 0.27},
                   {"contact_lost_ticks": 3}):
        assert sequence.task.judge_skill(sequence, hold, {"slide": {**slide, **spoilt}})[0] == "FAILURE", spoilt
    assert sequence.task.judge_skill(sequence, hold, {})[0] == "FAILURE"  # no slide ran
