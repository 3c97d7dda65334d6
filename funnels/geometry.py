"""Geometry of an object's motion in the palm frame: how the report and the judges measure a turn."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.spatial.transform import Rotation


def turn_figures_deg(start: Rotation, end: Rotation) -> tuple[float, float]:
    """How an object turned from `start` to `end` (palm frame): about the palm normal (counter-clockwise
    positive), and how far its own normal tipped away from the palm normal. A spin is judged by these."""
    turn = end * start.inv()
    x_axis, z_axis = turn.apply([1.0, 0.0, 0.0]), turn.apply([0.0, 0.0, 1.0])
    return (float(np.degrees(np.arctan2(x_axis[1], x_axis[0]))),
            float(np.degrees(np.arccos(np.clip(z_axis[2], -1.0, 1.0)))))


class ObjectMotion:
    """How the object has moved since the first call, in the palm frame: mm along x, y, z, its turn about the palm
    normal and its tilt in degrees, as a skill's `object_delta` gives them. The log's `measure` every tick for a
    rig that knows the object's pose and measures nothing else (`funnels.task.Rig`): what `funnels view` draws
    over the whole run."""

    def __init__(self, pose: Callable[[], tuple[np.ndarray, Rotation]]):
        self.pose = pose
        self.start: tuple[np.ndarray, Rotation] | None = None

    def __call__(self) -> dict[str, float]:
        position, rotation = self.pose()
        self.start = self.start or (position, rotation)
        moved = 1000.0 * (position - self.start[0])
        turn, tilt = turn_figures_deg(self.start[1], rotation)
        return {"object_x_mm": round(float(moved[0]), 3), "object_y_mm": round(float(moved[1]), 3),
                "object_z_mm": round(float(moved[2]), 3), "object_turn_deg": round(turn, 2),
                "object_tilt_deg": round(tilt, 2)}
