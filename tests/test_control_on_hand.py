"""The control core on the simulated hand: the free model's fit, and a demonstrated shift reproduced.

Judged by the cube: the shift skill worked when the cube moved towards the little finger, measured
by its pose, not when the controller's own error went to zero.
"""

import numpy as np
import pytest

from funnels.controller import Deformation, FunnelController, FunnelSkill, Status
from funnels.deformation import Normaliser
from funnels.demo import target_from_demonstration
from funnels.memory import FunnelMemory
from hand.demonstrator import Demonstration, demonstrate
from hand.scenes import CUBE, CubeScene, calibrate_hand, free_groups, free_motion_samples
from hand.sensors import nominal_ranges
from hand.spec import DEFAULT_HAND

SHIFT_ACTUATORS = ("thumb.tip", "thumb.scaffold.1", "thumb.scaffold.2", "thumb.scaffold.3",
                   "little.proximal", "little.distal")
RING = tuple(f"ring.strain.{k}" for k in ("proximal", "distal", "twist", "lateral"))


@pytest.fixture(scope="module")
def free(calibration_cache):
    return calibrate_hand(cache_dir=calibration_cache, show_progress=False)


def test_free_model_fits_held_out_free_motion_of_every_finger(free):
    rng = np.random.default_rng(11)
    for group in free_groups(DEFAULT_HAND)[:5]:  # the four fingers and the thumb tip
        # random jumps across the whole range need seconds to settle; the grid walk takes small steps
        points = [tuple(rng.uniform(0.05, 0.95, len(group.actuators))) for _ in range(8)]
        rows = [DEFAULT_HAND.sensors.index(s) for s in group.sensors]
        truth, predicted = [], []
        for a, s in free_motion_samples(DEFAULT_HAND, group.actuators, points, settle_s=4.0):
            truth.append(s[rows])
            predicted.append(free.predict(a)[rows])
        truth, predicted = np.array(truth), np.array(predicted)
        r2 = 1 - np.sum((truth - predicted) ** 2) / np.sum((truth - truth.mean(0)) ** 2)
        assert r2 >= 0.99, (group.actuators, r2)


@pytest.mark.xfail(strict=True, reason=(
    "known defect (issue 3, acceptance 5): the simulated hand does not reproduce the demonstrated shift. The "
    "controller reaches Δs states near the target with the cube moved the wrong way or rotated; see the issue note"))
def test_demonstrated_shift_is_reproduced_and_the_cube_moves_towards_the_little_finger(free):
    scene = CubeScene()
    held = scene.actuation()
    readings = demonstrate(scene, CUBE, Demonstration(translate_m=0.01, axis="x"))
    target = target_from_demonstration(readings, held, free)
    scene.close()
    ranges = nominal_ranges(DEFAULT_HAND, CubeScene().model)
    normaliser = Normaliser(-ranges / 2, ranges / 2)
    rows = [DEFAULT_HAND.sensors.index(d) for d in RING]
    skill = FunnelSkill("shift", RING, SHIFT_ACTUATORS, target[rows], threshold=0.008, max_ticks=300)
    scene = CubeScene()
    memory = FunnelMemory(scene.sensors, scene.actuators, normaliser)
    controller = FunnelController(scene, skill, Deformation(free, normaliser), memory)
    while controller.tick() is Status.RUNNING:
        scene.advance(0.2)
    assert controller.status is Status.SUCCESS, controller.reason
    assert controller.jacobians_used <= 5
    moved = scene.cube_pose().position_m - scene.start_pose.position_m
    assert moved[0] >= 0.005, moved
    assert moved[2] > -0.01  # never dropped
