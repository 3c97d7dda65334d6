"""Scenes: bodies composed into a task. The cube in the hand (free motion: `hand.free_motion`).

The cube scene is the paper's Fig. 1a: a cube held between the thumb and the middle and ring
fingers from a fixed initial inflation. The grasp is formed the way an operator would: the cube is
held in place (gravity off) while the hand inflates to the initial actuation, then let go.
"""

from __future__ import annotations

import math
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
# In the formed pinch the middle and ring pads touch the cube at x = -13.3 and +11.5 mm (palm frame,
# measured at 2.8 cm), and the cube's centre is at x = -2 mm. A cube under 3.1 cm spans both pads with
# less than 2 mm to spare, and hinges about their edges instead of sliding with them (hand v2.1 at 2.8 cm:
# the ring pad 0.4 mm from the edge, the shift pushed the cube 7.8 mm the wrong way). Up to 3.7 cm the
# two-pad pinch still holds the cube so that no swing shifts it 1 cm under 15° of tilt; from 3.8 cm it
# does (3.1-3.6 cm: session 11's `scripts/open_loop_paths.py`, when this bound was 3.1 cm; 3.7 and 3.8 cm:
# session 12, a probe with the bound moved, not kept; docs/hand.md "Other widths").
NARROW_PINCH_M = 0.038
# So the operator pinches a narrower cube between the thumb and the ring pad alone: the middle finger
# stands back (proximal 0.5 clears every 2.8-3.75 cm cube at every inclination, `scripts/narrow_holds.py`;
# 0.6 did on hand v2.1 below 3.1 cm, but on v2.2 the cube's weight at 270° brought it onto the middle pad
# with 0.05-0.18 N), and the ring finger, whose strains are the shift's target, holds the cube as it does
# in the wide pinch.
NARROW_STANDS_BACK: dict[str, float] = {"middle.proximal": 0.50}
# And higher than a wide cube: (below this width, by this much). At the wide cube's height the ring pad
# meets a 2.8 cm cube 0.5 mm inside its +x edge and the thumb's push tips it about 1.8° per millimetre of
# shift: no swing shifts a 2.8-3.3 cm cube 1 cm under 15° of tilt. Raised, the pad meets it further inside
# that edge: from 9 mm up every 2.8-3.6 cm cube shifts 1 cm tilted 9-14.7°, and with the palm folded and the
# thumb easing its swing for the pass (`hand.open_loop`) every raise from 6 to 18 mm passes it (`python
# scripts/narrow_pinch.py`, docs/hand.md "Narrow cubes"). From 15 mm up the pinch no longer holds every
# narrow cube (2.9 cm at 210° is lost, 2.95 cm at 333° drifts 13 mm in 10 s). So:
# - under 3.1 cm, 12 mm (session 11). 9 mm holds them as well and passes them open loop, but the shift
#   funnel, learnt at 4.5 cm, then tips a held-out 2.8 cm cube at 270° by 16.0° (at 12 mm: 8-12°);
# - from 3.1 cm, 9 mm (session 12): at 12 mm a 3.2 or 3.3 cm cube passed tilted 15.5-15.8° while the pass
#   still held the swing; at 9 mm none of the 2.8-3.75 cm cubes drifts 1 mm in 10 s at any inclination.
NARROW_PINCH_RAISES_M: tuple[tuple[float, float], ...] = ((0.031, 0.012), (NARROW_PINCH_M, 0.009))


@dataclass(frozen=True)
class Pinch:
    """How the operator pinches a cube on one hand: the actuation for a wide and for a narrow cube (under
    `NARROW_PINCH_M`), and how much higher than `PINCH_Z_M` the cube is held: (below this width, this much), in
    order; 0 for a cube wider than the last."""

    wide: dict[str, float]
    narrow: dict[str, float]
    raises_m: tuple[tuple[float, float], ...]

    def actuation(self, width_m: float) -> dict[str, float]:
        return dict(self.narrow if width_m < NARROW_PINCH_M else self.wide)

    def raise_m(self, width_m: float) -> float:
        for below_m, raise_m in self.raises_m:
            if width_m < below_m:
                return raise_m
        return 0.0


# Hand v3 (`hand.spec.HANDS`, session 15). Its longer thumb comes over the cube from above: at v2.3's height and with
# session 14's settings (flex 0.357, tip 0.214, ring 0.877 / 0.111) the tip hooks the cube's top edge (it pushes 21.3 mm
# above the centre of a 4.5 cm cube, 12.4 mm above a 2.8 cm one's), at 5.1-5.7 cm with up to 43 N (1.5 N at 5.0 cm), and
# 5 of 69 holds, all at 5.4-5.7 cm, drifted 6.5-20 mm (`funnels scene ... --hold-s 10`). Held higher, with the thumb
# flexed more and its tip curled less, the thumb still pushes high on the cube but the pads opposite push as far below
# its centre (2.8 cm: the thumb 12.1 mm above it, the ring pad 11.9 mm below; 4.5 cm: 20.2 mm above, the ring and middle
# pads 9.6 and 6.8 mm below), and no hold drifts. Both pinches were found by random searches (`scripts/pinch_search.py`;
# docs/hand.md, "Hand v3"):
# - the wide one, of 40 judged by the clamp's step response (`benchmarks/step_response.py --hand v3`), is the
#   only one with no reading reversed and every reading at least 0.90 of its change within a period (0.916);
#   it then held 3.8-6.0 cm cubes at 0, 140, 224 and 344° with no drift;
# - the narrow one (the middle finger standing back), of 290 judged by the open-loop shift and pass at 2.8 cm: at
#   v2.3's height (0-18 mm above the wide pinch) none of 185 passed, 140 did not even shift it; 18-32 mm higher,
#   6 of 105 did, and this one shifts and passes every width from 2.8 to 3.75 cm (11 widths) and holds them at
#   every inclination tried.
V3_PINCH_GRASP: dict[str, float] = {**PINCH_GRASP, "middle.proximal": 0.813, "middle.distal": 0.135,
                                    "ring.proximal": 0.791, "ring.distal": 0.144,
                                    "thumb.tip": 0.127, "thumb.scaffold.1": 0.427}
V3_NARROW_PINCH_GRASP: dict[str, float] = {**PINCH_GRASP, "middle.proximal": 0.51, "ring.proximal": 0.829,
                                           "ring.distal": 0.095, "thumb.tip": 0.128, "thumb.scaffold.1": 0.472}
PINCHES = {  # each hand of `hand.spec.HANDS` has its own pinch
    "v2.3": Pinch(PINCH_GRASP, {**PINCH_GRASP, **NARROW_STANDS_BACK}, NARROW_PINCH_RAISES_M),
    "v3": Pinch(V3_PINCH_GRASP, V3_NARROW_PINCH_GRASP, ((NARROW_PINCH_M, 0.0215), (math.inf, 0.0257))),
}
PINCHES["v4"] = PINCHES["v3"]  # v4 is v3 with side chambers, vented in the pinch


def pinch_raise_m(width_m: float, hand: str = DEFAULT_HAND_NAME) -> float:
    """How much higher than `PINCH_Z_M` the operator pinches a cube of `width_m` on `hand` (v2.3: 0 for a wide one)."""
    return PINCHES[hand].raise_m(width_m)


def grasp_actuation(grasp: str, width_m: float, hand: str = DEFAULT_HAND_NAME) -> dict[str, float]:
    """The initial actuation an operator forms `grasp` with, for a cube of `width_m`, on that hand."""
    if grasp != "pinch":
        return dict(GRASPS[grasp])
    return PINCHES[hand].actuation(width_m)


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
        super().__init__(HANDS[config.hand] if spec is None else spec, config.palm_inclination_deg, gravity=True,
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
