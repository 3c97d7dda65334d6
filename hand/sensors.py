"""Strain and bend sensors computed from the hand's joint state.

Liquid-metal strain sensors (Wall et al., ICRA 2017) are wrapped around every soft finger and the
thumb tip, four per chain: `proximal` and `distal` lie along the back of a compartment at
`sensor_offset_m` from the strain-limiting layer, so their strain is offset·(bend of that
compartment)/(its length); `twist` is wound helically and `lateral` runs along the side, both over
the whole chain. The thumb tip has one chamber: its proximal and distal sensors cover its halves.
The thumb scaffold's bend sensors (Bendlabs) read their joint's angle in radians.

Everything is a fixed linear map G of the joint angles, s = G·θ, declared here in one place; the
non-linearity of s(a) comes from the chambers, as on the real hand.
"""

from __future__ import annotations

import numpy as np

from hand.model import HandModel
from hand.spec import STRAIN_KINDS, HandSpec


def sensor_matrix(spec: HandSpec, model: HandModel) -> np.ndarray:
    """G with s = G·θ, rows in `spec.sensors` order, columns in `model.joints` order."""
    names = spec.sensors
    G = np.zeros((len(names), len(model.joints)))
    row = {name: i for i, name in enumerate(names)}
    for chain in (*spec.fingers, spec.thumb.tip):
        bends = [i for i, j in enumerate(model.joints) if j.chain == chain.name and j.kind == "bend"]
        halves = _sensor_spans(chain.compartments, bends)
        chain_length = chain.link_length_m * len(bends)
        for kind, joints in zip(STRAIN_KINDS[:2], halves, strict=True):
            span_length = chain.link_length_m * len(joints)
            G[row[f"{chain.name}.strain.{kind}"], joints] = chain.sensor_offset_m / span_length
        for kind in STRAIN_KINDS[2:]:
            joints = [i for i, j in enumerate(model.joints) if j.chain == chain.name and j.kind == kind]
            G[row[f"{chain.name}.strain.{kind}"], joints] = chain.sensor_offset_m / chain_length
    for k, bellows in enumerate(spec.thumb.scaffold, start=1):
        G[row[f"thumb.bend.{k}"], model.joint_index(bellows.name)] = 1.0
    return G


def _sensor_spans(compartments: tuple[int, ...], bends: list[int]) -> tuple[list[int], list[int]]:
    """The joints under the proximal and the distal strain sensor."""
    if len(compartments) >= 2:
        return bends[: compartments[0]], bends[compartments[0] : compartments[0] + compartments[1]]
    half = len(bends) // 2
    return bends[:half], bends[half:]


class SensorModel:
    """Reads the sensor vector from joint angles, with optional seeded white noise.

    noise_std is in sensor units (strain or rad), one value for all sensors; 0 (default) is exact.
    """

    def __init__(self, spec: HandSpec, model: HandModel, noise_std: float = 0.0, seed: int | None = None):
        self.names = spec.sensors
        self.G = sensor_matrix(spec, model)
        self.noise_std = noise_std
        self.rng = np.random.default_rng(seed)

    def reseed(self, seed: int | None) -> None:
        self.rng = np.random.default_rng(seed)

    def read(self, theta: np.ndarray) -> np.ndarray:
        s = self.G @ theta
        if self.noise_std > 0:
            s = s + self.rng.normal(0.0, self.noise_std, size=s.shape)
        return s


def nominal_ranges(spec: HandSpec, model: HandModel) -> np.ndarray:
    """Each sensor's nominal span, to judge what a "large" or "small" change is.

    Bend strains and scaffold bends: from vented to the largest air mass in free motion (no
    gravity); twist and lateral strains: ±0.3 rad on each of the chain's passive knots.
    """
    G = sensor_matrix(spec, model)
    layout, k = model.layout, model.stiffness
    vented = layout.vented_air_mass()
    full = layout.max_air_mass(spec.pneumatics.max_gauge_pressure_pa, k)
    span = np.abs(G @ (layout.free_joint_angles(full, k) - layout.free_joint_angles(vented, k)))
    passive = np.array([j.kind in ("twist", "lateral") for j in model.joints], float) * 0.6
    for i, name in enumerate(spec.sensors):
        if name.endswith((".twist", ".lateral")):
            span[i] = np.abs(G[i]) @ passive
    return span
