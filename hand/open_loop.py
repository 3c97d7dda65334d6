"""Open-loop paths that show what the plant can do before any feedback, judged by the cube, never by a sensor.

- **shift** (`find_shift`): from the pinch grasp, ramp the thumb's swing (0.03 a control period) until the cube
  has moved at least 1 cm along +x (towards the little finger) with its tilt and its turn under 15° and still
  held (a last step that overshoots the tilt is taken again by half).
- **pass** (`replay_shift_and_pass`, each hand's `HandVariant.little_pass`): the found swing replayed in a new
  scene and held, then the palm folds a little (the palm bellows brings the little finger in towards the
  thumb, as on the RH3), the little finger curls, the ring finger deflates (the paper's gait) and the thumb
  eases its swing: the cube must end on the little finger, off the ring finger, still held by the thumb.

These are not the skills: they show that the funnels have something to learn. `hand/spin.py` holds the turn
found on hand v4. All judge the cube with `motion`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from funnels.geometry import turn_figures_deg
from funnels.plant import PlantFault
from hand.scenes import CUBE, CubeScene, CubeSceneConfig
from hand.simulation import Pose
from hand.spec import DEFAULT_HAND_NAME, HANDS

PERIOD_S = 0.2
SWING = "thumb.scaffold.2"
ROLL = "thumb.scaffold.3"
SWING_STEP = 0.03  # a control period's step, as the shift funnel's largest
SHIFT_M = 0.01  # at least 1 cm towards the little finger
MAX_TILT_DEG = 15.0
MAX_SHIFT_YAW_DEG = 15.0  # a shift translates: a cube turning over as it goes is not one (2.8 cm at swing 0.51: +54°)
MAX_DROP_M = 0.01
@dataclass(frozen=True)
class CubeMotion:
    """How the cube moved from the grasp's pose, in the palm frame, and what holds it."""

    dx_m: float
    dy_m: float
    dz_m: float
    yaw_deg: float
    tilt_deg: float
    contacts_n: dict[str, float]

    @property
    def held(self) -> bool:
        """Pinched: the thumb against at least one finger, and not dropped."""
        fingers = set(self.contacts_n) - {"thumb", "palm"}
        return "thumb" in self.contacts_n and bool(fingers) and self.dz_m > -MAX_DROP_M

    def as_dict(self) -> dict[str, object]:
        return {"dx_mm": round(self.dx_m * 1000, 1), "dy_mm": round(self.dy_m * 1000, 1),
                "dz_mm": round(self.dz_m * 1000, 1), "yaw_deg": round(self.yaw_deg, 1),
                "tilt_deg": round(self.tilt_deg, 1), "held": self.held,
                "contacts_n": {k: round(v, 2) for k, v in sorted(self.contacts_n.items())}}


def motion(scene: CubeScene, start: Pose) -> CubeMotion:
    """As the run report's `object_delta` measures it."""
    end = scene.cube_pose()
    dx, dy, dz = (float(v) for v in end.position_m - start.position_m)
    return CubeMotion(dx, dy, dz, *turn_figures_deg(start.rotation, end.rotation), scene.contacts(CUBE))



def ramp_to(scene: CubeScene, actuation: np.ndarray, name: str, target: float, step: float) -> None:
    """Move one actuator to `target` by at most `step` a control period, as a controller would."""
    i = scene.actuators.index(name)
    while abs(actuation[i] - target) > 1e-9:
        actuation[i] += float(np.clip(target - actuation[i], -step, step))
        scene.command(actuation)
        scene.advance(PERIOD_S)


def _shifted(motion_: CubeMotion) -> bool:
    return (motion_.dx_m >= SHIFT_M and motion_.tilt_deg < MAX_TILT_DEG and abs(motion_.yaw_deg) < MAX_SHIFT_YAW_DEG
            and motion_.held)


def find_shift(width_m: float, inclination_deg: float = 0.0, max_swing: float = 0.6,
               cube_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0), roll: float = 0.0,
               hand: str = DEFAULT_HAND_NAME) -> float | None:
    """The smallest swing (a multiple of the step, or of half a step) that shifts the cube 1 cm, or None.

    A narrow cube tilts about 1.3° per millimetre as it shifts, so the window between 1 cm and the
    judge's tilt can be narrower than one step moves it (1.2-1.5 mm): a step that passes 1 cm but tips
    the cube over the judge is taken again by half (a 3.25 cm cube: +10.0 mm at 13.8°, just short,
    then +11.1 mm at 15.8°). `cube_offset_m` moves the cube's start from where the operator pinches it
    (to measure that choice). `roll` turns the thumb about its own axis first (`ROLL`, 0: not at all).
    `hand` is one of `hand.spec.HANDS`, in its own pinch.
    """
    scene = CubeScene(CubeSceneConfig(grasp="pinch", cube_width_m=width_m, palm_inclination_deg=inclination_deg,
                                      cube_offset_m=cube_offset_m, hand=hand))
    try:
        start, actuation = scene.cube_pose(), scene.actuation()  # the grasp's
        ramp_to(scene, actuation, ROLL, roll, SWING_STEP)
        i = scene.actuators.index(SWING)
        while actuation[i] + SWING_STEP <= max_swing + 1e-9:
            before, swing_before = scene.snapshot(), float(actuation[i])
            try:
                ramp_to(scene, actuation, SWING, swing_before + SWING_STEP, SWING_STEP)
                now = motion(scene, start)
                if _shifted(now):
                    return round(float(actuation[i]), 4)
                if not now.held:
                    return None
                if now.dx_m >= SHIFT_M:  # past 1 cm in one step, but tipped or turned beyond the judge
                    scene.restore(before)
                    actuation[i] = swing_before
                    ramp_to(scene, actuation, SWING, swing_before + SWING_STEP / 2, SWING_STEP)
                    return round(float(actuation[i]), 4) if _shifted(motion(scene, start)) else None
            except PlantFault:  # dropped before it shifted
                return None
            finally:
                scene.forget(before)
        return None
    finally:
        scene.close()



def replay_shift_and_pass(width_m: float, swing: float, inclination_deg: float = 0.0, hold_s: float = 1.0,
                          cube_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
                          pass_palm: float | None = None, pass_swing_ease: float | None = None,
                          roll: float = 0.0, hand: str = DEFAULT_HAND_NAME) -> dict[str, object]:
    """The found swing (after the found roll) from a new grasp, held; then the pass to the little finger.
    Judged by the cube.

    The pass is the hand's (`HandVariant.little_pass`): the palm folds to `pass_palm`, the little finger curls,
    the ring finger deflates (the gait), and the thumb eases its swing to `pass_swing_ease` of the shift's.
    `pass_palm` and `pass_swing_ease` None: the hand's.
    """
    way = HANDS[hand].little_pass
    pass_palm = way.palm if pass_palm is None else pass_palm
    pass_swing_ease = way.swing_ease if pass_swing_ease is None else pass_swing_ease
    scene = CubeScene(CubeSceneConfig(grasp="pinch", cube_width_m=width_m, palm_inclination_deg=inclination_deg,
                                      cube_offset_m=cube_offset_m, hand=hand))
    try:
        start, actuation = scene.cube_pose(), scene.actuation()  # the grasp's
        ramp_to(scene, actuation, ROLL, roll, SWING_STEP)
        ramp_to(scene, actuation, SWING, swing, SWING_STEP)
        scene.advance(hold_s)
        shift = motion(scene, start)
        out: dict[str, object] = {"shift": {**shift.as_dict(), "succeeded": _shifted(shift)}}
        little = way.little
        try:
            ramp_to(scene, actuation, "palm", pass_palm, 0.1)
            ramp_to(scene, actuation, "little.proximal", little[0], 0.1)
            ramp_to(scene, actuation, "little.distal", little[1], 0.1)
            ramp_to(scene, actuation, "ring.distal", 0.0, 0.1)  # the gait: deflate both ring chambers
            ramp_to(scene, actuation, "ring.proximal", 0.0, 0.1)
            ramp_to(scene, actuation, SWING, swing * pass_swing_ease, SWING_STEP)  # the little finger holds it now
            scene.advance(2.0)
        except PlantFault as fault:  # dropped: an outcome of the pass, not an error of the search
            out["pass"] = {"succeeded": False, "lost": str(fault)}
            return out
        passed = motion(scene, start)
        on_little = "little" in passed.contacts_n and "ring" not in passed.contacts_n
        out["pass"] = {**passed.as_dict(), "succeeded": on_little and passed.held and passed.tilt_deg < MAX_TILT_DEG}
        return out
    finally:
        scene.close()
