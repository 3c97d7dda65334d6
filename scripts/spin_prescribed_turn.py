"""Issue 15's spin: if the cube's yaw is imposed, what does the pinch do with the rest of its pose?

`scripts/spin_ideal_couple.py` applies a torque and asks how far the cube turns. This script
imposes the turn instead (`hand.spin_probes.prescribed_turn`): a stiff servo on the cube's yaw about
the palm normal ramps it to 45° and then to 90°, with no actuator moving, and the contacts decide
its tilt and centre. It separates what the grasp allows from what any actuator could produce.

It is run on the hand as it is and on copies that change the fingers' passive knots, the axes that
let a pad stuck to the cube follow it sideways: the twist knot (about the finger's own axis, so it
also turns a curled pad's face about the pinch axis) and the lateral knot (about the palm normal).
One JSON line per case.

    python scripts/spin_prescribed_turn.py [--width 0.045] [--workers 2]
"""

from __future__ import annotations

from cases import print_cases

from hand.spec import HandSpec
from hand.spin_probes import STUDIED_HAND, prescribed_turn

CASES: list[tuple[str, float | None, float | None, str]] = [  # (label, twist, lateral N·m/rad, grasp)
    ("the hand (twist 0.12, lateral 0.30), pinch", None, None, "pinch"),
    ("twist 0.06 (v2.2)", 0.06, None, "pinch"),
    ("twist 0.25", 0.25, None, "pinch"),
    ("twist 1.0", 1.0, None, "pinch"),
    ("twist 1.0, lateral 0.10", 1.0, 0.10, "pinch"),
    ("the hand, palm grasp", None, None, "palm"),
]


def knots(twist: float | None, lateral: float | None) -> HandSpec:
    """The hand with every finger's and the thumb tip's passive knots changed (None: as they are)."""
    changes = {"twist_stiffness_nm_per_rad": twist, "lateral_stiffness_nm_per_rad": lateral}
    return STUDIED_HAND.with_soft_chains(**{k: v for k, v in changes.items() if v is not None})


def run(case: tuple[str, float | None, float | None, str], width_m: float) -> dict[str, object]:
    label, twist, lateral, grasp = case
    return {"case": label, **prescribed_turn(width_m=width_m, spec=knots(twist, lateral), grasp=grasp).as_dict()}


def main() -> None:
    print_cases(run, CASES, __doc__.splitlines()[0])


if __name__ == "__main__":
    main()
