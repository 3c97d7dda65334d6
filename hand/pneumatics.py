"""Air-mass pneumatics of the hand's chambers, pure numpy (no PyBullet).

Each chamber encloses an air mass m. Its volume grows with the bend b it spans,
V = V0 + A·r·b (b = Σ sign_j·θ_j over the joints it spans), so by the gas law p = m·R·T/V, and
it pushes every joint it spans with τ_j = sign_j·(p − p_atm)·A·r. Against the joints' springs this
fixes one equilibrium pose per air mass when nothing touches the hand: that is why air mass, not
pressure, is the actuation (Deimel et al., IROS 2016), and why Δs = s − f_free(a) means something.

Actuation a ∈ [0, 1] maps linearly from the vented air mass (atmospheric pressure at rest volume)
to the largest air mass, the one that reaches the spec's gauge pressure (250 kPa) in free motion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from hand.spec import P_ATM_PA, R_AIR_J_PER_KG_K, T_AIR_K

RT = R_AIR_J_PER_KG_K * T_AIR_K


@dataclass(frozen=True)
class ChamberLayout:
    """Which joints each chamber spans and with which sign, plus its geometry.

    incidence: (n_chambers, n_joints) matrix of −1/0/+1; area_m2, arm_m, rest_volume_m3 per chamber.
    """

    incidence: np.ndarray
    area_m2: np.ndarray
    arm_m: np.ndarray
    rest_volume_m3: np.ndarray
    min_volume_fraction: float = 0.2

    @property
    def lever_m3(self) -> np.ndarray:
        """dV/db = A·r, also the torque per pascal of gauge pressure."""
        return self.area_m2 * self.arm_m

    def bend(self, theta: np.ndarray) -> np.ndarray:
        return self.incidence @ theta

    def volume(self, theta: np.ndarray) -> np.ndarray:
        v = self.rest_volume_m3 + self.lever_m3 * self.bend(theta)
        return np.maximum(v, self.min_volume_fraction * self.rest_volume_m3)

    def pressure(self, air_mass_kg: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """Absolute pressure in pascal."""
        return air_mass_kg * RT / self.volume(theta)

    def joint_torques(self, air_mass_kg: np.ndarray, theta: np.ndarray) -> np.ndarray:
        gauge = self.pressure(air_mass_kg, theta) - P_ATM_PA
        return self.incidence.T @ (gauge * self.lever_m3)

    def series_compliance(self, stiffness: np.ndarray) -> np.ndarray:
        """Σ_j |S_cj| / k_j: the bend a unit torque on every spanned joint produces."""
        return np.abs(self.incidence) @ (1.0 / stiffness)

    def vented_air_mass(self) -> np.ndarray:
        return P_ATM_PA * self.rest_volume_m3 / RT

    def max_air_mass(self, max_gauge_pa: float, stiffness: np.ndarray) -> np.ndarray:
        """The air mass whose free (no contact, no gravity) equilibrium is at `max_gauge_pa`."""
        bend = max_gauge_pa * self.lever_m3 * self.series_compliance(stiffness)
        volume = self.rest_volume_m3 + self.lever_m3 * bend
        return (max_gauge_pa + P_ATM_PA) * volume / RT

    def free_bend(self, air_mass_kg: np.ndarray, stiffness: np.ndarray) -> np.ndarray:
        """Equilibrium bend of each chamber with no contact and no gravity (solved exactly).

        Balance: (m·R·T/V(b) − p_atm)·A·r = b / C, with C the series compliance; the left side
        falls and the right rises with b, so the root is unique.
        """
        compliance = self.series_compliance(stiffness)
        out = np.empty(len(air_mass_kg))
        for c, m in enumerate(air_mass_kg):
            lever, v0 = self.lever_m3[c], self.rest_volume_m3[c]
            v_min = self.min_volume_fraction * v0

            def residual(b: float, m: float = m, lever: float = lever, v0: float = v0, c: int = c,
                         v_min: float = v_min) -> float:
                v = max(v0 + lever * b, v_min)
                return (m * RT / v - P_ATM_PA) * lever - b / compliance[c]

            lo = (v_min - v0) / lever
            hi = 10.0
            out[c] = brentq(residual, lo, hi, xtol=1e-14, rtol=1e-14)
        return out

    def free_joint_angles(self, air_mass_kg: np.ndarray, stiffness: np.ndarray) -> np.ndarray:
        """Joint angles of the free equilibrium: each joint takes torque/k of its chamber's torque."""
        bend = self.free_bend(air_mass_kg, stiffness)
        torque_per_joint = bend / self.series_compliance(stiffness)
        return (self.incidence.T @ torque_per_joint) / stiffness


class AirMassValves:
    """The low-level air-mass controller: moves each chamber's m towards its command at a bounded rate.

    Valves are not instant: filling from vented to the largest air mass takes `full_fill_time_s`.
    A disabled chamber is held vented and ignores commands (a burst tube or a dead valve).

    `flow_ramp_s` > 0 makes the flow itself build up (and die down before the target) over that long
    instead of starting at full rate, a jerk-limited profile. The hand runs with 0; it is there to
    measure whether a smoother fill removes the step response's two sign reversals (it does not:
    `benchmarks/step_response.py --valve-ramp`, docs/hand.md).
    """

    def __init__(self, vented_kg: np.ndarray, max_kg: np.ndarray, full_fill_time_s: float | np.ndarray,
                 flow_ramp_s: float = 0.0):
        self.vented_kg = np.asarray(vented_kg, float)
        self.max_kg = np.asarray(max_kg, float)
        self.rate_kg_s = (self.max_kg - self.vented_kg) / full_fill_time_s
        self.flow_ramp_s = flow_ramp_s
        self.flow_kg_s = np.zeros(len(self.vented_kg))
        self.enabled = np.ones(len(self.vented_kg), bool)
        self.commanded = np.zeros(len(self.vented_kg))
        self.air_mass_kg = self.vented_kg.copy()

    def to_air_mass(self, actuation: np.ndarray) -> np.ndarray:
        return self.vented_kg + np.clip(actuation, 0.0, 1.0) * (self.max_kg - self.vented_kg)

    def actuation(self) -> np.ndarray:
        """The present air mass, normalised 0..1 (what the chambers actually hold)."""
        return (self.air_mass_kg - self.vented_kg) / (self.max_kg - self.vented_kg)

    def command(self, actuation: np.ndarray) -> None:
        self.commanded = np.where(self.enabled, np.clip(actuation, 0.0, 1.0), 0.0)

    def fill(self, actuation: np.ndarray) -> None:
        """Set the air masses at once (scene set-up, not a valve motion)."""
        self.command(actuation)
        self.air_mass_kg = self.to_air_mass(self.commanded)
        self.flow_kg_s = np.zeros(len(self.vented_kg))

    def disable(self, index: int) -> None:
        self.enabled[index] = False
        self.commanded[index] = 0.0

    def step(self, dt_s: float) -> None:
        target = self.to_air_mass(self.commanded)
        if self.flow_ramp_s <= 0.0:
            max_change = self.rate_kg_s * dt_s
            self.air_mass_kg += np.clip(target - self.air_mass_kg, -max_change, max_change)
            return
        # the fastest flow that can still die down at this ramp's rate by the time it reaches the target
        change_rate = self.rate_kg_s / self.flow_ramp_s
        error = target - self.air_mass_kg
        wanted = np.sign(error) * np.minimum(self.rate_kg_s, np.sqrt(2.0 * change_rate * np.abs(error)))
        self.flow_kg_s += np.clip(wanted - self.flow_kg_s, -change_rate * dt_s, change_rate * dt_s)
        move = self.flow_kg_s * dt_s
        arrived = np.sign(error) * (error - move) <= 0.0
        self.air_mass_kg += np.where(arrived, error, move)
        self.flow_kg_s = np.where(arrived, 0.0, self.flow_kg_s)
