"""Why a narrow cube is pinched higher and the pass folds the palm (issue 14, items 5 (b)-(d)); hand v2.3's study.

For cubes of 2.8, 2.9, 3.0, 3.3 and 3.6 cm (the narrow pinch: the thumb against the ring pad alone), it raises
the cube's start by 0 to 18 mm and, for each raise, runs `hand.open_loop`'s search and replay: the
smallest swing that shifts the cube 1 cm along +x under 15° of tilt and turn, then the pass to the
little finger with the palm bellows at 0 (no fold) and at `PASS_PALM` (the thumb easing its swing as
`hand.open_loop` does). Judged by the cube. One JSON line per case; deterministic.

    python scripts/narrow_pinch.py [--workers 2]
"""

from __future__ import annotations

from cases import print_cases

from hand.open_loop import PASS_PALM, find_shift, replay_shift_and_pass
from hand.scenes import pinch_raise_m

STUDIED = "v2.3"  # the hand this study chose the raises for (hand v3's own narrow pinch: hand/scenes.py)
WIDTHS_M = (0.028, 0.029, 0.030, 0.033, 0.036)
RAISES_M = (0.0, 0.006, 0.009, 0.010, 0.012, 0.015, 0.018)


def run(case: tuple[float, float]) -> dict[str, object]:
    width, raise_m = case
    offset = (0.0, 0.0, raise_m - pinch_raise_m(width, STUDIED))  # from where the operator now pinches it
    row: dict[str, object] = {"width_m": width, "raise_mm": round(raise_m * 1000, 1)}
    swing = find_shift(width, cube_offset_m=offset, hand=STUDIED)
    row["swing"] = swing
    if swing is None:
        return {**row, "shift": {"succeeded": False}}
    for palm in (0.0, PASS_PALM):
        result = replay_shift_and_pass(width, swing, cube_offset_m=offset, pass_palm=palm, hand=STUDIED)
        row["shift"] = result["shift"]
        row[f"pass_palm_{palm:g}"] = result["pass"]
    return row


def main() -> None:
    cases = [(w, r) for w in WIDTHS_M for r in RAISES_M]
    print_cases(run, cases, __doc__.splitlines()[0], width=False)


if __name__ == "__main__":
    main()
