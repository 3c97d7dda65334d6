"""The best open-loop spin found so far, measured from perturbed starts (docs/experiments.md, Spin).

A random search (800 actuations, then 200 refinements scored from three starts) looked for a pinch
grasp and one change of actuation that turns the 4.5 cm cube 90° counter-clockwise about the palm
normal without tilting it. This script replays the best one from `--starts` seeded starts (cube
offset ±3 mm, yaw ±5°) and prints, per start, the cube's yaw about the palm normal, its tilt (the
angle between the palm normal and the nearest cube face normal), how far it dropped, and which
fingers still hold it. `--ramp S` ramps the actuation over S seconds instead of commanding it at
once (the valves still fill at their own rate).

    python scripts/spin_open_loop.py --starts 10
"""

from __future__ import annotations

import argparse

import numpy as np

from hand.scenes import CUBE, CubeScene, CubeSceneConfig

GRASP = {"middle.proximal": 0.8, "ring.proximal": 0.8, "middle.distal": 0.165, "ring.distal": 0.165,
         "thumb.tip": 0.0, "thumb.scaffold.1": 0.352, "thumb.scaffold.3": 0.89}
SPIN = {"thumb.scaffold.2": 0.612, "thumb.scaffold.3": 0.074, "index.proximal": 0.058, "index.distal": 0.866,
        "abduction.1": 0.575, "abduction.3": 0.614, "little.proximal": 0.069, "little.distal": 0.176,
        "middle.distal": 0.821, "ring.distal": 0.064, "thumb.tip": 0.611}


def replay(offset_m: tuple[float, float], yaw_deg: float, ramp_s: float, hold_s: float = 4.0) -> dict[str, object]:
    scene = CubeScene(CubeSceneConfig(grasp="pinch", initial_actuation=GRASP, cube_offset_m=(*offset_m, 0.0),
                                      cube_yaw_deg=yaw_deg, hand="v2.3"))  # the spin studies' hand
    try:
        start, a0 = scene.cube_pose(), scene.actuation()
        a1 = a0.copy()
        for name, value in SPIN.items():
            a1[scene.actuators.index(name)] = value
        steps = round(ramp_s / 0.2)  # 0: the whole change at once
        for k in range(1, steps + 1):
            scene.command(a0 + (a1 - a0) * k / steps)
            scene.advance(0.2)
        scene.command(a1)
        scene.advance(hold_s)
        end = scene.cube_pose()
        turn = end.rotation * start.rotation.inv()
        x_axis = turn.apply([1.0, 0.0, 0.0])
        yaw = float(np.degrees(np.arctan2(x_axis[1], x_axis[0])))
        up = float(np.abs(end.rotation.apply(np.eye(3))[:, 2]).max())
        return {"yaw_deg": round(yaw), "tilt_deg": round(float(np.degrees(np.arccos(min(1.0, up))))),
                "drop_mm": round(float(start.position_m[2] - end.position_m[2]) * 1000, 1),
                "held_by": sorted(k for k in scene.contacts(CUBE) if k != "palm")}
    finally:
        scene.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--starts", type=int, default=10)
    parser.add_argument("--seed", type=int, default=5)
    parser.add_argument("--ramp", type=float, default=0.0, help="seconds to ramp the actuation over")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    in_band = 0
    for k in range(args.starts):
        offset = (float(rng.uniform(-0.003, 0.003)), float(rng.uniform(-0.003, 0.003)))
        yaw = float(rng.uniform(-5.0, 5.0))
        result = replay(offset, yaw, args.ramp)
        in_band += 75 <= result["yaw_deg"] <= 105 and len(result["held_by"]) >= 2
        print(f"start {k}: offset {offset[0] * 1000:+.1f}, {offset[1] * 1000:+.1f} mm, yaw {yaw:+.1f}° -> {result}")
    print(f"{in_band}/{args.starts} turned 90° ± 15° and still held by two fingers or more")


if __name__ == "__main__":
    main()
