"""A rig: the plant a sequence runs on, with what the tree needs around it.

The tree's leaves see a Plant, the deformation (free model and normaliser), and, when the plant is
a simulator, what only it knows (object pose, true contacts, frames). Leaves never step the plant.
A task (`funnels/task.py`) builds the rig; validating a file never builds one, so never starts physics.
"""

from __future__ import annotations

import fnmatch
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.spatial.transform import Rotation

from funnels.controller import Deformation
from funnels.deformation import Normaliser
from funnels.plant import Plant
from funnels.task import fingers_of
from funnels.tree.schema import Demo

if TYPE_CHECKING:
    from funnels.tree.loader import Sequence


def turn_figures_deg(start: Rotation, end: Rotation) -> tuple[float, float]:
    """How an object turned from `start` to `end` (palm frame): about the palm normal (counter-clockwise
    positive), and how far its own normal tipped away from the palm normal. A spin is judged by these."""
    turn = end * start.inv()
    x_axis, z_axis = turn.apply([1.0, 0.0, 0.0]), turn.apply([0.0, 0.0, 1.0])
    return (float(np.degrees(np.arctan2(x_axis[1], x_axis[0]))),
            float(np.degrees(np.arccos(np.clip(z_axis[2], -1.0, 1.0)))))


@dataclass
class Rig:
    plant: Plant
    deformation: Deformation
    fingerprint: str
    restart: Callable[[], None]  # back to the scene's start (after a demonstration)
    demonstrate: Callable[[Demo], list[np.ndarray]] | None = None
    object_pose: Callable[[], tuple[np.ndarray, Rotation]] | None = None
    true_contacts: Callable[[], dict[str, float]] | None = None
    frame: Callable[[int, int], np.ndarray] | None = None  # an RGB frame (width, height); None: cannot render
    finger_rows: dict[str, list[int]] = field(default_factory=dict)
    clock: int = 0  # the executor's tick, for the records leaves keep
    measure: Callable[[], dict[str, float]] | None = None  # what the log records every tick (forces, positions)
    observe: Callable[[dict[str, Any], frozenset[str]], None] | None = None  # every tick's record, running names
    summary: Callable[[], dict[str, Any]] | None = None  # what the task adds to the run's report
    empirical: Callable[[list[np.ndarray]], tuple[Normaliser, np.ndarray]] | None = None  # see normaliser_for

    def __post_init__(self) -> None:
        sensors = tuple(self.plant.sensors)
        self.finger_rows = {f: [i for i, s in enumerate(sensors) if s.startswith(f + ".")] for f in fingers_of(sensors)}

    def close(self) -> None:
        self.plant.close()

    def normaliser_for(self, readings: list[np.ndarray]) -> tuple[Normaliser, np.ndarray]:
        """A new funnel's normaliser: the task's empirical one over the calibration and these readings
        (its demonstration), with which sensors fell back to nominal ranges; else the rig's own."""
        if self.empirical is not None:
            return self.empirical(readings)
        return self.deformation.normaliser, np.zeros(len(self.plant.sensors), bool)

    def deformation_n(self) -> np.ndarray:
        """Normalised Δs of the present state."""
        ds = self.deformation.state(self.plant.read(), self.plant.actuation())
        return self.deformation.normaliser.difference(ds)

    def touching(self, threshold: float) -> set[str]:
        """Fingers whose deformation exceeds `threshold`: contact as the hand itself senses it."""
        ds = np.abs(self.deformation_n())
        return {f for f, rows in self.finger_rows.items() if rows and ds[rows].max() > threshold}


def select_dims(sensors: tuple[str, ...], patterns: list[str]) -> tuple[str, ...]:
    """Sensor names matching the patterns, in the plant's order."""
    return tuple(s for s in sensors if any(fnmatch.fnmatch(s, p) for p in patterns))


def build_rig(sequence: Sequence, seed: int, cache_dir: Path | None = None, show_progress: bool = True) -> Rig:
    """The rig of the sequence's task, for its scene."""
    return sequence.task.build_rig(sequence.head.scene, seed, cache_dir, show_progress)
