"""A hand change measured before it is made: the thumb's base 18 mm nearer the wrist, the cube on the open palm.

Why: a 4.5 cm cube turning about the palm normal sweeps a 6.4 cm circle, and on this hand the palm
between the thumb (its base at y = -12 mm) and the finger roots (y = +50 mm) is shorter than that,
so a cube turned on the palm climbs the curled fingers (`scripts/spin_enclosed_palm.py`). In a copy
of the hand with the thumb mounted at y = -30 mm (`THUMB_BACK`), the cube is set on the palm at
y = +14 mm, clear of both, and the thumb tip curls over it. Two questions, judged by the cube:

- **a prescribed turn** (`hand.spin_probes.prescribed_turn`): does the grasp let it be turned to 90°
  flat, and keep it there once let go? With the thumb tip at 0.6 and at 0.9, the flex at 0; and, to
  compare, the hand as it is with the fingers flat and the cube at y = +30 mm (`CUBE_Y_HERE_M`, as far
  from the thumb as the palm allows; flat fingers lie flush with the palm, so the sweep passes over them).
- **which actuator turns it**: each of the thumb's swing and roll, both together, and the index,
  middle and ring fingers curling, ramped to 1.0 in five settings held 1 s each (`try_couple`).

The thumb tip there presses the cube's top edge, 17 mm from its centre, so the cube turns about the
thumb. A second copy (`LONG_TIP`, session 12) also gives the thumb tip 10 links instead of 6, so that
at 0.7 its pad pins the top face within 4 mm of the centre (the cube at y = +20 mm), and asks both
questions again, with the little finger, the palm bellows and the abduction bellows among the actuators.

One JSON line per case. `held` there means pinched between the thumb and a finger
(`hand.open_loop.CubeMotion`); a cube pinned between the thumb and the palm, as here, reads False:
its contacts say what holds it. Measured, not adopted: every grasp and figure of the hand would change.

    python scripts/spin_thumb_back.py [--workers 2]
"""

from __future__ import annotations

from cases import print_cases

from hand.scenes import INITIAL_GRASP, cube_start_position
from hand.spin_probes import STUDIED_HAND, Couple, prescribed_turn, try_couple

THUMB_BACK = STUDIED_HAND.with_thumb(back_m=0.018)  # its base at y = -30 mm instead of -12
CUBE_Y_M = 0.014  # the 6.4 cm sweep clears the thumb's column and the finger roots
OFFSET_M = (0.0, CUBE_Y_M - float(cube_start_position(0.045, "palm")[1]), 0.0)
CUBE_Y_HERE_M = 0.030
OFFSET_HERE_M = (0.0, CUBE_Y_HERE_M - float(cube_start_position(0.045, "palm")[1]), 0.0)
LONG_TIP = STUDIED_HAND.with_thumb(tip_links=10, back_m=0.018)
LONG_TIP_GRASP = {"thumb.tip": 0.7, "thumb.scaffold.1": 0.0}  # the pad on the top face, 1.6 and 3.2 mm from its centre
OFFSET_LONG_M = (0.0, 0.020 - float(cube_start_position(0.045, "palm")[1]), 0.0)


def ramp(*names: str) -> list[dict[str, float]]:
    return [{name: round(0.2 * k, 1) for name in names} for k in range(1, 6)]


PLANS = {
    "the swing": ramp("thumb.scaffold.2"),
    "the roll": ramp("thumb.scaffold.3"),
    "swing and roll together": ramp("thumb.scaffold.2", "thumb.scaffold.3"),
    "the index finger curls": ramp("index.proximal", "index.distal"),
    "the middle finger curls": ramp("middle.proximal", "middle.distal"),
    "the ring finger curls": ramp("ring.proximal", "ring.distal"),
}
LONG_TIP_PLANS = {**PLANS, "the little finger curls": ramp("little.proximal", "little.distal"),
                  "the palm bellows": ramp("palm"), "abduction.1": ramp("abduction.1"),
                  "abduction.3": ramp("abduction.3")}


def run(case: tuple[str, float | str]) -> dict[str, object]:
    kind, value = case
    if kind == "turn here":
        grasp = {"thumb.tip": float(value), "thumb.scaffold.1": 0.0}
        outcome = prescribed_turn(grasp="palm", initial_actuation=grasp, cube_offset_m=OFFSET_HERE_M)
        return {"case": f"the hand as it is, prescribed turn, thumb tip {value}", **outcome.as_dict()}
    if kind == "turn":
        grasp = {"thumb.tip": float(value), "thumb.scaffold.1": 0.0}
        outcome = prescribed_turn(spec=THUMB_BACK, grasp="palm", initial_actuation=grasp, cube_offset_m=OFFSET_M)
        return {"case": f"prescribed turn, thumb tip {value}", **outcome.as_dict()}
    if kind == "long tip turn":
        outcome = prescribed_turn(spec=LONG_TIP, grasp="palm", initial_actuation=LONG_TIP_GRASP,
                                  cube_offset_m=OFFSET_LONG_M)
        return {"case": "thumb back with a 10-link tip, prescribed turn, thumb tip 0.7", **outcome.as_dict()}
    long_tip = kind == "long tip plan"
    thumb = LONG_TIP_GRASP if long_tip else {"thumb.tip": 0.9, "thumb.scaffold.1": 0.0}
    vented = dict.fromkeys(INITIAL_GRASP, 0.0)  # the palm grasp with its fingers vented: only the thumb over the cube
    plan = (LONG_TIP_PLANS if long_tip else PLANS)[str(value)]
    couple = Couple(plan, {**vented, **thumb}, OFFSET_LONG_M if long_tip else OFFSET_M, grasp="palm")
    path = [{**setting, **m.as_dict()} for setting, m in try_couple(couple, spec=LONG_TIP if long_tip else THUMB_BACK)]
    return {"case": f"thumb back with a 10-link tip: {value}" if long_tip else str(value), "path": path}

def main() -> None:
    cases: list[tuple[str, float | str]] = [("turn", 0.6), ("turn", 0.9), ("turn here", 0.9),
                                            *(("plan", p) for p in PLANS), ("long tip turn", 0.7),
                                            *(("long tip plan", p) for p in LONG_TIP_PLANS)]
    print_cases(run, cases, __doc__.splitlines()[0], width=False)


if __name__ == "__main__":
    main()
