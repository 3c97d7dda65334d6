"""Issue 15's spin: is the wall the hand's actuators, or the grasp? An ideal couple answers it.

No actuator moves. A pure torque about the palm normal, through the cube's centre, is ramped up
over 3 s on the grasped cube, held 0.6 s, ramped down over 1 s, and the cube is measured a second
later (`hand.spin_probes.ideal_couple`). That is the couple the notes say a turn about the centre
needs, with none of the push that makes the thumb's turns pivots. If even it cannot leave the cube
turned 90°, no actuator of this grasp can, and the change needed is in the grasp or the hand.

It is run on the hand as it is and on copies that change one thing each (not the hand's settings):
rounded pads, the fingers' friction, the twist knots, the palm grasp, and the palm grasp enclosed by
the index and little fingers (the grasp the spin's proposal asks for, roughly). One JSON line per case.

    python scripts/spin_ideal_couple.py [--width 0.045] [--workers 2]
"""

from __future__ import annotations

from dataclasses import replace

from cases import print_cases

from hand.scenes import INITIAL_GRASP
from hand.spec import HandSpec
from hand.spin_probes import STUDIED_HAND, ideal_couple


def variant(pad_m: float = 0.0, finger_friction: float | None = None, twist: float | None = None) -> HandSpec:
    """The hand with rounded pads of `pad_m` (0: flat), another finger friction, another twist stiffness."""
    changes = {"pad_radius_m": pad_m} if pad_m else {}
    if twist is not None:
        changes["twist_stiffness_nm_per_rad"] = twist
    spec = STUDIED_HAND.with_soft_chains(**changes)
    if finger_friction is not None:
        spec = replace(spec, materials=replace(spec.materials, lateral_friction=finger_friction))
    return spec


CASES: list[tuple[str, float, dict[str, object]]] = [  # (label, couple N·m, variant and grasp)
    ("the hand, pinch", 0.05, {}),
    ("the hand, pinch", 0.1, {}),
    ("the hand, pinch", 0.2, {}),
    ("rounded pads 7 mm", 0.1, {"pad_m": 0.007}),
    ("rounded pads 7 mm", 0.2, {"pad_m": 0.007}),
    ("rounded pads 7 mm, finger friction 1.0", 0.1, {"pad_m": 0.007, "finger_friction": 1.0}),
    ("rounded pads 4 mm, finger friction 1.0", 0.1, {"pad_m": 0.004, "finger_friction": 1.0}),
    ("twist knots 0.48 (x4)", 0.1, {"twist": 0.48}),
    ("twist knots 0.03 (/4)", 0.1, {"twist": 0.03}),
    ("the hand, palm grasp", 0.1, {"grasp": "palm"}),
    ("the hand, palm grasp", 0.15, {"grasp": "palm"}),
    ("palm grasp enclosed: index and little curled, thumb tip 0.4", 0.1, {"grasp": "palm", "enclosed": True}),
    ("palm grasp enclosed: index and little curled, thumb tip 0.4", 0.15, {"grasp": "palm", "enclosed": True}),
]
# The proposal's grasp, roughly: the cube on the palm with a finger on each side and a lighter thumb.
ENCLOSED = {**INITIAL_GRASP, "index.proximal": 0.7, "index.distal": 0.7, "little.proximal": 0.7,
            "little.distal": 0.7, "thumb.tip": 0.4}


def run(case: tuple[str, float, dict[str, object]], width_m: float) -> dict[str, object]:
    label, torque, options = case
    grasp = str(options.get("grasp", "pinch"))
    spec = variant(**{k: v for k, v in options.items() if k not in ("grasp", "enclosed")})  # type: ignore[arg-type]
    grasp_actuation = ENCLOSED if options.get("enclosed") else None
    outcome = ideal_couple(torque, width_m, spec, grasp, initial_actuation=grasp_actuation)
    return {"case": label, "couple_nm": torque, **outcome.as_dict()}


def main() -> None:
    print_cases(run, CASES, __doc__.splitlines()[0])


if __name__ == "__main__":
    main()
