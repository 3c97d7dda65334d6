"""Issue 14, item 5 (a): does any couple of this hand turn the pinched cube 90° about the palm normal?

Each plan of `hand.spin_probes.COUPLES` is applied from the pinch grasp one setting at a time, each
settled for a second (quasi-static), and the cube is measured after every setting: its turn about
the palm normal, its tilt, how far its centre moved and what holds it. A table per plan, then one
JSON line per plan with its largest turn and whether any point met item 5 (a). Then the rate test:
the little finger curled hard (1.0, 0.3) in the pinch, the cube 12, 14 or 16 mm towards it, and the
swing ramped to 0.7 by 0.02, 0.05 or 0.1 a control period and held 1 s. A turn that a funnel could
learn would not depend on the rate. Last, the best turn found from there (`hand.spin_probes.snap_turn`:
the swing to 0.4, then the little finger curled on and the thumb tip let give) from the nominal start,
from the 10 starts `funnels experiment robustness --seeds 10` perturbs (±3 mm, ±5°; `start_perturbation`),
and at 4.0 and 5.5 cm, judged as issue 15 judges a spin (90° ± 15°, tilt under 15°, held).
Deterministic.

    python scripts/spin_couples.py [--width 0.045] [--dwell 1.0] [--hand v3]   (v2.3 by default: the studied hand)
"""

from __future__ import annotations

import argparse
import json

from funnels.experiments import start_perturbation
from hand.spec import HANDS
from hand.spin_probes import (
    COUPLES,
    SNAP_GRASP_EXTRA,
    STUDIED,
    ramped_turn,
    snap_turn,
    spun,
    try_couple,
    turned_and_kept,
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--width", type=float, default=0.045, help="cube width, m")
    parser.add_argument("--dwell", type=float, default=1.0, help="settling after each setting, s")
    parser.add_argument("--hand", choices=sorted(HANDS), default=STUDIED,
                        help="the couples on this hand, in its own pinch (the rate test and the snap stay v2.3's)")
    args = parser.parse_args()
    summary = []
    for plan, couple in COUPLES.items():
        path = try_couple(couple, args.width, args.dwell, hand=args.hand)
        print(f"\n{plan}")
        print(f"  {'setting':44s} {'turn°':>6s} {'tilt°':>6s} {'dx mm':>6s} {'dy mm':>6s} {'dz mm':>6s}  contacts N")
        for setting, m in path:
            label = ", ".join(f"{k}={v:.2f}" for k, v in setting.items())
            contacts = " ".join(f"{g}:{f:.2f}" for g, f in sorted(m.contacts_n.items()))
            print(f"  {label:44s} {m.yaw_deg:+6.1f} {m.tilt_deg:6.1f} {m.dx_m * 1000:+6.1f} "
                  f"{m.dy_m * 1000:+6.1f} {m.dz_m * 1000:+6.1f}  {contacts}")
        best = max(path, key=lambda p: p[1].yaw_deg)[1]
        summary.append({"plan": plan, "largest_turn": best.as_dict(), "spun": any(spun(m) for _, m in path)})
    print("\nthe same end actuation at three rates: turn°/tilt°/dx mm after 1 s held ('!': let go)")
    rates = (0.02, 0.05, 0.1)
    print(f"  {'cube offset':12s}" + "".join(f"{f'{r:.2f} a period':>20s}" for r in rates))
    turns = []
    for offset in (0.012, 0.014, 0.016):
        cells = []
        for rate in rates:
            m = ramped_turn(args.width, offset, rate, SNAP_GRASP_EXTRA)
            turns.append(m.yaw_deg)
            cells.append(f"{m.yaw_deg:+.0f}/{m.tilt_deg:.0f}/{m.dx_m * 1000:+.0f}{'' if m.held else '!'}")
        print(f"  {f'{offset * 1000:.0f} mm':12s}" + "".join(f"{c:>20s}" for c in cells))
    print("\nthe best snap (hand.spin_probes.snap_turn) from perturbed starts")
    starts = [("nominal", 0.045, (0.0, 0.0, 0.0), 0.0)]
    for seed in range(10):  # the robustness experiment's own starts for seeds 0-9
        dx, dy, yaw = start_perturbation(seed)
        starts.append((f"seed {seed}: {dx * 1000:+.1f}, {dy * 1000:+.1f} mm, {yaw:+.1f}°", 0.045, (dx, dy, 0.0), yaw))
    starts += [("4.0 cm", 0.040, (0.0, 0.0, 0.0), 0.0), ("5.5 cm", 0.055, (0.0, 0.0, 0.0), 0.0)]
    spins = {}
    for label, width, offset, yaw in starts:
        m = snap_turn(width, offset, yaw)
        spins[label] = turned_and_kept(m)
        print(f"  {label:32s} turn {m.yaw_deg:+6.1f}°  tilt {m.tilt_deg:5.1f}°  dx {m.dx_m * 1000:+5.1f}  "
              f"dy {m.dy_m * 1000:+5.1f} mm  {'spun' if spins[label] else '-'}")
    print()
    for row in summary:
        print(json.dumps(row))
    print(json.dumps({"rate_test_turn_deg": [round(t, 1) for t in turns]}))
    print(json.dumps({"snap_spun": sum(spins.values()), "snap_starts": len(spins)}))


if __name__ == "__main__":
    main()
