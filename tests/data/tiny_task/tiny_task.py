"""A task from outside `funnels` and `hand`: two valves squeezing a spring-loaded pad (docs/architecture.md)."""

from typing import Literal

import numpy as np
from pydantic import Field

from funnels.controller import Deformation
from funnels.deformation import FreeMotionModel, Normaliser
from funnels.plant import AnalyticPlant
from funnels.task import PlantNames, Rig, Task
from funnels.tree.schema import SceneBase


class PadScene(SceneBase):
    task: Literal["pad"]
    stiffness: float = Field(2.0, gt=0.0, description="the pad's spring, relative to the valves")


class PadTask(Task):
    name = "pad"
    scene_model = PadScene
    seed_effect = "nothing: the pad is exact"

    def names(self, scene: PadScene) -> PlantNames:
        return PlantNames(("left", "right"), ("pad.squeeze", "pad.shear"), ("pad",))

    def build_rig(self, scene: PadScene, seed: int, cache_dir, show_progress: bool) -> Rig:
        k = scene.stiffness

        def reading(a: np.ndarray) -> np.ndarray:  # squeeze saturates, shear is the difference
            return np.array([np.tanh((a[0] + a[1]) / k), (a[0] - a[1]) / k])

        plant = AnalyticPlant(("left", "right"), ("pad.squeeze", "pad.shear"), reading)
        free = FreeMotionModel(plant.actuators, plant.sensors, [], [], np.zeros(2), "pad")
        deformation = Deformation(free, Normaliser(np.array([0.0, -1.0]), np.array([1.0, 1.0])))
        return Rig(plant, deformation, f"pad-{k}", restart=lambda: plant.reset(seed))


PAD_TASK = PadTask()
