"""The simulated hand as a Plant: PyBullet world, chamber torques, sensors, faults.

One `HandSimulation` owns one PyBullet client in DIRECT mode. Every physics sub-step it reads
all joint angles and velocities, computes chamber torques (`hand/pneumatics.py`) minus the joints'
springs and dampers, and applies them in one `setJointMotorControlArray` call; no PyBullet motor
holds a joint. The valves move the air masses at a bounded rate between sub-steps.

`world_scale` X runs the same hand in a world X times larger, as SoMo does (Bullet prefers sizes
above 0.1 m): inside PyBullet every length is X times longer, forces X and torques and inertias X²
times larger, masses and times unchanged, so the motion is the same in the hand's own units. Every
method here takes and returns the hand's units (metres, newtons); only what is handed to PyBullet is
scaled (`benchmarks/step_response.py --world-scale`).
"""

from __future__ import annotations

import contextlib
import copy
import os
import tempfile
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from funnels.plant import PlantFault
from hand.bullet import direct_client, pb
from hand.model import HandModel, build_hand
from hand.pneumatics import AirMassValves
from hand.sensors import SensorModel
from hand.spec import DEFAULT_HAND, HandSpec

HAND_HEIGHT_M = 0.5
HAND_GROUP, OBJECT_GROUP, WORLD_GROUP = 1, 2, 4


@dataclass(frozen=True)
class Pose:
    """A pose in the palm frame: position (m) and rotation."""

    position_m: np.ndarray
    rotation: Rotation


def palm_orientation(inclination_deg: float) -> Rotation:
    """Palm inclination: rotation about the forearm axis (palm y); 0° is palm up."""
    return Rotation.from_euler("y", inclination_deg, degrees=True)


@dataclass(frozen=True)
class Snapshot:
    state_id: int
    air_mass_kg: np.ndarray
    commanded: np.ndarray
    flow_kg_s: np.ndarray
    time_s: float
    steps: int
    extra: dict[str, Any]  # the Python side of the world: the sensors' noise, a subclass's own (`_SNAPSHOT`)


class HandSimulation:
    """The soft hand in PyBullet. Satisfies `funnels.plant.Plant`; adds what only a simulator knows.

    Objects are added by scenes (`add_box`); they live in the same client.
    """

    finger_friction: float | None = None  # a scene whose objects pair differently sets its own; None: the spec's

    def __init__(self, spec: HandSpec = DEFAULT_HAND, palm_inclination_deg: float = 0.0,
                 gravity: bool = True, sensor_noise_std: float = 0.0, seed: int | None = 0,
                 hand_collisions: bool = True, world_scale: float = 1.0):
        self.spec = spec
        self.world_scale = float(world_scale)
        self.model: HandModel = build_hand(spec, self.world_scale)
        self.actuators = spec.actuators
        self.sensors = spec.sensors
        self.palm_inclination_deg = float(palm_inclination_deg) % 360.0
        self.gravity = gravity
        self.hand_collisions = hand_collisions
        self.sensor_model = SensorModel(spec, self.model, sensor_noise_std, seed)
        self.dt_s = 1.0 / spec.integration.physics_hz
        layout, stiffness = self.model.layout, self.model.stiffness
        self._stiffness = stiffness
        self._damping = np.full(len(stiffness), spec.integration.joint_damping_nms_per_rad)
        self._damping[[j.kind in ("twist", "lateral") for j in self.model.joints]] *= 0.5
        self.valves = AirMassValves(layout.vented_air_mass(),
                                    layout.max_air_mass(spec.pneumatics.max_gauge_pressure_pa, stiffness),
                                    np.array(spec.fill_times_s()))
        self._disabled: set[str] = set()
        self.client = direct_client()
        self._urdf_path = self._write_urdf()
        self.objects: dict[str, int] = {}
        self.time_s = 0.0
        self.steps = 0
        self._build_world()

    # ----------------------------------------------------------------- world
    def _write_urdf(self) -> str:
        fd, path = tempfile.mkstemp(suffix=".urdf", prefix="rbo_hand_")
        with os.fdopen(fd, "w") as f:
            f.write(self.model.urdf)
        return path

    def _build_world(self) -> None:
        c, spec = self.client, self.spec
        c.resetSimulation()
        c.setPhysicsEngineParameter(fixedTimeStep=self.dt_s, numSolverIterations=spec.integration.solver_iterations,
                                    deterministicOverlappingPairs=1, numSubSteps=0)
        self.set_gravity_world(np.array([0.0, 0.0, -9.81 if self.gravity else 0.0]))
        position, orientation = self.mount_pose()
        self.hand = c.loadURDF(self._urdf_path, list(position * self.world_scale), list(orientation.as_quat()),
                               useFixedBase=self.fixed_base, flags=pb.URDF_USE_INERTIA_FROM_FILE)
        names = {c.getJointInfo(self.hand, i)[1].decode(): i for i in range(c.getNumJoints(self.hand))}
        self._joint_ids = [names[j.name] for j in self.model.joints]
        self._ft_joint = names["wrist.ft"]
        c.enableJointForceTorqueSensor(self.hand, self._ft_joint, True)
        self.link_group = {-1: "wrist"}
        for i in range(c.getNumJoints(self.hand)):
            link_name = c.getJointInfo(self.hand, i)[12].decode()
            self.link_group[i] = self.model.link_groups[link_name]
        c.setJointMotorControlArray(self.hand, self._joint_ids, pb.VELOCITY_CONTROL,
                                    forces=[0.0] * len(self._joint_ids))
        integ = spec.integration
        rate_of = {"twist": integ.velocity_decay_twist_per_s, "lateral": integ.velocity_decay_passive_per_s}
        rates = np.array([rate_of.get(j.kind, integ.velocity_decay_per_s) for j in self.model.joints])
        self._velocity_decay = np.exp(-rates * self.dt_s)  # applied to every joint's velocity every step
        m = spec.materials
        c.changeDynamics(self.hand, -1, linearDamping=integ.link_linear_damping,
                         angularDamping=integ.link_angular_damping)
        for link in range(-1, c.getNumJoints(self.hand)):
            fingers = m.lateral_friction if self.finger_friction is None else self.finger_friction
            friction = m.palm_friction if self.link_group[link] in ("palm", "wrist") else fingers
            c.changeDynamics(self.hand, link, lateralFriction=friction,
                             spinningFriction=m.spinning_friction * self.world_scale,  # a length
                             rollingFriction=m.rolling_friction * self.world_scale,
                             restitution=0.0, contactStiffness=m.contact_stiffness_n_per_m,
                             contactDamping=m.contact_damping_ns_per_m, frictionAnchor=True)
            # The hand's links never collide with each other; filtering by group in the broadphase
            # is far cheaper than PyBullet's own multibody self-collision test.
            group, mask = (HAND_GROUP, OBJECT_GROUP | WORLD_GROUP) if self.hand_collisions else (0, 0)
            c.setCollisionFilterGroupMask(self.hand, link, group, mask)
        self.objects = {}
        self.time_s = 0.0
        self.steps = 0
        self._build_surroundings()

    # A hand on a fixed stand by default; scenes that carry it on an arm override these three.
    fixed_base = True

    def mount_pose(self) -> tuple[np.ndarray, Rotation]:
        """Where the hand's wrist is placed when the world is built."""
        return np.array([0.0, 0.0, HAND_HEIGHT_M]), palm_orientation(self.palm_inclination_deg)

    def _build_surroundings(self) -> None:
        """Bodies other than the hand (tables, arms); the cube scene adds its cube itself."""

    def add_box(self, name: str, size_m: tuple[float, float, float], mass_kg: float,
                position_palm_m: np.ndarray, rotation_palm: Rotation | None = None,
                colour: tuple[float, float, float, float] = (0.2, 0.45, 0.85, 1.0)) -> int:
        """A box object placed in the palm frame."""
        c, m = self.client, self.spec.materials
        half = [s / 2 * self.world_scale for s in size_m]
        shape = c.createCollisionShape(pb.GEOM_BOX, halfExtents=half)
        visual = c.createVisualShape(pb.GEOM_BOX, halfExtents=half, rgbaColor=colour)
        position, orientation = self.palm_to_world(position_palm_m, rotation_palm or Rotation.identity())
        body = c.createMultiBody(mass_kg, shape, visual, position, orientation)
        c.changeDynamics(body, -1, lateralFriction=m.object_friction,
                         spinningFriction=m.spinning_friction * self.world_scale,
                         rollingFriction=m.rolling_friction * self.world_scale, restitution=0.0, frictionAnchor=True,
                         linearDamping=0.04, angularDamping=0.04)
        c.setCollisionFilterGroupMask(body, -1, OBJECT_GROUP, HAND_GROUP | OBJECT_GROUP | WORLD_GROUP)
        self.objects[name] = body
        return body

    def close(self) -> None:
        if self.client is not None:
            self.client.disconnect()
            self.client = None
        if os.path.exists(self._urdf_path):
            os.remove(self._urdf_path)

    def __del__(self) -> None:
        with contextlib.suppress(Exception):  # interpreter shutdown: nothing left to release
            self.close()

    # ----------------------------------------------------------------- Plant
    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Normalised air mass: 0 vented, 1 the mass that reaches full pressure in free motion."""
        return np.zeros(len(self.actuators)), np.ones(len(self.actuators))

    def reset(self, seed: int | None = None) -> np.ndarray:
        """Back to a vented hand with no objects (scenes re-add theirs); the first reading."""
        self.sensor_model.reseed(seed)
        self._build_world()
        self.valves.fill(np.zeros(len(self.valves.vented_kg)))
        for name in self._disabled:
            self.valves.disable(self.actuators.index(name))
        return self.read()

    def actuation(self) -> np.ndarray:
        return self.valves.commanded.copy()

    def command(self, actuation: np.ndarray) -> None:
        actuation = np.asarray(actuation, float)
        if actuation.shape != (len(self.actuators),):
            raise ValueError(f"actuation has shape {actuation.shape}, expected ({len(self.actuators)},)")
        self.valves.command(actuation)

    def read(self) -> np.ndarray:
        theta, _ = self.joint_state()
        return self.sensor_model.read(theta)

    def advance(self, seconds: float) -> None:
        for _ in range(max(1, round(seconds / self.dt_s))):
            self.step()
        self.check_penetration()

    # ----------------------------------------------------------------- branches
    def branch_tops(self) -> list[int]:
        """For each compliant joint, the topmost compliant joint on its way to the wrist (itself if none).

        On a fixed base the joints under different tops are independent: the inertia matrix of a tree
        whose root cannot move is block-diagonal by branch, so with no contact one branch's motion
        exerts nothing on another's. Free-motion calibration samples such branches at once.
        """
        if not self.fixed_base:
            raise ValueError("branches are independent only when the hand's base is fixed")
        c, model_index = self.client, {pid: k for k, pid in enumerate(self._joint_ids)}
        tops = []
        for pid in self._joint_ids:
            top, link = pid, pid
            while link >= 0:
                if link in model_index:
                    top = link
                link = c.getJointInfo(self.hand, link)[16]  # the parent link's index
            tops.append(model_index[top])
        return tops

    def restart_branch(self, joints: list[int], actuators: list[int]) -> None:
        """These joints and chambers as a new world has them: straight, still and vented (commands kept)."""
        for k in joints:
            self.client.resetJointState(self.hand, self._joint_ids[k], 0.0, 0.0)
        self.valves.air_mass_kg[actuators] = self.valves.vented_kg[actuators]

    # ----------------------------------------------------------------- physics
    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        states = self.client.getJointStates(self.hand, self._joint_ids)
        theta = np.fromiter((s[0] for s in states), float, len(states))
        omega = np.fromiter((s[1] for s in states), float, len(states))
        return theta, omega

    def step(self) -> None:
        theta, omega = self.joint_state()
        if not np.all(np.isfinite(theta)) or not np.all(np.isfinite(omega)):
            raise PlantFault(f"simulation unstable: non-finite joint state at t={self.time_s:.3f} s")
        fastest = int(np.argmax(np.abs(omega)))
        if abs(omega[fastest]) > self.spec.integration.max_joint_speed_rad_s:
            raise PlantFault(f"simulation unstable: joint {self.model.joints[fastest].name} at "
                             f"{omega[fastest]:.0f} rad/s at t={self.time_s:.3f} s")
        # The hand's viscous damping, integrated exactly and apart from the solver (operator splitting):
        # stable at any rate, and no solver rows. As velocity motors (hand v2.1) it cost 425 of 706 µs a step.
        omega = omega * self._velocity_decay
        self.client.resetJointStatesMultiDof(self.hand, self._joint_ids, theta[:, None].tolist(),
                                             omega[:, None].tolist())
        torque = (self.model.layout.joint_torques(self.valves.air_mass_kg, theta)
                  - self._stiffness * theta - self._damping * omega)
        if self.world_scale != 1.0:
            torque = torque * self.world_scale**2
        self.client.setJointMotorControlArray(self.hand, self._joint_ids, pb.TORQUE_CONTROL, forces=torque)
        self.client.stepSimulation()
        self.valves.step(self.dt_s)
        self.time_s += self.dt_s
        self.steps += 1

    def check_penetration(self) -> None:
        limit = self.spec.integration.max_penetration_m
        self.client.performCollisionDetection()  # contacts of the present state, not the last step's
        for name, body in self.objects.items():
            for point in self.client.getContactPoints(bodyA=body):
                depth = -point[8] / self.world_scale
                if depth > limit:
                    raise PlantFault(f"deep penetration: {name} {depth * 1000:.1f} mm into "
                                     f"{self.link_group.get(point[4], 'body') if point[2] == self.hand else 'body'}")

    # ----------------------------------------------------------------- what only a simulator knows
    _SNAPSHOT: tuple[str, ...] = ()  # a subclass's attributes that change as it runs (the arm's set-points)

    def snapshot(self) -> Snapshot:
        """The whole state, physics, valves, the sensors' noise and a subclass's own, to come back to exactly
        (twin experiments, searches, a reference probe that must leave no trace)."""
        extra = {name: copy.deepcopy(getattr(self, name)) for name in self._SNAPSHOT if hasattr(self, name)}
        extra["noise"] = copy.deepcopy(self.sensor_model.rng.bit_generator.state)
        return Snapshot(self.client.saveState(), self.valves.air_mass_kg.copy(), self.valves.commanded.copy(),
                        self.valves.flow_kg_s.copy(), self.time_s, self.steps, extra)

    def restore(self, snapshot: Snapshot) -> None:
        """Back to a snapshot of this same world (bodies are not re-created)."""
        self.client.restoreState(snapshot.state_id)
        self.valves.air_mass_kg = snapshot.air_mass_kg.copy()
        self.valves.commanded = snapshot.commanded.copy()
        self.valves.flow_kg_s = snapshot.flow_kg_s.copy()
        self.time_s, self.steps = snapshot.time_s, snapshot.steps
        self.sensor_model.rng.bit_generator.state = copy.deepcopy(snapshot.extra["noise"])
        for name in self._SNAPSHOT:
            if name in snapshot.extra:
                setattr(self, name, copy.deepcopy(snapshot.extra[name]))

    def forget(self, snapshot: Snapshot) -> None:
        """Free a snapshot no longer needed (PyBullet keeps every saved state until it is removed)."""
        self.client.removeState(snapshot.state_id)

    def disable(self, actuator: str) -> None:
        """The actuator stays vented and ignores commands from now on."""
        self._disabled.add(actuator)
        self.valves.disable(self.actuators.index(actuator))

    @property
    def disabled(self) -> tuple[str, ...]:
        return tuple(sorted(self._disabled))

    def palm_pose_world(self) -> tuple[np.ndarray, Rotation]:
        if self.fixed_base:
            return self.mount_pose()
        position, quat = self.client.getBasePositionAndOrientation(self.hand)
        return np.array(position) / self.world_scale, Rotation.from_quat(quat)

    def palm_to_world(self, position_m: np.ndarray, rotation: Rotation) -> tuple[list[float], list[float]]:
        """A pose in the palm frame as PyBullet's world has it (lengths × `world_scale`)."""
        origin, palm = self.palm_pose_world()
        return list((origin + palm.apply(position_m)) * self.world_scale), list((palm * rotation).as_quat())

    def set_gravity_world(self, gravity: np.ndarray) -> None:
        """Gravity (m/s²) in the world frame; PyBullet's is `world_scale` times larger."""
        self.client.setGravity(*(np.asarray(gravity, float) * self.world_scale))

    def set_gravity_palm(self, gravity_palm: np.ndarray) -> None:
        """Gravity given in the palm frame (scene set-up)."""
        self.set_gravity_world(palm_orientation(self.palm_inclination_deg).apply(gravity_palm))

    def push_object(self, name: str, force_world_n: np.ndarray) -> None:
        """A force (N, world frame) through the object's centre for the next physics step (PyBullet clears it)."""
        body = self.objects[name]
        self.client.applyExternalForce(body, -1, list(np.asarray(force_world_n, float) * self.world_scale),
                                       self.client.getBasePositionAndOrientation(body)[0], pb.WORLD_FRAME)

    def twist_object(self, name: str, torque_world_nm: np.ndarray) -> None:
        """A torque (N·m, world frame) on the object for the next physics step (PyBullet clears it)."""
        self.client.applyExternalTorque(self.objects[name], -1,
                                        list(np.asarray(torque_world_nm, float) * self.world_scale**2), pb.WORLD_FRAME)

    def object_world_position(self, name: str) -> np.ndarray:
        """The object's centre in the world frame (z is up, against gravity)."""
        return np.array(self.client.getBasePositionAndOrientation(self.objects[name])[0]) / self.world_scale

    def object_pose(self, name: str) -> Pose:
        """The object's pose in the palm frame."""
        position, quat = self.client.getBasePositionAndOrientation(self.objects[name])
        origin, palm = self.palm_pose_world()
        return Pose(palm.inv().apply(np.array(position) / self.world_scale - origin),
                    palm.inv() * Rotation.from_quat(quat))

    def contacts(self, name: str) -> dict[str, float]:
        """Total normal force (N) between the object and each finger group that touches it."""
        forces: dict[str, float] = {}
        for point in self.client.getContactPoints(bodyA=self.objects[name], bodyB=self.hand):
            group = self.link_group[point[4]]
            forces[group] = forces.get(group, 0.0) + point[9] / self.world_scale
        return forces

    def wrist_wrench(self) -> np.ndarray:
        """Force (N) and torque (N·m) in the wrist's fixed joint, in the palm frame."""
        wrench = np.array(self.client.getJointState(self.hand, self._ft_joint)[2])
        return wrench / np.repeat([self.world_scale, self.world_scale**2], 3)

    def pressures_pa(self) -> np.ndarray:
        theta, _ = self.joint_state()
        return self.model.layout.pressure(self.valves.air_mass_kg, theta)
