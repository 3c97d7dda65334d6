"""A reference Jacobian probed mid-run must leave no trace: the simulated hand's snapshot brings back the whole
world (physics, valves, sensor noise, the arm's set-points), so a run with reference probes at every funnel's
exit is the run without them, and the estimators experiment can measure a Jacobian's angle on the hand."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from funnels.estimators import ExitJacobians
from funnels.tree.executor import RunOptions, run_sequence
from funnels.tree.loader import load_sequence

ROOT = Path(__file__).resolve().parents[1]


def _twice_from_a_snapshot(sim, command: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    snapshot = sim.snapshot()
    sim.command(command)
    sim.advance(1.0)
    first = np.concatenate([sim.read(), sim.actuation()])
    sim.restore(snapshot)
    sim.forget(snapshot)
    sim.command(command)
    sim.advance(1.0)
    return first, np.concatenate([sim.read(), sim.actuation()])


@pytest.mark.sim
def test_the_cube_scene_comes_back_exactly_to_a_snapshot_noise_included():
    from hand.scenes import CubeScene, CubeSceneConfig

    sim = CubeScene(CubeSceneConfig(sensor_noise_std=0.01), seed=3)
    sim.reset(3)
    sim.advance(0.6)
    command = sim.actuation() + np.where(np.arange(len(sim.actuators)) < 4, 0.05, 0.0)
    first, again = _twice_from_a_snapshot(sim, command)
    assert np.array_equal(first, again)


@pytest.mark.sim
def test_the_table_scene_comes_back_exactly_to_a_snapshot_with_the_arm_moving():
    from hand.table import TableScene

    sim = TableScene("mid", seed=0)
    sim.reset(0)
    sim.advance(0.4)
    command = sim.actuation()
    command[-3:] += [0.02, 0.0, -0.03]  # the arm sideways and down: its interpolated set-points are mid-way
    sim.command(command)
    sim.advance(0.1)
    first, again = _twice_from_a_snapshot(sim, command + np.r_[np.zeros(len(command) - 3), 0.01, 0.0, 0.0])
    assert np.array_equal(first, again)


def _report(tmp_path: Path, sequence_file: str, cache: Path, on_exit=None) -> dict:
    shutil.copy(ROOT / "sequences" / sequence_file, tmp_path / sequence_file)
    report = run_sequence(load_sequence(tmp_path / sequence_file),
                          RunOptions(fresh=True, frozen=True, cache_dir=cache, echo=lambda line: None,
                                     on_funnel_exit=on_exit))
    report.pop("wall_time_s")
    for skill in report["skills"]:
        skill.pop("memory", None)  # where it would have been kept: this run's folder
    return report


def test_a_run_with_reference_probes_at_each_exit_is_the_run_without_them(tmp_path, calibration_cache):
    """The table slide: the press's exit is mid-run (the slide follows it), so a trace would show in the slide."""
    sequence = load_sequence(ROOT / "sequences" / "table_sliding.yaml")
    exits = ExitJacobians(sequence, 1.0 / sequence.head.control.rate_hz)
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    plain = _report(tmp_path / "a", "table_sliding.yaml", calibration_cache)
    probed = _report(tmp_path / "b", "table_sliding.yaml", calibration_cache, exits)
    assert json.dumps(probed["skills"]) == json.dumps(plain["skills"])
    assert probed["slide"] == plain["slide"] and probed["ticks"] == plain["ticks"]
    press = exits.angles["press"]["reference"]  # one actuator, two strains: J is a direction in 2-D
    assert 0.0 <= press < 45.0, press
