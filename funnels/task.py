"""Tasks are the seam between control and plants: what a sequence's `scene.task` names.

A task is one object, registered through the entry-point group `funnels.tasks` (pyproject.toml):

    [project.entry-points."funnels.tasks"]
    cube = "hand.tasks:CUBE_TASK"

It supplies its scene model (pydantic, with `task: Literal[<its name>]`), the actuator and sensor
names a sequence may use, checks that only it can make, and its rig: the plant, the demonstrator
and what it measures and adds to the report. `funnels/` finds tasks by entry point only and never
imports a plant package; the simulated hand (`hand/`) registers `cube` and `table`, this package
registers the analytic `linear` plant.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cache
from importlib.metadata import entry_points
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from pydantic import BaseModel
from scipy.spatial.transform import Rotation

from funnels.controller import Deformation
from funnels.deformation import Normaliser
from funnels.geometry import ObjectMotion
from funnels.plant import Plant
from funnels.verdict import judged_by_the_object

if TYPE_CHECKING:
    from funnels.tree.schema import Demo

ENTRY_POINT_GROUP = "funnels.tasks"


@dataclass(frozen=True)
class PlantNames:
    """What a sequence may name for a scene: known before any plant is built (`validate` is fast)."""

    actuators: tuple[str, ...]
    sensors: tuple[str, ...]
    fingers: tuple[str, ...]  # contact groups: `entry.contact`, conditions


def fingers_of(sensors: tuple[str, ...]) -> tuple[str, ...]:
    """A finger is the first part of a sensor name: `ring.strain.twist` belongs to `ring`."""
    return tuple(dict.fromkeys(s.split(".", 1)[0] for s in sensors))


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
    # what the log records every tick (forces, positions); default, where the object's pose is known: its motion
    measure: Callable[[], dict[str, float]] | None = None
    observe: Callable[[dict[str, Any], frozenset[str]], None] | None = None  # every tick's record, running names
    summary: Callable[[], dict[str, Any]] | None = None  # what the task adds to the run's report
    empirical: Callable[[list[np.ndarray]], tuple[Normaliser, np.ndarray]] | None = None  # see normaliser_for
    # the plant's whole state and the way back to it, exactly (a simulator's; a real hand has neither): what a
    # reference probe at a funnel's exit needs, which must leave the run as it would have been without it
    snapshot: Callable[[], Any] | None = None
    rewind: Callable[[Any], None] | None = None  # back to a snapshot, which is then freed

    def __post_init__(self) -> None:
        if self.measure is None and self.object_pose is not None:
            self.measure = ObjectMotion(self.object_pose)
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


@dataclass(frozen=True)
class Sweep:
    """A generalisation experiment of a task: one scene field set to each value of a grid in turn (the paper's
    Fig. 5: cube widths, palm inclinations). `label` formats a value for the table, after `scale`."""

    field: str  # the scene field, e.g. "cube_width_m"
    values: tuple[float, ...]
    label: str = "{:g}"
    scale: float = 1.0

    def label_of(self, value: float) -> str:
        return self.label.format(value * self.scale)


@dataclass(frozen=True)
class StartFields:
    """Where a task's scene puts the object's start, for the robustness sweep to perturb: an offset (x, y, z)
    field, a turn about the palm normal (degrees), and the seed's own jitter, which the sweep sets to 0."""

    offset: str
    yaw_deg: str
    jitter: str


class Task:
    """One kind of scene. Subclass it, set `name`, `scene_model` and `seed_effect`, and register it.

    `names` must not build a plant (it runs on every `validate`); `build_rig` may take seconds. What a task's
    experiments vary is the task's to say: `sweeps` (by experiment name), `plotted_dim` (the Δs dimension
    Fig. 5 plots; default the funnel's first target dimension) and `start_fields` (for the robustness sweep;
    None: its start cannot be perturbed).
    """

    name: ClassVar[str]
    scene_model: ClassVar[type[BaseModel]]
    seed_effect: ClassVar[str] = "nothing: the plant is deterministic"  # documented for users
    can_render: ClassVar[bool] = False  # its rigs give frames (`--record`, `funnels scene --png`)
    sweeps: ClassVar[Mapping[str, Sweep]] = {}
    plotted_dim: ClassVar[str | None] = None
    start_fields: ClassVar[StartFields | None] = None

    def names(self, scene: Any) -> PlantNames:
        raise NotImplementedError

    def check(self, scene: Any, skills: Mapping[str, Any], names: PlantNames) -> list[tuple[tuple[Any, ...], str]]:
        """What the schema cannot check for this task: (path in the file, message) pairs."""
        return []

    def build_rig(self, scene: Any, seed: int, cache_dir: Path | None, show_progress: bool) -> Rig:
        raise NotImplementedError

    def judge_skill(self, sequence: Any, skill: dict[str, Any], report: dict[str, Any]) -> tuple[str, str]:
        """A skill's verdict in a sweep (robustness, estimators), by the object: (status, reason). By default an
        in-hand one: a funnel whose demonstration translated the object succeeded only if the object moved so in
        the hand (`funnels.verdict.judged_by_the_object`); a task whose skills do something else says how."""
        demo = getattr(sequence.skills.get(skill["name"]), "demo", None)
        return judged_by_the_object(skill["status"], skill.get("reason", ""), skill.get("object_delta"), demo)

    def true_jacobian(self, scene: Any, time_s: float) -> np.ndarray | None:
        """∂Δs/∂a of the scene's plant at `time_s`, sensors × actuators, where it is known exactly (an analytic
        plant's); None where it is not (a simulator's, a real hand's): the estimators experiment's reference."""
        return None


class UnknownTask(LookupError):
    def __init__(self, name: str, known: tuple[str, ...]):
        listing = ", ".join(known) if known else "none: is the package installed (pip install -e .)?"
        super().__init__(f"unknown task {name!r} (registered: {listing})")


@cache
def registered_tasks() -> dict[str, Task]:
    """Every task installed in this environment, by name (loaded once per process)."""
    tasks: dict[str, Task] = {}
    for point in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda p: p.name):
        task = point.load()
        if point.name in tasks or getattr(task, "name", None) != point.name:
            raise RuntimeError(f"entry point {point.name} = {point.value}: a task object whose name is "
                               f"{point.name!r}, registered once")
        tasks[point.name] = task
    return tasks


def get_task(name: str) -> Task:
    tasks = registered_tasks()
    if name not in tasks:
        raise UnknownTask(name, tuple(tasks))
    return tasks[name]
