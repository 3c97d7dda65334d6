"""The names a sequence may use for a scene: actuators, sensors and fingers (contact groups).

Known before any plant is built, so `validate` checks a file in milliseconds. `hand.spec` is plain
data (it imports no physics), so the cube task's names come straight from the hand's spec.
"""

from __future__ import annotations

from dataclasses import dataclass

from funnels.tree.schema import Scene


@dataclass(frozen=True)
class PlantNames:
    actuators: tuple[str, ...]
    sensors: tuple[str, ...]
    fingers: tuple[str, ...]


def fingers_of(sensors: tuple[str, ...]) -> tuple[str, ...]:
    """A finger is the first part of a sensor name: `ring.strain.twist` belongs to `ring`."""
    return tuple(dict.fromkeys(s.split(".", 1)[0] for s in sensors))


def names_for_scene(scene: Scene) -> PlantNames:
    if scene.task == "linear":
        assert scene.sensors is not None and scene.actuators is not None
        sensors = tuple(scene.sensors)
        return PlantNames(tuple(scene.actuators), sensors, fingers_of(sensors))
    from hand.spec import DEFAULT_HAND

    actuators = DEFAULT_HAND.actuators + (("arm.x", "arm.y", "arm.z") if scene.task == "table" else ())
    return PlantNames(actuators, DEFAULT_HAND.sensors, (*fingers_of(DEFAULT_HAND.sensors), "palm"))
