"""Table-top sliding (Sec. V-G, Fig. 7): the soft hand on a Franka Panda, pressing an object and sliding it.

The hand hangs palm down from the Panda's flange through the wrist force/torque sensor (the fixed
joint `wrist.ft` of the hand's URDF) and a fixed constraint. The arm's motion is three more
actuators of the same Plant, `arm.x`, `arm.y`, `arm.z`: Cartesian offsets of the hand from its
start, normalised 0..1 over ±`ARM_RANGE_M`, tracked by the Panda's own joint position controller
through inverse kinematics (solved on a separate, plain Panda in its own DIRECT client: the shared
notes measured 120 µs there against 760 µs on the arm carrying the hand). The arm's joint torques are limited, and the
contact force comes through the fingers' bending: the hand is what is compliant, as on the real robot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from funnels.plant import PlantFault
from hand.bullet import direct_client, pb, pybullet_data
from hand.simulation import OBJECT_GROUP, WORLD_GROUP, HandSimulation
from hand.spec import DEFAULT_HAND, HandSpec

ARM_ACTUATORS = ("arm.x", "arm.y", "arm.z")
ARM_RANGE_M = np.array([0.55, 0.30, 0.12])  # actuation 0..1 spans ±range around the start: x a 50 cm slide,
# z the 5.3 cm the table falls under it on top of the press (±8 cm ran out 40 cm into the slide)
PANDA_BASE = np.array([0.0, -0.50, 0.0])
PANDA_HOME = (0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785)
PANDA_FORCES_N = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)
TABLE_TOP_Z = 0.0
OBJECT_SURFACE_FRICTION = 0.9  # card and foam boxes; against the silicone fingers (1.0 here) that is 0.9
SILICONE_HERE = 1.0  # the fingers' coefficient in this scene, not the cube scene's 3.0 (TableScene)
CONTROL_PERIOD_S = 0.2  # arm targets are interpolated over one period of the 5 Hz controller
FLANGE_TO_PALM_M = 0.075  # the palm's outer face sits this far below the Panda hand link
START_X = -0.25  # the slide runs from here 50 cm along +x, centred on the Panda
OBJECT_Y = 0.0  # the hand starts above this line; the object is then placed under the ring fingertip
PANDA_HAND_LINK = 8  # `panda_hand` in pybullet_data's panda.urdf
TABLE_SLOPE_DEG = -6.0  # the table falls away along +x


@dataclass(frozen=True)
class SlideObject:
    """An object resting on the table."""

    name: str
    size_m: tuple[float, float, float]
    mass_kg: float
    friction_on_table: float


OBJECTS = {  # light boxes (card and foam) of three heights, masses and frictions
    "low": SlideObject("low", (0.08, 0.06, 0.03), 0.06, 0.20),
    "mid": SlideObject("mid", (0.07, 0.06, 0.05), 0.08, 0.22),
    "tall": SlideObject("tall", (0.06, 0.06, 0.08), 0.07, 0.25),
}

SLIDE_GRASP = {"ring.proximal": 0.25, "ring.distal": 0.15, "middle.proximal": 0.25, "middle.distal": 0.15,
               "thumb.scaffold.1": 1.0}  # the thumb folded up under the palm, clear of the table


class TableScene(HandSimulation):
    """Panda, table, object and the soft hand; the hand starts just above the object's top."""

    _SNAPSHOT = ("_arm_offset", "_q_from", "_q_to", "_q_steps", "_q_k", "_q_target", "_force_samples")

    fixed_base = False
    # Bullet multiplies two bodies' coefficients, so one number a body cannot give every pair its own:
    # the cube scene's silicone (3.0, against a 1.2 plastic cube: 3.6) would grip this table at 2.0.
    # Here the fingers carry 1.0, so that they grip the card and foam objects with 0.9 and the table,
    # under them, as a wooden one (0.2-0.3).
    finger_friction = SILICONE_HERE

    def __init__(self, obj: str = "mid", spec: HandSpec = DEFAULT_HAND, seed: int | None = 0,
                 clearance_m: float = 0.004, sensor_noise_std: float = 0.0,
                 object_offset_m: tuple[float, float] | np.ndarray = (0.0, 0.0)):
        if obj not in OBJECTS:
            raise ValueError(f"unknown object {obj!r}: one of {', '.join(OBJECTS)}")
        self.obj = OBJECTS[obj]
        self.clearance_m = clearance_m
        self.object_offset_m = np.array([*object_offset_m, 0.0], float)  # world x, y: from the seed (hand.tasks)
        self._ik = direct_client()
        self._ik.setAdditionalSearchPath(pybullet_data.getDataPath())
        self._ik_panda = self._ik.loadURDF("franka_panda/panda.urdf", list(PANDA_BASE), useFixedBase=True)
        super().__init__(spec, 0.0, gravity=True, sensor_noise_std=sensor_noise_std, seed=seed)
        self.actuators = (*spec.actuators, *ARM_ACTUATORS)
        self.reset(seed)

    # ------------------------------------------------------------------ the world
    def table_height(self, x: float) -> float:
        """The tilted table's surface height at x (m)."""
        return TABLE_TOP_Z + np.tan(np.radians(TABLE_SLOPE_DEG)) * x

    def start_palm_position(self) -> np.ndarray:
        """The palm's centre above the object, before the fingertip clearance is measured."""
        sz = self.obj.size_m[2]
        return np.array([START_X, OBJECT_Y + 0.09, self.table_height(START_X) + sz + 0.06])

    def mount_pose(self) -> tuple[np.ndarray, Rotation]:
        """Palm down (palm z is world −z); the fingers point along world −y, towards the robot."""
        return self.start_palm_position(), Rotation.from_euler("x", 180, degrees=True)

    def _build_surroundings(self) -> None:
        c = self.client
        c.setAdditionalSearchPath(pybullet_data.getDataPath())
        half = [0.6, 0.4, 0.025]
        shape = c.createCollisionShape(pb.GEOM_BOX, halfExtents=half)
        visual = c.createVisualShape(pb.GEOM_BOX, halfExtents=half, rgbaColor=[0.6, 0.45, 0.3, 1])
        tilt = Rotation.from_euler("y", -TABLE_SLOPE_DEG, degrees=True)
        self.table = c.createMultiBody(0, shape, visual, list(tilt.apply([0.0, 0.0, -half[2]])), list(tilt.as_quat()))
        # Bullet multiplies the two bodies' coefficients: with the object's surface at
        # OBJECT_SURFACE_FRICTION, this table gives the object its friction_on_table, and the
        # silicone fingers (1.0) grip the object with OBJECT_SURFACE_FRICTION.
        c.changeDynamics(self.table, -1, lateralFriction=self.obj.friction_on_table / OBJECT_SURFACE_FRICTION)
        c.setCollisionFilterGroupMask(self.table, -1, WORLD_GROUP, OBJECT_GROUP | 1)
        self.panda = c.loadURDF("franka_panda/panda.urdf", list(PANDA_BASE), useFixedBase=True)
        for link in range(-1, c.getNumJoints(self.panda)):
            c.setCollisionFilterGroupMask(self.panda, link, 0, 0)  # only the soft hand touches anything
        self._arm_joints = [i for i in range(c.getNumJoints(self.panda))
                            if c.getJointInfo(self.panda, i)[2] == pb.JOINT_REVOLUTE][:7]
        self._flange = next(i for i in range(c.getNumJoints(self.panda))
                            if c.getJointInfo(self.panda, i)[12].decode() == "panda_hand")

    def reset(self, seed: int | None = None) -> np.ndarray:
        super().reset(seed)
        c = self.client
        self._arm_offset = np.zeros(3)
        self._q_target = None
        self.tare = None
        self._force_samples: list[float] = []
        self._home_palm = self.start_palm_position()
        q = self._solve_ik(self._home_palm)
        for joint, value in zip(self._arm_joints, q, strict=True):
            c.resetJointState(self.panda, joint, value)
        flange_com = c.getDynamicsInfo(self.panda, self._flange)[3]
        c.createConstraint(self.panda, self._flange, self.hand, -1, pb.JOINT_FIXED, [0, 0, 0],
                           parentFramePosition=[-flange_com[0], -flange_com[1], FLANGE_TO_PALM_M - flange_com[2]],
                           childFramePosition=[0, 0, 0],
                           parentFrameOrientation=[0, 0, 0, 1], childFrameOrientation=[0, 0, 0, 1])
        self._drive_arm(q)
        self.valves.fill(self._hand_vector(SLIDE_GRASP))
        self.command(np.concatenate([self._hand_vector(SLIDE_GRASP), np.full(3, 0.5)]))
        HandSimulation.advance(self, 1.0)
        # bring the hand down until its ring fingertip hangs `clearance_m` above where the object's top will be
        sx, _, sz = self.obj.size_m
        tip = self._ring_tip()
        highest_top = self.table_height(tip[0]) + sz + sx / 2 * abs(np.tan(np.radians(TABLE_SLOPE_DEG)))
        drop = tip[2] - self.clearance_m - highest_top
        self._home_palm = self._home_palm - np.array([0.0, 0.0, drop])
        self._drive_arm(self._solve_ik(self._home_palm))
        HandSimulation.advance(self, 1.5)
        self.tare = self.wrist_wrench().copy()  # the sensor zeroed with the hand hanging free
        tip = self._ring_tip()
        tilt = Rotation.from_euler("y", -TABLE_SLOPE_DEG, degrees=True)
        x, y = tip[0] + self.object_offset_m[0], tip[1] + self.object_offset_m[1]
        centre = np.array([x, y, self.table_height(x)]) + tilt.apply([0.0, 0.0, sz / 2 + 1e-4])
        self.add_box("object", self.obj.size_m, self.obj.mass_kg, np.zeros(3))
        body = self.objects["object"]
        c.resetBasePositionAndOrientation(body, list(centre), list(tilt.as_quat()))
        c.changeDynamics(body, -1, lateralFriction=OBJECT_SURFACE_FRICTION)
        HandSimulation.advance(self, 1.5)
        self._force_samples = []
        self.time_s = 0.0
        self.start_object_position = self.object_position()
        return self.read()

    def _ring_tip(self) -> np.ndarray:
        """The lowest point of the ring finger (x, y of that link's box centre, z of its bottom)."""
        boxes = [self.client.getAABB(self.hand, i) for i, g in self.link_group.items() if g == "ring"]
        low, high = min(boxes, key=lambda b: b[0][2])
        return np.array([(low[0] + high[0]) / 2, (low[1] + high[1]) / 2, low[2]])

    def _hand_vector(self, values: dict[str, float]) -> np.ndarray:
        a = np.zeros(len(self.spec.actuators))
        for name, value in values.items():
            a[self.spec.actuators.index(name)] = value
        return a

    # ------------------------------------------------------------------ the arm
    def _solve_ik(self, palm_position: np.ndarray) -> list[float]:
        """Joint angles that put the palm (palm down) at `palm_position`, from the plain Panda."""
        target = palm_position + np.array([0.0, 0.0, FLANGE_TO_PALM_M])
        down = Rotation.from_euler("x", 180, degrees=True).as_quat()
        # start from where the arm is (home before it exists): IK then stays on the arm's branch
        seed = PANDA_HOME if getattr(self, "_q_target", None) is None else self._q_target
        for joint, value in zip(range(7), seed, strict=True):
            self._ik.resetJointState(self._ik_panda, joint, float(value))
        q = self._ik.calculateInverseKinematics(self._ik_panda, PANDA_HAND_LINK, list(target), list(down),
                                                maxNumIterations=200, residualThreshold=1e-6)
        return list(q[:7])

    def _drive_arm(self, q: list[float], over_s: float = 0.0) -> None:
        """Joint targets reached by a linear interpolation over `over_s` (one control period when commanded)."""
        start = getattr(self, "_q_target", None)
        self._q_from = np.array(q if start is None or over_s == 0.0 else start)
        self._q_to = np.array(q)
        self._q_steps = max(1, round(over_s / self.dt_s))
        self._q_k = 0 if over_s > 0.0 else self._q_steps
        self._q_target = np.array(q)
        self._send_arm_target()

    def _send_arm_target(self) -> None:
        fraction = min(1.0, self._q_k / self._q_steps)
        q = self._q_from + (self._q_to - self._q_from) * fraction
        self.client.setJointMotorControlArray(self.panda, self._arm_joints, pb.POSITION_CONTROL,
                                              targetPositions=list(q), forces=PANDA_FORCES_N, positionGains=[0.08] * 7)

    def step(self) -> None:
        """One physics step: the arm's interpolated target, the hand, and the wrist force sample."""
        if self._q_k < self._q_steps:
            self._q_k += 1
            self._send_arm_target()
        super().step()
        self._force_samples.append(self._instant_normal_force())

    # ------------------------------------------------------------------ Plant
    def actuation(self) -> np.ndarray:
        return np.concatenate([self.valves.commanded, 0.5 + self._arm_offset / (2 * ARM_RANGE_M)])

    def command(self, actuation: np.ndarray) -> None:
        actuation = np.asarray(actuation, float)
        if actuation.shape != (len(self.actuators),):
            raise ValueError(f"actuation has shape {actuation.shape}, expected ({len(self.actuators)},)")
        self.valves.command(actuation[: len(self.spec.actuators)])
        arm = np.clip(actuation[len(self.spec.actuators):], 0.0, 1.0)
        offset = (arm - 0.5) * 2 * ARM_RANGE_M
        if not np.allclose(offset, self._arm_offset):
            self._arm_offset = offset
            self._drive_arm(self._solve_ik(self._home_palm + offset), over_s=CONTROL_PERIOD_S)

    def advance(self, seconds: float) -> None:
        self._force_samples = []
        super().advance(seconds)
        for point in self.client.getContactPoints(bodyA=self.hand, bodyB=self.table):
            if point[8] < -0.005:
                raise PlantFault(f"the hand is {-point[8] * 1000:.1f} mm into the table")
        if self.object_position()[2] < TABLE_TOP_Z - 0.02:
            raise PlantFault("object lost: it fell off the table")

    # ------------------------------------------------------------------ measurements
    def object_position(self) -> np.ndarray:
        return np.array(self.client.getBasePositionAndOrientation(self.objects["object"])[0])

    def _instant_normal_force(self) -> float:
        if self.tare is None:
            return 0.0
        _, palm = self.palm_pose_world()
        force_world = palm.apply((self.wrist_wrench() - self.tare)[:3])
        return float(-force_world[2])

    def normal_force_n(self) -> float:
        """The wrist's force along the world vertical (N, the object pushing the hand up is +), tared with
        the hand hanging free and averaged over the last `advance`, as an F/T sensor's filter would."""
        return float(np.mean(self._force_samples)) if self._force_samples else self._instant_normal_force()

    def penetration_into_table_m(self) -> float:
        depths = [-p[8] for p in self.client.getContactPoints(bodyA=self.hand, bodyB=self.table)]
        return max([0.0, *depths])

    def close(self) -> None:
        super().close()
        if self._ik is not None:
            self._ik.disconnect()
            self._ik = None
