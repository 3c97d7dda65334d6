"""Open-loop paths that show what the plant can do before any feedback (issue 14, item 5).

Each path is found by a deterministic search and judged by the cube, never by a sensor:
- **shift**: from the pinch grasp, ramp the thumb's swing (0.03 a control period) until the cube
  has moved at least 1 cm along +x (towards the little finger) with its tilt and its turn under 15°
  and still held (a last step that overshoots the tilt is taken again by half); if no swing does, the
  thumb is rolled a little first (ROLL_ASSISTS) and the swing searched again. Then the found path is
  replayed in a new scene and held for a second, and judged again.
- **pass** (each hand's, `PASSES`): from the shifted cube, fold the palm a little (the palm bellows,
  which brings the little finger in towards the thumb, as on the RH3), curl the little finger (on
  v2.3 as the ring finger is curled in the pinch), deflate the ring finger (the paper's gait), then
  ease the swing: the cube must end on the little finger, off the ring finger, still held by the
  thumb, not dropped.

These are not the skills: they show that the funnels have something to learn.
`python scripts/open_loop_paths.py` runs them for the paper's widths and prints one JSON line each.
Item 5 (a), the turn, is not found on this hand's actuators: `hand/spin_probes.py` holds what was tried, and
`hand/spin.py` the path found on hand v4, whose side chambers it needs. All judge the cube
with `motion` and read its grip with `grip`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from funnels.plant import PlantFault
from funnels.tree.rig import turn_figures_deg
from hand.scenes import CUBE, CubeScene, CubeSceneConfig
from hand.simulation import Pose
from hand.spec import DEFAULT_HAND_NAME

PERIOD_S = 0.2
SWING = "thumb.scaffold.2"
ROLL = "thumb.scaffold.3"
ROLL_ASSISTS = (0.0, 0.05, 0.1)  # the thumb's roll before the swing, tried in turn (`find_shift_path`)
SWING_STEP = 0.03  # a control period's step, as the shift funnel's largest
SHIFT_M = 0.01  # issue 14: at least 1 cm towards the little finger
MAX_TILT_DEG = 15.0
MAX_SHIFT_YAW_DEG = 15.0  # a shift translates: a cube turning over as it goes is not one (2.8 cm at swing 0.51: +54°)
MAX_DROP_M = 0.01
# Without the fold a narrow cube shifted 1 cm only just reaches the little finger's pad, and it tips over
# as the ring finger lets go: of the 32 narrow cases that `scripts/narrow_pinch.py` shifts, 3 pass with
# the palm flat and all 32 with it folded (session 11, the swing held: 3 of 15 and 12 of 15). Wide cubes
# pass either way.
PASS_PALM = 0.3
# Once the little finger has the cube, the thumb eases its swing to this fraction of the shift's. The
# swing's push is what tilts the pinched cube as it shifts (10-14°), and the pass adds 1-4° to that:
# with the swing held, six two-pad-pinched cubes between 3.8 and 4.05 cm ended tilted 15.2-17.1°, over
# the judge. Eased to half, all 45 widths of docs/hand.md from 2.8 to 6.0 cm end tilted 5.3-12.9°, still
# held by the thumb and the little finger (`scripts/open_loop_paths.py`; 0.7 of the swing: 6.3-15.0°, a probe).
PASS_SWING_EASE = 0.5


@dataclass(frozen=True)
class Pass:
    """How one hand passes the shifted cube to the little finger: the palm bellows' fold, the little finger's curl
    (None: as the ring finger is curled in the pinch) and the swing kept, as a fraction of the shift's."""

    palm: float = PASS_PALM
    little: tuple[float, float] | None = None  # (proximal, distal)
    swing_ease: float = PASS_SWING_EASE


# Hand v3 (session 15): in session 14's v3 pinch the thumb pushed 0.6-0.7 N on a 2.8 cm cube, and as the palm
# folded for v2.3's pass it came onto the cube's top face (21.5 mm above its centre, `grip`); none of 48 passes
# (the fold, the little finger's curl, the ring's deflation rate and the ease; probes, not kept) left the cube
# on the little finger: 45 tipped it 41-125°, 3 let it fall onto the palm. v3's pass was found with its narrow
# pinch (`hand.scenes.V3_NARROW_PINCH_GRASP`): the palm folded further, the little finger curled less, the swing
# eased less; it passes every width from 2.8 to 6.0 cm tried.
PASSES = {"v2.3": Pass(), "v3": Pass(palm=0.52, little=(0.683, 0.054), swing_ease=0.78)}
# v4 is v3 with side chambers, vented here. Since those are smaller (session 19), v3's pass tips v4's 2.8 cm cube 40.5°
# (the vented chambers stiffen the middle and ring fingers sideways, by less than before). Of 29 random passes (palm
# 0.3-0.7, little 0.5-0.95 / 0-0.2, swing kept 0.4-1.0; docs/experiments.md), 19 pass the 2.8, 4.5 and 6.0 cm cubes;
# this one tilts them least (2.9°, 4.6°, 3.6°).
PASSES["v4"] = Pass(palm=0.322, little=(0.673, 0.082), swing_ease=0.43)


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


def grip(scene: CubeScene) -> dict[str, dict[str, object]]:
    """How each finger group holds the cube, in the palm frame: its normal force, where it pushes
    (force-weighted, from the cube's centre) and the friction it applies to the cube.

    A contact below the centre whose friction pushes up, and one above it whose friction pulls down,
    tip the cube: this is how the prescribed turn's tilt is read contact by contact.
    """
    client, body = scene.client, scene.objects[CUBE]
    _, palm = scene.palm_pose_world()
    centre = np.array(client.getBasePositionAndOrientation(body)[0])
    sums: dict[str, list] = {}  # group → [normal force, force-weighted point, friction]
    x = scene.world_scale  # PyBullet's lengths and forces are x times the hand's
    for point in client.getContactPoints(bodyA=body, bodyB=scene.hand):
        total = sums.setdefault(scene.link_group[point[4]], [0.0, np.zeros(3), np.zeros(3)])
        total[0] += point[9] / x
        total[1] += point[9] / x * (np.array(point[5]) - centre) / x
        total[2] += (point[10] * np.array(point[11]) + point[12] * np.array(point[13])) / x  # on the cube (body A)
    out = {}
    for group, (normal_n, moment, friction) in sorted(sums.items()):
        at = moment / normal_n if normal_n > 0 else moment
        out[group] = {"n": round(normal_n, 2),
                      "at_mm": [round(float(v) * 1000, 1) for v in palm.inv().apply(at)],
                      "friction_n": [round(float(v), 2) for v in palm.inv().apply(friction)]}
    return out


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


def find_shift_path(width_m: float, inclination_deg: float = 0.0,
                    hand: str = DEFAULT_HAND_NAME) -> tuple[float, float] | None:
    """(swing, roll): the swing alone if it shifts the cube (`find_shift`), else with the thumb rolled first.

    The swing's push tips a narrow cube about 1.3° a millimetre; rolled a little first, the thumb tips it
    less for the same shift (3.25 cm: 14.7° at +10.6 mm with no roll, 11.9° at +8.9 mm at 0.05), and a
    2.8 cm cube at 270°, which no swing alone shifts 1 cm under 15° of tilt, shifts at 0.05
    (`python scripts/open_loop_paths.py --inclination 270`). Every path the swing alone finds is kept.
    """
    for roll in ROLL_ASSISTS:
        swing = find_shift(width_m, inclination_deg, roll=roll, hand=hand)
        if swing is not None:
            return swing, roll
    return None


def replay_shift_and_pass(width_m: float, swing: float, inclination_deg: float = 0.0, hold_s: float = 1.0,
                          cube_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
                          pass_palm: float | None = None, pass_swing_ease: float | None = None,
                          roll: float = 0.0, hand: str = DEFAULT_HAND_NAME) -> dict[str, object]:
    """The found swing (after the found roll) from a new grasp, held; then the pass to the little finger.
    Judged by the cube.

    The pass is the hand's (`PASSES`): the palm folds to `pass_palm`, the little finger curls (as the ring
    finger is curled, unless the hand's pass says how far), the ring finger deflates (the gait), and the thumb
    eases its swing to `pass_swing_ease` of the shift's. `pass_palm` and `pass_swing_ease` None: the hand's.
    """
    way = PASSES[hand]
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
        ring = tuple(float(actuation[scene.actuators.index(n)]) for n in ("ring.proximal", "ring.distal"))
        little = ring if way.little is None else way.little  # by default curled as the ring finger is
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
