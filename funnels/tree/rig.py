"""A rig: the plant a sequence runs on, with what the tree needs around it.

The tree's leaves see a Plant, the deformation (free model and normaliser), and, when the plant is
a simulator, what only it knows (object pose, true contacts, frames). Leaves never step the plant.
Building the cube rig imports `hand/` (PyBullet) lazily: validating a file never starts physics.
"""

from __future__ import annotations

import fnmatch
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from funnels.controller import Deformation
from funnels.deformation import FreeMotionModel, Normaliser
from funnels.plant import Plant, linear_plant
from funnels.tree.names import fingers_of
from funnels.tree.schema import Demo, Scene


@dataclass
class Rig:
    plant: Plant
    deformation: Deformation
    fingerprint: str
    restart: Callable[[], None]  # back to the scene's start (after a demonstration)
    demonstrate: Callable[[Demo], list[np.ndarray]] | None = None
    object_pose: Callable[[], tuple[np.ndarray, Rotation]] | None = None
    true_contacts: Callable[[], dict[str, float]] | None = None
    frame: Callable[[], np.ndarray] | None = None
    finger_rows: dict[str, list[int]] = field(default_factory=dict)
    close: Callable[[], None] = lambda: None
    clock: int = 0  # the executor's tick, for the records leaves keep
    measure: Callable[[], dict[str, float]] | None = None  # what the log records every tick (forces, positions)

    def __post_init__(self) -> None:
        sensors = tuple(self.plant.sensors)
        self.finger_rows = {f: [i for i, s in enumerate(sensors) if s.startswith(f + ".")] for f in fingers_of(sensors)}

    def deformation_n(self) -> np.ndarray:
        """Normalised Δs of the present state."""
        ds = self.deformation.state(self.plant.read(), self.plant.actuation())
        return self.deformation.normaliser.difference(ds)

    def touching(self, threshold: float) -> set[str]:
        """Fingers whose deformation exceeds `threshold`: contact as the hand itself senses it."""
        ds = np.abs(self.deformation_n())
        return {f for f, rows in self.finger_rows.items() if rows and ds[rows].max() > threshold}


def select_dims(sensors: tuple[str, ...], patterns: list[str]) -> tuple[str, ...]:
    """Sensor names matching the patterns, in the plant's order."""
    return tuple(s for s in sensors if any(fnmatch.fnmatch(s, p) for p in patterns))


def build_rig(scene: Scene, seed: int, cache_dir: Path | None = None, show_progress: bool = True) -> Rig:
    if scene.task == "linear":
        return _linear_rig(scene)
    if scene.task == "table":
        return _table_rig(scene, seed, cache_dir, show_progress)
    return _cube_rig(scene, seed, cache_dir, show_progress)


def _linear_rig(scene: Scene) -> Rig:
    J = np.array(scene.jacobian, float)
    start = np.array(scene.start) if scene.start is not None else np.zeros(J.shape[1])
    plant = linear_plant(J, start=start)
    plant.actuators, plant.sensors = tuple(scene.actuators or ()), tuple(scene.sensors or ())
    for name in scene.disabled_actuators:
        plant.disable(name)
    free = FreeMotionModel(plant.actuators, plant.sensors, [], [], np.zeros(len(plant.sensors)), "linear")
    normaliser = Normaliser(np.minimum(J, 0).sum(1), np.maximum(J, 0).sum(1) + 1e-12)
    return Rig(plant, Deformation(free, normaliser), "linear", restart=lambda: plant.reset())


def _cube_rig(scene: Scene, seed: int, cache_dir: Path | None, show_progress: bool) -> Rig:
    from hand.demonstrator import Demonstration, demonstrate
    from hand.render import render_frame
    from hand.scenes import CUBE, CubeScene, CubeSceneConfig, calibrate_hand
    from hand.sensors import nominal_ranges

    config = CubeSceneConfig(
        cube_width_m=scene.cube_width_m, palm_inclination_deg=scene.palm_inclination_deg,
        disabled_actuators=tuple(scene.disabled_actuators), cube_offset_m=scene.cube_offset_m,
        cube_yaw_deg=scene.cube_yaw_deg, sensor_noise_std=scene.sensor_noise_std,
        grasp=scene.grasp, initial_actuation=dict(scene.initial_actuation) if scene.initial_actuation else None)
    free = calibrate_hand(cache_dir=cache_dir, show_progress=show_progress)
    sim = CubeScene(config, seed=seed)
    ranges = nominal_ranges(sim.spec, sim.model)
    normaliser = Normaliser(-ranges / 2, ranges / 2)

    def run_demo(demo: Demo) -> list[np.ndarray]:
        motion = Demonstration(translate_m=demo.translate_m, rotate_deg=demo.rotate_deg, push_n=demo.push_n,
                               axis=demo.axis, over_s=demo.over_s)
        return demonstrate(sim, CUBE, motion)

    def pose() -> tuple[np.ndarray, Rotation]:
        p = sim.cube_pose()
        return p.position_m, p.rotation

    return Rig(sim, Deformation(free, normaliser), free.fingerprint, restart=lambda: sim.reset(seed),
               demonstrate=run_demo, object_pose=pose, true_contacts=lambda: sim.contacts(CUBE),
               frame=lambda: render_frame(sim, 320, 240), close=sim.close)


def _table_rig(scene: Scene, seed: int, cache_dir: Path | None, show_progress: bool) -> Rig:
    import dataclasses

    from hand.demonstrator import Demonstration, demonstrate
    from hand.scenes import calibrate_hand
    from hand.sensors import nominal_ranges
    from hand.table import TableScene

    free = calibrate_hand(cache_dir=cache_dir, show_progress=show_progress)
    sim = TableScene(scene.object, seed=seed)
    for name in scene.disabled_actuators:
        sim.disable(name)
    free = dataclasses.replace(free, actuators=tuple(sim.actuators))  # the arm has no free model: ∂f/∂arm = 0
    ranges = nominal_ranges(sim.spec, sim.model)
    normaliser = Normaliser(-ranges / 2, ranges / 2)

    def run_demo(demo: Demo) -> list[np.ndarray]:
        motion = Demonstration(translate_m=demo.translate_m, rotate_deg=demo.rotate_deg, push_n=demo.push_n,
                               axis=demo.axis, over_s=demo.over_s)
        return demonstrate(sim, "object", motion)

    def pose() -> tuple[np.ndarray, Rotation]:
        p = sim.object_pose("object")
        return p.position_m, p.rotation

    def measure() -> dict[str, float]:
        x, y, _ = sim.object_position()
        touching = sum(v for k, v in sim.contacts("object").items() if k != "palm")
        return {"force_n": round(sim.normal_force_n(), 4), "object_x_m": round(float(x), 5),
                "hand_contact_n": round(touching, 4),
                "object_y_m": round(float(y), 5), "penetration_m": round(sim.penetration_into_table_m(), 5)}

    def frame() -> np.ndarray:
        from hand.render import render_world

        x = float(sim.palm_pose_world()[0][0])
        return render_world(sim, np.array([x + 0.05, -0.45, 0.25]), np.array([x, -0.02, 0.04]), 320, 240)

    return Rig(sim, Deformation(free, normaliser), free.fingerprint, restart=lambda: sim.reset(seed),
               demonstrate=run_demo, object_pose=pose, true_contacts=lambda: sim.contacts("object"),
               measure=measure, frame=frame, close=sim.close)
