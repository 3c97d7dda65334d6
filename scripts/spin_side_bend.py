"""Search and replay the open-loop 90° turn of the pinched cube on hand v4 (`hand.spin`).

    python scripts/spin_side_bend.py [--workers 2] [--widths 0.044 0.045 0.046]   # the robust search (17 min)
    python scripts/spin_side_bend.py --search grid                   # the first search, at 4.5 cm only (3 min)
    python scripts/spin_side_bend.py --search width --widths 0.05 0.06   # a path for each width
    python scripts/spin_side_bend.py --search local --around V4_SPIN_42 --widths 0.042 0.043 --seed 60 \
        --steps 0.06 0.06 0.02 0.03 0.03 0.03                            # steps about one path (40 by default)
    python scripts/spin_side_bend.py --replay [--widths 0.042 0.045 0.047] [--inclinations 0 30] [--grid | --per-width]
    python scripts/spin_side_bend.py --compare sequences/cube_reconfiguration.yaml

The robust search judges each path by its worst of `hand.spin.ROBUST_WIDTHS_M`: `hand.spin.width_paths()` at the
middle one, then two rounds of `hand.spin.local_paths()` (`ROBUST_LOCAL_STEPS`), each about the best so far. The
grid search judges `hand.spin.candidates()` and
`hand.spin.refinements()` about the best of those at 4.5 cm. The width search finds a path for each width on its
own: `hand.spin.width_paths()` (their swing's range grows with the width), then two rounds of steps about the best
so far (`hand.spin.WIDTH_LOCAL_STEPS`), then each path that turned the cube too far eased back (`hand.spin.EASES`,
`SpinPath.ease`); it prints one summary line per width, and all of them last. The local search takes one round of
`hand.spin.local_paths()` about `--around` (a kept path's name in `hand.spin`, or a path as JSON), each judged by its
worst of `--widths`, so that a search can be carried on from where another stopped. Each search
prints one JSON line per path (judged by the cube a `hold_s` after the ramp with the actuation held), then the best.

`--replay` runs the kept path `hand.spin.V4_SPIN` (`--grid`: `hand.spin.GRID_SPIN`, also for `--compare`) at each
width and inclination; `--per-width`: each path of `hand.spin.SPIN_BY_WIDTH` at its own width. `--compare` asks
whether a spin funnel could learn that path from the sequence's spin demonstration (on v4): it records the
demonstration, then runs the path from the same grasp, and prints how each sensor's Δs changed in both
(normalised), then one JSON line.
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor

from hand import spin
from hand.spin import (
    GRID_SPIN,
    ROBUST_LOCAL_PATHS,
    ROBUST_LOCAL_SEED,
    ROBUST_LOCAL_STEPS,
    ROBUST_WIDTHS_M,
    SPIN_BY_WIDTH,
    V4_SPIN,
    WIDTH_LOCAL_PATHS,
    WIDTH_LOCAL_STEPS,
    WIDTH_SEED,
    SpinOutcome,
    SpinPath,
    best,
    candidates,
    eased,
    local_paths,
    overshoots,
    refinements,
    replay_spin,
    run_path,
    width_paths,
    worst_of,
)


def _search(path: SpinPath) -> SpinOutcome:
    return replay_spin(path)


def _replay(case: tuple[SpinPath, float, float]) -> SpinOutcome:
    path, width, inclination = case
    return replay_spin(path, width, inclination_deg=inclination)


def _robust(job: tuple[SpinPath, tuple[float, ...]]) -> list[SpinOutcome]:
    path, widths = job
    return [replay_spin(path, width) for width in widths]


def _robust_row(outcomes: list[SpinOutcome]) -> dict[str, object]:
    worst = worst_of(outcomes)
    return {**worst.as_dict(), "worst_width_m": worst.width_m,
            "at": {f"{o.width_m:g}": o.as_dict().get("end") for o in outcomes}}


def robust_search(pool: ProcessPoolExecutor, widths: tuple[float, ...] = ROBUST_WIDTHS_M) -> None:
    judged = list(pool.map(_robust, [(p, widths) for p in width_paths(sorted(widths)[len(widths) // 2])]))
    for k, step in enumerate(ROBUST_LOCAL_STEPS):
        around = worst_of(max(judged, key=lambda os: worst_of(os).margin)).path
        steps = local_paths(around, ROBUST_LOCAL_SEED + k, ROBUST_LOCAL_PATHS, step)
        judged += list(pool.map(_robust, [(p, widths) for p in steps]))
    _report_worst_of(judged)


def local_search(pool: ProcessPoolExecutor, around: SpinPath, widths: tuple[float, ...], seed: int, n: int,
                 step: tuple[float, ...]) -> None:
    """One round of random steps about `around` (itself included, first), each judged by its worst of `widths`."""
    _report_worst_of(list(pool.map(_robust, [(p, widths) for p in [around, *local_paths(around, seed, n, step)]])))


def _report_worst_of(judged: list[list[SpinOutcome]]) -> None:
    """One JSON line per path judged at several widths, then the best by its worst width and how many turned."""
    for outcomes in judged:
        print(json.dumps(_robust_row(outcomes)))
    found = max(judged, key=lambda os: worst_of(os).margin)
    turned = sum(worst_of(os).turned for os in judged)
    print(json.dumps({"best": _robust_row(found), "turned_at_every_width": turned, "paths": len(judged)}))


def kept_or_given(text: str) -> SpinPath:
    """`--around`: the name of a path kept in `hand.spin` (e.g. V4_SPIN_42), or one as a JSON object of its fields."""
    kept = getattr(spin, text, None)
    if isinstance(kept, SpinPath):
        return kept
    try:
        fields = json.loads(text)
        path = SpinPath(**fields)
        bad = [k for k, v in fields.items() if isinstance(v, bool) or not isinstance(v, int | float)]
        if bad:
            raise TypeError(f"not a number: {', '.join(bad)}")
        return path
    except (json.JSONDecodeError, TypeError) as error:
        message = f"not a path kept in hand.spin nor a SpinPath as JSON: {text!r} ({error})"
        raise argparse.ArgumentTypeError(message) from None


def _at_width(pool: ProcessPoolExecutor, paths: list[SpinPath], width: float) -> list[SpinOutcome]:
    return list(pool.map(_replay, [(p, width, 0.0) for p in paths]))


def width_search(pool: ProcessPoolExecutor, widths: tuple[float, ...]) -> None:
    """Item 5 (d): a path of its own for each width, judged there alone (`hand.spin.width_paths`, then steps)."""
    summary = {}
    for width in widths:
        outcomes = _at_width(pool, width_paths(width), width)
        for k, step in enumerate(WIDTH_LOCAL_STEPS):
            steps = local_paths(best(outcomes).path, WIDTH_SEED + k, WIDTH_LOCAL_PATHS, step)
            outcomes += _at_width(pool, steps, width)
        outcomes += _at_width(pool, eased(overshoots(outcomes)), width)
        for outcome in outcomes:
            print(json.dumps(outcome.as_dict()))
        found = best(outcomes)
        summary[f"{width:g}"] = {"best": found.as_dict(), "turned": sum(o.turned for o in outcomes)}
        print(json.dumps({"width_m": width, **summary[f"{width:g}"], "paths": len(outcomes)}), flush=True)
    print(json.dumps({"per_width": summary}))


def compare(sequence_file: str, path: SpinPath, skill: str = "spin") -> None:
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
        run_path(plant, path)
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
    parser.add_argument("--widths", type=float, nargs="+", help="--replay (default 0.045), the robust search "
                        "(default hand.spin.ROBUST_WIDTHS_M): cube widths, m")
    parser.add_argument("--inclinations", type=float, nargs="+", default=[0.0], help="--replay: palm, degrees")
    parser.add_argument("--compare", metavar="SEQUENCE", help="the sequence's spin demonstration against the path")
    parser.add_argument("--search", choices=["robust", "grid", "width", "local"], default="robust")
    parser.add_argument("--around", type=kept_or_given, help="--search local: the path to step about")
    parser.add_argument("--seed", type=int, default=0, help="--search local: the steps' seed")
    parser.add_argument("--paths", type=int, default=40, help="--search local: how many steps")
    parser.add_argument("--steps", type=float, nargs=6, metavar="SD", default=ROBUST_LOCAL_STEPS[0],
                        help="--search local: the steps' standard deviations of middle_side, ring_side, swing, roll, "
                        "flex and tip")
    parser.add_argument("--per-width", action="store_true",
                        help="--replay: each path of hand.spin.SPIN_BY_WIDTH at its own width")
    parser.add_argument("--grid", action="store_true", help="--replay, --compare: the grid search's path instead")
    args = parser.parse_args()
    if args.search == "local" and (args.around is None or not args.widths):
        parser.error("--search local needs --around and --widths")
    if args.compare:
        compare(args.compare, GRID_SPIN if args.grid else V4_SPIN)
        return
    with ProcessPoolExecutor(args.workers) as pool:
        if args.replay:
            path = GRID_SPIN if args.grid else V4_SPIN
            cases = [(path, w, i) for w in (args.widths or [0.045]) for i in args.inclinations]
            if args.per_width:  # each kept path at the width it was found for
                cases = [(p, w, i) for w, p in SPIN_BY_WIDTH.items() for i in args.inclinations]
            for (_path, _width, inclination), outcome in zip(cases, pool.map(_replay, cases), strict=True):
                print(json.dumps({**outcome.as_dict(), "inclination_deg": inclination}))
            return
        if args.search == "width":
            width_search(pool, tuple(args.widths or [0.045]))
            return
        if args.search == "local":
            local_search(pool, args.around, tuple(args.widths), args.seed, args.paths, tuple(args.steps))
            return
        if args.search == "robust":
            robust_search(pool, tuple(args.widths) if args.widths else ROBUST_WIDTHS_M)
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
