"""Demonstrations → targets (Sec. V-D): the last Δs of a demonstration, on the skill's dimensions.

During a demonstration the actuation is held fixed while the operator moves the object, so every
change in Δs is the deformation that the object's motion caused.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from funnels.deformation import FreeMotionModel


def target_from_demonstration(readings: Sequence[np.ndarray], held_actuation: np.ndarray,
                              free: FreeMotionModel) -> np.ndarray:
    """The full Δs vector at the demonstration's last reading (select the target dims from it)."""
    if len(readings) == 0:
        raise ValueError("a demonstration with no readings has no target")
    return free.deformation(np.asarray(readings[-1]), held_actuation)

