"""Why the spin is not a Δs funnel in this hand: what each actuator does to the spin's Δs, measured.

In the pinch grasp of `sequences/cube_reconfiguration.yaml` this script prints two things:

1. The demonstration's path: the change of Δs (normalised) while the operator turns the cube 90°
   counter-clockwise about the palm normal with the actuation held, at 10°, 20°, 30°, 45°, 60° and
   90° of the turn. Every channel moves one way all along (no 45° barrier in Δs).
2. Each actuator's effect: the cube's turn and displacement and the change of Δs on the same
   channels after that actuator alone is changed by 0.2 and the hand has settled (1.5 s). This is a
   quasi-static column of the Jacobian, plus what the cube really did.

What it shows (docs/experiments.md, Spin): only the thumb's swing turns the cube counter-clockwise,
and it moves the demonstration's main channels the opposite way; the thumb tip moves them the
demonstrated way with the cube turned slightly clockwise. A funnel that descends the error
therefore curls the thumb tip, whatever its memory holds, and via-points taken from the
demonstration's path would be reached the same way.

    python scripts/spin_columns.py
"""

from __future__ import annotations

import numpy as np

from hand.demonstrator import Demonstration, demonstrate, minimum_jerk
from hand.free_motion import calibrate_hand
from hand.scenes import CUBE, CubeScene, CubeSceneConfig
from hand.sensors import nominal_ranges
from hand.simulation import Pose

CHANNELS = ("middle.strain.twist", "ring.strain.twist", "thumb.strain.lateral", "thumb.strain.twist",
            "middle.strain.proximal", "thumb.bend.2")
ACTUATORS = ("thumb.scaffold.2", "thumb.scaffold.3", "thumb.tip", "thumb.scaffold.1", "abduction.1",
             "abduction.2", "abduction.3", "middle.distal", "ring.distal", "middle.proximal", "ring.proximal")
TURN_S = 3.0
STEP = 0.2


def yaw_deg(scene: CubeScene, start: Pose) -> float:
    x_axis = (scene.cube_pose().rotation * start.rotation.inv()).apply([1.0, 0.0, 0.0])
    return float(np.degrees(np.arctan2(x_axis[1], x_axis[0])))


def main() -> None:
    free = calibrate_hand(show_progress=False)  # the default calibration cache, as `funnels run`
    config = CubeSceneConfig(grasp="pinch", hand="v2.3")  # the spin studies' hand
    scene = CubeScene(config)
    span = nominal_ranges(scene.spec, scene.model)
    rows = [scene.sensors.index(c) for c in CHANNELS]
    held = scene.actuation()
    start_ds = free.deformation(scene.read(), held)
    readings = demonstrate(scene, CUBE, Demonstration(rotate_deg=90, axis="z", over_s=TURN_S))
    scene.close()
    turned = [90.0 * minimum_jerk((k + 1) * 0.1 / TURN_S) for k in range(len(readings))]
    print("the demonstration's change of Δs at each angle of the turn")
    print(f"{'':>8}" + "".join(f"{c:>24}" for c in CHANNELS))
    for angle in (10, 20, 30, 45, 60, 90):
        k = int(np.argmin([abs(t - angle) for t in turned]))
        change = (free.deformation(readings[k], held) - start_ds) / span
        print(f"{angle:>6}° " + "".join(f"{change[r]:>+24.3f}" for r in rows))
    print(f"\neach actuator changed by ±{STEP} alone, settled 1.5 s")
    print(f"{'actuator':>18} {'turn°':>6} {'dx mm':>6} {'dy mm':>6}" + "".join(f"{c:>24}" for c in CHANNELS))
    for name in ACTUATORS:
        scene = CubeScene(config)
        try:
            a = scene.actuation()
            start, before = scene.cube_pose(), free.deformation(scene.read(), a)
            i = scene.actuators.index(name)
            a[i] += STEP if a[i] + STEP <= 1.0 else -STEP
            scene.command(a)
            scene.advance(1.5)
            change = (free.deformation(scene.read(), scene.actuation()) - before) / span
            moved = (scene.cube_pose().position_m - start.position_m) * 1000
            print(f"{name:>18} {yaw_deg(scene, start):>+6.1f} {moved[0]:>+6.1f} {moved[1]:>+6.1f}"
                  + "".join(f"{change[r]:>+24.3f}" for r in rows))
        finally:
            scene.close()


if __name__ == "__main__":
    main()
