"""Scenes: bodies composed into a task. The cube in the hand, and free-motion sampling.

The cube scene is the paper's Fig. 1a: a cube held between the thumb and the middle and ring
fingers from a fixed initial inflation. The grasp is formed the way an operator would: the cube is
held in place (gravity off) while the hand inflates to the initial actuation, then let go.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

import funnels.deformation as deformation_module
from funnels.calibration import calibrate
from funnels.deformation import FreeGroup, FreeMotionModel
from funnels.plant import PlantFault
from hand.simulation import HandSimulation, Pose
from hand.spec import DEFAULT_HAND, STRAIN_KINDS, HandSpec

CUBE = "cube"
LOST_DISTANCE_M = 0.06
PLASTIC_DENSITY_KG_M3 = 660.0  # a 4.5 cm cube then weighs 60 g, as in the paper

INITIAL_GRASP: dict[str, float] = {  # "palm": the cube on the palm, wrapped by middle and ring
    "middle.proximal": 0.60,
    "middle.distal": 0.60,
    "ring.proximal": 0.60,
    "ring.distal": 0.60,
    "thumb.tip": 0.65,
    "thumb.scaffold.1": 0.20,
}
PINCH_GRASP: dict[str, float] = {  # "pinch": the cube held off the palm between thumb and fingertip pads
    "middle.proximal": 0.90,
    "middle.distal": 0.15,
    "ring.proximal": 0.90,
    "ring.distal": 0.15,
    "thumb.tip": 0.30,
    "thumb.scaffold.1": 0.30,
}
GRASPS = {"palm": INITIAL_GRASP, "pinch": PINCH_GRASP}
PINCH_PAD_Y_M, PINCH_Z_M = 0.063, 0.05  # where the curled fingers' distal pads face the thumb


@dataclass(frozen=True)
class CubeSceneConfig:
    """What a sequence file's `scene:` block sets for the cube task."""

    cube_width_m: float = 0.045
    palm_inclination_deg: float = 0.0
    disabled_actuators: tuple[str, ...] = ()
    cube_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)  # perturbation of the start, palm frame
    cube_yaw_deg: float = 0.0
    sensor_noise_std: float = 0.0
    grasp: str = "palm"
    initial_actuation: dict[str, float] | None = None  # None: the grasp's own

    def __post_init__(self) -> None:
        if not 0.02 <= self.cube_width_m <= 0.07:
            raise ValueError(f"cube_width_m={self.cube_width_m} is outside 0.02..0.07 m")
        if self.grasp not in GRASPS:
            raise ValueError(f"grasp must be one of {', '.join(GRASPS)}, not {self.grasp!r}")

    @property
    def actuation(self) -> dict[str, float]:
        return dict(GRASPS[self.grasp] if self.initial_actuation is None else self.initial_actuation)


def initial_actuation_vector(spec: HandSpec, values: dict[str, float]) -> np.ndarray:
    a = np.zeros(len(spec.actuators))
    for name, value in values.items():
        a[spec.actuators.index(name)] = value
    return a


def cube_start_position(width_m: float, grasp: str = "palm") -> np.ndarray:
    """Cube centre in the palm frame: resting on the palm, or (pinch) between thumb and fingertip pads.

    Its far face 1 mm short of the finger roots; a cube too wide for the gap between thumb pad
    and finger roots rests with its near face 1 mm from the thumb pad, over the finger roots.
    """
    if grasp == "pinch":
        return np.array([-0.002, PINCH_PAD_Y_M - 0.001 - width_m / 2, PINCH_Z_M])
    thumb_pad_y, finger_root_y = -0.004, 0.049
    y = finger_root_y - 0.001 - width_m / 2
    y = max(y, thumb_pad_y + 0.001 + width_m / 2)
    return np.array([-0.002, y, width_m / 2 + 0.0015])


class CubeScene(HandSimulation):
    """The hand holding a cube; `reset` forms the grasp again, deterministically for a seed."""

    def __init__(self, config: CubeSceneConfig = CubeSceneConfig(), spec: HandSpec = DEFAULT_HAND,
                 seed: int | None = 0):
        self.start_pose: Pose | None = None  # where the formed grasp holds the cube
        super().__init__(spec, config.palm_inclination_deg, gravity=True,
                         sensor_noise_std=config.sensor_noise_std, seed=seed)
        self.config = config
        for name in config.disabled_actuators:
            self.disable(name)
        self.reset(seed)

    def reset(self, seed: int | None = None) -> np.ndarray:
        super().reset(seed)
        cfg = self.config
        width = cfg.cube_width_m
        mass = PLASTIC_DENSITY_KG_M3 * width**3
        position = cube_start_position(width, cfg.grasp) + np.asarray(cfg.cube_offset_m)
        rotation = Rotation.from_euler("z", cfg.cube_yaw_deg, degrees=True)
        self.start_pose = None
        self.add_box(CUBE, (width, width, width), mass, position, rotation)
        self.form_grasp()
        return self.read()

    def form_grasp(self, close_s: float = 1.5, settle_s: float = 1.0) -> None:
        """Close the hand on the cube with gravity into the palm, then turn the palm as configured.

        Palm grasp: like an operator who sets the cube on the palm-up hand; the thumb pushes it
        along the palm until the fingers stop it, whatever its width. Pinch grasp: the operator
        holds the cube between thumb and fingertips while they close on it. Only then does gravity
        take its true direction for the configured palm inclination.
        """
        self.command(initial_actuation_vector(self.spec, self.config.actuation))
        if self.config.grasp == "pinch":
            body = self.objects[CUBE]
            position, orientation = self.client.getBasePositionAndOrientation(body)
            self.client.setGravity(0.0, 0.0, 0.0)
            for _ in range(round(close_s / self.dt_s)):
                self.step()
                self.client.resetBasePositionAndOrientation(body, position, orientation)
                self.client.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0])
        else:
            self.set_gravity_palm(np.array([0.0, 0.0, -9.81]))
            self.advance(close_s)
        self.client.setGravity(0.0, 0.0, -9.81)
        self.advance(settle_s)
        self.time_s = 0.0
        self.start_pose = self.object_pose(CUBE)

    def cube_pose(self) -> Pose:
        return self.object_pose(CUBE)

    def advance(self, seconds: float) -> None:
        """As the hand's, and the cube must stay in the hand: a dropped cube is a PlantFault."""
        super().advance(seconds)
        if self.start_pose is not None:
            distance = float(np.linalg.norm(self.cube_pose().position_m - self.start_pose.position_m))
            if distance > LOST_DISTANCE_M:
                raise PlantFault(f"object lost: the cube is {distance * 100:.0f} cm from where the grasp held it")


FREE_LEVELS = {1: 17, 2: 9}  # per number of actuators in a group: 17 levels, or a 9×9 grid
FREE_SETTLE_S = 0.6  # each grid point is read after this long at its actuation
FREE_MLP_HIDDEN = (5, 3)  # the paper's free-motion network
FREE_MOTION_SOURCES = ("spec.py", "model.py", "pneumatics.py", "sensors.py", "simulation.py", "bullet.py",
                       "scenes.py")  # the code free motion depends on: a change re-makes the calibration


def calibration_fingerprint(spec: HandSpec) -> str:
    """What shapes the free-motion model: the hand's numbers, the code that simulates free motion and
    the code that fits it, the grid, the settle time and the network's size. A cache under another
    fingerprint is stale."""
    digest = hashlib.sha256()
    for name in FREE_MOTION_SOURCES:
        digest.update((Path(__file__).parent / name).read_bytes())
    digest.update(Path(deformation_module.__file__).read_bytes())  # the MLP and its fit
    levels = "-".join(str(v) for v in FREE_LEVELS.values())
    hidden = "x".join(str(h) for h in FREE_MLP_HIDDEN)
    return f"{spec.fingerprint()}-{digest.hexdigest()[:12]}-l{levels}-s{FREE_SETTLE_S:g}-h{hidden}"


def free_groups(spec: HandSpec) -> list[FreeGroup]:
    """Which actuators move which sensors with nothing touching the hand (the paper's per-actuator models)."""
    groups = [FreeGroup((f"{f.name}.proximal", f"{f.name}.distal"),
                        tuple(f"{f.name}.strain.{k}" for k in STRAIN_KINDS)) for f in spec.fingers]
    groups.append(FreeGroup(("thumb.tip",), tuple(f"thumb.strain.{k}" for k in STRAIN_KINDS)))
    groups += [FreeGroup((b.name,), (f"thumb.bend.{i}",)) for i, b in enumerate(spec.thumb.scaffold, start=1)]
    return groups


def grid_points(n_actuators: int, levels: int) -> list[tuple[float, ...]]:
    """A dense grid over 0..1, walked as a serpentine so each point starts from its neighbour's pose."""
    grid = np.linspace(0.0, 1.0, levels)
    if n_actuators == 1:
        return [(float(g),) for g in grid]
    return [(float(g1), float(g2)) for i, g1 in enumerate(grid) for g2 in (grid if i % 2 == 0 else grid[::-1])]


def free_motion_samples(spec: HandSpec, actuators: tuple[str, ...], points: list[tuple[float, ...]],
                        settle_s: float = FREE_SETTLE_S) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """(actuation, sensors) pairs of the hand with no object, one per point, the rest vented.

    Gravity is on and the palm up: the free model is what the hand reads with nothing touching it.
    """
    sim = HandSimulation(spec, gravity=True)
    try:
        index = [spec.actuators.index(a) for a in actuators]
        for point in points:
            a = np.zeros(len(spec.actuators))
            a[index] = point
            sim.command(a)
            sim.advance(settle_s)
            yield a, sim.read()
    finally:
        sim.close()


def calibrate_hand(spec: HandSpec = DEFAULT_HAND, cache_dir: Path | None = None,
                   show_progress: bool = True) -> FreeMotionModel:
    """The hand's free-motion model: a 9×9 grid per finger, 17 levels per single actuator; cached."""
    groups = free_groups(spec)

    def sample(group: FreeGroup) -> Iterator[tuple[np.ndarray, np.ndarray]]:
        n = len(group.actuators)
        return free_motion_samples(spec, group.actuators, grid_points(n, FREE_LEVELS[n]))

    model, _ = calibrate(spec.actuators, spec.sensors, groups, sample,
                         lambda g: FREE_LEVELS[len(g.actuators)] ** len(g.actuators),
                         calibration_fingerprint(spec), cache_dir, show_progress, hidden=FREE_MLP_HIDDEN)
    return model
