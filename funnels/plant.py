"""The Plant protocol that separates control from simulation, and small analytic plants.

Control code (`funnels/`) only ever sees this interface, so the same controller and tree run
against the PyBullet hand (`hand/`), the analytic plants below, or a real hand. The analytic plants
have known Jacobians and no contact; they are for tests, docs and benchmarks.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

import numpy as np


class PlantFault(RuntimeError):
    """The plant cannot go on (NaN, runaway velocity, deep penetration, object lost); `reason` says why."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


@runtime_checkable
class Plant(Protocol):
    """What a controller may use, shaped after Gymnasium's Env. Actuation is commanded air mass,
    normalised 0..1 within `bounds`; `advance` lets time pass and is the executor's alone."""

    actuators: tuple[str, ...]
    sensors: tuple[str, ...]

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]: ...  # (low, high) per actuator, normalised

    def reset(self, seed: int | None = None) -> np.ndarray: ...  # back to the start; the first reading

    def actuation(self) -> np.ndarray: ...

    def command(self, actuation: np.ndarray) -> None: ...

    def read(self) -> np.ndarray: ...

    def advance(self, seconds: float) -> None: ...

    def close(self) -> None: ...  # release the physics client or the device; idempotent


class AnalyticPlant:
    """s = g(a) with a user-given smooth map g, reached instantly (a quasi-static plant).

    `free` is the free-motion part f(a) (what the plant reads with no contact); `g` is the full
    response. The deformation a controller sees is then g(a) − f(a). Actuators can be disabled:
    they then stay at 0 and ignore commands, like a deflated chamber.
    """

    def __init__(self, actuators: tuple[str, ...], sensors: tuple[str, ...],
                 g: Callable[[np.ndarray], np.ndarray], start: np.ndarray | None = None):
        self.actuators = tuple(actuators)
        self.sensors = tuple(sensors)
        self._g = g
        self._start = np.zeros(len(actuators)) if start is None else np.asarray(start, float).copy()
        self._enabled = np.ones(len(actuators), bool)
        self._a = self._start.copy()
        self.time_s = 0.0

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros(len(self.actuators)), np.ones(len(self.actuators))

    def reset(self, seed: int | None = None) -> np.ndarray:
        self._a = np.where(self._enabled, self._start, 0.0)
        self.time_s = 0.0
        return self.read()

    def actuation(self) -> np.ndarray:
        return self._a.copy()

    def command(self, actuation: np.ndarray) -> None:
        a = np.clip(np.asarray(actuation, float), 0.0, 1.0)
        self._a = np.where(self._enabled, a, 0.0)

    def read(self) -> np.ndarray:
        return np.asarray(self._g(self._a), float)

    def advance(self, seconds: float) -> None:
        self.time_s += seconds

    def disable(self, actuator: str) -> None:
        i = self.actuators.index(actuator)
        self._enabled[i] = False
        self._a[i] = 0.0

    def close(self) -> None:
        """Nothing to release."""


def linear_plant(J: np.ndarray, offset: np.ndarray | None = None, start: np.ndarray | None = None,
                 actuators: tuple[str, ...] | None = None, sensors: tuple[str, ...] | None = None) -> AnalyticPlant:
    """s = offset + J·a: its Jacobian is J exactly. Names default to a0.., s0.."""
    J = np.asarray(J, float)
    b = np.zeros(J.shape[0]) if offset is None else np.asarray(offset, float)
    n_s, n_a = J.shape
    return AnalyticPlant(actuators or tuple(f"a{i}" for i in range(n_a)), sensors or tuple(f"s{i}" for i in range(n_s)),
                         lambda a: b + J @ a, start)
