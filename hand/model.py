"""Builds the pseudo-rigid-body hand from `hand/spec.py`: a URDF text, the joint table, the chambers.

Pure Python: PyBullet loads the URDF in `hand/simulation.py`. Every soft actuator is a chain of
short silicone boxes joined by compliant revolute joints (bending), with passive twist and lateral
axes at the base of every compartment. Axes that PyBullet can only express as single-DoF revolute
joints are chained through light "knot" links without collision shapes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hand.pneumatics import ChamberLayout
from hand.spec import BellowsJointSpec, HandSpec, SoftChainSpec

KNOT_MASS_KG = 2e-3

COLOURS = {
    "palm": "0.55 0.55 0.6 1",
    "finger": "0.93 0.55 0.25 1",
    "thumb": "0.95 0.7 0.3 1",
    "scaffold": "0.3 0.3 0.35 1",
}


@dataclass(frozen=True)
class JointInfo:
    """One compliant joint: what it is, which chain it belongs to, its spring."""

    name: str
    kind: str  # "bend" | "twist" | "lateral" | "scaffold" | "palm"
    chain: str  # "index", ..., "thumb", or "palm"
    compartment: int  # 0-based compartment of a soft chain, -1 elsewhere
    stiffness_nm_per_rad: float


@dataclass
class HandModel:
    """What the simulation needs to know about the body it loads."""

    urdf: str
    joints: list[JointInfo]
    link_groups: dict[str, str]  # link name -> "index" | ... | "thumb" | "palm"
    layout: ChamberLayout = field(repr=False)

    @property
    def stiffness(self) -> np.ndarray:
        return np.array([j.stiffness_nm_per_rad for j in self.joints])

    def joint_index(self, name: str) -> int:
        for i, joint in enumerate(self.joints):
            if joint.name == name:
                return i
        raise KeyError(name)


class _UrdfWriter:
    """Accumulates links and joints; keeps the XML in one place.

    `scale` is the world's length scale in PyBullet (`HandSimulation.world_scale`): every length written
    is multiplied by it and every inertia by its square; masses stay. The joint table and the chambers
    keep the hand's own units."""

    def __init__(self, spec: HandSpec, scale: float = 1.0):
        self.spec = spec
        self.scale = scale
        self.parts: list[str] = []
        self.joints: list[JointInfo] = []
        self.link_groups: dict[str, str] = {}

    def link(self, name: str, group: str, mass: float, box: tuple[float, float, float] | None,
             centre: tuple[float, float, float] = (0.0, 0.0, 0.0), colour: str = "finger",
             floor: bool = True, capsule_radius: float | None = None) -> None:
        """A link whose visual is `box`; it collides as that box, or as a capsule along its y axis."""
        floor_kgm2 = self.spec.integration.inertia_floor_kgm2 if floor else 0.0
        if box is None:
            inertia = (floor_kgm2 or 1e-6,) * 3
        else:
            sx, sy, sz = box
            inertia = (
                max(mass * (sy**2 + sz**2) / 12, floor_kgm2),
                max(mass * (sx**2 + sz**2) / 12, floor_kgm2),
                max(mass * (sx**2 + sy**2) / 12, floor_kgm2),
            )
        x = self.scale
        inertia = tuple(i * x * x for i in inertia)
        centre = tuple(v * x for v in centre)
        box = None if box is None else tuple(v * x for v in box)
        capsule_radius = None if capsule_radius is None else capsule_radius * x
        xyz = " ".join(f"{v:.6g}" for v in centre)
        text = [f'<link name="{name}"><inertial><origin xyz="{xyz}"/><mass value="{mass:.6g}"/>'
                f'<inertia ixx="{inertia[0]:.6g}" iyy="{inertia[1]:.6g}" izz="{inertia[2]:.6g}" '
                f'ixy="0" ixz="0" iyz="0"/></inertial>']
        if box is not None:
            size = " ".join(f"{v:.6g}" for v in box)
            geometry = f'<origin xyz="{xyz}"/><geometry><box size="{size}"/></geometry>'
            collision = geometry
            if capsule_radius is not None:  # URDF capsules lie along z: turned onto the link's y
                cylinder = max(box[1] - 2 * capsule_radius, 1e-4)
                collision = (f'<origin xyz="{xyz}" rpy="1.5707963 0 0"/><geometry><capsule radius='
                             f'"{capsule_radius:.6g}" length="{cylinder:.6g}"/></geometry>')
            text.append(f'<visual>{geometry}<material name="{colour}"><color rgba="{COLOURS[colour]}"/>'
                        f'</material></visual><collision>{collision}</collision>')
        text.append("</link>")
        self.parts.append("".join(text))
        self.link_groups[name] = group

    def joint(self, info: JointInfo | None, name: str, parent: str, child: str,
              xyz: tuple[float, float, float] = (0.0, 0.0, 0.0),
              rpy: tuple[float, float, float] = (0.0, 0.0, 0.0),
              axis: tuple[float, float, float] = (1.0, 0.0, 0.0)) -> None:
        origin = (f'<origin xyz="{" ".join(f"{v * self.scale:.6g}" for v in xyz)}" '
                  f'rpy="{" ".join(f"{v:.8g}" for v in rpy)}"/>')
        if info is None:
            self.parts.append(f'<joint name="{name}" type="fixed"><parent link="{parent}"/>'
                              f'<child link="{child}"/>{origin}</joint>')
            return
        # No hard limits: PyBullet turns each into solver rows that cost more than the whole
        # articulated-body step; springs and the chambers' bounded torque keep every joint in range.
        self.parts.append(
            f'<joint name="{name}" type="continuous"><parent link="{parent}"/><child link="{child}"/>'
            f'{origin}<axis xyz="{" ".join(f"{v:g}" for v in axis)}"/>'
            f'<dynamics damping="0" friction="0"/></joint>')
        self.joints.append(info)

    def soft_chain(self, chain: SoftChainSpec, parent: str, colour: str) -> None:
        """Lateral and twist knots at each compartment's base, then its bend joints."""
        length, width, thick = chain.link_length_m, chain.width_m, chain.thickness_m
        link_mass = chain.density_kg_m3 * length * width * thick
        previous, xyz, rpy = parent, chain.mount_xyz, chain.mount_rpy
        bend_no = 0
        for comp, n_links in enumerate(chain.compartments):
            for kind, axis, k in (
                ("lateral", (0.0, 0.0, 1.0), chain.lateral_stiffness_nm_per_rad),
                ("twist", (0.0, 1.0, 0.0), chain.twist_stiffness_nm_per_rad),
            ):
                knot = f"{chain.name}.{kind}.{comp + 1}"
                self.link(knot, chain.name, KNOT_MASS_KG, None)
                info = JointInfo(knot, kind, chain.name, comp, k)
                self.joint(info, knot, previous, knot, xyz, rpy, axis)
                previous, xyz, rpy = knot, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
            for _ in range(n_links):
                bend_no += 1
                name = f"{chain.name}.bend.{bend_no}"
                self.link(name, chain.name, link_mass, (width, 0.96 * length, thick),
                          centre=(0.0, length / 2, 0.0), colour=colour, capsule_radius=chain.pad_radius_m or None)
                info = JointInfo(name, "bend", chain.name, comp, chain.bend_stiffness_nm_per_rad)
                self.joint(info, name, previous, name, xyz, rpy, (1.0, 0.0, 0.0))
                previous, xyz, rpy = name, (0.0, length, 0.0), (0.0, 0.0, 0.0)

    def bellows_joint(self, bellows: BellowsJointSpec, kind: str, chain: str, parent: str, child: str,
                      xyz: tuple[float, float, float], rpy: tuple[float, float, float]) -> None:
        info = JointInfo(bellows.name, kind, chain, -1, bellows.stiffness_nm_per_rad)
        self.joint(info, bellows.name, parent, child, xyz, rpy, bellows.axis)


def build_hand(spec: HandSpec, scale: float = 1.0) -> HandModel:
    """The URDF text (lengths × `scale`), the joint table (in PyBullet's joint order) and the chamber layout."""
    w = _UrdfWriter(spec, scale)
    # The root is the wrist: a fixed joint to the palm carries the force/torque sensor.
    w.link("wrist", "wrist", 0.05, None, floor=False)
    sx, sy, sz = spec.palm_size_m
    half_x, hinge = sx / 2, spec.palm_hinge_x_m
    base_w = hinge + half_x
    w.link("palm", "palm", spec.palm_mass_kg, (base_w, sy, sz),
           centre=(-half_x + base_w / 2, 0.0, -sz / 2), colour="palm", floor=False)
    w.joint(None, "wrist.ft", "wrist", "palm")
    plate_w = half_x - hinge
    for finger in spec.fingers:
        on_plate = finger.mount_xyz[0] > hinge
        if on_plate:
            continue
        w.soft_chain(finger, "palm", "finger")
    w.link("palm.plate", "palm", 0.03, (plate_w, sy, sz), centre=(plate_w / 2, 0.0, -sz / 2), colour="palm")
    w.bellows_joint(spec.palm_bellows, "palm", "palm", "palm", "palm.plate", (hinge, 0.0, 0.0), (0.0, 0.0, 0.0))
    for finger in spec.fingers:
        if finger.mount_xyz[0] > hinge:
            x, y, z = finger.mount_xyz
            shifted = SoftChainSpec(**{**finger.__dict__, "mount_xyz": (x - hinge, y, z)})
            w.soft_chain(shifted, "palm.plate", "finger")

    thumb = spec.thumb
    parent, xyz, rpy = "palm", thumb.mount_xyz, thumb.mount_rpy
    for i, bellows in enumerate(thumb.scaffold, start=1):
        is_last = i == len(thumb.scaffold)
        child = "thumb.metacarpal" if is_last else f"thumb.scaffold.{i}"
        if is_last:
            length = thumb.metacarpal_length_m
            w.link(child, "thumb", 0.02, (thumb.metacarpal_width_m, length, thumb.tip.thickness_m),
                   centre=(0.0, length / 2, 0.0), colour="scaffold")
        else:
            w.link(child, "thumb", KNOT_MASS_KG * 5, None)
        w.bellows_joint(bellows, "scaffold", "thumb", parent, child, xyz, rpy)
        parent, xyz, rpy = child, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    w.soft_chain(thumb.tip, "thumb.metacarpal", "thumb")

    layout = _chamber_layout(spec, w.joints)
    urdf = "\n".join(['<?xml version="1.0"?>', '<robot name="rbo_hand_3">', *w.parts, "</robot>"])
    return HandModel(urdf=urdf, joints=w.joints, link_groups=w.link_groups, layout=layout)


def _chamber_layout(spec: HandSpec, joints: list[JointInfo]) -> ChamberLayout:
    """One chamber per actuator, in `spec.actuators` order."""
    index = {j.name: i for i, j in enumerate(joints)}
    rows, area, arm, volume = [], [], [], []

    def add(members: dict[str, float], a: float, r: float, v0: float) -> None:
        row = np.zeros(len(joints))
        for name, sign in members.items():
            row[index[name]] = sign
        rows.append(row)
        area.append(a)
        arm.append(r)
        volume.append(v0)

    for chain in (*spec.fingers, spec.thumb.tip):
        first = 1
        for n_links in chain.compartments:  # one chamber per compartment (the thumb tip has one)
            members = {f"{chain.name}.bend.{b}": 1.0 for b in range(first, first + n_links)}
            add(members, chain.chamber_area_m2, chain.chamber_arm_m,
                chain.chamber_rest_volume_per_link_m3 * len(members))
            first += n_links
    for bellows in spec.thumb.scaffold:
        add({bellows.name: 1.0}, bellows.area_m2, bellows.arm_m, bellows.rest_volume_m3)
    palm = spec.palm_bellows
    add({palm.name: 1.0}, palm.area_m2, palm.arm_m, palm.rest_volume_m3)
    for bellows in spec.abduction:
        a, b = bellows.fingers
        add({f"{a}.lateral.1": 1.0, f"{b}.lateral.1": -1.0}, bellows.area_m2, bellows.arm_m,
            bellows.rest_volume_m3)
    chains = {finger.name: finger for finger in spec.fingers}
    for side in spec.side_bends:
        knots = {f"{side.finger}.lateral.{c}": 1.0 for c in range(1, len(chains[side.finger].compartments) + 1)}
        add(knots, side.area_m2, side.arm_m, side.rest_volume_m3)
    return ChamberLayout(
        incidence=np.array(rows), area_m2=np.array(area), arm_m=np.array(arm),
        rest_volume_m3=np.array(volume), min_volume_fraction=spec.pneumatics.min_volume_fraction,
    )
