"""Item 5 (a) on hand v4: search and replay the open-loop 90° turn of the pinched cube (`hand.spin`).

    python scripts/spin_side_bend.py [--workers 2]                   # the grid at 4.5 cm; the best last
    python scripts/spin_side_bend.py --replay [--widths 0.04 0.045 0.05] [--inclinations 0 30]

The search prints one JSON line per path of `hand.spin.candidates()` (side chambers, swing, ramp) and of
`hand.spin.refinements()` about the best of those, each judged by the cube a `hold_s` after the ramp with the
actuation held, then the best as its last line. `--replay` runs
the kept path `hand.spin.V4_SPIN` at each width and inclination given instead.
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor

from hand.spin import V4_SPIN, SpinOutcome, SpinPath, best, candidates, refinements, replay_spin


def _search(path: SpinPath) -> SpinOutcome:
    return replay_spin(path)


def _replay(case: tuple[float, float]) -> SpinOutcome:
    width, inclination = case
    return replay_spin(V4_SPIN, width, inclination_deg=inclination)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--replay", action="store_true", help="replay hand.spin.V4_SPIN instead of searching")
    parser.add_argument("--widths", type=float, nargs="+", default=[0.045], help="--replay: cube widths, m")
    parser.add_argument("--inclinations", type=float, nargs="+", default=[0.0], help="--replay: palm, degrees")
    args = parser.parse_args()
    with ProcessPoolExecutor(args.workers) as pool:
        if args.replay:
            cases = [(w, i) for w in args.widths for i in args.inclinations]
            for (_width, inclination), outcome in zip(cases, pool.map(_replay, cases), strict=True):
                print(json.dumps({**outcome.as_dict(), "inclination_deg": inclination}))
            return
        outcomes = list(pool.map(_search, candidates()))
        outcomes += list(pool.map(_search, refinements(best(outcomes).path)))
    for outcome in outcomes:
        print(json.dumps(outcome.as_dict()))
    found = best(outcomes)
    turned = sum(o.turned for o in outcomes)
    print(json.dumps({"best": found.as_dict(), "turned": turned, "paths": len(outcomes)}))


if __name__ == "__main__":
    main()
