"""Does the narrow pinch still hold, raised? 10 s holds of narrow cubes at every 15° of inclination.

`hand.scenes` pinches a cube under 3.1 cm 12 mm higher than a wide one, so that the swing can shift it
(`scripts/narrow_pinch.py`). Raised too far, the pinch no longer holds it: this script holds 2.8 to
3.09 cm cubes at 0-345° in steps of 15° (and four held-out cases of docs/hand.md) for 10 s, at raises
of 0, 12 and 15 mm, and prints how many drifted 1 mm or more and 3 mm or more (issue 14's limit), and
which. One JSON line per raise; deterministic. About 7 minutes on 2 workers.

    python scripts/narrow_holds.py [--workers 2]
"""

from __future__ import annotations

import argparse
import itertools
import json
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from funnels.plant import PlantFault
from hand.scenes import NARROW_PINCH_RAISE_M, CubeScene, CubeSceneConfig

WIDTHS_M = (0.028, 0.0285, 0.029, 0.0295, 0.030, 0.0305, 0.0309)
HELD_OUT = [(0.0295, 333.0), (0.029, 250.0), (0.028, 301.0), (0.0285, 160.0)]
RAISES_M = (0.0, 0.012, 0.015)


def drift_mm(case: tuple[float, float, float]) -> float:
    """The cube's drift over a 10 s hold (inf if it was lost)."""
    raise_m, width, inclination = case
    offset = (0.0, 0.0, raise_m - NARROW_PINCH_RAISE_M)  # from where the operator now pinches it
    scene = CubeScene(CubeSceneConfig(grasp="pinch", cube_width_m=width, palm_inclination_deg=inclination,
                                      cube_offset_m=offset))
    try:
        start = scene.cube_pose().position_m.copy()
        scene.advance(10.0)
        return round(float(np.linalg.norm(scene.cube_pose().position_m - start)) * 1000, 2)
    except PlantFault:
        return float("inf")
    finally:
        scene.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    grid = [*itertools.product(WIDTHS_M, [float(a) for a in range(0, 360, 15)]), *HELD_OUT]
    with ProcessPoolExecutor(args.workers) as pool:
        for raise_m in RAISES_M:
            drifts = list(pool.map(drift_mm, [(raise_m, w, a) for w, a in grid]))
            moved = [(w, a, d) for (w, a), d in zip(grid, drifts, strict=True) if d >= 1.0]
            which = [{"width_m": w, "inclination_deg": a, "drift_mm": "lost" if d == float("inf") else d}
                     for w, a, d in moved]
            print(json.dumps({"raise_mm": round(raise_m * 1000), "holds": len(grid), "drift_1mm_or_more": len(moved),
                              "drift_3mm_or_more": sum(d >= 3.0 for *_, d in moved), "which": which}))


if __name__ == "__main__":
    main()
