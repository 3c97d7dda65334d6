"""Free motion: the hand with nothing touching it, sampled on a grid and fitted, once per hand.

The free-motion model f_free(a) is what Δs = s − f_free(a) subtracts. Its samples come from the
simulated hand with gravity on, the palm up and no object; the groups (`free_groups`) are the
paper's per-actuator models. Independent branches of the hand are walked in one world at once.
"""

from __future__ import annotations

import hashlib
import itertools
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import funnels.deformation as deformation_module
from funnels.calibration import calibrate
from funnels.deformation import FreeGroup, FreeMotionModel
from hand.simulation import HandSimulation
from hand.spec import DEFAULT_HAND, STRAIN_KINDS, HandSpec

FREE_LEVELS = {1: 17, 2: 9}  # per number of actuators in a group: 17 levels, or a 9×9 grid
FREE_SETTLE_S = 0.6  # each grid point is read after this long at its actuation
FREE_MLP_HIDDEN = (5, 3)  # the paper's free-motion network
FREE_MOTION_SOURCES = ("spec.py", "model.py", "pneumatics.py", "sensors.py", "simulation.py", "bullet.py",
                       "free_motion.py")  # the code free motion depends on: a change re-makes the calibration


def calibration_fingerprint(spec: HandSpec) -> str:
    """What shapes the free-motion model: the hand's numbers, the code that simulates free motion and
    the code that fits it, the grid, the settle time and the network's size. A cache under another
    fingerprint is stale."""
    digest = hashlib.sha256()
    for name in FREE_MOTION_SOURCES:
        digest.update((Path(__file__).parent / name).read_bytes())
    digest.update(Path(deformation_module.__file__).read_bytes())  # the MLP and its fit
    levels = "-".join(str(v) for v in FREE_LEVELS.values())
    hidden = "x".join(str(h) for h in FREE_MLP_HIDDEN)
    return f"{spec.fingerprint()}-{digest.hexdigest()[:12]}-l{levels}-s{FREE_SETTLE_S:g}-h{hidden}"


def free_groups(spec: HandSpec) -> list[FreeGroup]:
    """Which actuators move which sensors with nothing touching the hand (the paper's per-actuator models)."""
    sided = {side.finger: side.name for side in spec.side_bends}
    groups = []
    for f in spec.fingers:  # a finger with a side chamber: that chamber alone moves its lateral strain
        kinds = [k for k in STRAIN_KINDS if not (f.name in sided and k == "lateral")]
        strains = tuple(f"{f.name}.strain.{k}" for k in kinds)
        groups.append(FreeGroup((f"{f.name}.proximal", f"{f.name}.distal"), strains))
        if f.name in sided:
            groups.append(FreeGroup((sided[f.name],), (f"{f.name}.strain.lateral",)))
    groups.append(FreeGroup(("thumb.tip",), tuple(f"thumb.strain.{k}" for k in STRAIN_KINDS)))
    groups += [FreeGroup((b.name,), (f"thumb.bend.{i}",)) for i, b in enumerate(spec.thumb.scaffold, start=1)]
    return groups


def grid_points(n_actuators: int, levels: int) -> list[tuple[float, ...]]:
    """A dense grid over 0..1, walked as a serpentine so each point starts from its neighbour's pose."""
    grid = np.linspace(0.0, 1.0, levels)
    if n_actuators == 1:
        return [(float(g),) for g in grid]
    return [(float(g1), float(g2)) for i, g1 in enumerate(grid) for g2 in (grid if i % 2 == 0 else grid[::-1])]


def free_motion_samples(spec: HandSpec, actuators: tuple[str, ...], points: list[tuple[float, ...]],
                        settle_s: float = FREE_SETTLE_S) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """(actuation, sensors) pairs of the hand with no object, one per point, the rest vented.

    Gravity is on and the palm up: the free model is what the hand reads with nothing touching it.
    """
    sim = HandSimulation(spec, gravity=True)
    try:
        index = [spec.actuators.index(a) for a in actuators]
        for point in points:
            a = np.zeros(len(spec.actuators))
            a[index] = point
            sim.command(a)
            sim.advance(settle_s)
            yield a, sim.read()
    finally:
        sim.close()


def _branches(sim: HandSimulation, tops: list[int], group: FreeGroup) -> set[int]:
    """The tops of the joints a group's chambers drive and its sensors read."""
    incidence, readout = sim.model.layout.incidence, sim.sensor_model.G
    joints = {int(j) for a in group.actuators for j in np.flatnonzero(incidence[sim.actuators.index(a)])}
    joints |= {int(j) for s in group.sensors for j in np.flatnonzero(readout[sim.sensors.index(s)])}
    return {tops[j] for j in joints}


def free_motion_lanes(sim: HandSimulation, groups: list[FreeGroup],
                      tops: list[int] | None = None) -> list[list[FreeGroup]]:
    """Groups that may be sampled at once: one lane per set of branches, its groups one after another.

    A group's branches are the tops (`HandSimulation.branch_tops`) of the joints its chambers drive
    and its sensors read. Groups that share a branch (the thumb's chambers are stacked on each other)
    go in one lane, walked one after another; lanes share nothing. Each finger is a lane of its own
    (the little finger's branch starts at the palm bellows, which carries it).
    """
    tops = sim.branch_tops() if tops is None else tops
    lanes: list[tuple[set[int], list[FreeGroup]]] = []
    for group in groups:
        mine = _branches(sim, tops, group)
        shared = [lane for lane in lanes if lane[0] & mine]
        merged = (mine.union(*(b for b, _ in shared)), [g for _, gs in shared for g in gs] + [group])
        lanes = [lane for lane in lanes if lane not in shared] + [merged]
    return [sorted(gs, key=groups.index) for _, gs in lanes]


def _vented_readings(spec: HandSpec, settle_s: float) -> Iterator[np.ndarray]:
    """What the vented hand reads every `settle_s` from a new world, as it sags under gravity and
    settles; once two readings agree to 1e-12, the last is repeated instead of simulated."""
    sim = HandSimulation(spec, gravity=True)
    try:
        previous = None
        while True:
            sim.advance(settle_s)
            reading = sim.read()
            yield reading
            if previous is not None and np.max(np.abs(reading - previous)) < 1e-12:
                break
            previous = reading
    finally:
        sim.close()
    while True:
        yield reading


def free_motion_samples_at_once(spec: HandSpec, groups: list[FreeGroup],
                                points: dict[FreeGroup, list[tuple[float, ...]]], settle_s: float = FREE_SETTLE_S,
                                ) -> Iterator[tuple[FreeGroup, np.ndarray, np.ndarray]]:
    """(group, actuation, sensors) for every group's points, as `free_motion_samples` gives them one
    group at a time, but with the independent lanes (`free_motion_lanes`) walked in one world.

    Each group starts as in a world of its own: its lane's joints straight and still, its chambers
    vented. Its j-th sample carries its own actuation (the rest 0) and, outside its lane, what a
    vented hand reads j settle times after it starts. So the samples are those of separate worlds,
    to within the solver's tolerance: Bullet stops iterating on the residual of all rows, so the
    other lanes' motion shifts a sensor by up to ~3e-6 (`tests/test_hand.py` compares). The
    calibration takes the longest lane's time instead of the sum of all.
    """
    longest = max(len(p) for p in points.values())
    vented = list(itertools.islice(_vented_readings(spec, settle_s), longest))
    sim = HandSimulation(spec, gravity=True)
    try:
        tops = sim.branch_tops()
        lanes = [_Lane.of(sim, tops, lane, points) for lane in free_motion_lanes(sim, groups, tops)]
        actuation = np.zeros(len(spec.actuators))
        for k in range(max(len(lane.walk) for lane in lanes)):
            walking = [lane for lane in lanes if k < len(lane.walk)]  # a finished lane holds its last pose
            restarting = [lane for lane in walking if lane.starts_a_group(k)]
            for lane in restarting:
                actuation[lane.chambers] = 0.0
            for lane in walking:
                group, point, _ = lane.walk[k]
                actuation[[spec.actuators.index(a) for a in group.actuators]] = point
            sim.command(actuation)
            for lane in restarting:
                sim.restart_branch(lane.joints, lane.chambers)
            sim.advance(settle_s)
            reading = sim.read()
            for lane in walking:
                group, point, step = lane.walk[k]
                own, sample = np.zeros(len(spec.actuators)), vented[step].copy()
                own[[spec.actuators.index(a) for a in group.actuators]] = point
                sample[lane.sensors] = reading[lane.sensors]
                yield group, own, sample
    finally:
        sim.close()


@dataclass(frozen=True)
class _Lane:
    """One lane of `free_motion_lanes`: its branch's joints, the sensors and chambers on them, and the
    walk of (group, point, the point's step in its group's own walk)."""

    joints: list[int]
    sensors: np.ndarray
    chambers: list[int]
    walk: list[tuple[FreeGroup, tuple[float, ...], int]]

    @classmethod
    def of(cls, sim: HandSimulation, tops: list[int], groups: list[FreeGroup],
           points: dict[FreeGroup, list[tuple[float, ...]]]) -> _Lane:
        mine = set().union(*(_branches(sim, tops, g) for g in groups))
        joints = [j for j, top in enumerate(tops) if top in mine]
        incidence, readout = sim.model.layout.incidence, sim.sensor_model.G
        return cls(joints, np.flatnonzero(np.any(readout[:, joints] != 0, axis=1)),
                   [c for c in range(len(sim.actuators)) if np.any(incidence[c, joints] != 0)],
                   [(g, p, step) for g in groups for step, p in enumerate(points[g])])

    def starts_a_group(self, k: int) -> bool:
        """Whether step k begins the walk of a group after another (its branch must start afresh)."""
        return k > 0 and self.walk[k][2] == 0


def calibrate_hand(spec: HandSpec = DEFAULT_HAND, cache_dir: Path | None = None,
                   show_progress: bool = True) -> FreeMotionModel:
    """The hand's free-motion model: a 9×9 grid per finger, 17 levels per single actuator; cached."""
    groups = free_groups(spec)

    def sample(todo: list[FreeGroup]) -> Iterator[tuple[FreeGroup, np.ndarray, np.ndarray]]:
        points = {g: grid_points(len(g.actuators), FREE_LEVELS[len(g.actuators)]) for g in todo}
        return free_motion_samples_at_once(spec, todo, points)

    model, _ = calibrate(spec.actuators, spec.sensors, groups, sample,
                         lambda g: FREE_LEVELS[len(g.actuators)] ** len(g.actuators),
                         calibration_fingerprint(spec), cache_dir, show_progress, hidden=FREE_MLP_HIDDEN)
    return model
