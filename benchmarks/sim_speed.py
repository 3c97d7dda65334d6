"""Real-time factor of the cube scene: the cube held, all 16 actuators active and moving.

Prints one JSON line. Options override the spec's integration settings, to compare them:
    python benchmarks/sim_speed.py [--hz 240] [--iterations 20] [--seconds 10] [--world-scale 20] [--hand v4]
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace

import numpy as np

from hand.scenes import CUBE, CubeScene, CubeSceneConfig, initial_actuation_vector
from hand.spec import DEFAULT_HAND, DEFAULT_HAND_NAME, HANDS


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--hz", type=float, default=DEFAULT_HAND.integration.physics_hz)
    parser.add_argument("--iterations", type=int, default=DEFAULT_HAND.integration.solver_iterations)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--world-scale", type=float, default=1.0, help="PyBullet's lengths this many times the hand's")
    parser.add_argument("--hand", choices=sorted(HANDS), default=DEFAULT_HAND_NAME, help="which of hand.spec.HANDS")
    args = parser.parse_args()
    hand = HANDS[args.hand].spec
    integration = hand.integration
    scale = (integration.physics_hz / args.hz) ** 2  # keep h·ω_max constant
    spec = replace(hand, integration=replace(
        integration, physics_hz=args.hz, solver_iterations=args.iterations,
        inertia_floor_kgm2=integration.inertia_floor_kgm2 * scale,
        joint_damping_nms_per_rad=integration.joint_damping_nms_per_rad * scale))
    sim = CubeScene(CubeSceneConfig(hand=args.hand), spec, world_scale=args.world_scale)
    base = initial_actuation_vector(spec, sim.config.actuation)
    rng = np.random.default_rng(0)
    start = sim.cube_pose().position_m
    period = 0.2
    n_periods = round(args.seconds / period)
    steps0 = sim.steps
    t0 = time.perf_counter()
    for _ in range(n_periods):
        # every actuator moves a little every control period, as during probing
        sim.command(np.clip(base + rng.uniform(-0.02, 0.02, len(base)), 0, 1))
        sim.advance(period)
    wall = time.perf_counter() - t0
    moved = float(np.linalg.norm(sim.cube_pose().position_m - start))
    print(json.dumps({
        "real_time_factor": round(n_periods * period / wall, 2),
        "hand": args.hand,
        "physics_hz": args.hz,
        "solver_iterations": args.iterations,
        "world_scale": args.world_scale,
        "steps_per_s": round((sim.steps - steps0) / wall),
        "us_per_step": round(wall / (sim.steps - steps0) * 1e6, 1),
        "links": sim.client.getNumJoints(sim.hand) + 1,
        "joints": len(sim.model.joints),
        "cube_contacts": len(sim.client.getContactPoints(bodyA=sim.objects[CUBE])),
        "cube_moved_mm": round(moved * 1000, 2),
    }))


if __name__ == "__main__":
    main()
