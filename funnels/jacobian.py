"""Deformation Jacobians from explore-and-return probes (Sec. IV-A of the paper).

For each chosen actuator: read s¹, command a + Δa, let one control period pass, read s², return
to a, let one period pass, read s³; the column is (2s² − s¹ − s³)/(2Δa). The symmetric form
cancels a drift that is linear in time. From that ∂s/∂a the free model's own ∂f/∂a is subtracted
(it is non-zero only on the actuator's own sensor rows), giving the Jacobian of Δs. Rows cover
every sensor, so a Jacobian probed for one skill serves another.

A probe is tick-driven like everything the tree runs: `ProbeRun.tick(s, a_now)` is called once a
control period and returns the actuation to command next; the caller lets the plant advance.
s³ of one actuator is s¹ of the next, so n actuators take 2n + 1 ticks.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np


class JacobianEstimator(Protocol):
    """Something that improves a Jacobian from what a control step observed (Broyden, Kalman, ...)."""

    def update(self, J: np.ndarray, da: np.ndarray, dds: np.ndarray) -> np.ndarray: ...


@dataclass
class BroydenUpdate:
    """Broyden's rank-one secant update: the new J explains the last step's (Δa, Δ(Δs)) exactly."""

    min_step: float = 1e-9

    def update(self, J: np.ndarray, da: np.ndarray, dds: np.ndarray) -> np.ndarray:
        norm2 = float(da @ da)
        if norm2 < self.min_step**2:
            return J
        return J + np.outer(dds - J @ da, da) / norm2


def probe_column(s1: np.ndarray, s2: np.ndarray, s3: np.ndarray, delta_a: float) -> np.ndarray:
    """∂s/∂a ≈ (2s² − s¹ − s³)/(2Δa)."""
    return (2.0 * s2 - s1 - s3) / (2.0 * delta_a)


@dataclass
class ProbeRun:
    """Explore-and-return over `columns` (actuator indices); yields ∂s/∂a in the units of s given.

    A column whose actuator did not move (disabled, or already at a bound in both directions) is
    zero: the plant reports the actuation it really holds, and that is what Δa is measured from.
    """

    base: np.ndarray
    columns: list[int]
    amplitude: float
    ds_da: np.ndarray = field(init=False)
    _k: int = field(default=0, init=False)
    _phase: int = field(default=0, init=False)  # 0: read s¹ and explore; 1: read s², return; 2: read s³
    _s1: np.ndarray | None = field(default=None, init=False)
    _s2: np.ndarray | None = field(default=None, init=False)
    _delta: float = field(default=0.0, init=False)

    def __post_init__(self) -> None:
        self.base = np.asarray(self.base, float).copy()
        self.ds_da = np.zeros((0, 0))
        self._cols: list[np.ndarray] = []

    @property
    def done(self) -> bool:
        return self._k >= len(self.columns)

    def tick(self, s: np.ndarray, a_now: np.ndarray) -> np.ndarray:
        """One control period: takes the reading, returns the actuation to command."""
        if self.done:
            return self.base
        i = self.columns[self._k]
        if self._phase == 0:
            self._s1 = s.copy()
            # the amplitude's sign is the first direction explored; turn back at a bound
            step = self.amplitude if 0.0 <= self.base[i] + self.amplitude <= 1.0 else -self.amplitude
            explore = self.base.copy()
            explore[i] = np.clip(self.base[i] + step, 0.0, 1.0)
            self._delta = explore[i] - self.base[i]
            self._phase = 1
            return explore
        if self._phase == 1:
            self._s2 = s.copy()
            self._delta = float(a_now[i] - self.base[i])  # what the plant really holds
            self._phase = 2
            return self.base
        assert self._s1 is not None and self._s2 is not None
        if abs(self._delta) < 1e-12:
            column = np.zeros_like(s)
        else:
            column = probe_column(self._s1, self._s2, s, self._delta)
        self._cols.append(column)
        self._k += 1
        self._phase = 0
        if self.done:
            self.ds_da = np.array(self._cols).T
            return self.base
        return self.tick(s, a_now)  # s³ of this column is s¹ of the next

    @property
    def moved(self) -> np.ndarray:
        """Which probed columns saw their actuator move (a disabled one did not)."""
        return np.array([np.any(c != 0.0) for c in self._cols])


def deformation_jacobian(ds_da: np.ndarray, free_jacobian: np.ndarray, columns: list[int],
                         moved: np.ndarray, n_actuators: int) -> np.ndarray:
    """Full-width J of Δs: probed columns minus ∂f/∂a; columns not probed or not moving stay zero."""
    J = np.zeros((ds_da.shape[0], n_actuators))
    for k, i in enumerate(columns):
        if moved[k]:
            J[:, i] = ds_da[:, k] - free_jacobian[:, i]
    return J
