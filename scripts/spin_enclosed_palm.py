"""Issue 15's proposal, measured before it is built: the cube on the palm, every finger curled round it.

The spin's proposal asks for a grasp in which the palm carries the cube and the fingers enclose it,
so that the palm, not the pads' twist, takes the tilt. This script forms the nearest grasp this
hand has (the palm grasp with all four fingers fully curled and a lighter thumb, `CURLED`) and asks
three things of it, each judged by the cube (`hand.open_loop`):

- **the swing**: the thumb's swing set to 0.2 … 1.0, each setting held 1 s (`try_couple`);
- **a prescribed turn** to 45° and 90° by a stiff servo on the cube's yaw (`prescribed_turn`);
- **an ideal couple** of 0.1, 0.2 and 0.3 N·m about the palm normal (`ideal_couple`).

One JSON line each. Measured, not built: no funnel uses this grasp.

    python scripts/spin_enclosed_palm.py [--workers 2]
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor

from hand.open_loop import SWING, Couple, ideal_couple, prescribed_turn, try_couple
from hand.scenes import INITIAL_GRASP

CURLED = {**{f"{finger}.{chamber}": 1.0 for finger in ("index", "middle", "ring", "little")
             for chamber in ("proximal", "distal")}, "thumb.tip": 0.4}  # on top of the palm grasp


def run(case: tuple[str, float]) -> dict[str, object]:
    kind, value = case
    if kind == "swing":
        path = try_couple(Couple([{SWING: round(0.2 * k, 1)} for k in range(1, 6)], CURLED, grasp="palm"))
        return {"case": "the swing", "path": [{"swing": s[SWING], **m.as_dict()} for s, m in path]}
    if kind == "turn":
        return {"case": "prescribed turn", **prescribed_turn(grasp="palm",
                                                             initial_actuation={**INITIAL_GRASP, **CURLED}).as_dict()}
    outcome = ideal_couple(value, grasp="palm", initial_actuation={**INITIAL_GRASP, **CURLED})
    return {"case": "ideal couple", "couple_nm": value, **outcome.as_dict()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    cases = [("swing", 0.0), ("turn", 0.0), ("couple", 0.1), ("couple", 0.2), ("couple", 0.3)]
    with ProcessPoolExecutor(args.workers) as pool:
        for row in pool.map(run, cases):
            print(json.dumps(row))


if __name__ == "__main__":
    main()
