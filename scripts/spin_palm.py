"""Item 5 (a) on hand v3 with the cube on the palm: the thumb pins it, but what turns it? (issue 14)

Session 12's proposal (docs/experiments.md, "Spin") asks for two changes: a thumb whose pad pins the cube's
top face at its centre on the palm, and a contact that pushes the cube's side along its face. Hand v3's
longer metacarpal carries the thumb's pad over the top face without moving the thumb back, so this asks,
judged by the cube (`hand.open_loop.motion`), on hand v3 as it is:

- **pins**: with the fingers vented, the flex at 0.05 and the thumb tip at 0.7-1.0, where does the thumb
  press the 4.5 cm cube, and how hard (`hand.open_loop.grip`, from the cube's centre, mm)?
- **turns**: in those pins, does an imposed turn (`hand.spin_probes.prescribed_turn`) stay flat, in place,
  and stay once let go?
- **variants** (session 17): the same imposed turn on copies of v3 that change one thing each: the palm
  15 or 30 mm longer (the fingers that much further from the thumb), the thumb tip's twist and lateral
  knots four or ten times as stiff, or both. Which of them keeps the turned cube in place?
- **strokes**: the one stroke found that turns the pinned cube step by step: the middle finger curled to
  0.9 and vented again, four times, with the cube 24 mm towards the little finger and the swing at 0.3.
- **search** (`--candidates`): random open-loop paths of one to three settings (one to four of the 16
  actuators each, ramped over 1 s and held 0.8 s), from either the pin above (the cube up to 1 cm either
  way along x and up to 1 cm towards the fingers) or a palm grasp the fingers wrap at random.

One JSON line per case. `held` there means pinched between the thumb and a finger (`CubeMotion`): a cube
pinned between the thumb and the palm reads False; its contacts say what holds it.

    python scripts/spin_palm.py [--candidates 400] [--seed 0] [--workers 2] [--variant "thumb tip knots x10"]
"""

from __future__ import annotations

import argparse

import numpy as np
from cases import print_rows

from funnels.plant import PlantFault
from hand.open_loop import grip, motion
from hand.scenes import INITIAL_GRASP, CubeScene, CubeSceneConfig
from hand.spec import HANDS, HandSpec
from hand.spin_probes import prescribed_turn

HAND = "v3"
VENTED = dict.fromkeys(INITIAL_GRASP, 0.0)  # the palm grasp's fingers vented: only the thumb over the cube
PIN_TIPS = (0.7, 0.8, 1.0)
# The strokes: the cube 24 mm towards the little finger, pinned with the swing at 0.3, the middle finger curling.
STROKE_OFFSET_M = (0.022, 0.0, 0.0)
STROKE_PIN = {"thumb.scaffold.2": 0.3}
STROKE_FINGER, STROKE_CURL, STROKES = "middle.proximal", 0.9, 4


V3 = HANDS[HAND]
TIP = V3.thumb.tip
VARIANT_TIPS = (0.8, 1.0)
VARIANTS: dict[str, HandSpec] = {  # name → a copy of v3 that changes one thing (or two)
    "palm 15 mm longer": V3.with_longer_palm(0.015),
    "palm 30 mm longer": V3.with_longer_palm(0.030),
    "thumb tip knots x4": V3.with_thumb_tip_knots(4 * TIP.twist_stiffness_nm_per_rad,
                                                   4 * TIP.lateral_stiffness_nm_per_rad),
    "thumb tip knots x10": V3.with_thumb_tip_knots(10 * TIP.twist_stiffness_nm_per_rad,
                                                    10 * TIP.lateral_stiffness_nm_per_rad),
    "thumb tip knots x10, palm 15 mm longer": V3.with_longer_palm(0.015).with_thumb_tip_knots(
        10 * TIP.twist_stiffness_nm_per_rad, 10 * TIP.lateral_stiffness_nm_per_rad),
}


def pin(tip: float, also: dict[str, float] | None = None) -> dict[str, float]:
    """The fingers vented, the flex at 0.05 and the thumb tip at `tip`, with `also` set as well."""
    return {**VENTED, "thumb.tip": tip, "thumb.scaffold.1": 0.05, **(also or {})}


def scene(actuation: dict[str, float], offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
          variant: str | None = None) -> CubeScene:
    """The palm grasp on v3, or on the copy of it that `variant` names (VARIANTS)."""
    spec = VARIANTS[variant] if variant else None
    config = CubeSceneConfig(grasp="palm", initial_actuation=actuation, cube_offset_m=offset_m, hand=HAND)
    return CubeScene(config, spec)


def candidate(seed: int, index: int) -> dict[str, object]:
    """Search candidate `index`: its grasp, the cube's offset and its settings, the same for a given seed."""
    rng = np.random.default_rng(seed * 100000 + index)
    actuators = list(HANDS[HAND].actuators)
    if index % 2 == 0:  # the pin
        grasp = pin(round(float(rng.uniform(0.5, 1.0)), 3), {"thumb.scaffold.1": round(float(rng.uniform(0, 0.15)), 3)})
        offset = (float(rng.uniform(-0.01, 0.01)), float(rng.uniform(0.0, 0.01)), 0.0)
    else:  # a palm grasp wrapped at random
        grasp = {**VENTED, "thumb.tip": round(float(rng.uniform(0.1, 0.9)), 3),
                 "thumb.scaffold.1": round(float(rng.uniform(0.1, 0.6)), 3)}
        for finger in ("index", "middle", "ring", "little"):
            if rng.uniform() < 0.6:
                grasp[f"{finger}.proximal"] = round(float(rng.uniform(0.2, 0.9)), 3)
                grasp[f"{finger}.distal"] = round(float(rng.uniform(0.0, 0.9)), 3)
        for name in ("thumb.scaffold.2", "thumb.scaffold.3", "palm"):
            if rng.uniform() < 0.3:
                grasp[name] = round(float(rng.uniform(0.0, 0.6)), 3)
        offset = (float(rng.uniform(-0.01, 0.01)), float(rng.uniform(-0.004, 0.006)), 0.0)
    settings = []
    for _ in range(int(rng.integers(1, 4))):
        names = rng.choice(actuators, size=int(rng.integers(1, 5)), replace=False)
        settings.append({str(name): round(float(rng.uniform(0.0, 1.0)), 2) for name in names})
    return {"grasp": grasp, "cube_offset_m": [round(v, 4) for v in offset], "settings": settings}


def search(job: tuple[int, int, str | None]) -> dict[str, object]:
    """Apply a candidate's settings one after another, each ramped over 1 s and held 0.8 s; the cube at the end."""
    seed, index, variant = job
    c = candidate(seed, index)
    out: dict[str, object] = {"case": f"search {seed}/{index}" + (f" on {variant}" if variant else ""), **c}
    try:
        s = scene(c["grasp"], tuple(c["cube_offset_m"]), variant)  # type: ignore[arg-type]
        start, actuation = s.cube_pose(), s.actuation()
        for setting in c["settings"]:  # type: ignore[attr-defined]
            target = actuation.copy()
            for name, value in setting.items():
                target[s.actuators.index(name)] = value
            for k in range(1, 6):
                s.command(actuation + (target - actuation) * k / 5)
                s.advance(0.2)
            actuation = target
            s.advance(0.8)
        s.advance(1.0)
        m = motion(s, start)
        out["end"] = {**m.as_dict(), "drift_mm": round(float(np.hypot(m.dx_m, m.dy_m)) * 1000, 1)}
    except PlantFault as fault:
        out["fault"] = str(fault)
    return out


def run(case: tuple[str, object]) -> dict[str, object]:
    kind, value = case
    if kind == "search":
        return search(value)  # type: ignore[arg-type]
    if kind == "pin":
        s = scene(pin(float(value)))  # type: ignore[arg-type]
        return {"case": f"pin, thumb tip {value}", "grip": grip(s)}
    if kind == "turn":  # the palm grasp is the same on every hand, so the copy given is the hand itself
        turn = prescribed_turn(spec=HANDS[HAND], grasp="palm", initial_actuation=pin(float(value)))  # type: ignore[arg-type]
        return {"case": f"prescribed turn, thumb tip {value}", **turn.as_dict()}
    if kind == "variant":
        name, tip = value  # type: ignore[misc]
        turn = prescribed_turn(spec=VARIANTS[name], grasp="palm", initial_actuation=pin(tip))
        return {"case": f"prescribed turn, {name}, thumb tip {tip}", **turn.as_dict()}
    s = scene(pin(0.8, STROKE_PIN), STROKE_OFFSET_M)
    start, actuation, path = s.cube_pose(), s.actuation(), []
    for stroke in range(1, STROKES + 1):
        for curl in (STROKE_CURL, 0.0):
            actuation[s.actuators.index(STROKE_FINGER)] = curl
            s.command(actuation)
            s.advance(1.0)
            path.append({"stroke": stroke, STROKE_FINGER: curl, **motion(s, start).as_dict()})
    return {"case": "middle finger strokes under the pin", "path": path}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--candidates", type=int, default=0, help="random paths to search as well")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--variant", choices=sorted(VARIANTS), help="search on this copy of v3 instead")
    args = parser.parse_args()
    cases: list[tuple[str, object]] = [*(("pin", t) for t in PIN_TIPS), *(("turn", t) for t in PIN_TIPS),
                                       *(("variant", (v, t)) for v in VARIANTS for t in VARIANT_TIPS),
                                       ("strokes", None),
                                       *(("search", (args.seed, i, args.variant)) for i in range(args.candidates))]
    print_rows(run, cases, args.workers)


if __name__ == "__main__":
    main()
