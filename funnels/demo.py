"""Demonstrations → targets (Sec. V-D): the last Δs of a demonstration, on the skill's dimensions.

The paper's demonstration holds the actuation fixed while the operator moves the object, so every change
in Δs is the deformation that the object's motion caused. A demonstration by actuation (teleoperation)
drives chosen actuators along a path instead (`run_actuation_demo`); its target is the Δs at the path's
end, at the actuation the path ended at. Both kinds run on any plant.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from funnels.deformation import FreeMotionModel
from funnels.plant import Plant


class StepLike(Protocol):
    set: Mapping[str, float]
    over_s: float
    hold_s: float


def target_from_demonstration(readings: Sequence[np.ndarray], held_actuation: np.ndarray,
                              free: FreeMotionModel) -> np.ndarray:
    """The full Δs vector at the demonstration's last reading (select the target dims from it)."""
    if len(readings) == 0:
        raise ValueError("a demonstration with no readings has no target")
    return free.deformation(np.asarray(readings[-1]), held_actuation)



def step_plan(actuators: Sequence[str], start: np.ndarray, steps: Sequence[StepLike],
              rate_hz: float) -> tuple[list[int], list[np.ndarray]]:
    """The set-points an open-loop trajectory commands, one per control period: each step ramps linearly from
    where the last ended over `over_s`, then holds for `hold_s`. Returns the columns it moves (its actuators, in
    sorted order) and their values, period by period; the other actuators are left as they are."""
    names = sorted({name for step in steps for name in step.set})
    columns = [list(actuators).index(n) for n in names]
    a = np.asarray(start, float)[columns]
    plan: list[np.ndarray] = []
    for step in steps:
        goal = a.copy()
        for name, value in step.set.items():
            goal[names.index(name)] = value
        if step.set:  # a step that sets nothing only holds
            n_ramp = max(1, round(step.over_s * rate_hz))
            plan += [a + (goal - a) * (k / n_ramp) for k in range(1, n_ramp + 1)]
        plan += [goal] * round(step.hold_s * rate_hz)
        a = goal
    return columns, plan


@dataclass
class ActuationDemoRun:
    """What a demonstration by actuation recorded: where the demonstrated path began (after the lead-in) and
    the readings along it, one per control period, with the actuation it ended at."""

    start_reading: np.ndarray
    start_actuation: np.ndarray
    readings: list[np.ndarray]
    end_actuation: np.ndarray


def _drive(plant: Plant, steps: Sequence[StepLike], rate_hz: float) -> list[np.ndarray]:
    """Commands the steps' plan period by period, as an open-loop leaf in the tree does; the reading after each."""
    if not steps:
        return []
    columns, plan = step_plan(plant.actuators, plant.actuation(), steps, rate_hz)
    readings = []
    for values in plan:
        command = plant.actuation()
        command[columns] = values
        plant.command(command)
        plant.advance(1.0 / rate_hz)
        readings.append(plant.read())
    return readings


def run_actuation_demo(plant: Plant, lead_in: Sequence[StepLike], drive: Sequence[StepLike],
                       rate_hz: float) -> ActuationDemoRun:
    """The operator's path: `lead_in` to the skill's start (not recorded), then `drive`, recorded."""
    _drive(plant, lead_in, rate_hz)
    start_reading, start_actuation = plant.read(), plant.actuation()
    readings = _drive(plant, drive, rate_hz)
    return ActuationDemoRun(start_reading, start_actuation, readings, plant.actuation())
