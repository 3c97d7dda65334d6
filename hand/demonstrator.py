"""The operator who demonstrates a skill: moves the object while the hand's actuation is held.

The operator's grip is a force-limited fixed constraint between the object and the world, whose
target pose is moved smoothly (minimum-jerk) from the start pose over `over_s`; a push is a
constant external force instead, pressed through the object's centre. A finger that presses travels
only so far: if the grasp gives way and the object moves more than `PUSH_TRAVEL_M` along the push,
the demonstration stops with a fault that says so (before, the force went on pushing a cube that had
left the grasp, and the run failed with "the cube is 73 m from where the grasp held it").
Afterwards the operator lets go and the hand settles, deformed: the last Δs of that is the skill's
target (`funnels/demo.py`). Motions are given in the palm frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from funnels.plant import PlantFault
from hand.bullet import pb
from hand.simulation import HandSimulation

# How far an operator's pressing finger follows the object. A grasp that resists the push moves it 2-3 mm
# (the clamp's 2 N into a 4.5 cm pinch: 2.7 mm); one that gives way lets it go (a 3.2 cm cube held by the
# ring pad alone slips past the pad's edge under 1.5 N).
PUSH_TRAVEL_M = 0.01
AXES = {"x": np.array([1.0, 0.0, 0.0]), "y": np.array([0.0, 1.0, 0.0]), "z": np.array([0.0, 0.0, 1.0])}


@dataclass(frozen=True)
class Demonstration:
    """One operator motion, in the palm frame. Exactly one of translate, rotate, push is non-zero."""

    translate_m: float = 0.0
    rotate_deg: float = 0.0
    push_n: float = 0.0
    axis: str = "x"
    over_s: float = 2.0
    settle_s: float = 0.6
    grip_force_n: float = 20.0

    def __post_init__(self) -> None:
        if self.axis not in AXES:
            raise ValueError(f"axis must be one of x, y, z, not {self.axis!r}")
        if sum(v != 0.0 for v in (self.translate_m, self.rotate_deg, self.push_n)) != 1:
            raise ValueError("a demonstration moves the object one way: give one of translate_m, rotate_deg, push_n")
        if self.over_s <= 0:
            raise ValueError("over_s must be positive")


def minimum_jerk(t: float) -> float:
    """0 → 1 over t ∈ [0, 1] with zero velocity and acceleration at both ends."""
    t = min(max(t, 0.0), 1.0)
    return t**3 * (10 - 15 * t + 6 * t**2)


def demonstrate(sim: HandSimulation, obj: str, demo: Demonstration) -> list[np.ndarray]:
    """Run the demonstration with the actuation held; returns the sensor readings, one per 0.1 s.

    The operator holds the object at the end pose for `settle_s` so the hand settles there; the
    last reading is taken then, still held (it is the skill's target). Then the operator lets go.
    """
    held = sim.actuation()
    body = sim.objects[obj]
    client = sim.client
    start = sim.object_pose(obj)
    axis = AXES[demo.axis]
    readings: list[np.ndarray] = []
    n_steps = round(demo.over_s / sim.dt_s)
    every = max(1, round(0.1 / sim.dt_s))
    grip = None
    if demo.push_n == 0.0:
        position, orientation = sim.palm_to_world(start.position_m, start.rotation)
        grip = client.createConstraint(body, -1, -1, -1, pb.JOINT_FIXED, [0, 0, 0], [0, 0, 0], position,
                                       childFrameOrientation=orientation)
        client.changeConstraint(grip, position, orientation, maxForce=demo.grip_force_n * sim.world_scale)
    _, palm = sim.palm_pose_world()
    n_hold = round(demo.settle_s / sim.dt_s)
    for k in range(1, n_steps + n_hold + 1):
        s = minimum_jerk(k / n_steps)
        if grip is not None:
            position_m = start.position_m + axis * demo.translate_m * s
            rotation = Rotation.from_rotvec(axis * np.radians(demo.rotate_deg) * s) * start.rotation
            world_position, world_orientation = sim.palm_to_world(position_m, rotation)
            client.changeConstraint(grip, world_position, world_orientation,
                                    maxForce=demo.grip_force_n * sim.world_scale)
        else:
            travel = float((sim.object_pose(obj).position_m - start.position_m) @ axis) * np.sign(demo.push_n)
            if travel > PUSH_TRAVEL_M:
                raise PlantFault(f"object lost: the grasp gave way under the operator's push of {demo.push_n:g} N "
                                 f"along {demo.axis}: the {obj} moved {travel * 1000:.0f} mm in {k * sim.dt_s:.2f} s, "
                                 f"past the {PUSH_TRAVEL_M * 1000:.0f} mm a pressing finger follows it; "
                                 "demonstrate a smaller push_n", demo_field="push_n")
            sim.push_object(obj, palm.apply(axis * demo.push_n))
        sim.command(held)
        sim.step()
        if k % every == 0 or k == n_steps + n_hold:
            readings.append(sim.read())
    if grip is not None:
        client.removeConstraint(grip)
    sim.advance(0.2)
    return readings
