"""Jacobian estimators on analytic plants whose Jacobian is known: the paper's probes, and probes refined online
from every step (Broyden, recursive least squares, Kalman), on a fixed plant and on one whose J jumps (a slip)."""

from __future__ import annotations

import numpy as np
import pytest

from funnels.controller import Deformation, FunnelController, FunnelSkill, Status
from funnels.deformation import FreeMotionModel, Normaliser
from funnels.jacobian import ESTIMATORS, KalmanJacobian, RecursiveLeastSquares, angle_deg, estimator_for
from funnels.memory import FunnelMemory
from funnels.plant import AnalyticPlant

J_BEFORE = np.array([[1.0, 0.3, 0.0], [0.2, 1.0, 0.4], [0.0, 0.3, 0.8]])
J_AFTER = np.array([[0.4, 0.9, 0.0], [-0.6, 0.5, 0.3], [0.2, 0.0, 1.0]])  # 33° away: the grasp slipped


@pytest.mark.parametrize("estimator", [RecursiveLeastSquares(), KalmanJacobian()], ids=["rls", "kalman"])
def test_an_online_estimator_recovers_the_true_jacobian_from_steps_alone(estimator):
    """From a J 60° wrong, random steps of 0.02 and their exact answers bring it within 10° of the truth."""
    rng = np.random.default_rng(0)
    J = np.array([[0.2, 1.0, 0.0], [1.0, 0.0, 0.5], [0.5, 0.2, 0.0]])
    assert angle_deg(J, J_BEFORE) > 45.0
    for _ in range(40):
        da = rng.normal(0.0, 0.02, 3)
        J = estimator.update(J, da, J_BEFORE @ da)
    assert angle_deg(J, J_BEFORE) < 10.0, angle_deg(J, J_BEFORE)


def test_an_estimator_is_made_by_name_and_a_wrong_name_is_refused():
    assert estimator_for("probe") is None
    assert {type(estimator_for(n)).__name__ for n in ESTIMATORS[1:]} == {"BroydenUpdate", "RecursiveLeastSquares",
                                                                       "KalmanJacobian"}
    with pytest.raises(ValueError, match="jacobian must be one of"):
        estimator_for("newton")


class SlippingPlant(AnalyticPlant):
    """s = J·a, its J jumping from J_BEFORE to J_AFTER the first time `slip_at` ticks have passed (continuous in s:
    the reading does not jump, only how it answers the actuation)."""

    def __init__(self, slip_at: int | None):
        super().__init__(("a0", "a1", "a2"), ("s0", "s1", "s2"), self._respond, start=np.full(3, 0.2))
        self.slip_at, self.ticks, self.J, self.pivot = slip_at, 0, J_BEFORE, np.zeros(3)

    def _respond(self, a: np.ndarray) -> np.ndarray:
        return J_BEFORE @ self.pivot + self.J @ (a - self.pivot)

    def advance(self, seconds: float) -> None:
        super().advance(seconds)
        self.ticks += 1
        if self.ticks == self.slip_at:
            self.pivot, self.J = self.actuation(), J_AFTER


def _reach(estimator: str, slip_at: int | None) -> tuple[FunnelController, SlippingPlant]:
    plant = SlippingPlant(slip_at)
    free = FreeMotionModel(plant.actuators, plant.sensors, [], [], np.zeros(3), "analytic")
    normaliser = Normaliser(np.zeros(3), np.ones(3))
    target = J_BEFORE @ np.array([0.6, 0.5, 0.55])
    skill = FunnelSkill("reach", plant.sensors, plant.actuators, target, threshold=0.002, max_ticks=300,
                        max_step=0.02, probe_amplitude=0.02, estimator=estimator)
    controller = FunnelController(plant, skill, Deformation(free, normaliser), FunnelMemory(plant.sensors,
                                                                                           plant.actuators, normaliser))
    while controller.tick() is Status.RUNNING:
        plant.advance(0.2)
    return controller, plant


@pytest.mark.parametrize("estimator", ESTIMATORS)
def test_on_a_fixed_plant_every_estimator_reaches_the_target_with_one_probe(estimator):
    controller, _ = _reach(estimator, slip_at=None)
    assert controller.status is Status.SUCCESS, controller.reason
    assert controller.jacobians_probed == 1
    assert angle_deg(controller.memory.J[-1], J_BEFORE) < 1.0  # the probe is exact on an exact plant


def test_after_a_slip_the_online_estimators_follow_the_new_jacobian_and_the_probes_must_probe_again():
    """The paper's weakness it names itself: when the grasp slips mid-skill, the probed J is stale. The probe-only
    funnel probes again once the error stops falling; the online estimators fold the slip into J step by step."""
    outcomes = {name: _reach(name, slip_at=12) for name in ESTIMATORS}
    for name, (controller, plant) in outcomes.items():
        assert controller.status is Status.SUCCESS, (name, controller.reason)
        assert plant.ticks > plant.slip_at, name  # the slip happened while the funnel worked
    probe, _ = outcomes["probe"]
    assert probe.jacobians_probed >= 2  # its first J went stale
    assert angle_deg(probe.memory.J[0], J_AFTER) > 20.0
    for name in ("rls", "kalman"):
        controller, _ = outcomes[name]
        assert controller.jacobians_probed == 1, name  # no second probe
        assert controller.jacobians_updated > 0, name
        assert angle_deg(controller.memory.J[-1], J_AFTER) < angle_deg(controller.memory.J[0], J_AFTER), name


def test_the_estimators_experiment_compares_them_on_a_slipping_plant_and_writes_its_csv_table_and_plot(tmp_path,
                                                                                                       capsys):
    import csv
    import json
    from pathlib import Path

    from funnels.cli import main

    slip = Path(__file__).resolve().parents[1] / "sequences" / "linear_slip.yaml"
    out = tmp_path / "est"
    assert main(["experiment", "estimators", str(slip), "--seeds", "1", "--workers", "1", "--out", str(out)]) == 0
    printed = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert printed["succeeded"] == dict.fromkeys(ESTIMATORS, 1)
    rows = {r["estimator"]: r for r in csv.DictReader((out / "estimators.csv").open())}
    assert list(rows) == list(ESTIMATORS)
    assert int(rows["probe"]["jacobians_probed"]) >= 2  # the slip made its first probe stale
    for name in ("rls", "kalman"):
        assert int(rows[name]["jacobians_probed"]) == 1 and int(rows[name]["ticks"]) < int(rows["probe"]["ticks"])
        assert float(rows[name]["jacobian_angle_deg"]) < 20.0  # followed the slip
    for row in rows.values():  # a J probed at the exit, on the analytic plant: the true J itself
        assert float(row["reference_angle_deg"]) == pytest.approx(float(row["jacobian_angle_deg"]), abs=0.01)
    assert (out / "estimators.md").read_text().startswith("**estimators**")
    assert (out / "estimators.png").read_bytes()[:4] == b"\x89PNG"
    no_funnel = tmp_path / "open_loop.yaml"
    no_funnel.write_text("sequence: g\nscene: {task: linear, sensors: [s], actuators: [p], jacobian: [[1.0]]}\n"
                         "skills:\n  g: {type: open_loop, steps: [{hold_s: 1}]}\ntree: g\n")
    assert main(["experiment", "estimators", str(no_funnel), "--out", str(tmp_path / "none")]) == 2
    assert "has no funnel skill" in capsys.readouterr().err


def test_a_reference_probe_measures_the_deformation_jacobian_and_a_snapshot_undoes_it():
    """`probe_jacobian` probes as a funnel does, free motion taken off: on s = J·a + f(a) with f known, the
    result is J exactly; after it the plant's snapshot brings back the actuation and the time, and (slipped or
    not) the same answers."""
    from funnels.controller import probe_jacobian
    from funnels.jacobian import Settling
    from funnels.plant import SlippingLinearPlant

    f_jacobian = np.array([[0.3, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.2]])
    plant = AnalyticPlant(("a0", "a1", "a2"), ("s0", "s1", "s2"), lambda a: (J_BEFORE + f_jacobian) @ a,
                          start=np.array([0.3, 0.4, 0.5]), free=lambda a: f_jacobian @ a,
                          free_jacobian=lambda a: f_jacobian)
    deformation = Deformation(plant.free_model(), Normaliser(np.zeros(3), np.ones(3)))
    J = probe_jacobian(plant, deformation, [0, 1, 2], 0.04, Settling(), 0.2)
    assert np.allclose(J, J_BEFORE, atol=1e-9)
    slipping = SlippingLinearPlant(J_BEFORE, J_AFTER, after_s=1.0, start=np.array([0.3, 0.4, 0.5]))
    snapshot = slipping.snapshot()
    J = probe_jacobian(slipping, Deformation(slipping.free_model(), Normaliser(np.zeros(3), np.ones(3))),
                       [0, 1], 0.04, Settling(), 0.2)
    # it slipped while probing: the first column was read before the slip, the second after it
    assert slipping.time_s > 1.0 and np.allclose(J[:, 0], J_BEFORE[:, 0]) and np.allclose(J[:, 1], J_AFTER[:, 1])
    slipping.restore(snapshot)
    assert slipping.time_s == 0.0 and slipping.jacobian_now() is J_BEFORE
    assert np.allclose(slipping.actuation(), [0.3, 0.4, 0.5])


def test_the_estimators_run_over_an_experiments_variations_and_name_the_ones_that_failed(tmp_path, capsys):
    """`--over disabled`: every estimator with each set of 1–3 of the funnel's actuators disabled, each from an
    empty memory. With one of three actuators gone the 3-D target is out of reach: those runs fail, for every
    estimator alike, and the table names them."""
    import csv
    from pathlib import Path

    from funnels.cli import main

    slip = Path(__file__).resolve().parents[1] / "sequences" / "linear_slip.yaml"
    out = tmp_path / "est"
    assert main(["experiment", "estimators", str(slip), "--over", "disabled", "--only", "r", "--only", "p + q",
                 "--seeds", "1", "--workers", "1", "--out", str(out)]) == 0
    capsys.readouterr()
    rows = list(csv.DictReader((out / "estimators.csv").open()))
    assert sorted({r["variation"] for r in rows}) == ["p + q", "r"]
    assert len(rows) == 2 * len(ESTIMATORS)
    assert all(r["status"] == "FAILURE" for r in rows)  # s is 3-D, two or one actuators cannot reach it
    table = (out / "estimators.md").read_text()
    assert "in each of 2 disabled variations" in table and "p + q, seed 0" in table
    assert main(["experiment", "estimators", str(slip), "--over", "object-size", "--out", str(tmp_path / "x")]) == 2
    assert "has no object-size experiment" in capsys.readouterr().err
    assert main(["experiment", "estimators", str(slip), "--only", "r", "--out", str(tmp_path / "y")]) == 2
    assert main(["experiment", "robustness", str(slip), "--over", "disabled", "--out", str(tmp_path / "z")]) == 2
    assert "--over is taken by estimators only" in capsys.readouterr().err
