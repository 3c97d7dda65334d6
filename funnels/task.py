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

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from importlib.metadata import entry_points
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from pydantic import BaseModel

if TYPE_CHECKING:
    from funnels.tree.rig import Rig

ENTRY_POINT_GROUP = "funnels.tasks"
DEFAULT_TASK = "cube"


@dataclass(frozen=True)
class PlantNames:
    """What a sequence may name for a scene: known before any plant is built (`validate` is fast)."""

    actuators: tuple[str, ...]
    sensors: tuple[str, ...]
    fingers: tuple[str, ...]  # contact groups: `entry.contact`, conditions


def fingers_of(sensors: tuple[str, ...]) -> tuple[str, ...]:
    """A finger is the first part of a sensor name: `ring.strain.twist` belongs to `ring`."""
    return tuple(dict.fromkeys(s.split(".", 1)[0] for s in sensors))


class Task:
    """One kind of scene. Subclass it, set `name`, `scene_model` and `seed_effect`, and register it.

    `names` must not build a plant (it runs on every `validate`); `build_rig` may take seconds.
    """

    name: ClassVar[str]
    scene_model: ClassVar[type[BaseModel]]
    seed_effect: ClassVar[str] = "nothing: the plant is deterministic"  # documented for users
    can_render: ClassVar[bool] = False  # its rigs give frames (`--record`, `funnels scene --png`)

    def names(self, scene: Any) -> PlantNames:
        raise NotImplementedError

    def check(self, scene: Any, skills: Mapping[str, Any], names: PlantNames) -> list[tuple[tuple[Any, ...], str]]:
        """What the schema cannot check for this task: (path in the file, message) pairs."""
        return []

    def build_rig(self, scene: Any, seed: int, cache_dir: Path | None, show_progress: bool) -> Rig:
        raise NotImplementedError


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
