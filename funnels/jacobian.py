"""Deformation Jacobians from explore-and-return probes (Sec. IV-A of the paper).

For each chosen actuator: read s¹, command a + Δa, wait until the readings settle, read s², return
to a, wait until they settle, read s³; the column is (2s² − s¹ − s³)/(2Δa). The symmetric form
cancels a drift that is linear in time. From that ∂s/∂a the free model's own ∂f/∂a is subtracted
(it is non-zero only on the actuator's own sensor rows), giving the Jacobian of Δs. Rows cover
every sensor, so a Jacobian probed for one skill serves another.

Waiting matters: a plant read one control period after a step shows a transient, not its
response (a first-order lag of τ = 0.3 s makes 49 % of its change in a 0.2 s period, and the
formula then gives (f + f²)/2 of the Jacobian for f = 0.49, about 64 % too small). So each
reading is taken once the change over the last period is under `settle_tolerance` of the change
since the command (or under `floor`, for a channel that does not move), or after `max_periods`.
Before the first column the probe also lets the plant come to rest at the base actuation.

A probe is tick-driven like everything the tree runs: `ProbeRun.tick(s, a_now)` is called once a
control period and returns the actuation to command next; the caller lets the plant advance.
s³ of one actuator is s¹ of the next.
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


def _shared_row_correction(J: np.ndarray, P: np.ndarray, da: np.ndarray, dds: np.ndarray,
                           noise: float) -> tuple[np.ndarray, np.ndarray]:
    """One correction of every row of J by the step's (Δa, Δ(Δs)), with the covariance P over the actuators that
    all rows share (they all see the same Δa): the gain P·Δa/(noise + Δaᵀ·P·Δa). Returns J and P corrected."""
    Pda = P @ da
    gain = Pda / (noise + float(da @ Pda))
    return J + np.outer(dds - J @ da, gain), P - np.outer(gain, Pda)


@dataclass
class RecursiveLeastSquares:
    """Recursive least squares with a forgetting factor over every step's (Δa, Δ(Δs)): the J that best explains
    the recent steps, older ones weighted down by `forgetting` per step. Starts from a probed J with
    `initial_variance` (per squared unit of actuation: 100 lets a step of 0.02-0.03, the funnels' usual, move J
    by a third of what it failed to explain at first; at 1 it would take a hundred steps)."""

    forgetting: float = 0.9
    initial_variance: float = 100.0
    min_step: float = 1e-9
    P: np.ndarray | None = None

    def update(self, J: np.ndarray, da: np.ndarray, dds: np.ndarray) -> np.ndarray:
        if self.P is None:
            self.P = np.eye(len(da)) * self.initial_variance
        if float(da @ da) < self.min_step**2:
            return J
        J, P = _shared_row_correction(J, self.P, da, dds, self.forgetting)
        self.P = P / self.forgetting
        return J


@dataclass
class KalmanJacobian:
    """The Jacobian's entries as the state of a Kalman filter (after Qian & Su, ICRA 2002, who estimate an image
    Jacobian so): a random walk with process noise `process_variance` per step (the grasp changes), observed
    through Δ(Δs) = J·Δa with `measurement_variance` (the sensors' noise, normalised). As in RLS, the rows share
    one covariance; unlike RLS the covariance grows by the process noise, not by forgetting old steps."""

    process_variance: float = 1e-3
    measurement_variance: float = 1e-4
    initial_variance: float = 1.0
    min_step: float = 1e-9
    P: np.ndarray | None = None

    def update(self, J: np.ndarray, da: np.ndarray, dds: np.ndarray) -> np.ndarray:
        if self.P is None:
            self.P = np.eye(len(da)) * self.initial_variance
        self.P = self.P + np.eye(len(da)) * self.process_variance  # predict: the grasp may have changed
        if float(da @ da) < self.min_step**2:
            return J
        J, self.P = _shared_row_correction(J, self.P, da, dds, self.measurement_variance)
        return J


ESTIMATORS = ("probe", "broyden", "rls", "kalman")


def estimator_for(name: str) -> JacobianEstimator | None:
    """A new online estimator by name, refining a probed J after every step; None for `probe` (the paper's:
    the probed J is used as it is until it stops lowering the error)."""
    if name == "probe":
        return None
    if name == "broyden":
        return BroydenUpdate()
    if name == "rls":
        return RecursiveLeastSquares()
    if name == "kalman":
        return KalmanJacobian()
    raise ValueError(f"jacobian must be one of {', '.join(ESTIMATORS)}, not {name!r}")


def angle_deg(J: np.ndarray, reference: np.ndarray) -> float:
    """The angle between two Jacobians as vectors (Frobenius): 0 when one is a positive multiple of the other."""
    a, b = np.ravel(J), np.ravel(reference)
    denominator = float(np.linalg.norm(a) * np.linalg.norm(b))
    if denominator <= 0.0:
        return 90.0
    return float(np.degrees(np.arccos(np.clip(float(a @ b) / denominator, -1.0, 1.0))))


def probe_column(s1: np.ndarray, s2: np.ndarray, s3: np.ndarray, delta_a: float) -> np.ndarray:
    """∂s/∂a ≈ (2s² − s¹ − s³)/(2Δa)."""
    return (2.0 * s2 - s1 - s3) / (2.0 * delta_a)


@dataclass(frozen=True)
class Settling:
    """When a probe's reading counts as settled; readings are compared in normalised units."""

    tolerance: float = 0.02  # change over the last period, relative to the change since the command
    floor: float = 1e-4  # or absolute (normalised): a channel that does not move is settled at once
    max_periods: int = 8  # read anyway after this many periods (noise, creep)

    def settled(self, periods: int, previous: np.ndarray, now: np.ndarray, reference: np.ndarray) -> bool:
        if periods >= self.max_periods:
            return True
        change = float(np.linalg.norm(now - previous))
        if change <= self.floor:
            return True
        return periods >= 2 and change <= self.tolerance * float(np.linalg.norm(now - reference))


@dataclass
class ProbeRun:
    """Explore-and-return over `columns` (actuator indices); yields ∂s/∂a in the units of s given.

    `scale` is the sensors' span (readings are compared as s/scale when judging settling). A column
    whose actuator did not move (disabled, or already at a bound in both directions) is zero: the
    plant reports the actuation it really holds, and that is what Δa is measured from.
    """

    base: np.ndarray
    columns: list[int]
    amplitude: float
    scale: np.ndarray | float = 1.0
    settling: Settling = field(default_factory=Settling)
    ds_da: np.ndarray = field(init=False)
    _k: int = field(default=0, init=False)
    _phase: str = field(default="rest", init=False)  # rest → explore → back → (next column) explore ...
    _periods: int = field(default=0, init=False)
    _previous: np.ndarray | None = field(default=None, init=False)
    _reference: np.ndarray | None = field(default=None, init=False)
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
        x = s / self.scale
        if self._previous is None:  # the probe's first tick: the plant starts coming to rest at the base
            self._previous = self._reference = x
            self._periods = 0
            return self.base
        self._periods += 1
        if not self.settling.settled(self._periods, self._previous, x, self._reference):
            self._previous = x
            return self.base if self._phase != "explore" else self._explore_command()
        if self._phase == "explore":  # s² read: return to the base
            self._s2 = s.copy()
            self._delta = float(a_now[self.columns[self._k]] - self.base[self.columns[self._k]])
            return self._wait("back", x, self.base)
        if self._phase == "back":  # s³ read: this column is done
            assert self._s1 is not None and self._s2 is not None
            self._cols.append(np.zeros_like(s) if abs(self._delta) < 1e-12
                              else probe_column(self._s1, self._s2, s, self._delta))
            self._k += 1
            if self.done:
                self.ds_da = np.array(self._cols).T
                return self.base
        self._s1 = s.copy()  # at rest: s¹ of the next column (s³ of the last one)
        return self._wait("explore", x, self._explore_command())

    def _wait(self, phase: str, x: np.ndarray, command: np.ndarray) -> np.ndarray:
        self._phase, self._periods, self._previous, self._reference = phase, 0, x, x
        return command

    def _explore_command(self) -> np.ndarray:
        """The amplitude's sign is the first direction explored; it turns back at a bound."""
        i = self.columns[self._k]
        step = self.amplitude if 0.0 <= self.base[i] + self.amplitude <= 1.0 else -self.amplitude
        explore = self.base.copy()
        explore[i] = np.clip(self.base[i] + step, 0.0, 1.0)
        return explore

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
