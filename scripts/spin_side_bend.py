"""Item 5 (a) on hand v4: search and replay the open-loop 90° turn of the pinched cube (`hand.spin`).

    python scripts/spin_side_bend.py [--workers 2]                   # the grid at 4.5 cm; the best last
    python scripts/spin_side_bend.py --replay [--widths 0.04 0.045 0.05] [--inclinations 0 30]
    python scripts/spin_side_bend.py --compare sequences/cube_reconfiguration.yaml

The search prints one JSON line per path of `hand.spin.candidates()` (side chambers, swing, ramp) and of
`hand.spin.refinements()` about the best of those, each judged by the cube a `hold_s` after the ramp with the
actuation held, then the best as its last line. `--replay` runs
the kept path `hand.spin.V4_SPIN` at each width and inclination given instead. `--compare` asks whether a spin
funnel could learn that path from the sequence's spin demonstration (on v4): it records the demonstration, then
runs the path from the same grasp, and prints how each sensor's Δs changed in both (normalised), then one JSON line.
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor

from hand.spin import SIDES, SWING, TICK_S, V4_SPIN, SpinOutcome, SpinPath, best, candidates, refinements, replay_spin


def _search(path: SpinPath) -> SpinOutcome:
    return replay_spin(path)


def _replay(case: tuple[float, float]) -> SpinOutcome:
    width, inclination = case
    return replay_spin(V4_SPIN, width, inclination_deg=inclination)


def compare(sequence_file: str, skill: str = "spin") -> None:
    """The demonstration's change of Δs against the path's, sensor by sensor, from the same grasp on v4."""
    from funnels.tree.loader import load_sequence
    from funnels.tree.rig import build_rig

    sequence = load_sequence(sequence_file, ("scene.hand=v4",))
    rig = build_rig(sequence, 0, show_progress=False)
    try:
        plant, deformation = rig.plant, rig.deformation
        held = plant.actuation()
        start = deformation.state(plant.read(), held)
        demonstrated = deformation.state(rig.demonstrate(sequence.skills[skill].demo)[-1], held)
        rig.restart()
        grasp, target = plant.actuation(), plant.actuation()
        actuators = list(plant.actuators)
        for name, level in zip(SIDES, (V4_SPIN.middle_side, V4_SPIN.ring_side), strict=True):
            target[actuators.index(name)] = level
        target[actuators.index(SWING)] += V4_SPIN.swing
        ticks = round(V4_SPIN.ramp_s / TICK_S)
        for k in range(1, ticks + 1):
            plant.command(grasp + (target - grasp) * k / ticks)
            plant.advance(TICK_S)
        plant.advance(V4_SPIN.hold_s)
        turned = deformation.state(plant.read(), plant.actuation())
        span = deformation.normaliser.span
        changes = ((demonstrated - start) / span, (turned - start) / span)
        rows = {s: (round(float(changes[0][i]), 3), round(float(changes[1][i]), 3))
                for i, s in enumerate(plant.sensors)}
        print(f"{'sensor':<26} {'demonstration':>14} {'path':>8}")
        for s, (d, p) in rows.items():
            if max(abs(d), abs(p)) > 0.02:
                print(f"{s:<26} {d:>+14.3f} {p:>+8.3f}")
        print(json.dumps({"skill": skill, "demonstration_vs_path": rows}))
    finally:
        rig.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--replay", action="store_true", help="replay hand.spin.V4_SPIN instead of searching")
    parser.add_argument("--widths", type=float, nargs="+", default=[0.045], help="--replay: cube widths, m")
    parser.add_argument("--inclinations", type=float, nargs="+", default=[0.0], help="--replay: palm, degrees")
    parser.add_argument("--compare", metavar="SEQUENCE", help="the sequence's spin demonstration against the path")
    args = parser.parse_args()
    if args.compare:
        compare(args.compare)
        return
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
