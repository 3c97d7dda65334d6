"""The experiments' machinery: variations, learning then reuse, worker-independent results."""

from pathlib import Path

import pytest

from funnels.experiments import chosen, run_experiment, run_robustness, start_perturbation, variations

DATA = Path(__file__).resolve().parent / "data"
ROOT = Path(__file__).resolve().parents[1]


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


def test_only_runs_the_named_variations_in_the_experiments_order_and_a_wrong_name_exits_2(tmp_path, capsys):
    from funnels.cli import main

    rows = run_experiment("disabled", DATA / "linear_reach.yaml", tmp_path / "some", workers=1, only=("q + r", "p"))
    assert [r["variation"] for r in rows] == ["p", "q + r"]
    csv_rows = (tmp_path / "some" / "disabled.csv").read_text().splitlines()[1:]
    assert [line.split(",")[0] for line in csv_rows] == ["p", "q + r"]
    shift = ROOT / "sequences" / "shift.yaml"  # the cube task declares the widths and inclinations it sweeps
    widths = [v.label for v in chosen(variations("object-size", shift), ("2.8", "6.0 cm"))]
    assert widths == ["2.8 cm", "6.0 cm"]
    assert [v.label for v in chosen(variations("inclination", shift), ("270",))] == ["270°"]
    out = tmp_path / "never"
    assert main(["experiment", "inclination", str(shift), "--only", "275", "--out", str(out)]) == 2
    said = capsys.readouterr().err
    assert "--only '275' is not one of its variations" in said and "270°" in said
    assert not out.exists()  # refused before anything ran
    assert main(["experiment", "object-size", str(DATA / "linear_reach.yaml"), "--out", str(out)]) == 2
    assert "the linear task has no object-size experiment" in capsys.readouterr().err and not out.exists()
    assert main(["experiment", "robustness", str(DATA / "linear_reach.yaml"), "--only", "p"]) == 2


def test_overrides_change_the_learning_and_every_variation_but_not_the_varied_field(tmp_path):
    # with only p and q, the disabled experiment varies those two; the learnt memory is for them too
    rows = run_experiment("disabled", DATA / "linear_reach.yaml", tmp_path / "pq", workers=1,
                          overrides=("skills.reach.actuators=[p, q]",))
    assert [r["variation"] for r in rows] == ["p", "q", "p + q"]
    assert all(r["status"] == "FAILURE" for r in rows)  # without r, one of p and q cannot reach both strains
    # a target p alone reaches (q disabled is 0, r stays at 0.1: a = p + 0.03, b = 0.3 p + 0.02, p = 0.3)
    rows = run_experiment("disabled", DATA / "linear_reach.yaml", tmp_path / "near", workers=1,
                          overrides=("skills.reach.target={ring.strain.a: 0.33, ring.strain.b: 0.11}",
                                     "skills.reach.actuators=[p, q]"))
    assert {r["variation"]: r["status"] for r in rows}["q"] == "SUCCESS"
    with pytest.raises(ValueError, match=r"sets scene\.disabled_actuators itself"):
        run_experiment("disabled", DATA / "linear_reach.yaml", tmp_path / "clash", workers=1,
                       overrides=("scene.disabled_actuators=[p]",))


def test_start_perturbations_stay_within_three_millimetres_and_five_degrees_and_differ_by_seed():
    draws = [start_perturbation(seed) for seed in range(200)]
    assert all(abs(x) <= 0.003 and abs(y) <= 0.003 and abs(yaw) <= 5.0 for x, y, yaw in draws)
    assert len(set(draws)) == 200
    assert max(abs(x) for x, _, _ in draws) > 0.0027 and max(abs(yaw) for _, _, yaw in draws) > 4.5  # spans the box


def test_robustness_sweep_is_the_same_for_one_and_two_workers_and_moves_the_cube_start(calibration_cache, tmp_path):
    shift = ROOT / "sequences" / "shift.yaml"
    one = run_robustness(shift, tmp_path / "one", seeds=2, workers=1, cache_dir=calibration_cache)
    run_robustness(shift, tmp_path / "two", seeds=2, workers=2, cache_dir=calibration_cache)
    assert (tmp_path / "one" / "robustness.csv").read_text() == (tmp_path / "two" / "robustness.csv").read_text()
    assert [(r["seed"], r["skill"]) for r in one] == [(0, "shift"), (1, "shift")]
    assert one[0]["offset_x_mm"] == start_perturbation(0)[0] * 1000
    assert "runs succeeded" in (tmp_path / "one" / "robustness.md").read_text()
    later = run_robustness(shift, tmp_path / "later", seeds=1, workers=1, cache_dir=calibration_cache, first_seed=1)
    assert later == one[1:]  # a later first seed runs the same starts as the sweep that reached them


def test_experiment_cli_refuses_a_set_it_would_ignore_or_overwrite(capsys):
    from funnels.cli import main

    assert main(["experiment", "table-sliding", str(ROOT / "sequences" / "table_sliding.yaml"),
                 "--set", "scene.object=tall"]) == 2  # the object is what it varies
    assert main(["experiment", "object-size", str(ROOT / "sequences" / "shift.yaml"),
                 "--set", "scene.cube_width_m=0.05"]) == 2
    assert "sets scene.cube_width_m itself" in capsys.readouterr().err


def test_a_variation_succeeds_only_when_the_cube_moved_as_demonstrated():
    from funnels.tree.schema import Demo
    from funnels.verdict import judged_by_the_object

    demo = Demo(translate_m=0.01, axis="x")

    def verdict(dx: float, dy: float = 0.0, tilt: float = 2.0, controller: str = "SUCCESS") -> str:
        delta = {"translation_m": [dx, dy, 0.0], "tilt_deg": tilt}
        return judged_by_the_object(controller, "error below threshold", delta, demo)[0]

    assert verdict(0.006) == "SUCCESS"
    assert verdict(0.003) == "FAILURE"  # the error went to zero, the cube barely moved
    assert verdict(-0.008) == "FAILURE"  # the wrong way
    assert verdict(0.006, tilt=20.0) == "FAILURE"
    assert verdict(0.006, dy=0.02) == "FAILURE"  # it left the grasp sideways
    assert verdict(0.02, controller="FAILURE") == "FAILURE"  # the cube alone does not make a success
    backwards = Demo(translate_m=-0.01, axis="y")
    assert judged_by_the_object("SUCCESS", "", {"translation_m": [0.0, -0.006, 0.0], "tilt_deg": 0.0},
                                backwards)[0] == "SUCCESS"
    assert judged_by_the_object("SUCCESS", "ok", None, demo) == ("SUCCESS", "ok")  # no object: nothing to judge


def test_a_job_that_failed_on_every_attempt_is_an_error_row_and_the_others_are_kept(tmp_path, monkeypatch):
    """What a cluster's JobError becomes in the outputs (map_on_ray's retries are tested in test_cluster)."""
    import funnels.experiments as experiments
    from funnels.cluster import JobError

    real = experiments.map_jobs

    def second_fails(worker, jobs, *args, **kwargs):
        results = real(worker, jobs, *args, **kwargs)
        return [JobError("job failed twice: worker lost") if k == 1 else r for k, r in enumerate(results)]

    monkeypatch.setattr(experiments, "map_jobs", second_fails)
    rows = run_experiment("disabled", DATA / "linear_reach.yaml", tmp_path / "d", workers=1)
    assert [r["status"] for r in rows][1] == "ERROR" and rows[1]["variation"] == "q"
    assert rows[0]["status"] != "ERROR" and rows[2]["status"] != "ERROR"
    written = (tmp_path / "d" / "disabled.csv").read_text().splitlines()
    assert written[2].startswith("q,ERROR,ERROR,0,0,0,nan")
    assert written[2].endswith("job failed twice: worker lost,False")
    assert "| q | ERROR |" in (tmp_path / "d" / "disabled.md").read_text()
    assert (tmp_path / "d" / "disabled.png").stat().st_size > 10_000  # the plot is made without the lost line

    monkeypatch.setattr(experiments, "map_jobs", lambda worker, jobs, *a, **k: [JobError("node died")] * len(jobs))
    rows = run_robustness(DATA / "linear_reach.yaml", tmp_path / "r", seeds=2, workers=1, first_seed=7)
    assert [(r["seed"], r["run_status"], r["reason"]) for r in rows] == [(7, "ERROR", "node died"),
                                                                         (8, "ERROR", "node died")]
    assert rows[0]["offset_x_mm"] == start_perturbation(7)[0] * 1000  # the start it was given, though it never ran
    table = (tmp_path / "r" / "robustness.md").read_text()
    assert "0/2 runs succeeded" in table


def test_a_sweep_judges_a_translating_funnel_by_the_cube_not_by_its_error():
    """Robustness counts a shift only if the cube moved as demonstrated, as the generalisation
    experiments do: the controller's SUCCESS with the cube 3 mm along is a failure."""
    from funnels.tree.loader import load_sequence

    sequence = load_sequence(ROOT / "sequences" / "shift.yaml")
    skill = {"name": "shift", "status": "SUCCESS", "reason": "error under threshold",
             "object_delta": {"translation_m": [0.003, 0.0, 0.0], "tilt_deg": 2.0}}
    assert sequence.task.judge_skill(sequence, skill, {})[0] == "FAILURE"
    skill["object_delta"]["translation_m"] = [0.006, 0.0, 0.0]
    assert sequence.task.judge_skill(sequence, skill, {}) == ("SUCCESS", "error under threshold")
    skill["status"] = "FAILURE"  # a controller failure stays one
    assert sequence.task.judge_skill(sequence, skill, {})[0] == "FAILURE"


def test_the_robustness_command_ends_with_succeeded_and_variations(calibration_cache, tmp_path, capsys):
    """The command's contract: the last line is one JSON object with `succeeded` and `variations`,
    counted by the cube as the CSV judges each skill."""
    import csv
    import json

    from funnels.cli import main

    code = main(["experiment", "robustness", str(ROOT / "sequences" / "shift.yaml"), "--seeds", "1", "--workers", "1",
                 "--cache", str(calibration_cache), "--out", str(tmp_path / "r")])
    assert code == 0
    last = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    rows = list(csv.DictReader((tmp_path / "r" / "robustness.csv").open()))
    assert last["variations"] == 1
    assert last["succeeded"] == int(all(r["status"] == "SUCCESS" for r in rows))


def test_more_workers_than_jobs_start_no_idle_processes(monkeypatch):
    """`--workers 8` on three jobs: three processes (each would import the simulator), the same results."""
    import multiprocessing.context

    import funnels.experiments as experiments

    started = []
    real_pool = multiprocessing.context.SpawnContext.Pool

    def counted(self, processes=None, *args, **kwargs):
        started.append(processes)
        return real_pool(self, processes, *args, **kwargs)

    monkeypatch.setattr(multiprocessing.context.SpawnContext, "Pool", counted)
    assert experiments.map_jobs(abs, [-1, -2, -3], 8) == [1, 2, 3]
    assert started == [3]
    assert experiments.map_jobs(abs, [-4], 8) == [4] and started == [3]  # one job: in this process


def test_the_summary_counts_the_controllers_false_successes_and_the_moves_it_failed_to_see():
    from funnels.experiments import summary_table

    def row(label: str, controller: str, moved: bool) -> dict:
        status = "SUCCESS" if controller == "SUCCESS" and moved else "FAILURE"
        return {"variation": label, "status": status, "controller_status": controller, "cube_moved": moved,
                "reason": "", "jacobians": 1, "jacobians_probed": 0, "iterations": 6, "sim_time_s": 1.2,
                "dx_m": 0.009 if moved else 0.001, "tilt_deg": 5.0}

    rows = [row("a", "SUCCESS", True), row("b", "SUCCESS", False), row("c", "FAILURE", True),
            row("d", "FAILURE", False)]
    learnt = {"status": "SUCCESS", "jacobians_probed": 1, "iterations": 25, "dx_m": 0.0087}
    table = summary_table("object-size", rows, learnt)
    assert table.startswith("**object-size**: 1/4 succeeded.")
    assert "The controller said SUCCESS 2 times; 1 of them false" in table
    assert "It failed 1 times with the cube moved as demonstrated." in table


def test_table_sliding_takes_a_set_for_both_files_but_not_the_object_it_varies(tmp_path, capsys):
    from funnels.cli import main

    file = ROOT / "sequences" / "table_sliding.yaml"
    assert main(["experiment", "table-sliding", str(file), "--set", "scene.object=low", "--out", str(tmp_path)]) == 2
    assert "--set scene.object" in capsys.readouterr().err
    assert main(["experiment", "table-sliding", str(file), "--set", "scene.hand=v9", "--out", str(tmp_path)]) == 2
    assert "scene.hand" in capsys.readouterr().err  # checked in both files before anything runs
    assert not list(tmp_path.iterdir())
