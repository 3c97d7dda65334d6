"""Item 5 (a) on hand v4: the pinched cube turned 90° counter-clockwise, open loop, judged by the cube.

Hand v4 is v3 with a side chamber on the middle and the ring finger (`hand.spec.SideBendSpec`). From v4's
pinch (v3's: the thumb pad on the cube's near face, the middle and ring pads on its far face), the path ramps
both side chambers and the thumb's swing together over `ramp_s`, then holds them:
- the swing carries the thumb's pad along the near face towards the little finger (+x);
- the side chambers carry the middle and ring pads along the far face towards the index finger (−x).

The two make the couple about the palm normal that a turn about the cube's centre needs (issue 14's first
hint); v3's fingers have no such motion (their abduction bellows turn the pinched cube under 1°,
docs/experiments.md). The pads give as the diagonal comes round (issue 14's second hint) because the
fingers are soft. The cube is judged `hold_s` after the ramp with the actuation still held: the turn is
kept by the pads that made it, and let go it springs back (the pads never slip).

`find_spin` is the deterministic grid search that chose `V4_SPIN`; `python scripts/spin_side_bend.py` runs it.
These paths are not the spin skill: they show that the plant can do what the spin funnel must learn.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from funnels.plant import PlantFault
from hand.open_loop import CubeMotion, motion
from hand.scenes import CubeScene, CubeSceneConfig
from hand.spec import HandSpec

SWING = "thumb.scaffold.2"
SIDES = ("middle.side", "ring.side")
TICK_S = 0.5  # the ramp's set-points, as a slow operator's: the plant settles within each
# Issue 14, item 5 (a): 90° ± 10° counter-clockwise, tilted under 10°, the centre moved under 1 cm, held.
TURN_DEG, TURN_TOLERANCE_DEG, MAX_TILT_DEG, MAX_DRIFT_M = 90.0, 10.0, 10.0, 0.01


@dataclass(frozen=True)
class SpinPath:
    """Both side chambers to their levels and the swing raised by `swing` over `ramp_s`, then held `hold_s`."""

    middle_side: float
    ring_side: float
    swing: float  # added to the pinch's own swing
    ramp_s: float = 10.0
    hold_s: float = 2.0


@dataclass(frozen=True)
class SpinOutcome:
    path: SpinPath
    width_m: float
    end: CubeMotion | None  # None: the plant faulted (the cube dropped or the simulation diverged)
    fault: str = ""

    @property
    def drift_m(self) -> float:
        return float("inf") if self.end is None else float(np.hypot(self.end.dx_m, self.end.dy_m))

    @property
    def margin(self) -> float:
        """How far inside item 5 (a) the cube ended, in units of each limit (negative: outside)."""
        if self.end is None or not self.end.held:
            return -1.0
        return min(1.0 - abs(self.end.yaw_deg - TURN_DEG) / TURN_TOLERANCE_DEG,
                   1.0 - self.end.tilt_deg / MAX_TILT_DEG, 1.0 - self.drift_m / MAX_DRIFT_M)

    @property
    def turned(self) -> bool:
        return self.margin > 0.0

    def as_dict(self) -> dict[str, object]:
        return {"path": asdict(self.path), "width_m": self.width_m, "turned": self.turned,
                "margin": round(self.margin, 3), "drift_mm": round(self.drift_m * 1000, 1),
                **({"end": self.end.as_dict()} if self.end else {"fault": self.fault})}


def replay_spin(path: SpinPath, width_m: float = 0.045, hand: str = "v4",
                inclination_deg: float = 0.0, spec: HandSpec | None = None,
                grasp: dict[str, float] | None = None) -> SpinOutcome:
    """Form `hand`'s pinch (or `grasp`), run the path, hold it, and judge the cube (`spec`: a copy of the hand)."""
    scene = CubeScene(CubeSceneConfig(grasp="pinch", cube_width_m=width_m, hand=hand, initial_actuation=grasp,
                                      palm_inclination_deg=inclination_deg), spec)
    try:
        start, grasp = scene.cube_pose(), scene.actuation()
        target = grasp.copy()
        for name, level in zip(SIDES, (path.middle_side, path.ring_side), strict=True):
            if name in scene.actuators:
                target[scene.actuators.index(name)] = level
            elif level:
                raise ValueError(f"hand {hand} has no {name}: only v4 can run a path that uses it")
        target[scene.actuators.index(SWING)] += path.swing
        ticks = max(1, round(path.ramp_s / TICK_S))
        for k in range(1, ticks + 1):
            scene.command(grasp + (target - grasp) * k / ticks)
            scene.advance(TICK_S)
        scene.advance(path.hold_s)
        return SpinOutcome(path, width_m, motion(scene, start))
    except PlantFault as fault:
        return SpinOutcome(path, width_m, None, str(fault))
    finally:
        scene.close()


SIDE_LEVELS = (0.5, 0.6, 0.7, 0.8)
SWING_LEVELS = (0.2, 0.22, 0.24)
RAMPS_S = (6.0, 10.0)


def candidates() -> list[SpinPath]:
    """`find_spin`'s grid, in a fixed order."""
    return [SpinPath(m, r, s, t) for m in SIDE_LEVELS for r in SIDE_LEVELS for s in SWING_LEVELS for t in RAMPS_S]


def refinements(path: SpinPath) -> list[SpinPath]:
    """The second stage: a finer grid about the first stage's best (its own levels excluded)."""
    found = []
    for dm in (-0.05, 0.0, 0.05, 0.1):
        for dr in (-0.05, 0.0, 0.05):
            for ds in (-0.01, 0.0, 0.01, 0.02):
                for ramp in (path.ramp_s, path.ramp_s * 1.4):
                    candidate = SpinPath(round(path.middle_side + dm, 3), round(path.ring_side + dr, 3),
                                         round(path.swing + ds, 3), ramp)
                    if candidate != path and 0.0 <= candidate.middle_side <= 1.0 and 0.0 <= candidate.ring_side <= 1.0:
                        found.append(candidate)
    return found


def best(outcomes: list[SpinOutcome]) -> SpinOutcome:
    """The one furthest inside the limits; the first of equals (the grid's order decides ties)."""
    return max(outcomes, key=lambda o: o.margin)


# Found by `python scripts/spin_side_bend.py` (session 17): the best of its 96 paths and their 95 refinements at
# 4.5 cm (4 and 2 of them turn the cube as item 5 (a) asks: a narrow region, docs/experiments.md).
V4_SPIN = SpinPath(middle_side=0.85, ring_side=0.45, swing=0.24, ramp_s=14.0)
