"""Issue 14, item 5 (b)-(d): open-loop shift and pass paths, found and replayed, judged by the cube.

For each width (default: the paper's 2.8, 4.5 and 6.0 cm) it searches the thumb's swing that shifts
the pinched cube 1 cm towards the little finger, after a little roll if the swing alone does not
(`hand/open_loop.py` says how; the row's `roll`), replays it in a
new scene, then passes the cube to the little finger by deflating the ring finger, the thumb easing
its swing to `--pass-swing-ease` of the shift's once the little finger has it (1: held; the hand's pass by
default, `hand.open_loop.PASSES`). One JSON
line per width, in order; deterministic.

    python scripts/open_loop_paths.py [--widths 0.028 0.045 0.06] [--inclination 0] [--pass-swing-ease 0.5]
        [--hand v3] [--workers 2]
"""

from __future__ import annotations

import argparse
from functools import partial

from cases import print_rows

from hand.open_loop import PASS_SWING_EASE, ROLL_ASSISTS, find_shift_path, replay_shift_and_pass
from hand.spec import DEFAULT_HAND_NAME, HANDS


def path(width: float, inclination: float, ease: float | None, hand: str = DEFAULT_HAND_NAME) -> dict[str, object]:
    found = find_shift_path(width, inclination, hand)
    swing, roll = found if found else (None, None)
    row: dict[str, object] = {"width_m": width, "inclination_deg": inclination, "hand": hand, "swing": swing,
                              "roll": roll}
    if found is None:
        row["shift"] = {"succeeded": False, "reason": "no swing up to 0.6 shifted it 1 cm, held and flat, "
                                                      f"after any of the rolls {list(ROLL_ASSISTS)}"}
    else:
        row.update(replay_shift_and_pass(width, swing, inclination, pass_swing_ease=ease, roll=roll, hand=hand))
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--widths", type=float, nargs="+", default=[0.028, 0.045, 0.06])
    parser.add_argument("--inclination", type=float, default=0.0, help="palm inclination, degrees")
    parser.add_argument("--pass-swing-ease", type=float, default=None,
                        help="the swing after the pass, as a fraction of the shift's (1: held; default: the hand's, "
                             f"{PASS_SWING_EASE} on v2.3)")
    parser.add_argument("--hand", choices=sorted(HANDS), default=DEFAULT_HAND_NAME,
                        help="the simulated hand (hand.spec.HANDS)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    print_rows(partial(path, inclination=args.inclination, ease=args.pass_swing_ease, hand=args.hand), args.widths,
               args.workers)


if __name__ == "__main__":
    main()
