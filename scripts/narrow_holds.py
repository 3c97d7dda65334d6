"""Does the narrow pinch hold, raised? 10 s holds of narrow cubes at every 15° of inclination (hand v2.3's).

`hand.scenes` pinches a cube under 3.8 cm between the thumb and the ring pad alone, higher than a wide
one (12 mm under 3.1 cm, 9 mm above: `pinch_raise_m`), so that the swing can shift it
(`scripts/narrow_pinch.py`). Raised too far, the pinch no longer holds it, and a cube too wide for the
narrow pinch would lean on the middle finger, which stands back. This script holds 2.8 to 3.75 cm cubes
(every 0.5 mm) at 0-345° in steps of 15°, and docs/hand.md's four held-out cases, for 10 s, and prints
how many drifted 1 mm or more and 3 mm or more (issue 14's limit), how many ended touching the middle
finger, and which. By default each cube is raised as the operator raises it; `--raises` holds every
cube at each raise given instead. One JSON line per raise; deterministic. About 7 minutes a raise on
2 workers.

    python scripts/narrow_holds.py [--raises 0.009 0.012] [--widths 0.028 ...] [--hand v3] [--workers 2]

Session 11 ran it on 2.8-3.09 cm at raises of 0, 12 and 15 mm (`--raises 0 0.012 0.015 --widths
0.028 0.0285 0.029 0.0295 0.03 0.0305 0.0309`), which chose 12 mm then (docs/hand.md).
"""

from __future__ import annotations

import argparse
import itertools
import json
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from funnels.plant import PlantFault
from hand.scenes import CUBE, NARROW_PINCH_M, CubeScene, CubeSceneConfig, pinch_raise_m
from hand.spec import HANDS

STUDIED = "v2.3"  # the hand whose narrow pinch this study chose the raises for (`--hand v3`: hand v3's own)
WIDTHS_M = tuple(round(0.028 + 0.0005 * k, 4) for k in range(round((NARROW_PINCH_M - 0.028) / 0.0005)))
HELD_OUT = [(0.0295, 333.0), (0.029, 250.0), (0.028, 301.0), (0.0285, 160.0)]
LOST = float("inf")


def hold(case: tuple[float | None, float, float, str]) -> tuple[float, bool]:
    """The cube's drift over a 10 s hold in mm (inf if it was lost, or the grasp never held it), and whether it
    ends on the middle finger.

    `raise_m` None: where the operator pinches it."""
    raise_m, width, inclination, hand = case
    offset = (0.0, 0.0, 0.0 if raise_m is None else raise_m - pinch_raise_m(width, hand))
    try:
        scene = CubeScene(CubeSceneConfig(grasp="pinch", cube_width_m=width, palm_inclination_deg=inclination,
                                          cube_offset_m=offset, hand=hand))
    except PlantFault:
        return LOST, False
    try:
        start = scene.cube_pose().position_m.copy()
        scene.advance(10.0)
        drift = round(float(np.linalg.norm(scene.cube_pose().position_m - start)) * 1000, 2)
        return drift, "middle" in scene.contacts(CUBE)
    except PlantFault:
        return LOST, False
    finally:
        scene.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--raises", type=float, nargs="+", default=[None],
                        help="m above the wide pinch (default: each width's own, hand.scenes.pinch_raise_m)")
    parser.add_argument("--widths", type=float, nargs="+", default=list(WIDTHS_M), help="cube widths, m")
    parser.add_argument("--hand", choices=sorted(HANDS), default=STUDIED, help="the hand, in its own narrow pinch")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    grid = [*itertools.product(args.widths, [float(a) for a in range(0, 360, 15)]), *HELD_OUT]
    with ProcessPoolExecutor(args.workers) as pool:
        for raise_m in args.raises:
            results = list(pool.map(hold, [(raise_m, w, a, args.hand) for w, a in grid]))
            moved = [(w, a, d) for (w, a), (d, _) in zip(grid, results, strict=True) if d >= 1.0]
            which = [{"width_m": w, "inclination_deg": a, "drift_mm": "lost" if d == LOST else d}
                     for w, a, d in moved]
            on_middle = [{"width_m": w, "inclination_deg": a}
                         for (w, a), (_, middle) in zip(grid, results, strict=True) if middle]
            label = "the operator's" if raise_m is None else round(raise_m * 1000, 1)
            print(json.dumps({"hand": args.hand, "raise_mm": label, "holds": len(grid),
                              "drift_1mm_or_more": len(moved), "drift_3mm_or_more": sum(d >= 3.0 for *_, d in moved),
                              "which": which, "touching_middle": len(on_middle), "on_middle": on_middle,
                              "worst_drift_mm": max(d for d, _ in results)}))


if __name__ == "__main__":
    main()
