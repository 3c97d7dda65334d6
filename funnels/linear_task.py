"""The `linear` task: an analytic plant s = J·a, for trying trees without physics.

It has no object, so it takes no demonstrations: its funnels give explicit targets. Registered
in pyproject.toml like any other task, so it is also the smallest example of one.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator

from funnels.controller import Deformation
from funnels.deformation import FreeMotionModel, Normaliser
from funnels.plant import SlippingLinearPlant, linear_plant
from funnels.task import PlantNames, Rig, Task, fingers_of
from funnels.tree.schema import Demo, Fraction, SceneBase, Strict


class Slip(Strict):
    """The grasp slips: after `after_s` of plant time the plant answers the actuation through another Jacobian."""

    after_s: float = Field(gt=0.0, le=1e6, description="plant time before the slip, seconds")
    jacobian: list[list[float]] = Field(description="J after the slip, one row per sensor")


class LinearScene(SceneBase):
    """`linear`: an analytic plant s = J·a, reached at once."""

    task: Literal["linear"]
    sensors: list[str] = Field(min_length=1, description="sensor names")
    actuators: list[str] = Field(min_length=1, description="actuator names")
    jacobian: list[list[float]] = Field(description="J, one row per sensor")
    start: list[Fraction] | None = Field(None, description="initial actuation (default: all 0)")
    slip: Slip | None = Field(None, description="the grasp slips mid-run: J changes (a test of the estimators)")

    @model_validator(mode="after")
    def _shapes_agree(self) -> LinearScene:
        if len(self.jacobian) != len(self.sensors) or any(len(r) != len(self.actuators) for r in self.jacobian):
            raise ValueError("jacobian must have one row per sensor and one column per actuator")
        if self.slip is not None and (len(self.slip.jacobian) != len(self.sensors)
                                      or any(len(r) != len(self.actuators) for r in self.slip.jacobian)):
            raise ValueError("slip.jacobian must have one row per sensor and one column per actuator")
        if self.start is not None and len(self.start) != len(self.actuators):
            raise ValueError("start must have one value per actuator")
        return self


class LinearTask(Task):
    name = "linear"
    scene_model = LinearScene
    seed_effect = "nothing: the plant is exact and noiseless"

    def names(self, scene: LinearScene) -> PlantNames:
        sensors = tuple(scene.sensors)
        return PlantNames(tuple(scene.actuators), sensors, fingers_of(sensors))

    def check(self, scene: LinearScene, skills: Any, names: PlantNames) -> list[tuple[tuple[Any, ...], str]]:
        return [(("skills", name, "demo"), "a linear scene has no object to demonstrate with: give target, or "
                 "demonstrate by actuation (drive)")
                for name, skill in skills.items() if isinstance(getattr(skill, "demo", None), Demo)]

    def build_rig(self, scene: LinearScene, seed: int, cache_dir: Path | None, show_progress: bool) -> Rig:
        J = np.array(scene.jacobian, float)
        start = np.array(scene.start) if scene.start is not None else np.zeros(J.shape[1])
        names = {"actuators": tuple(scene.actuators), "sensors": tuple(scene.sensors)}
        plant = linear_plant(J, start=start, **names) if scene.slip is None else SlippingLinearPlant(
            J, np.array(scene.slip.jacobian, float), scene.slip.after_s, start, **names)
        for name in scene.disabled_actuators:
            plant.disable(name)
        free = FreeMotionModel(plant.actuators, plant.sensors, [], [], np.zeros(len(plant.sensors)), "linear")
        normaliser = Normaliser(np.minimum(J, 0).sum(1), np.maximum(J, 0).sum(1) + 1e-12)
        return Rig(plant, Deformation(free, normaliser), "linear", restart=lambda: plant.reset(seed),
                   snapshot=plant.snapshot, rewind=plant.restore)

    def true_jacobian(self, scene: LinearScene, time_s: float) -> np.ndarray:
        """J, or the slip's J once its time has passed (the free model is zero: Δs = s)."""
        slipped = scene.slip is not None and time_s >= scene.slip.after_s
        return np.array(scene.slip.jacobian if slipped else scene.jacobian, float)


LINEAR_TASK = LinearTask()
