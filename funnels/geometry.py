"""Geometry of an object's motion in the palm frame: how the report and the judges measure a turn."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


def turn_figures_deg(start: Rotation, end: Rotation) -> tuple[float, float]:
    """How an object turned from `start` to `end` (palm frame): about the palm normal (counter-clockwise
    positive), and how far its own normal tipped away from the palm normal. A spin is judged by these."""
    turn = end * start.inv()
    x_axis, z_axis = turn.apply([1.0, 0.0, 0.0]), turn.apply([0.0, 0.0, 1.0])
    return (float(np.degrees(np.arctan2(x_axis[1], x_axis[0]))),
            float(np.degrees(np.arccos(np.clip(z_axis[2], -1.0, 1.0)))))
