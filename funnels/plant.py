"""The Plant protocol that separates control from simulation, and small analytic plants.

Control code (`funnels/`) only ever sees this interface, so the same controller and tree run
against the PyBullet hand (`hand/`), the analytic plants below, or a real hand. The analytic plants
have known Jacobians and no contact; they are for tests, docs and benchmarks.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import numpy as np


class PlantFault(RuntimeError):
    """The plant cannot go on (NaN, runaway velocity, deep penetration, object lost); `reason` says why.

    `demo_field` names the demonstration's field that caused it, when one did (e.g. "push_n": a push the
    grasp gave way to), so that the executor can name the sequence file's field to change."""

    def __init__(self, reason: str, demo_field: str | None = None):
        super().__init__(reason)
        self.reason = reason
        self.demo_field = demo_field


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

    `free` is the free-motion part f(a) (what the plant would read with nothing touching it) and
    `free_jacobian` its ∂f/∂a; `g` is the full response. The deformation a controller sees is then
    g(a) − f(a), and `free_model()` gives the controller that f exactly. Actuators can be
    disabled: they then stay at 0 and ignore commands, like a deflated chamber.
    """

    def __init__(self, actuators: tuple[str, ...], sensors: tuple[str, ...],
                 g: Callable[[np.ndarray], np.ndarray], start: np.ndarray | None = None,
                 free: Callable[[np.ndarray], np.ndarray] | None = None,
                 free_jacobian: Callable[[np.ndarray], np.ndarray] | None = None):
        if (free is None) != (free_jacobian is None):
            raise ValueError("give free and free_jacobian together")
        self.actuators = tuple(actuators)
        self.sensors = tuple(sensors)
        self._g = g
        self._free, self._free_jacobian = free, free_jacobian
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
        return self.response(self._a)

    def response(self, a: np.ndarray) -> np.ndarray:
        """What the plant reads once settled at actuation a."""
        return np.asarray(self._g(a), float)

    def free_model(self):
        """The exact f_free of this plant, as the controller's free-motion model (zero if none was given)."""
        from funnels.deformation import AnalyticFreeModel

        n_s, n_a = len(self.sensors), len(self.actuators)
        f = self._free or (lambda a: np.zeros(n_s))
        df = self._free_jacobian or (lambda a: np.zeros((n_s, n_a)))
        return AnalyticFreeModel(self.actuators, self.sensors, f, df)

    def advance(self, seconds: float) -> None:
        self.time_s += seconds

    def snapshot(self) -> dict[str, Any]:
        """The plant's whole state, to come back to (`restore`): a reference probe leaves no trace."""
        return {"a": self._a.copy(), "time_s": self.time_s}

    def restore(self, snapshot: dict[str, Any]) -> None:
        self._a, self.time_s = snapshot["a"].copy(), snapshot["time_s"]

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


class SlippingLinearPlant(AnalyticPlant):
    """s = J·a until `after_s` of plant time, then the grasp slips: from there on s answers the actuation through
    `J_after` instead, continuously (s does not jump, only its Jacobian does). It stands in for the paper's slip,
    which makes a probed Jacobian stale mid-skill."""

    def __init__(self, J: np.ndarray, J_after: np.ndarray, after_s: float, start: np.ndarray | None = None,
                 actuators: tuple[str, ...] | None = None, sensors: tuple[str, ...] | None = None):
        n_s, n_a = np.shape(J)
        self.J_before, self.J_after, self.after_s = np.asarray(J, float), np.asarray(J_after, float), after_s
        self._pivot: np.ndarray | None = None  # the actuation the slip happened at
        super().__init__(actuators or tuple(f"a{i}" for i in range(n_a)), sensors or tuple(f"s{i}" for i in range(n_s)),
                         self._respond, start)

    def _respond(self, a: np.ndarray) -> np.ndarray:
        if self._pivot is None:
            return self.J_before @ a
        return self.J_before @ self._pivot + self.J_after @ (a - self._pivot)

    def jacobian_now(self) -> np.ndarray:
        return self.J_before if self._pivot is None else self.J_after

    def reset(self, seed: int | None = None) -> np.ndarray:
        self._pivot = None
        return super().reset(seed)

    def advance(self, seconds: float) -> None:
        super().advance(seconds)
        if self._pivot is None and self.time_s >= self.after_s - 1e-9:
            self._pivot = self.actuation()

    def snapshot(self) -> dict[str, Any]:
        return {**super().snapshot(), "pivot": None if self._pivot is None else self._pivot.copy()}

    def restore(self, snapshot: dict[str, Any]) -> None:
        super().restore(snapshot)
        self._pivot = None if snapshot["pivot"] is None else snapshot["pivot"].copy()


class FirstOrderLag:
    """A wrapper that makes an analytic plant slow: its actuation x follows the command through a
    first-order lag of `tau_s`, integrated exactly, and it reads g(x).

    `wrong_way` > 0 makes the response non-minimum phase: right after a step the reading first
    moves against its settled change, by `wrong_way` times the change still to come.
    """

    def __init__(self, plant: AnalyticPlant, tau_s: float, wrong_way: float = 0.0):
        self.plant, self.tau_s, self.wrong_way = plant, tau_s, wrong_way
        self.actuators, self.sensors = plant.actuators, plant.sensors
        self._x = plant.actuation()

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.plant.bounds

    def reset(self, seed: int | None = None) -> np.ndarray:
        self.plant.reset(seed)
        self._x = self.plant.actuation()
        return self.read()

    def actuation(self) -> np.ndarray:
        return self.plant.actuation()

    def command(self, actuation: np.ndarray) -> None:
        self.plant.command(actuation)

    def read(self) -> np.ndarray:
        now, settled = self.plant.response(self._x), self.plant.response(self.plant.actuation())
        return now - self.wrong_way * (settled - now)

    def advance(self, seconds: float) -> None:
        a = self.plant.actuation()
        decay = np.exp(-seconds / self.tau_s) if self.tau_s > 0 else 0.0
        self._x = a + (self._x - a) * decay
        self.plant.advance(seconds)

    def close(self) -> None:
        self.plant.close()
