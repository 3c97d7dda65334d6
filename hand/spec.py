"""The simulated RBO Hand 3 as data: every dimension, stiffness and material constant lives here.

Nothing in this module talks to PyBullet. `hand/model.py` builds the body from these numbers,
`hand/pneumatics.py` turns air masses into torques with them, `hand/sensors.py` reads strains
from the joint angles they define. Change a number here and the calibration cache (keyed by
`HandSpec.fingerprint()`) is invalidated by itself.

Frames. The palm frame has its origin at the palm centre, z out of the palm, y towards the
fingertips, x towards the little finger. Every soft chain is built in a local frame where it points
along +y and bends about +x, so that positive bend curls it towards its pad (+z).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field, replace

P_ATM_PA = 101_325.0
R_AIR_J_PER_KG_K = 287.05
T_AIR_K = 293.15


@dataclass(frozen=True)
class Pneumatics:
    """Chamber constants shared by all actuators."""

    max_gauge_pressure_pa: float = 250_000.0  # the paper: the largest air mass reaches 250 kPa in free motion
    full_fill_time_s: float = 0.1  # valves are not instant: 0 -> m_max takes this long (v1: 0.4 s)
    min_volume_fraction: float = 0.2  # a squeezed chamber keeps this fraction of its rest volume


@dataclass(frozen=True)
class SoftChainSpec:
    """A PneuFlex-style finger: a chain of short silicone links with compliant joints.

    `compartments` gives the number of bend joints of each air chamber, from the base out; the
    finger has one passive lateral and one passive twist axis at the base of each compartment.
    Each passive knot stands for a whole compartment, whose strain-limiting layer resists in-plane
    bending and twist: laterally it is stiffer than the compartment's four bend joints in series
    (0.30 against 0.35/4 N·m/rad). With 0.10 lateral and 0.06 twist the fingers sagged under a
    60 g cube held sideways and the pinch slipped 4–7 mm in 4 s; with 0.30 lateral it holds within
    1 mm at every palm inclination (docs/experiments.md). The twist is soft: a pad stuck to the cube
    follows it until the twist torque exceeds what friction holds. Hand v2.1 halved it to 0.06 so the
    ring pad was carried further in the shift; v2.3 is back at 0.12 with the twist damped near
    critical, which settles within a control period and keeps every shift figure (docs/hand.md). A
    stiffer twist reads faster still but the shift generalises worse (0.25: inclination 8/12), and
    the twist is what tips a pinched cube that is turned about the palm normal (docs/experiments.md).
    """

    name: str
    mount_xyz: tuple[float, float, float]
    mount_rpy: tuple[float, float, float]
    compartments: tuple[int, ...]
    link_length_m: float
    width_m: float = 0.018
    thickness_m: float = 0.014
    density_kg_m3: float = 1100.0  # silicone (Dragon Skin / Elastosil)
    bend_stiffness_nm_per_rad: float = 0.35
    twist_stiffness_nm_per_rad: float = 0.12  # v2.1-v2.2: 0.06; v2.3 with its own decay (Integration)
    lateral_stiffness_nm_per_rad: float = 0.30
    chamber_area_m2: float = 1.2e-4  # effective pressurised area of one chamber's cross-section
    chamber_arm_m: float = 0.006  # lever from the neutral (strain-limiting) layer to the area's centre
    chamber_rest_volume_per_link_m3: float = 1.2e-6
    pad_radius_m: float = 0.0  # > 0: the links collide as capsules: rounded pads roll where flat boxes hinge on an edge
    sensor_offset_m: float = 0.008  # strain sensor distance from the neutral layer


@dataclass(frozen=True)
class BellowsJointSpec:
    """A fabric bellows driving one rigid revolute joint (thumb scaffold, palm)."""

    name: str  # actuator name, e.g. "thumb.scaffold.1"
    axis: tuple[float, float, float]  # joint axis in the parent link's frame
    stiffness_nm_per_rad: float = 0.6
    area_m2: float = 2.4e-4  # with arm and stiffness: about 1 rad at the largest air mass
    arm_m: float = 0.010
    rest_volume_m3: float = 8.0e-6


@dataclass(frozen=True)
class ThumbSpec:
    """Thumb: a three-joint scaffold of bellows, a short rigid metacarpal, and a single-chamber soft tip.

    The thumb stands at the wrist end of the palm, opposing middle and ring: its local +y (long
    axis) is palm +z and its pad (local +z) faces the fingers (palm +y). The scaffold joints,
    from the base out: flex towards the fingers, swing towards the little finger, roll about the
    thumb's own axis (which turns a held object about the palm normal).
    """

    mount_xyz: tuple[float, float, float] = (-0.004, -0.012, 0.0)
    mount_rpy: tuple[float, float, float] = (1.5707963, 0.0, 3.1415927)
    scaffold: tuple[BellowsJointSpec, ...] = (
        BellowsJointSpec("thumb.scaffold.1", axis=(1.0, 0.0, 0.0)),  # flex
        BellowsJointSpec("thumb.scaffold.2", axis=(0.0, 0.0, 1.0)),  # swing
        BellowsJointSpec("thumb.scaffold.3", axis=(0.0, 1.0, 0.0)),  # roll
    )
    # The rigid link between the scaffold and the soft tip: 36 mm, so that the thumb-tip pad meets every
    # fingertip pad face to face (the RH3's Kapandji test, `python -m hand.reach`); 12 mm met the little finger's only.
    metacarpal_length_m: float = 0.036
    metacarpal_width_m: float = 0.020
    tip: SoftChainSpec = field(
        default_factory=lambda: SoftChainSpec(
            name="thumb",
            mount_xyz=(0.0, 0.036, 0.0),  # at the metacarpal's end
            mount_rpy=(0.0, 0.0, 0.0),
            compartments=(6,),
            link_length_m=0.011,
            width_m=0.020,
            thickness_m=0.016,
            bend_stiffness_nm_per_rad=0.30,
        )
    )


@dataclass(frozen=True)
class AbductionSpec:
    """A bellows between two neighbouring fingers; it spans their base lateral joints."""

    name: str
    fingers: tuple[str, str]
    area_m2: float = 1.5e-5  # about 0.3 rad of spread per finger at the largest air mass
    arm_m: float = 0.008
    rest_volume_m3: float = 3.0e-6


@dataclass(frozen=True)
class SideBendSpec:
    """A chamber along one side of a finger that bends it sideways, towards the index finger.

    It spans the finger's lateral knots (one at each compartment's base), as a bend chamber spans its bend
    joints. The RH3 has none; the anchor's fingers (SoMoGym's in-hand task, after Teeple et al.) bend in both
    planes. Hand v4 (docs/hand.md) puts one on the middle and the ring finger, which oppose the thumb in the
    pinch: with the thumb's swing pushing the near face one way and these pads the far face the other, the
    pinched cube gets the couple a spin needs (docs/experiments.md, "Spin"). At the largest air mass the default
    chamber applies 250 kPa · 1.75 cm² · 8 mm = 0.35 N·m at each knot, twice a bend chamber's 0.18 N·m; v4's
    are smaller (`HAND_V4`), because the default's 0.2 steps jolt the pinched cube.
    """

    name: str  # actuator name, e.g. "middle.side"
    finger: str
    area_m2: float = 1.75e-4
    arm_m: float = 0.008
    rest_volume_m3: float = 3.0e-6
    full_fill_time_s: float | None = None  # None: every valve's (Pneumatics.full_fill_time_s)


@dataclass(frozen=True)
class Materials:
    """Contact and friction: silicone on a plastic cube.

    Bullet multiplies the two bodies' coefficients. The fingers and the cube carry SoMoGym's values
    for its in-hand task (3 on the fingers, 1.2 on the cube), so silicone grips
    the cube with 3.6. At 1.0 against 1.0 the thumb's push turned the pinched cube under the ring pad
    before the pad had carried it 5 mm, at 240-300° of palm inclination and from starts turned
    counter-clockwise (docs/experiments.md: inclination 9/12 then, 12/12 now).
    """

    lateral_friction: float = 3.0  # the silicone fingers and thumb
    object_friction: float = 1.2  # the plastic cube (objects of other tasks set their own)
    palm_friction: float = 0.4  # the palm's fabric-covered surface is smoother than the silicone fingers
    spinning_friction: float = 0.002
    rolling_friction: float = 0.0
    contact_stiffness_n_per_m: float = 1.0e4  # compliant silicone pads
    contact_damping_ns_per_m: float = 20.0


@dataclass(frozen=True)
class Integration:
    """Physics rate and what keeps the hand both stable and quick enough for a 5 Hz controller.

    Explicit joint springs are stable when h·ω_max ≲ 0.6 (shared/notes), so the rotational inertia
    of every soft link is raised to `inertia_floor_kgm2` ("armature"; statics stay exact). Hand v1
    used 120 Hz and 4e-4 kg·m²: a finger then made only 20–33 % of a step in one 0.2 s control
    period. Hand v2 runs at 480 Hz with 6.25e-6 kg·m² (h·ω_max ≈ 0.5), where the fingers' own mass
    sets a 5 Hz mode; silicone is heavily damped, so every joint's velocity also decays at
    `velocity_decay_per_s`, integrated exactly between solver steps (ω ← ω·e^(−r·h)): it stays stable
    where an explicit damper of that strength would not. Hand v2.1 did this with a velocity motor on
    every joint, solved with the contacts; those 60 solver rows cost 425 of a step's 706 µs, and the
    decay applied apart from the solver settles the clamp better (benchmarks/step_response.py).
    """

    physics_hz: float = 360.0
    solver_iterations: int = 5
    inertia_floor_kgm2: float = 1.1e-5  # scales with 1/rate²
    joint_damping_nms_per_rad: float = 0.001  # explicit, on top of the velocity decay
    velocity_decay_per_s: float = 60.0  # on the bend and bellows joints (v2.1: a velocity motor at 240)
    velocity_decay_passive_per_s: float = 120.0  # lateral knots (docs/hand.md: 60 reads faster, shifts worse)
    # Twist knots (v2.3): about critical for their stiffness, 2·sqrt(k/I) = 2·sqrt(0.12 / 6e-5) ≈ 90 s⁻¹,
    # with I the floor inertia of the 4-6 links a knot turns. At 120 (v2.2) the twist was overdamped and
    # made 67 % of a step within a control period; at 60 it makes 93 % (docs/hand.md, "v2.3").
    velocity_decay_twist_per_s: float = 60.0
    link_angular_damping: float = 0.0  # 1/s on absolute angular velocity (v1: 12, unstable at 480 Hz)
    link_linear_damping: float = 0.5
    max_joint_speed_rad_s: float = 150.0  # beyond this the simulation is unstable: PlantFault
    max_penetration_m: float = 0.006


@dataclass(frozen=True)
class HandSpec:
    """The whole hand. `actuators` and `sensors` fix the order of every vector the plant exchanges."""

    palm_size_m: tuple[float, float, float] = (0.090, 0.100, 0.022)
    palm_mass_kg: float = 0.25
    fingers: tuple[SoftChainSpec, ...] = (
        SoftChainSpec("index", (-0.030, 0.050, -0.006), (0.0, 0.0, 0.0), (4, 4), 0.0120),
        SoftChainSpec("middle", (-0.010, 0.050, -0.006), (0.0, 0.0, 0.0), (4, 4), 0.0125),
        SoftChainSpec("ring", (0.010, 0.050, -0.006), (0.0, 0.0, 0.0), (4, 4), 0.0120),
        SoftChainSpec("little", (0.030, 0.050, -0.006), (0.0, 0.0, 0.0), (4, 4), 0.0105),
    )
    thumb: ThumbSpec = field(default_factory=ThumbSpec)
    palm_bellows: BellowsJointSpec = BellowsJointSpec(
        "palm", axis=(0.0, -1.0, 0.0), stiffness_nm_per_rad=1.0, area_m2=2.0e-4
    )
    palm_hinge_x_m: float = 0.020  # the little-finger side of the palm folds about this line
    abduction: tuple[AbductionSpec, ...] = (
        AbductionSpec("abduction.1", ("index", "middle")),
        AbductionSpec("abduction.2", ("middle", "ring")),
        AbductionSpec("abduction.3", ("ring", "little")),
    )
    side_bends: tuple[SideBendSpec, ...] = ()  # hand v4: sideways chambers on some fingers
    pneumatics: Pneumatics = field(default_factory=Pneumatics)
    materials: Materials = field(default_factory=Materials)
    integration: Integration = field(default_factory=Integration)

    @property
    def actuators(self) -> tuple[str, ...]:
        names: list[str] = []
        for finger in self.fingers:
            names += [f"{finger.name}.proximal", f"{finger.name}.distal"]
        names.append("thumb.tip")
        names += [joint.name for joint in self.thumb.scaffold]
        names.append(self.palm_bellows.name)
        names += [bellows.name for bellows in self.abduction]
        names += [side.name for side in self.side_bends]  # last: every other index stays v3's
        return tuple(names)

    def fill_times_s(self) -> tuple[float, ...]:
        """Each actuator's full fill time, in `actuators` order: the valves' own unless a chamber has its own."""
        own = {side.name: side.full_fill_time_s for side in self.side_bends if side.full_fill_time_s is not None}
        return tuple(own.get(name, self.pneumatics.full_fill_time_s) for name in self.actuators)

    @property
    def sensors(self) -> tuple[str, ...]:
        names: list[str] = []
        for chain in (*self.fingers, self.thumb.tip):
            names += [f"{chain.name}.strain.{kind}" for kind in STRAIN_KINDS]
        names += [f"thumb.bend.{i}" for i in range(1, len(self.thumb.scaffold) + 1)]
        return tuple(names)

    def with_soft_chains(self, **changes: float) -> HandSpec:
        """A copy with every finger and the thumb tip changed alike (the knots, the pads): for experiments."""
        fingers = tuple(replace(f, **changes) for f in self.fingers)
        return replace(self, fingers=fingers, thumb=replace(self.thumb, tip=replace(self.thumb.tip, **changes)))

    def with_thumb(self, tip_links: int | None = None, tip_link_length_m: float | None = None,
                   back_m: float = 0.0, tip_bend_stiffness_nm_per_rad: float | None = None,
                   metacarpal_length_m: float | None = None) -> HandSpec:
        """A copy whose thumb tip has `tip_links` bend joints of `tip_link_length_m` and that stiffness, on a
        rigid metacarpal of `metacarpal_length_m`, the thumb's base `back_m` nearer the wrist: another thumb,
        to measure it before it is made (docs/hand.md, "Thumb opposition")."""
        tip = self.thumb.tip
        metacarpal = metacarpal_length_m or self.thumb.metacarpal_length_m
        tip = replace(tip, compartments=(tip_links,) if tip_links else tip.compartments,
                      link_length_m=tip_link_length_m or tip.link_length_m,
                      bend_stiffness_nm_per_rad=tip_bend_stiffness_nm_per_rad or tip.bend_stiffness_nm_per_rad,
                      mount_xyz=(tip.mount_xyz[0], metacarpal, tip.mount_xyz[2]))  # at the metacarpal's end
        x, y, z = self.thumb.mount_xyz
        return replace(self, thumb=replace(self.thumb, tip=tip, mount_xyz=(x, y - back_m, z),
                                           metacarpal_length_m=metacarpal))

    def fingerprint(self) -> str:
        """A short hash of every number above: a calibration made for another hand is refused."""
        text = json.dumps(asdict(self), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


STRAIN_KINDS = ("proximal", "distal", "twist", "lateral")

# ------------------------------------------------------------------------------------------ the hands
NARROW_PINCH_M = 0.038  # under this width the operator pinches a cube between the thumb and the ring pad alone


@dataclass(frozen=True)
class Pinch:
    """How the operator pinches a cube on one hand: the actuation for a wide and for a narrow cube (under
    `NARROW_PINCH_M`), and how much higher than `hand.scenes.PINCH_Z_M` the cube is held: (below this width, this
    much), in order; 0 for a cube wider than the last."""

    wide: dict[str, float]
    narrow: dict[str, float]
    raises_m: tuple[tuple[float, float], ...]

    def actuation(self, width_m: float) -> dict[str, float]:
        return dict(self.narrow if width_m < NARROW_PINCH_M else self.wide)

    def raise_m(self, width_m: float) -> float:
        for below_m, raise_m in self.raises_m:
            if width_m < below_m:
                return raise_m
        return 0.0


@dataclass(frozen=True)
class Pass:
    """How one hand passes the shifted cube to the little finger (`hand.open_loop.replay_shift_and_pass`): the
    palm bellows' fold, the little finger's curl (proximal, distal) and the swing kept, as a fraction of the
    shift's."""

    palm: float
    little: tuple[float, float]
    swing_ease: float


@dataclass(frozen=True)
class HandVariant:
    """One hand a sequence may name (`scene.hand`): its body and what the operator and the open-loop paths do
    with it. A variant that differs from the RH3 says so, and why, in docs/hand.md."""

    name: str
    summary: str  # one line: what it is
    spec: HandSpec
    pinch: Pinch
    little_pass: Pass


# The pinch: the thumb pad on the cube's near face, the middle and ring pads on its far face, the cube held off the
# palm, higher than the fingers' pads by `raises_m`. Found by random searches judged by the cube and by the clamp's
# step response (docs/design-notes.md): the wide one is the only one of 40 with no reading reversed and every
# reading at least 0.90 of its change within a control period; the narrow one (the middle finger standing back,
# the cube between the thumb and the ring pad) shifts and passes every width from 2.8 to 3.75 cm.
V3_PINCH = Pinch(
    wide={"middle.proximal": 0.813, "middle.distal": 0.135, "ring.proximal": 0.791, "ring.distal": 0.144,
          "thumb.tip": 0.127, "thumb.scaffold.1": 0.427},
    narrow={"middle.proximal": 0.51, "middle.distal": 0.15, "ring.proximal": 0.829, "ring.distal": 0.095,
            "thumb.tip": 0.128, "thumb.scaffold.1": 0.472},
    raises_m=((NARROW_PINCH_M, 0.0215), (float("inf"), 0.0257)),
)
V3_PASS = Pass(palm=0.52, little=(0.683, 0.054), swing_ease=0.78)
HAND_V3 = HandSpec()
# v3 with a sideways chamber on the middle and the ring finger: the finger-side half of the couple that turns
# the pinched cube about the palm normal (the thumb's swing is the other half). 0.9 and 1.3 cm² rather than
# 1.75: with 1.75 two of their 0.2 steps jolt the pinched cube so that another finger's twist first moves the
# wrong way. Its vented side chambers stiffen the fingers sideways, so it passes the cube its own way.
HAND_V4 = replace(HAND_V3, side_bends=(SideBendSpec("middle.side", "middle", area_m2=0.9e-4),
                                       SideBendSpec("ring.side", "ring", area_m2=1.3e-4)))
V4_PASS = Pass(palm=0.322, little=(0.673, 0.082), swing_ease=0.43)
# v4 with pads as soft as silicone: contact stiffness 1000 N/m instead of 1e4 (1 N indents a pad about 1 mm, not
# 0.1 mm), damping at the same ratio (6.32 N·s/m). The real pads deform where rigid links cannot; with them the
# turned cube is shifted on, where on v4 every shift of a turned cube lets it go or tips it (docs/hand.md).
HAND_V5 = replace(HAND_V4, materials=replace(Materials(), contact_stiffness_n_per_m=1000.0,
                                             contact_damping_ns_per_m=6.32))
HANDS: dict[str, HandVariant] = {
    "v3": HandVariant("v3", "the RBO Hand 3's layout: 16 actuators, a 36 mm thumb metacarpal", HAND_V3, V3_PINCH,
                      V3_PASS),
    "v4": HandVariant("v4", "v3 with side chambers on the middle and ring fingers (the spin's couple)", HAND_V4,
                      V3_PINCH, V4_PASS),
    "v5": HandVariant("v5", "v4 with pads as soft as silicone (contact stiffness 1000 N/m)", HAND_V5, V3_PINCH,
                      V4_PASS),
}
DEFAULT_HAND_NAME = "v3"
DEFAULT_HAND = HANDS[DEFAULT_HAND_NAME].spec
