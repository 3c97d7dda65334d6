"""The simulated hand's tasks, registered in pyproject.toml: `cube` (in-hand) and `table` (sliding).

Each gives the sequence loader its scene model and names, and the executor its rig: the PyBullet
scene as a Plant, the operator who demonstrates, and what only a simulator can measure. PyBullet is
imported only when a rig is built, so `funnels validate` never loads physics.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path
from types import MappingProxyType
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import AfterValidator, Field
from scipy.spatial.transform import Rotation

from funnels.controller import Deformation
from funnels.deformation import Normaliser
from funnels.names import did_you_mean
from funnels.task import PlantNames, Rig, StartFields, Sweep, Task, fingers_of
from funnels.tree.schema import Demo, Fraction, SceneBase
from hand.spec import DEFAULT_HAND, DEFAULT_HAND_NAME, HANDS, HandSpec


def _in_one_turn(deg: float) -> float:
    """Any angle is a palm inclination: -90 and 450 are the palm at 270 and 90 degrees, and are kept as those."""
    turned = deg % 360.0
    return 0.0 if turned >= 360.0 else turned  # -1e-20 % 360 rounds to 360.0


Angle = Annotated[float, AfterValidator(_in_one_turn)]  # finite, as every number of a scene (SceneBase)
# a start moved further than 3 cm is another grasp, not a perturbation of this one
Offset = Annotated[float, Field(ge=-0.03, le=0.03)]

SEED_EFFECT = ("seed 0 is the scene as written; any other seed moves the object's start by up to "
               "±start_jitter_m in x and y (the palm's axes for the cube, the table's for the table; uniform, "
               "drawn from the seed) and seeds the sensor noise")


HandName = Literal[tuple(HANDS)]  # type: ignore[valid-type]  # the registry's names, as an enum
HAND_HELP = "the simulated hand (docs/hand.md): " + "; ".join(f"{v.name}, {v.summary}" for v in HANDS.values())


class CubeScene(SceneBase):
    """`cube`: the simulated RBO Hand 3 holding a cube."""

    task: Literal["cube"] = "cube"
    cube_width_m: float = Field(0.045, ge=0.02, le=0.07, description="cube edge length")
    palm_inclination_deg: Angle = Field(0.0, description="rotation about the forearm axis, degrees (any angle; "
                                        "kept modulo 360)")
    cube_offset_m: tuple[Offset, Offset, Offset] = Field((0.0, 0.0, 0.0), description="the cube's start, moved "
                                                         "in the palm frame (each within ±3 cm)")
    cube_yaw_deg: float = Field(0.0, ge=-45.0, le=45.0, description="the cube's start, turned about the palm normal")
    sensor_noise_std: float = Field(0.0, ge=0.0, le=0.01, description="Gaussian noise on every sensor (rad)")
    start_jitter_m: float = Field(0.001, ge=0.0, le=0.005, description="seeds other than 0 move the start "
                                  "by up to this much")
    grasp: Literal["palm", "pinch"] = Field("palm", description="on the palm, or off it between thumb and "
                                            "fingertips")
    initial_actuation: dict[str, Fraction] | None = Field(None, description="the inflation the grasp is formed "
                                                          "with (default: the grasp's own)")
    hand: HandName = Field(DEFAULT_HAND_NAME, description=HAND_HELP)


class TableScene(SceneBase):
    """`table`: the hand on a Franka Panda above an object on a table (Sec. V-G)."""

    task: Literal["table"]
    object: Literal["low", "mid", "tall"] = Field("mid", description="the object to slide (3, 5, 8 cm)")
    sensor_noise_std: float = Field(0.0, ge=0.0, le=0.01, description="Gaussian noise on every sensor (rad)")
    start_jitter_m: float = Field(0.002, ge=0.0, le=0.01, description="seeds other than 0 move the object's "
                                  "start by up to this much")
    hand: HandName = Field(DEFAULT_HAND_NAME, description=HAND_HELP)


def seeded_offset(seed: int, jitter_m: float) -> np.ndarray:
    """The start offset (x, y, 0) for a seed: zero for seed 0, else uniform in ±jitter_m."""
    if seed == 0 or jitter_m == 0.0:
        return np.zeros(3)
    rng = np.random.default_rng(seed)
    return np.array([*rng.uniform(-jitter_m, jitter_m, 2), 0.0])


def _hand_names(arm: bool, hand: HandSpec = DEFAULT_HAND) -> PlantNames:
    """The names a sequence may use: the chosen hand's (v4 has side chambers v3 has not), and the arm's."""
    actuators = hand.actuators + (("arm.x", "arm.y", "arm.z") if arm else ())
    return PlantNames(actuators, hand.sensors, (*fingers_of(hand.sensors), "palm"))


def _unknown_actuators(items: Any, where: tuple[Any, ...], names: PlantNames) -> list[tuple[tuple[Any, ...], str]]:
    keyed = isinstance(items, dict)
    return [((*where, name if keyed else i), f"unknown actuator {name!r}{did_you_mean(name, names.actuators)}")
            for i, name in enumerate(items) if name not in names.actuators]


def _demonstrator(sim: Any, body: str):
    from hand.demonstrator import Demonstration, demonstrate

    def run(demo: Demo) -> list[np.ndarray]:
        motion = Demonstration(translate_m=demo.translate_m, rotate_deg=demo.rotate_deg, push_n=demo.push_n,
                               axis=demo.axis, over_s=demo.over_s)
        return demonstrate(sim, body, motion)

    return run


def _pose_of(sim: Any, body: str):
    def pose() -> tuple[np.ndarray, Rotation]:
        p = sim.object_pose(body)
        return p.position_m, p.rotation

    return pose


def _normalisers(sim: Any, free: Any):
    """The rig's normaliser (empirical over the calibration) and the maker of each new funnel's
    (over the calibration and its demonstration); nominal spans where free motion does not move a
    sensor enough to measure its range (twist, lateral)."""
    from hand.sensors import nominal_ranges

    nominal = nominal_ranges(sim.spec, sim.model)
    if free.sample_range is None:  # a model without its samples' range: the nominal one
        fixed = Normaliser(-nominal / 2, nominal / 2)
        return fixed, lambda readings: (fixed, np.ones(len(nominal), bool))

    def make(readings: list[np.ndarray]) -> tuple[Normaliser, np.ndarray]:
        return Normaliser.empirical(free.sample_range, readings, nominal)

    return make([])[0], make


# The paper's generalisation grids (Fig. 5): eight cube widths from 2.8 to 6 cm, twelve palm inclinations
WIDTHS_M = (0.028, 0.032, 0.036, 0.040, 0.045, 0.050, 0.055, 0.060)
INCLINATIONS_DEG = tuple(range(0, 360, 30))


class CubeTask(Task):
    name = "cube"
    scene_model = CubeScene
    seed_effect = SEED_EFFECT
    can_render = True
    sweeps = MappingProxyType({"object-size": Sweep("cube_width_m", WIDTHS_M, "{:.1f} cm", scale=100.0),
                               "inclination": Sweep("palm_inclination_deg", INCLINATIONS_DEG, "{:g}°")})
    plotted_dim = "ring.strain.twist"  # the paper plots the most variable strain dimension, the twist
    start_fields = StartFields(offset="cube_offset_m", yaw_deg="cube_yaw_deg", jitter="start_jitter_m")

    def names(self, scene: CubeScene) -> PlantNames:
        return _hand_names(arm=False, hand=HANDS[scene.hand].spec)

    def check(self, scene: CubeScene, skills: Any, names: PlantNames) -> list[tuple[tuple[Any, ...], str]]:
        errors = _unknown_actuators(scene.disabled_actuators, ("scene", "disabled_actuators"), names)
        if scene.initial_actuation:
            errors += _unknown_actuators(scene.initial_actuation, ("scene", "initial_actuation"), names)
        return errors

    def build_rig(self, scene: CubeScene, seed: int, cache_dir: Path | None, show_progress: bool) -> Rig:
        from hand.free_motion import calibrate_hand
        from hand.render import render_frame
        from hand.scenes import CUBE, CubeSceneConfig
        from hand.scenes import CubeScene as Simulation

        offset = np.asarray(scene.cube_offset_m) + seeded_offset(seed, scene.start_jitter_m)
        config = CubeSceneConfig(
            cube_width_m=scene.cube_width_m, palm_inclination_deg=scene.palm_inclination_deg,
            disabled_actuators=tuple(scene.disabled_actuators), cube_offset_m=tuple(float(v) for v in offset),
            cube_yaw_deg=scene.cube_yaw_deg, sensor_noise_std=scene.sensor_noise_std, grasp=scene.grasp,
            initial_actuation=dict(scene.initial_actuation) if scene.initial_actuation else None, hand=scene.hand)
        free = calibrate_hand(HANDS[scene.hand].spec, cache_dir=cache_dir, show_progress=show_progress)
        sim = Simulation(config, seed=seed)
        normaliser, empirical = _normalisers(sim, free)
        drop = DropStats(lambda: sim.object_world_position(CUBE)[2])
        return Rig(sim, Deformation(free, normaliser), free.fingerprint, restart=lambda: sim.reset(seed),
                   empirical=empirical,
                   demonstrate=_demonstrator(sim, CUBE), object_pose=_pose_of(sim, CUBE),
                   true_contacts=lambda: sim.contacts(CUBE), frame=lambda w, h: render_frame(sim, w, h),
                   observe=drop.observe, summary=drop.summary,
                   snapshot=sim.snapshot, rewind=_rewinder(sim))


def _rewinder(sim: Any) -> Callable[[Any], None]:
    def rewind(snapshot: Any) -> None:
        sim.restore(snapshot)
        sim.forget(snapshot)

    return rewind


class DropStats:
    """The report's `object_max_drop_m`: how far the object sank below where it was as the tree
    started, along gravity (world z, whatever the palm's inclination), over the whole run."""

    def __init__(self, height: Callable[[], float]):
        self.height = height
        self.start: float | None = None
        self.lowest = float("inf")

    def observe(self, record: dict[str, Any], running: frozenset[str]) -> None:
        z = float(self.height())
        self.start = z if self.start is None else self.start
        self.lowest = min(self.lowest, z)

    def summary(self) -> dict[str, Any]:
        if self.start is None:
            return {}
        return {"object_max_drop_m": round(max(0.0, self.start - self.lowest), 5)}


class SlideStats:
    """The report's `slide` section: over the ticks the skill named `slide` runs, the wrist's normal
    force and how far the object went. The target is the force as the slide began: the median over
    its first `START_TICKS` ticks. (Hand v1 took the last ticks of `press`; hand v2 settles within a
    period, so those ticks show press's last step still ringing, 0.2–0.4 N below where it settles.)"""

    START_TICKS = 5

    def __init__(self) -> None:
        self.forces: list[float] = []
        self.x: list[float] = []
        self.contact: list[float] = []
        self.penetration: list[float] = []

    def observe(self, record: dict[str, Any], running: frozenset[str]) -> None:
        measure = record.get("measure")
        if measure is None:
            return
        if "slide" in running:
            self.forces.append(measure["force_n"])
            self.x.append(measure["object_x_m"])
            self.contact.append(measure["hand_contact_n"])
            self.penetration.append(measure["penetration_m"])

    def summary(self) -> dict[str, Any]:
        if not self.forces:
            return {}
        target = float(np.median(self.forces[: self.START_TICKS]))
        forces = np.array(self.forces)
        return {"slide": {
            "distance_m": round(self.x[-1] - self.x[0], 4),
            "force_n": {"target": round(target, 3), "mean": round(float(forces.mean()), 3),
                        "min": round(float(forces.min()), 3), "max": round(float(forces.max()), 3)},
            "ticks": len(self.forces),
            "contact_lost_ticks": int(sum(c < 0.01 for c in self.contact)),
            "max_penetration_m": round(max(self.penetration), 5),
            "force_series_n": [round(f, 3) for f in self.forces]}}


SLIDE_BAND_N = 1.0  # the paper's Fig. 7: the force held within ±1 N of where the slide began
SLIDE_MIN_M = 0.45  # of the 50 cm the arm goes: the object slid with the hand, not left behind
PRESS_MIN_N = 0.5  # a press reached the object: the fingers push it with at least this (the slide's ~1.3 N)


def judge_slide(slide: dict[str, Any] | None) -> tuple[str, str]:
    """A slide by the object and the force: held within the band, never losing contact, the whole way."""
    if not slide:
        return "FAILURE", "no slide: the tree never ran the skill named slide"
    f = slide["force_n"]
    figures = (f"force {f['min']:.2f}–{f['max']:.2f} N against {f['target']:.2f} ± {SLIDE_BAND_N:g} N over "
               f"{slide['distance_m'] * 100:.1f} cm, contact lost {slide['contact_lost_ticks']} ticks")
    held = f["min"] >= f["target"] - SLIDE_BAND_N and f["max"] <= f["target"] + SLIDE_BAND_N
    ok = held and slide["distance_m"] >= SLIDE_MIN_M and slide["contact_lost_ticks"] == 0
    return ("SUCCESS" if ok else "FAILURE"), figures


class TableTask(Task):
    name = "table"
    scene_model = TableScene
    seed_effect = SEED_EFFECT
    can_render = True

    def judge_skill(self, sequence: Any, skill: dict[str, Any], report: dict[str, Any]) -> tuple[str, str]:
        """By the object and the force, not by in-hand motion (the object does not move in the hand here): a
        tracking funnel by the slide it held the force through; another funnel (the press) by the fingers
        pressing the object as it ended."""
        spec = sequence.skills.get(skill["name"])
        if getattr(spec, "track", False):
            return judge_slide(report.get("slide"))
        status, reason = skill["status"], skill.get("reason", "")
        if skill.get("kind") != "funnel" or status != "SUCCESS":
            return status, reason
        pressed = sum(v for part, v in (skill.get("contacts_after_n") or {}).items() if part != "palm")
        if pressed < PRESS_MIN_N:
            return "FAILURE", f"the fingers press the object with {pressed:.2f} N (< {PRESS_MIN_N:g} N); " + reason
        return "SUCCESS", f"{reason}; the fingers press the object with {pressed:.2f} N"

    def names(self, scene: TableScene) -> PlantNames:
        return _hand_names(arm=True, hand=HANDS[scene.hand].spec)

    def check(self, scene: TableScene, skills: Any, names: PlantNames) -> list[tuple[tuple[Any, ...], str]]:
        return _unknown_actuators(scene.disabled_actuators, ("scene", "disabled_actuators"), names)

    def build_rig(self, scene: TableScene, seed: int, cache_dir: Path | None, show_progress: bool) -> Rig:
        from hand.free_motion import calibrate_hand
        from hand.render import render_world
        from hand.table import TableScene as Simulation

        spec = HANDS[scene.hand].spec
        free = calibrate_hand(spec, cache_dir=cache_dir, show_progress=show_progress)
        sim = Simulation(scene.object, spec=spec, seed=seed, sensor_noise_std=scene.sensor_noise_std,
                         object_offset_m=seeded_offset(seed, scene.start_jitter_m)[:2])
        for name in scene.disabled_actuators:
            sim.disable(name)
        free = dataclasses.replace(free, actuators=tuple(sim.actuators))  # the arm has no free model: ∂f/∂arm = 0

        def measure() -> dict[str, float]:
            x, y, _ = sim.object_position()
            touching = sum(v for k, v in sim.contacts("object").items() if k != "palm")
            return {"force_n": round(sim.normal_force_n(), 4), "object_x_m": round(float(x), 5),
                    "hand_contact_n": round(touching, 4),
                    "object_y_m": round(float(y), 5), "penetration_m": round(sim.penetration_into_table_m(), 5)}

        def frame(width: int, height: int) -> np.ndarray:
            x = float(sim.palm_pose_world()[0][0])
            return render_world(sim, np.array([x + 0.05, -0.45, 0.25]), np.array([x, -0.02, 0.04]), width, height)

        stats = SlideStats()
        normaliser, empirical = _normalisers(sim, free)
        return Rig(sim, Deformation(free, normaliser), free.fingerprint, restart=lambda: sim.reset(seed),
                   empirical=empirical,
                   demonstrate=_demonstrator(sim, "object"), object_pose=_pose_of(sim, "object"),
                   true_contacts=lambda: sim.contacts("object"), measure=measure, frame=frame,
                   observe=stats.observe, summary=stats.summary, snapshot=sim.snapshot, rewind=_rewinder(sim))


CUBE_TASK = CubeTask()
TABLE_TASK = TableTask()
