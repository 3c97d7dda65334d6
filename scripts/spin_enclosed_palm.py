"""Issue 15's proposal, measured before it is built: the cube on the palm, every finger curled round it.

The spin's proposal asks for a grasp in which the palm carries the cube and the fingers enclose it,
so that the palm, not the pads' twist, takes the tilt. This script forms the nearest grasp this
hand has (the palm grasp with all four fingers fully curled and a lighter thumb, `CURLED`) and asks
three things of it, each judged by the cube (`hand.open_loop`):

- **the swing**: the thumb's swing set to 0.2 … 1.0, each setting held 1 s (`try_couple`);
- **a prescribed turn** to 45° and 90° by a stiff servo on the cube's yaw (`prescribed_turn`);
- **an ideal couple** of 0.1, 0.2 and 0.3 N·m about the palm normal (`ideal_couple`);
- **the couple repeated**: 0.3 N·m raised over 2 s and lowered over 1 s, four times; then once more
  with the middle and ring fingers let go to 0.7 and the thumb tip to 0.2 while it is on, and
  curled again before it is lowered.

One JSON line each. Measured, not built: no funnel uses this grasp.

    python scripts/spin_enclosed_palm.py [--workers 2]
"""

from __future__ import annotations

from cases import print_cases

from hand.open_loop import SWING, CubeMotion, motion
from hand.scenes import INITIAL_GRASP, CubeScene, CubeSceneConfig
from hand.spin_probes import Couple, couple_on_cube, ideal_couple, prescribed_turn, try_couple

CURLED = {**{f"{finger}.{chamber}": 1.0 for finger in ("index", "middle", "ring", "little")
             for chamber in ("proximal", "distal")}, "thumb.tip": 0.4}  # on top of the palm grasp


LET_GO = {"middle.proximal": 0.7, "middle.distal": 0.7, "ring.proximal": 0.7, "ring.distal": 0.7, "thumb.tip": 0.2}


def repeated_couple(torque_nm: float, times: int, let_go: dict[str, float]) -> list[tuple[str, CubeMotion]]:
    """The couple raised and lowered `times` times, then once more with `let_go` set (1 s) while it is
    on and the grasp's actuation back (1 s) before it is lowered."""
    scene = CubeScene(CubeSceneConfig(grasp="palm", initial_actuation={**INITIAL_GRASP, **CURLED}, hand="v2.3"))
    try:
        start, actuation = scene.cube_pose(), scene.actuation()
        scene.command(actuation)
        apply = couple_on_cube(scene)

        def couple(let_go: dict[str, float] | None = None) -> tuple[CubeMotion, CubeMotion]:
            for k in range(1, 11):
                apply(0.2, torque_nm * k / 10)
            if let_go:
                changed = actuation.copy()
                for name, value in let_go.items():
                    changed[scene.actuators.index(name)] = value
                scene.command(changed)
                apply(1.0, torque_nm)
                scene.command(actuation)  # curled again
                apply(1.0, torque_nm)
            on = motion(scene, start)
            for k in range(10):
                apply(0.1, torque_nm * (1 - (k + 1) / 10))
            apply(0.5, 0.0)
            return on, motion(scene, start)

        path = []
        for n in range(times):
            on, off = couple()
            path += [(f"couple {n + 1} on", on), (f"couple {n + 1} off", off)]
        on, off = couple(let_go)
        return [*path, ("let go, curled again, on", on), ("let go, curled again, off", off)]
    finally:
        scene.close()


def run(case: tuple[str, float]) -> dict[str, object]:
    kind, value = case
    if kind == "swing":
        path = try_couple(Couple([{SWING: round(0.2 * k, 1)} for k in range(1, 6)], CURLED, grasp="palm"))
        return {"case": "the swing", "path": [{"swing": s[SWING], **m.as_dict()} for s, m in path]}
    if kind == "turn":
        return {"case": "prescribed turn", **prescribed_turn(grasp="palm",
                                                             initial_actuation={**INITIAL_GRASP, **CURLED}).as_dict()}
    if kind == "repeated":
        path = repeated_couple(value, 4, LET_GO)
        steps = [{"step": k, **m.as_dict()} for k, m in path]
        return {"case": "the couple repeated", "couple_nm": value, "path": steps}
    outcome = ideal_couple(value, grasp="palm", initial_actuation={**INITIAL_GRASP, **CURLED})
    return {"case": "ideal couple", "couple_nm": value, **outcome.as_dict()}


def main() -> None:
    cases = [("repeated", 0.3), ("swing", 0.0), ("turn", 0.0), ("couple", 0.1), ("couple", 0.2), ("couple", 0.3)]
    print_cases(run, cases, __doc__.splitlines()[0], width=False)


if __name__ == "__main__":
    main()
