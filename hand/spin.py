"""The pinched cube turned 90° counter-clockwise on hand v4 (and v5), open loop, judged by the cube.

Hand v4 is v3 with a side chamber on the middle and the ring finger (`hand.spec.SideBendSpec`). From the pinch
(the thumb pad on the cube's near face, the middle and ring pads on its far face), a path (`SpinPath`) ramps both
side chambers and the thumb's swing (with its roll, flex and tip) together over `ramp_s`, then holds them:
- the swing carries the thumb's pad along the near face towards the little finger (+x);
- the side chambers carry the middle and ring pads along the far face towards the index finger (−x).

The two make the couple about the palm normal that a turn about the cube's centre needs; v3's fingers have no
such motion (their abduction bellows turn the pinched cube under 1°). The pads give as the diagonal comes round
because the fingers are soft. The cube is judged `hold_s` after the ramp with the actuation still held: the turn
is kept by the pads that made it; ramped back to the grasp's actuation the cube turns back with them.

`SPIN_BY_WIDTH` holds a path for each width it was found at (2.8 and 4.0-4.5 cm; none at 3.6 cm or from 5.0 cm
up). `candidates`/`refinements` (a grid), `width_paths` and `local_paths` (random paths and steps about one) are
the deterministic searches that found them; `python scripts/spin_side_bend.py` runs them and `--replay` replays
the kept ones. These paths show what the plant can do; `sequences/cube_reconfiguration.yaml` turns the cube on
hand v5 with a path of the same family.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from funnels.plant import Plant, PlantFault
from hand.open_loop import CubeMotion, motion
from hand.scenes import CubeScene, CubeSceneConfig
from hand.spec import HandSpec

SWING, ROLL, FLEX, TIP = "thumb.scaffold.2", "thumb.scaffold.3", "thumb.scaffold.1", "thumb.tip"
SIDES = ("middle.side", "ring.side")
TICK_S = 0.5  # the ramp's set-points, as a slow operator's: the plant settles within each
EASE_S = 2.0  # how long a path's ease back takes (`SpinPath.ease`)
# A turn: 90° ± 10° counter-clockwise, tilted under 10°, the centre moved under 1 cm, held.
TURN_DEG, TURN_TOLERANCE_DEG, MAX_TILT_DEG, MAX_DRIFT_M = 90.0, 10.0, 10.0, 0.01
LET_GO_MARGIN = -100.0  # below any held cube's: at worst 270° from the turn (−26), tilted 180° (−17)


@dataclass(frozen=True)
class SpinPath:
    """Both side chambers to their levels and the thumb's swing, roll, flex and tip changed by these amounts
    (from the pinch's own, within 0..1), all ramped together over `ramp_s`, then held `hold_s`."""

    middle_side: float
    ring_side: float
    swing: float
    roll: float = 0.0
    flex: float = 0.0
    tip: float = 0.0
    ramp_s: float = 10.0
    hold_s: float = 2.0
    # Then, if > 0, ease this fraction of the way back to the grasp over `EASE_S` and hold `hold_s` again: a cube
    # that snapped past the turn settles onto its new faces in the pinch (the 2.8 cm cube).
    ease: float = 0.0

    def target(self, actuators: tuple[str, ...], grasp: np.ndarray, hand: str) -> np.ndarray:
        """The actuation the ramp ends at, from the grasp."""
        target = grasp.copy()
        for name, level in zip(SIDES, (self.middle_side, self.ring_side), strict=True):
            if name in actuators:
                target[actuators.index(name)] = level
            elif level:
                raise ValueError(f"hand {hand} has no {name}: only v4 can run a path that uses it")
        for name, change in ((SWING, self.swing), (ROLL, self.roll), (FLEX, self.flex), (TIP, self.tip)):
            i = actuators.index(name)
            target[i] = float(np.clip(grasp[i] + change, 0.0, 1.0))
        return target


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
        """How far inside the turn's limits the cube ended, in units of each limit (negative: outside). A cube let
        go ranks below every held one (at −1 it would rank above a held cube turned 63° of 90°: 1 − 27/10)."""
        if self.end is None or not self.end.held:
            return LET_GO_MARGIN
        return min(1.0 - abs(self.end.yaw_deg - TURN_DEG) / TURN_TOLERANCE_DEG,
                   1.0 - self.end.tilt_deg / MAX_TILT_DEG, 1.0 - self.drift_m / MAX_DRIFT_M)

    @property
    def turned(self) -> bool:
        return self.margin > 0.0

    def as_dict(self) -> dict[str, object]:
        return {"path": asdict(self.path), "width_m": self.width_m, "turned": self.turned,
                "margin": round(self.margin, 3), "drift_mm": round(self.drift_m * 1000, 1),
                **({"end": self.end.as_dict()} if self.end else {"fault": self.fault})}


def _ramp(plant: Plant, start: np.ndarray, end: np.ndarray, seconds: float) -> None:
    ticks = max(1, round(seconds / TICK_S))
    for k in range(1, ticks + 1):
        plant.command(start + (end - start) * k / ticks)
        plant.advance(TICK_S)


def run_path(plant: Plant, path: SpinPath, hand: str = "v4") -> None:
    """Ramp the plant from its present actuation (the grasp) to the path's end in `TICK_S` steps, then hold; then
    ease it part of the way back and hold again, if the path says so."""
    held = plant.actuation()
    target = path.target(tuple(plant.actuators), held, hand)
    _ramp(plant, held, target, path.ramp_s)
    plant.advance(path.hold_s)
    if path.ease > 0.0:
        reached = plant.actuation()  # the target as the valves took it (within 0..1)
        _ramp(plant, reached, reached + (held - reached) * path.ease, EASE_S)
        plant.advance(path.hold_s)


def replay_spin(path: SpinPath, width_m: float = 0.045, hand: str = "v4",
                inclination_deg: float = 0.0, spec: HandSpec | None = None,
                grasp: dict[str, float] | None = None) -> SpinOutcome:
    """Form `hand`'s pinch (or `grasp`), run the path, hold it, and judge the cube (`spec`: a copy of the hand)."""
    scene = CubeScene(CubeSceneConfig(grasp="pinch", cube_width_m=width_m, hand=hand, initial_actuation=grasp,
                                      palm_inclination_deg=inclination_deg), spec)
    try:
        start = scene.cube_pose()
        run_path(scene, path, hand)
        return SpinOutcome(path, width_m, motion(scene, start))
    except PlantFault as fault:
        return SpinOutcome(path, width_m, None, str(fault))
    finally:
        scene.close()


# The first search: the side chambers and the swing only, judged at 4.5 cm. Its best turns the cube there and
# nowhere else.
SIDE_LEVELS = (0.5, 0.6, 0.7, 0.8)
SWING_LEVELS = (0.2, 0.22, 0.24)
RAMPS_S = (6.0, 10.0)


def candidates() -> list[SpinPath]:
    """The grid search's first stage, in a fixed order."""
    return [SpinPath(m, r, s, ramp_s=t)
            for m in SIDE_LEVELS for r in SIDE_LEVELS for s in SWING_LEVELS for t in RAMPS_S]


def refinements(path: SpinPath) -> list[SpinPath]:
    """The grid search's second stage: a finer grid about the first stage's best (its own levels excluded)."""
    found = []
    for dm in (-0.05, 0.0, 0.05, 0.1):
        for dr in (-0.05, 0.0, 0.05):
            for ds in (-0.01, 0.0, 0.01, 0.02):
                for ramp in (path.ramp_s, path.ramp_s * 1.4):
                    candidate = SpinPath(round(path.middle_side + dm, 3), round(path.ring_side + dr, 3),
                                         round(path.swing + ds, 3), ramp_s=ramp)
                    if candidate != path and 0.0 <= candidate.middle_side <= 1.0 and 0.0 <= candidate.ring_side <= 1.0:
                        found.append(candidate)
    return found


def best(outcomes: list[SpinOutcome]) -> SpinOutcome:
    """The one furthest inside the limits; the first of equals (the grid's order decides ties)."""
    return max(outcomes, key=lambda o: o.margin)


GRID_SPIN = SpinPath(middle_side=0.85, ring_side=0.45, swing=0.24, ramp_s=14.0)  # the grid search's best

# The second search (`--search robust`, the default): the thumb's roll, flex and tip as well, each path judged by
# its worst of three widths, so that the turn it finds is not a single width's: the third search's random paths
# at 4.5 cm (`width_paths`, below), then two rounds of random steps, each about the best so far.
ROBUST_WIDTHS_M = (0.044, 0.045, 0.046)
ROBUST_LOCAL_SEED, ROBUST_LOCAL_PATHS = 40, 40
ROBUST_LOCAL_STEPS = ((0.08, 0.08, 0.03, 0.04, 0.03, 0.04),  # of middle_side, ring_side, swing, roll, flex, tip
                      (0.04, 0.04, 0.015, 0.02, 0.02, 0.02))


def local_paths(around: SpinPath, seed: int, n: int, step: tuple[float, ...]) -> list[SpinPath]:
    """`n` random steps about `around`: normal, with these standard deviations, of its six levels and changes."""
    rng = np.random.default_rng(seed)
    base = np.array([around.middle_side, around.ring_side, around.swing, around.roll, around.flex, around.tip])
    paths = []
    for _ in range(n):
        v = base + rng.normal(0.0, 1.0, 7)[:6] * np.array(step)  # the seventh draw was the ramp's, unused
        ramp = float(rng.choice([6.0, 8.0, 10.0]))
        v[3] = max(0.0, v[3])
        paths.append(SpinPath(*(round(float(x), 3) for x in v), ramp_s=ramp))
    return paths


def worst_of(outcomes: list[SpinOutcome]) -> SpinOutcome:
    """A path judged at several widths is as good as its worst."""
    return min(outcomes, key=lambda o: o.margin)


# Found by `python scripts/spin_side_bend.py`: the one of 160 paths that meets the turn's limits at each of 4.4,
# 4.5 and 4.6 cm.
V4_SPIN = SpinPath(middle_side=0.679, ring_side=0.831, swing=0.26, roll=0.068, flex=-0.052, tip=0.09, ramp_s=10.0)


# The third search (`--search width`): one path per width. V4_SPIN's ranges were chosen at 4.5 cm; a wider cube needs
# more swing (its pads travel further round it) and both side chambers over more of
# their range. Random paths over these ranges, then two rounds of random steps about the best so far, then the
# overshoots eased back (`EASES`, below), each judged at that width alone.
WIDTH_SEED, WIDTH_PATHS, WIDTH_LOCAL_PATHS = 2, 80, 60
WIDTH_LOCAL_STEPS = ((0.08, 0.08, 0.05, 0.05, 0.04, 0.05),  # two rounds, each about the best so far
                     (0.04, 0.04, 0.025, 0.025, 0.02, 0.025))


def width_swing_range(width_m: float) -> tuple[float, float]:
    """The swing's change to search at `width_m`: up to +0.3 at 4.5 cm and below, 0.3 more per centimetre above."""
    return 0.1, float(np.clip(0.3 + 30.0 * (width_m - 0.045), 0.3, 0.8))


def width_paths(width_m: float, seed: int = WIDTH_SEED, n: int = WIDTH_PATHS) -> list[SpinPath]:
    rng = np.random.default_rng(seed)
    paths = []
    for _ in range(n):
        middle, ring, swing = rng.uniform(0.2, 1.0), rng.uniform(0.2, 1.0), rng.uniform(*width_swing_range(width_m))
        roll = rng.choice([0.0, rng.uniform(0.0, 0.4)])  # half of the paths roll the thumb
        flex, tip, ramp = rng.uniform(-0.25, 0.15), rng.uniform(-0.15, 0.3), rng.choice([8.0, 14.0])
        paths.append(SpinPath(round(float(middle), 2), round(float(ring), 2), round(float(swing), 3),
                              round(float(roll), 2), round(float(flex), 2), round(float(tip), 2), ramp_s=float(ramp)))
    return paths


# The width search's last stage: a cube that snapped past the turn may settle onto its new faces when the
# pinch eases back. Each held, flat, near path that turned the cube past the tolerance is tried with these eases.
EASES = (0.1, 0.2, 0.35, 0.5)


def overshoots(outcomes: list[SpinOutcome]) -> list[SpinPath]:
    """The paths that left the cube held, flat and near, but turned past 90° + the tolerance: in the order given."""
    return [o.path for o in outcomes if o.end is not None and o.end.held and o.end.tilt_deg < MAX_TILT_DEG
            and o.drift_m < MAX_DRIFT_M and o.end.yaw_deg > TURN_DEG + TURN_TOLERANCE_DEG]


def eased(paths: list[SpinPath]) -> list[SpinPath]:
    return [replace(p, ease=e) for p in paths for e in EASES]


# Found by `python scripts/spin_side_bend.py --search width --widths 0.04` (17 of its 200 paths meet the turn's
# limits): a path of its own turns the 4.0 cm cube.
V4_SPIN_40 = SpinPath(middle_side=0.981, ring_side=0.394, swing=0.286, roll=0.0, flex=-0.163, tip=0.053, ramp_s=6.0)
# At 2.8 cm the same search comes no nearer than +94.1°, 12.9 mm away, or, eased back 0.35, +103.2°, 3.5 mm. Two rounds
# of 29 steps about that one, each eased three ways, found this: the ramp snaps the cube past the turn, and easing
# 0.45 of the way back settles it.
V4_SPIN_28 = SpinPath(middle_side=0.643, ring_side=0.289, swing=0.271, roll=0.0, flex=-0.193, tip=0.083, ramp_s=8.0,
                      ease=0.45)
# Found by `python scripts/spin_side_bend.py --search width --widths 0.042` (8 of its 200 paths meet the turn's
# limits): it turns the 4.1-4.25 cm cubes, which V4_SPIN tilts and V4_SPIN_40 turns short.
V4_SPIN_42 = SpinPath(middle_side=0.894, ring_side=0.476, swing=0.287, roll=0.032, flex=-0.145, tip=0.041, ramp_s=6.0)
# At 4.3 cm the width search comes no nearer than +78.7°, 11.7 mm away. Two rounds of `--search local` about V4_SPIN_42,
# judged by the worst of 4.2 and 4.3 cm, found this: it meets the turn's limits at 4.2 and 4.3 cm, but not at 4.25 or
# 4.35 cm; a third round, judged at 4.25, 4.3 and 4.35 cm, found none that meets it at all
# three (its nearest carried the centre 11.6-11.7 mm).
V4_SPIN_43 = SpinPath(middle_side=0.937, ring_side=0.49, swing=0.31, roll=0.019, flex=-0.16, tip=0.016, ramp_s=8.0)
# Each kept path, by the width it was found at (`scripts/spin_side_bend.py --replay --per-width`).
SPIN_BY_WIDTH: dict[float, SpinPath] = {0.028: V4_SPIN_28, 0.040: V4_SPIN_40, 0.042: V4_SPIN_42, 0.043: V4_SPIN_43,
                                        0.045: V4_SPIN}
