"""Scenes: bodies composed into a task. The cube in the hand (free motion: `hand.free_motion`).

The cube scene is the paper's Fig. 1a: a cube held between the thumb and the middle and ring
fingers from a fixed initial inflation. The grasp is formed the way an operator would: the cube is
held in place (gravity off) while the hand inflates to the initial actuation, then let go.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from funnels.plant import PlantFault
from hand.simulation import HandSimulation, Pose
from hand.spec import DEFAULT_HAND_NAME, HANDS, HandSpec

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
GRASPS = ("palm", "pinch")  # "pinch": the cube held off the palm between thumb and fingertip pads (the hand's own)
PINCH_PAD_Y_M, PINCH_Z_M = 0.063, 0.05  # where the curled fingers' distal pads face the thumb


def pinch_raise_m(width_m: float, hand: str = DEFAULT_HAND_NAME) -> float:
    """How much higher than `PINCH_Z_M` the operator pinches a cube of `width_m` on `hand`."""
    return HANDS[hand].pinch.raise_m(width_m)


def grasp_actuation(grasp: str, width_m: float, hand: str = DEFAULT_HAND_NAME) -> dict[str, float]:
    """The initial actuation an operator forms `grasp` with, for a cube of `width_m`, on that hand."""
    if grasp != "pinch":
        return dict(INITIAL_GRASP)
    return HANDS[hand].pinch.actuation(width_m)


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
    hand: str = DEFAULT_HAND_NAME  # which of `hand.spec.HANDS`: its spec (unless a scene is given another), its pinch

    def __post_init__(self) -> None:
        if not 0.02 <= self.cube_width_m <= 0.07:
            raise ValueError(f"cube_width_m={self.cube_width_m} is outside 0.02..0.07 m")
        if self.grasp not in GRASPS:
            raise ValueError(f"grasp must be one of {', '.join(GRASPS)}, not {self.grasp!r}")
        if self.hand not in HANDS:
            raise ValueError(f"hand must be one of {', '.join(HANDS)}, not {self.hand!r}")

    @property
    def actuation(self) -> dict[str, float]:
        """What the hand inflates to while the operator holds the cube: the grasp's, for this width."""
        if self.initial_actuation is not None:
            return dict(self.initial_actuation)
        return grasp_actuation(self.grasp, self.cube_width_m, self.hand)


def initial_actuation_vector(spec: HandSpec, values: dict[str, float]) -> np.ndarray:
    a = np.zeros(len(spec.actuators))
    for name, value in values.items():
        a[spec.actuators.index(name)] = value
    return a


def cube_start_position(width_m: float, grasp: str = "palm", hand: str = DEFAULT_HAND_NAME) -> np.ndarray:
    """Cube centre in the palm frame: resting on the palm, or (pinch) between thumb and fingertip pads.

    Its far face 1 mm short of the finger roots; a cube too wide for the gap between thumb pad
    and finger roots rests with its near face 1 mm from the thumb pad, over the finger roots.
    """
    if grasp == "pinch":
        return np.array([-0.002, PINCH_PAD_Y_M - 0.001 - width_m / 2, PINCH_Z_M + pinch_raise_m(width_m, hand)])
    thumb_pad_y, finger_root_y = -0.004, 0.049
    y = finger_root_y - 0.001 - width_m / 2
    y = max(y, thumb_pad_y + 0.001 + width_m / 2)
    return np.array([-0.002, y, width_m / 2 + 0.0015])


class CubeScene(HandSimulation):
    """The hand holding a cube; `reset` forms the grasp again, deterministically for a seed."""

    def __init__(self, config: CubeSceneConfig = CubeSceneConfig(), spec: HandSpec | None = None,
                 seed: int | None = 0, world_scale: float = 1.0):
        """`spec` None: the hand `config.hand` names; a spec given is a copy of the hand, to measure a change."""
        self.start_pose: Pose | None = None  # where the formed grasp holds the cube
        super().__init__(HANDS[config.hand].spec if spec is None else spec, config.palm_inclination_deg, gravity=True,
                         sensor_noise_std=config.sensor_noise_std, seed=seed, world_scale=world_scale)
        self.config = config
        for name in config.disabled_actuators:
            self.disable(name)
        self.reset(seed)

    def reset(self, seed: int | None = None) -> np.ndarray:
        super().reset(seed)
        cfg = self.config
        width = cfg.cube_width_m
        mass = PLASTIC_DENSITY_KG_M3 * width**3
        position = cube_start_position(width, cfg.grasp, cfg.hand) + np.asarray(cfg.cube_offset_m)
        rotation = Rotation.from_euler("z", cfg.cube_yaw_deg, degrees=True)
        self.start_pose = None
        self.add_box(CUBE, (width, width, width), mass, position, rotation)
        self.form_grasp()
        return self.read()

    def form_grasp(self, close_s: float = 1.5, settle_s: float = 2.0) -> None:
        """Close the hand on the cube with gravity into the palm, then turn the palm as configured.

        Palm grasp: like an operator who sets the cube on the palm-up hand; the thumb pushes it
        along the palm until the fingers stop it, whatever its width. Pinch grasp: the operator
        holds the cube between thumb and fingertips while they close on it. Only then does gravity
        take its true direction for the configured palm inclination, and the cube settles under its
        weight for `settle_s` before its start pose is taken: on hand v2.2 a narrow cube at 250-285°
        sags up to 3 mm in the first 1.5 s (the passive knots are damped at 120 s⁻¹), which a 10 s hold
        would otherwise count as drift.
        """
        self.command(initial_actuation_vector(self.spec, self.config.actuation))
        if self.config.grasp == "pinch":
            body = self.objects[CUBE]
            position, orientation = self.client.getBasePositionAndOrientation(body)
            self.set_gravity_world(np.zeros(3))
            for _ in range(round(close_s / self.dt_s)):
                self.step()
                self.client.resetBasePositionAndOrientation(body, position, orientation)
                self.client.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0])
        else:
            self.set_gravity_palm(np.array([0.0, 0.0, -9.81]))
            self.advance(close_s)
        self.set_gravity_world(np.array([0.0, 0.0, -9.81]))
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
