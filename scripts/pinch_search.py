"""How hand v3's pinches were found (session 15): random pinches, each judged by the cube and by the clamp's readings.

A pinch is the actuation the operator forms the grasp with and how much higher than `PINCH_Z_M` the cube is held
(`hand.scenes.Pinch`). Each candidate is installed as hand v3's, in the worker that judges it, and judged:

- `--kind narrow` (the thumb against the ring pad alone, the middle finger standing back; with it hand v3's pass,
  `hand.open_loop.Pass`): at 2.8, 3.0, 3.3 and 3.6 cm, in that order until one fails, the open-loop shift and
  pass (`find_shift`, after the rolls of `ROLL_ASSISTS`, then `replay_shift_and_pass`); if all four pass, 10 s
  holds of the 2.8 and 3.6 cm cubes at 90, 180 and 270°. `--region low` samples v2.3's heights (0-18 mm above
  `PINCH_Z_M`) and thumbs, `--region high` 18-32 mm with the thumb flexed more and its tip curled less.
- `--kind wide` (the middle and ring pads): the clamp's step response at 4.5 cm (`benchmarks/step_response.py`'s
  responses, 0.05 and 0.2 steps of every actuator); if no reading reverses and every one makes 0.9 of its change
  within a period, 10 s holds of 3.8, 5.2, 5.5, 5.7 and 6.0 cm cubes at 0, 140, 224 and 344°.

One JSON line per candidate, as each ends, then a summary line. Deterministic for a seed.

    python scripts/pinch_search.py --kind narrow --region high --seed 3 --candidates 105   (6 pass 2.8 cm)
    python scripts/pinch_search.py --kind narrow --region low --seed 2 --candidates 185    (none does)
    python scripts/pinch_search.py --kind wide --seed 0 --candidates 40                    (one reads cleanly)

The first candidate of `--kind wide --seed 0` is hand v3's narrow settings with the middle finger curled and the
cube 21.5 mm higher (the first guess: 0.954, 3 reversals).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

import hand.open_loop as open_loop
import hand.scenes as scenes
from funnels.plant import PlantFault
from hand.sensors import nominal_ranges
from hand.spec import HANDS

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import narrow_holds  # this folder's: its 10 s hold
import step_response  # the benchmark's own responses and judge

HAND = "v3"
NARROW_WIDTHS_M = (0.028, 0.030, 0.033, 0.036)
WIDE_HOLDS = [(w, a) for w in (0.038, 0.052, 0.055, 0.057, 0.060) for a in (0.0, 140.0, 224.0, 344.0)]
REGIONS = {  # the ranges each setting is drawn from, in the order they are drawn
    "low": {"flex": (0.28, 0.5), "tip": (0.15, 0.45), "rp": (0.8, 1.0), "rd": (0.05, 0.3), "middle": (0.4, 0.6),
            "raise": (0.0, 0.018), "palm": (0.2, 0.6), "lp": (0.8, 1.0), "ld": (0.05, 0.35), "ease": (0.4, 1.0)},
    "high": {"flex": (0.45, 0.6), "tip": (0.05, 0.2), "rp": (0.8, 1.0), "rd": (0.05, 0.3), "middle": (0.4, 0.6),
             "raise": (0.018, 0.032), "palm": (0.2, 0.6), "lp": (0.5, 1.0), "ld": (0.0, 0.3), "ease": (0.4, 1.0)},
    "wide": {"flex": (0.40, 0.55), "tip": (0.08, 0.2), "rp": (0.78, 0.95), "rd": (0.05, 0.18), "mp": (0.8, 0.95),
             "md": (0.08, 0.22), "raise": (0.01, 0.028)},
}
DIGITS = {"raise": 4, "middle": 2, "palm": 2, "ease": 2}  # the rest to 3
FIRST_WIDE = {"flex": 0.472, "tip": 0.128, "rp": 0.829, "rd": 0.095, "mp": 0.9, "md": 0.15, "raise": 0.0215}


def candidates(kind: str, region: str, seed: int, count: int) -> list[dict[str, float]]:
    rng = np.random.default_rng(seed)
    ranges = REGIONS["wide" if kind == "wide" else region]
    out = [dict(FIRST_WIDE)] if kind == "wide" and seed == 0 else []
    while len(out) < count:
        out.append({k: round(float(rng.uniform(*bounds)), DIGITS.get(k, 3)) for k, bounds in ranges.items()})
    return out


def install(kind: str, c: dict[str, float]) -> None:
    """This worker's hand v3 pinches (and, for a narrow one, passes) as the candidate says."""
    pinch = scenes.PINCHES[HAND]
    if kind == "narrow":
        narrow = {**scenes.PINCH_GRASP, "middle.proximal": c["middle"], "thumb.scaffold.1": c["flex"],
                  "thumb.tip": c["tip"], "ring.proximal": c["rp"], "ring.distal": c["rd"]}
        wide_raise = pinch.raise_m(0.045)
        scenes.PINCHES[HAND] = scenes.Pinch(pinch.wide, narrow, ((scenes.NARROW_PINCH_M, c["raise"]),
                                                                 (math.inf, wide_raise)))
        open_loop.PASSES[HAND] = open_loop.Pass(palm=c["palm"], little=(c["lp"], c["ld"]), swing_ease=c["ease"])
    else:
        wide = {**scenes.PINCH_GRASP, "middle.proximal": c["mp"], "middle.distal": c["md"],
                "thumb.scaffold.1": c["flex"], "thumb.tip": c["tip"], "ring.proximal": c["rp"], "ring.distal": c["rd"]}
        scenes.PINCHES[HAND] = scenes.Pinch(wide, pinch.narrow, ((scenes.NARROW_PINCH_M, pinch.raise_m(0.03)),
                                                                (math.inf, c["raise"])))


def held_drift_mm(width_m: float, inclination_deg: float) -> float:
    """The cube's drift over a 10 s hold in mm, where the candidate pinches it; inf if the grasp lost it."""
    return narrow_holds.hold((None, width_m, inclination_deg, HAND))[0]


def shift_and_pass(width_m: float) -> dict[str, object]:
    found = open_loop.find_shift_path(width_m, hand=HAND)
    if found is None:
        return {"passed": False, "why": "no shift"}
    result = open_loop.replay_shift_and_pass(width_m, found[0], roll=found[1], hand=HAND)
    if not result["shift"]["succeeded"]:
        return {"passed": False, "why": "shift not replayed"}
    passed = result["pass"]
    return {"passed": bool(passed["succeeded"]), "swing": found[0], "roll": found[1],
            "why": passed.get("lost") or f"tilt {passed['tilt_deg']}°, on {sorted(passed['contacts_n'])}"}


def clamp_response() -> tuple[float, int]:
    """The 4.5 cm clamp's worst fraction within a period and its reversals (`benchmarks/step_response.py`)."""
    spec, worst, reversals = HANDS[HAND], 1.0, 0
    for _, sim, base in step_response.scenes(["clamp"], spec, hand=HAND):
        span = nominal_ranges(spec, sim.model)
        for _, _, change in step_response.responses(sim, base, [0.05, 0.2], list(range(len(spec.actuators)))):
            for _, fraction, reversed_ in step_response.judge(change, span):
                worst, reversals = min(worst, fraction), reversals + int(reversed_)
    return round(worst, 3), reversals


def judge(job: tuple[str, dict[str, float]]) -> dict[str, object]:
    kind, c = job
    install(kind, c)
    row: dict[str, object] = {"candidate": c}
    if kind == "narrow":
        for width in NARROW_WIDTHS_M:
            row[f"{width * 100:.1f} cm"] = found = shift_and_pass(width)
            if not found["passed"]:
                row["outcome"] = found["why"] if width == NARROW_WIDTHS_M[0] else "a wider cube"
                return row
        row["holds_mm"] = {f"{w * 100:.1f} cm at {a:g}°": held_drift_mm(w, a) for w in (0.028, 0.036)
                           for a in (90.0, 180.0, 270.0)}
    else:
        try:
            row["clamp"] = clamp_response()
        except PlantFault as fault:
            row["outcome"] = f"lost: {fault}"
            return row
        if row["clamp"][1] or row["clamp"][0] < 0.9:
            row["outcome"] = "the clamp reverses or is slow"
            return row
        row["holds_mm"] = {f"{w * 100:.1f} cm at {a:g}°": held_drift_mm(w, a) for w, a in WIDE_HOLDS}
    row["outcome"] = "held" if max(row["holds_mm"].values()) < 3.0 else "drifts"
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kind", choices=["narrow", "wide"], default="narrow")
    parser.add_argument("--region", choices=["low", "high"], default="high", help="narrow: where the cube is held")
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--candidates", type=int, default=105)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    jobs = [(args.kind, c) for c in candidates(args.kind, args.region, args.seed, args.candidates)]
    outcomes: Counter[str] = Counter()
    with ProcessPoolExecutor(args.workers) as pool:
        for row in pool.map(judge, jobs):
            outcome = str(row["outcome"])
            outcomes["tipped or dropped at 2.8 cm" if outcome.startswith("tilt") or "lost" in outcome else outcome] += 1
            print(json.dumps(row, default=str), flush=True)
    print(json.dumps({"kind": args.kind, "region": args.region, "seed": args.seed, "outcomes": dict(outcomes)}))


if __name__ == "__main__":
    main()
