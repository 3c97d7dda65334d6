"""Issue 14, item 5 (b)-(d): open-loop shift and pass paths, found and replayed, judged by the cube.

For each width (default: the paper's 2.8, 4.5 and 6.0 cm) it searches the thumb's swing that shifts
the pinched cube 1 cm towards the little finger (`hand/open_loop.py` says how), replays it in a
new scene, then passes the cube to the little finger by deflating the ring finger. One JSON line
per width; deterministic.

    python scripts/open_loop_paths.py [--widths 0.028 0.045 0.06] [--inclination 0]
"""

from __future__ import annotations

import argparse
import json

from hand.open_loop import find_shift, replay_shift_and_pass


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--widths", type=float, nargs="+", default=[0.028, 0.045, 0.06])
    parser.add_argument("--inclination", type=float, default=0.0, help="palm inclination, degrees")
    args = parser.parse_args()
    for width in args.widths:
        swing = find_shift(width, args.inclination)
        row: dict[str, object] = {"width_m": width, "inclination_deg": args.inclination, "swing": swing}
        if swing is None:
            row["shift"] = {"succeeded": False, "reason": "no swing up to 0.6 shifted it 1 cm, held and flat"}
        else:
            row.update(replay_shift_and_pass(width, swing, args.inclination))
        print(json.dumps(row))


if __name__ == "__main__":
    main()
