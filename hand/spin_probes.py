"""Item 5 (a), the spin: what can turn the pinched cube 90° about the palm normal? (issue 14; issue 15)

None of these is a skill, and none meets item 5 (a); they measure why (docs/experiments.md, "Spin"):
- **couples** (`COUPLES`, `try_couple`): the hand's own actuators, applied setting by setting;
- **the rate test and the snap** (`ramped_turn`, `snap_turn`): where the turn depends on the path;
- **an ideal couple** (`ideal_couple`): a pure torque on the cube, no actuator moving;
- **a prescribed turn** (`prescribed_turn`): the cube's yaw imposed, the contacts deciding the rest,
  with each finger's grip recorded (`hand.open_loop.grip`).
Each is judged by the cube (`hand.open_loop.motion`). They were measured on hand v2.3 (the default until
session 15), and each runs that hand and its pinch (`STUDIED`) unless it is given a copy of it (`spec`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from funnels.plant import PlantFault
from funnels.tree.rig import turn_figures_deg
from hand.open_loop import SWING, CubeMotion, grip, motion, ramp_to
from hand.scenes import CUBE, PLASTIC_DENSITY_KG_M3, CubeScene, CubeSceneConfig, grasp_actuation
from hand.spec import HANDS, HandSpec

STUDIED = "v2.3"  # the hand these studies were made on (docs/experiments.md, "Spin")
STUDIED_HAND = HANDS[STUDIED]

# --- item 5 (a): can any couple of this hand turn the pinched cube 90° about the palm normal? ---

SPIN_DEG, SPIN_TOLERANCE_DEG = 90.0, 10.0  # issue 14: 90° ± 10° counter-clockwise
SPIN_MAX_TILT_DEG, SPIN_MAX_DRIFT_M = 10.0, 0.01

# Each plan is a list of settings, applied one after another and each settled for `dwell_s`. They are
# the couples the sources suggest (notes/in-hand-rotation.md): the thumb's push alone turns the cube
# about the far pads; a stop on the cube's +x face (the little finger) or pads that give (the ring
# finger released) should turn that push into a turn about the centre; the abduction bellows move
# the finger side the other way.
SWING_RAMP = [{SWING: round(0.1 * k, 2)} for k in range(1, 9)]
LITTLE_CURLED = {"little.proximal": 0.9, "little.distal": 0.15}  # as the ring finger is curled in the pinch
OFFSET_PINCH = {"index.proximal": 0.9, "index.distal": 0.15, "ring.proximal": 0.0, "ring.distal": 0.0}


@dataclass(frozen=True)
class Couple:
    """Settings applied one after another from a grasp (the pinch unless said), which may differ from its own."""

    settings: list[dict[str, float]]
    grasp_extra: dict[str, float] | None = None  # inflated as well while the grasp forms
    cube_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    grasp: str = "pinch"


COUPLES: dict[str, Couple] = {
    "swing": Couple(SWING_RAMP),
    "swing and roll together": Couple([{SWING: round(0.1 * k, 2), "thumb.scaffold.3": round(0.1 * k, 2)}
                                       for k in range(1, 9)]),
    "little finger as a +x stop, then swing": Couple([LITTLE_CURLED, *SWING_RAMP]),
    "ring released, little finger as a stop, then swing": Couple([LITTLE_CURLED, {"ring.proximal": 0.6},
                                                                   *SWING_RAMP]),
    "little finger in the pinch, cube 10 mm towards it, then swing": Couple(SWING_RAMP, LITTLE_CURLED,
                                                                            (0.010, 0.0, 0.0)),
    "the same, the swing up to 0.5 and back to 0": Couple(
        [{SWING: v} for v in (0.1, 0.2, 0.3, 0.4, 0.5, 0.4, 0.3, 0.2, 0.1, 0.0)], LITTLE_CURLED, (0.010, 0.0, 0.0)),
    "ring pad towards -x (abduction.3), then swing": Couple([{"abduction.3": 0.5}, {"abduction.3": 1.0},
                                                             *SWING_RAMP]),
    "abduction bellows alone": Couple([{"abduction.1": 1.0}, {"abduction.1": 0.0, "abduction.2": 1.0},
                                       {"abduction.2": 0.0, "abduction.3": 1.0}]),
    # issue 14's other hint: the two fingers flexing by different amounts. The middle finger's column
    # leans in (towards -y) at the cube's -x side while the ring finger's leans out at its +x side.
    "middle and ring flexed differently (middle +0.1, ring -0.5)": Couple(
        [{"middle.proximal": round(0.9 + 0.02 * k, 3), "ring.proximal": round(0.9 - 0.1 * k, 3)} for k in range(1, 6)]),
    "the same, with the swing to 0.3": Couple(
        [{"middle.proximal": round(0.9 + 0.02 * k, 3), "ring.proximal": round(0.9 - 0.1 * k, 3),
          SWING: round(0.06 * k, 3)} for k in range(1, 6)]),
    # Session 12: a pinch whose squeeze is itself the couple. The thumb pad (x = -4 mm) pushes +y on the
    # cube's little-finger side while the index and middle pads push -y on its index side; the swing's
    # drag at the thumb turns it the same way.
    "offset pinch: index and middle against the thumb, the cube 18 mm towards the index, then swing": Couple(
        SWING_RAMP, OFFSET_PINCH, (-0.018, 0.0, 0.0)),
    "the same, the thumb flexed to 0.5 as well (a harder squeeze)": Couple(
        [{"thumb.scaffold.1": 0.5, **setting} for setting in SWING_RAMP], OFFSET_PINCH, (-0.018, 0.0, 0.0)),
}


def spun(m: CubeMotion) -> bool:
    """Item 5 (a), judged by the cube: turned 90° ± 10° counter-clockwise, untilted, in place, held."""
    drift = float(np.hypot(m.dx_m, m.dy_m))
    return (abs(m.yaw_deg - SPIN_DEG) <= SPIN_TOLERANCE_DEG and m.tilt_deg < SPIN_MAX_TILT_DEG
            and drift < SPIN_MAX_DRIFT_M and m.held)


def _grasped(width_m: float, inclination_deg: float = 0.0, grasp_extra: dict[str, float] | None = None,
             cube_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0), grasp: str = "pinch",
             cube_yaw_deg: float = 0.0, spec: HandSpec | None = None, hand: str = STUDIED) -> CubeScene:
    """The grasp for this width on `hand` (`hand.scenes.grasp_actuation`), with `grasp_extra` inflated as it forms.

    `spec` None: that hand's own; given, a copy of it (to measure a change)."""
    actuation = None if grasp_extra is None else {**grasp_actuation(grasp, width_m, hand), **grasp_extra}
    return CubeScene(CubeSceneConfig(grasp=grasp, cube_width_m=width_m, palm_inclination_deg=inclination_deg,
                                     initial_actuation=actuation, cube_offset_m=cube_offset_m,
                                     cube_yaw_deg=cube_yaw_deg, hand=hand), spec)


def try_couple(couple: Couple, width_m: float = 0.045, dwell_s: float = 1.0, inclination_deg: float = 0.0,
               spec: HandSpec | None = None, hand: str = STUDIED) -> list[tuple[dict[str, float], CubeMotion]]:
    """Apply each setting in turn from the couple's grasp (quasi-statically: settled `dwell_s`); the cube after each.

    `hand` is one of `hand.spec.HANDS`, in its own pinch; `spec` a copy of it, to measure a change before it is
    made (None: the hand itself)."""
    scene = _grasped(width_m, inclination_deg, couple.grasp_extra, couple.cube_offset_m, couple.grasp, spec=spec,
                     hand=hand)
    try:
        start, actuation = scene.cube_pose(), scene.actuation()
        path = []
        for setting in couple.settings:
            for name, value in setting.items():
                actuation[scene.actuators.index(name)] = value
            scene.command(actuation)
            scene.advance(dwell_s)
            path.append((setting, motion(scene, start)))
        return path
    finally:
        scene.close()


def ramped_turn(width_m: float, offset_m: float, step: float, grasp_extra: dict[str, float],
                swing: float = 0.7, hold_s: float = 1.0) -> CubeMotion:
    """The swing ramped by `step` a control period to `swing` from a pinch with `grasp_extra`, then held.

    The same end actuation reached at different rates: if the cube's turn is a function of the
    actuation (what a funnel needs), the rate does not matter.
    """
    scene = _grasped(width_m, grasp_extra=grasp_extra, cube_offset_m=(offset_m, 0.0, 0.0))
    try:
        start, actuation = scene.cube_pose(), scene.actuation()
        ramp_to(scene, actuation, SWING, swing, step)
        scene.advance(hold_s)
        return motion(scene, start)
    finally:
        scene.close()


SNAP_GRASP_EXTRA = {"little.proximal": 1.0, "little.distal": 0.3}  # the rate test's: the little finger curled hard
SNAP_OFFSET_M = 0.014  # where the rate test's turn does not depend on the rate
SNAP_SWING = 0.4
SNAP_FINISH = {"little.distal": 0.7, "thumb.tip": 0.2}  # the little finger presses the far corner on, the thumb gives


def snap_turn(width_m: float = 0.045, offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
              yaw_deg: float = 0.0) -> CubeMotion:
    """The best open-loop turn found on hand v2.3 (session 11), from a start moved by `offset_m` and `yaw_deg`.

    From the pinch with the little finger curled hard and the cube SNAP_OFFSET_M towards it, the swing
    rises to SNAP_SWING by 0.05 a control period: the cube snaps over the diagonal between 0.25 and
    0.35. Then the little finger curls on and the thumb tip gives (SNAP_FINISH), held 1.5 s. Judged by
    the cube; a dropped cube is an outcome (held False), not an error.
    """
    start_offset = (SNAP_OFFSET_M + offset_m[0], offset_m[1], offset_m[2])
    scene = _grasped(width_m, grasp_extra=SNAP_GRASP_EXTRA, cube_offset_m=start_offset, cube_yaw_deg=yaw_deg)
    try:
        start, actuation = scene.cube_pose(), scene.actuation()
        try:
            ramp_to(scene, actuation, SWING, SNAP_SWING, 0.05)
            scene.advance(0.6)
            for name, value in SNAP_FINISH.items():
                actuation[scene.actuators.index(name)] = value
            scene.command(actuation)
            scene.advance(1.5)
        except PlantFault:
            pass  # dropped: motion() below says so (held False)
        return motion(scene, start)
    finally:
        scene.close()


# --- what an ideal couple does: is the wall the hand's actuators, or the grasp itself? ---

def couple_on_cube(scene: CubeScene) -> Callable[[float, float], None]:
    """`apply(seconds, torque)`: step the scene that long with a pure torque about the palm normal on the cube.

    The torque acts through the cube's centre (a body's external torque), so it turns the cube and
    pushes it nowhere: the couple the notes say a turn about the centre needs. A dropped cube is an
    outcome here, not a fault, so the scene is stepped, not advanced.
    """
    _, palm = scene.palm_pose_world()
    normal = palm.apply([0.0, 0.0, 1.0])

    def apply(seconds: float, torque: float) -> None:
        for _ in range(max(1, round(seconds / scene.dt_s))):
            scene.twist_object(CUBE, normal * torque)
            scene.step()

    return apply


def turned_and_kept(m: CubeMotion) -> bool:
    """Issue 15's spin, judged with nothing turning the cube any more: 90° ± 15°, tilt under 15°, held."""
    return abs(m.yaw_deg - 90.0) <= 15.0 and m.tilt_deg < 15.0 and m.held


@dataclass(frozen=True)
class CoupleOutcome:
    """The cube under a pure torque about the palm normal through its centre (no actuator moves)."""

    peak_yaw_deg: float  # the furthest it turned while the couple rose
    held: CubeMotion  # with the full couple still applied
    released: CubeMotion  # a second after the couple fell back to zero

    @property
    def spun_and_kept(self) -> bool:
        """Issue 15's spin, judged once the couple is gone."""
        return turned_and_kept(self.released)

    def as_dict(self) -> dict[str, object]:
        return {"peak_yaw_deg": round(self.peak_yaw_deg, 1), "held": self.held.as_dict(),
                "released": self.released.as_dict(), "spun_and_kept": self.spun_and_kept}


def ideal_couple(torque_nm: float, width_m: float = 0.045, spec: HandSpec = STUDIED_HAND, grasp: str = "pinch",
                 rise_s: float = 3.0, hold_s: float = 0.6, release_s: float = 1.0,
                 initial_actuation: dict[str, float] | None = None) -> CoupleOutcome:
    """Apply a pure couple to the grasped cube: ramp it up over `rise_s`, hold, ramp it down, wait 1 s.

    The actuation stays at the grasp's, so this asks what the grasp lets a cube do, whatever
    actuator might one day make the couple: a couple is what the notes say a turn about the centre
    needs. A spin needs the cube at 90° and still there when the couple is gone. `initial_actuation`
    forms another grasp (None: the grasp's own).
    """
    scene = CubeScene(CubeSceneConfig(grasp=grasp, cube_width_m=width_m, initial_actuation=initial_actuation,
                                      hand=STUDIED), spec)
    try:
        start = scene.cube_pose()
        scene.command(scene.actuation())  # held throughout: no actuator moves
        apply = couple_on_cube(scene)
        peak, n_rise = 0.0, 10
        for k in range(1, n_rise + 1):
            apply(rise_s / n_rise, torque_nm * k / n_rise)
            peak = max(peak, motion(scene, start).yaw_deg)
        apply(hold_s, torque_nm)
        held = motion(scene, start)
        n_release = max(1, round(release_s / scene.dt_s))
        for k in range(n_release):
            apply(scene.dt_s, torque_nm * (1.0 - (k + 1) / n_release))
        apply(1.0, 0.0)  # stepped, not advanced: a dropped cube is an outcome here, not a fault
        return CoupleOutcome(peak, held, motion(scene, start))
    finally:
        scene.close()


# --- a prescribed turn: what the grasp does to the cube when its yaw is imposed ---

TURN_SERVO_NM_PER_RAD = 2.0  # stiff: 0.1 N·m of the grasp's resistance costs 3° of lag
TURN_SERVO_CAP_NM = 0.6  # six times the couple that carried the pinched cube past the diagonal (ideal_couple)


@dataclass(frozen=True)
class PrescribedTurn:
    """The cube with its yaw imposed: its pose at each target, held there, and after it was let go."""

    at: dict[float, CubeMotion]  # target yaw (deg) → the cube, servo still on
    peak_torque_nm: float  # the most the servo had to apply: what the grasp resisted
    released: CubeMotion  # a second after the servo let go at the last target
    grips: dict[float, dict[str, dict[str, object]]] = field(default_factory=dict)  # target → `grip` there

    def as_dict(self) -> dict[str, object]:
        return {"at": {f"{t:g}": {**m.as_dict(), "grip": self.grips.get(t, {})} for t, m in self.at.items()},
                "peak_torque_nm": round(self.peak_torque_nm, 3), "released": self.released.as_dict(),
                "spun_and_kept": self.spun_and_kept}

    @property
    def spun_and_kept(self) -> bool:
        """Issue 15's spin, judged a second after the servo let go."""
        return turned_and_kept(self.released)


def prescribed_turn(targets_deg: tuple[float, ...] = (45.0, 90.0), width_m: float = 0.045,
                    spec: HandSpec = STUDIED_HAND, grasp: str = "pinch", turn_s: float = 2.0,
                    hold_s: float = 0.5, initial_actuation: dict[str, float] | None = None,
                    cube_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> PrescribedTurn:
    """Turn the grasped cube about the palm normal by a stiff yaw servo; leave its other axes to the grasp.

    `ideal_couple` asks how far a given torque turns the cube. This asks the converse: if the cube's
    yaw is made to follow a ramp (to each target in `turn_s`, held `hold_s`), what do the contacts do
    with its tilt and centre, and does the grasp still hold it? The servo applies a torque about the
    palm normal through the cube's centre only, capped at TURN_SERVO_CAP_NM, and critically damped for
    the cube's own inertia. No actuator moves. A grasp in which a spin can be learnt must let the
    cube be turned this way to 90° and stay flat and held. `initial_actuation` forms another grasp,
    `cube_offset_m` starts the cube elsewhere in it.
    """
    scene = CubeScene(CubeSceneConfig(grasp=grasp, cube_width_m=width_m, initial_actuation=initial_actuation,
                                      cube_offset_m=cube_offset_m, hand=STUDIED), spec)
    try:
        start = scene.cube_pose()
        _, palm = scene.palm_pose_world()
        body, normal = scene.objects[CUBE], palm.apply([0.0, 0.0, 1.0])
        scene.command(scene.actuation())  # held throughout: no actuator moves
        apply = couple_on_cube(scene)
        mass = PLASTIC_DENSITY_KG_M3 * width_m**3
        damping = 2.0 * np.sqrt(TURN_SERVO_NM_PER_RAD * mass * width_m**2 / 6.0)  # critical, for a cube's inertia
        peak, at, grips, yaw = 0.0, {}, {}, 0.0
        for target in targets_deg:
            ramp, hold = round(turn_s / scene.dt_s), round(hold_s / scene.dt_s)
            for k in range(ramp + hold):
                aim = yaw + (target - yaw) * min(1.0, (k + 1) / ramp)
                rate = float(np.array(scene.client.getBaseVelocity(body)[1]) @ normal)
                now_deg = turn_figures_deg(start.rotation, scene.cube_pose().rotation)[0]  # no contact query a step
                torque = float(np.clip(TURN_SERVO_NM_PER_RAD * np.radians(aim - now_deg) - damping * rate,
                                       -TURN_SERVO_CAP_NM, TURN_SERVO_CAP_NM))
                peak = max(peak, abs(torque))
                apply(scene.dt_s, torque)
            at[target], grips[target], yaw = motion(scene, start), grip(scene), target
        apply(1.0, 0.0)
        return PrescribedTurn(at, peak, motion(scene, start), grips)
    finally:
        scene.close()
