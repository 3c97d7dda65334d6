"""The simulated hand: air-mass equilibria, sensors, contact with the cube, grasp, determinism."""

import json
from pathlib import Path

import numpy as np
import pybullet as pb
import pytest

from funnels.plant import Plant, PlantFault
from hand.demonstrator import Demonstration, demonstrate
from hand.scenes import (
    CUBE,
    CubeScene,
    CubeSceneConfig,
    initial_actuation_vector,
)
from hand.sensors import nominal_ranges
from hand.simulation import HandSimulation
from hand.spec import DEFAULT_HAND, DEFAULT_HAND_NAME, NARROW_PINCH_M

pytestmark = pytest.mark.sim  # every test here runs the simulated hand

FINGERS = ("index", "middle", "ring", "little", "thumb")


def _settled(sim: HandSimulation, a: np.ndarray, seconds: float = 4.0) -> np.ndarray:
    sim.command(a)
    sim.advance(seconds)
    return sim.joint_state()[0]


def test_hand_is_a_plant_with_the_named_actuators_and_sensors():
    sim = HandSimulation()
    assert isinstance(sim, Plant)
    assert sim.actuators == (
        "index.proximal", "index.distal", "middle.proximal", "middle.distal", "ring.proximal",
        "ring.distal", "little.proximal", "little.distal", "thumb.tip", "thumb.scaffold.1",
        "thumb.scaffold.2", "thumb.scaffold.3", "palm", "abduction.1", "abduction.2", "abduction.3")
    assert len(sim.sensors) == 23 and "ring.strain.twist" in sim.sensors and "thumb.bend.3" in sim.sensors
    sim.close()


@pytest.mark.parametrize("finger", FINGERS)
def test_free_pose_is_set_by_air_mass_alone(finger):
    """From vented and from full, the same air mass settles to the same pose (1e-3 rad)."""
    names = [a for a in DEFAULT_HAND.actuators if a.startswith(f"{finger}.")]
    a = np.zeros(len(DEFAULT_HAND.actuators))
    a[[DEFAULT_HAND.actuators.index(n) for n in names[:2]]] = 0.45
    joints = [i for i, j in enumerate(HandSimulation().model.joints) if j.chain == finger and j.kind == "bend"]
    poses = []
    for start in (0.0, 1.0):
        sim = HandSimulation()
        sim.valves.fill(np.full(len(a), start))
        poses.append(_settled(sim, a)[joints])
        sim.close()
    assert np.abs(poses[0] - poses[1]).max() < 1e-3
    assert poses[0].sum() > 0.5  # it did bend


def test_push_at_fixed_air_mass_bends_the_finger_and_it_returns():
    sim = HandSimulation()
    a = np.zeros(len(sim.actuators))
    a[sim.actuators.index("ring.proximal")] = 0.4
    rest = _settled(sim, a)
    tip = sim._joint_ids[sim.model.joint_index("ring.bend.8")]
    pressure_before = sim.pressures_pa()[sim.actuators.index("ring.proximal")]
    for _ in range(round(1.5 / sim.dt_s)):
        sim.client.applyExternalForce(sim.hand, tip, [0, 0, -0.3], [0, 0, 0], pb.LINK_FRAME)
        sim.step()
    pushed = sim.joint_state()[0]
    assert np.abs(pushed - rest).max() > 0.05
    assert sim.pressures_pa()[sim.actuators.index("ring.proximal")] != pytest.approx(pressure_before, rel=1e-4)
    back = _settled(sim, a)
    assert np.abs(back - rest).max() < 1e-3
    sim.close()


def test_every_actuator_moves_its_own_sensors_monotonically_and_disabled_ones_do_not():
    own = {
        "index.proximal": "index.strain.proximal", "middle.distal": "middle.strain.distal",
        "ring.proximal": "ring.strain.proximal", "ring.distal": "ring.strain.distal",
        "little.proximal": "little.strain.proximal", "little.distal": "little.strain.distal",
        "index.distal": "index.strain.distal", "middle.proximal": "middle.strain.proximal",
        "thumb.tip": "thumb.strain.proximal", "thumb.scaffold.1": "thumb.bend.1",
        "thumb.scaffold.2": "thumb.bend.2", "thumb.scaffold.3": "thumb.bend.3",
        "abduction.1": "index.strain.lateral", "abduction.3": "little.strain.lateral",
    }
    sim = HandSimulation()
    for actuator, sensor in own.items():
        readings = []
        for level in np.linspace(0.0, 1.0, 5):
            a = np.zeros(len(sim.actuators))
            a[sim.actuators.index(actuator)] = level
            sim.command(a)
            sim.advance(1.5)
            readings.append(sim.read()[sim.sensors.index(sensor)])
        steps = np.diff(readings) * np.sign(readings[-1] - readings[0])
        assert np.all(steps > 1e-4), (actuator, readings)  # strictly monotonic
    # the palm bellows has no sensor on the real hand: its joint must still move monotonically
    palm_angles = []
    for level in (0.0, 0.5, 1.0):
        a = np.zeros(len(sim.actuators))
        a[sim.actuators.index("palm")] = level
        palm_angles.append(_settled(sim, a, 1.5)[sim.model.joint_index("palm")])
    assert np.all(np.diff(palm_angles) > 0.05)
    sim.disable("ring.proximal")
    before = sim.read()
    a = np.zeros(len(sim.actuators))
    a[sim.actuators.index("ring.proximal")] = 1.0
    sim.command(a)
    sim.advance(1.0)
    assert sim.actuation()[sim.actuators.index("ring.proximal")] == 0.0
    row = sim.sensors.index("ring.strain.proximal")
    assert abs(sim.read()[row] - before[row]) < 1e-6
    sim.close()


def test_cube_deforms_the_fingers_it_touches_and_no_others():
    scene = CubeScene(CubeSceneConfig(grasp="pinch"))
    touching = set(scene.contacts(CUBE)) - {"palm"}
    assert {"thumb", "ring", "middle"} <= touching and not touching & {"index", "little"}
    free = HandSimulation()
    free.command(initial_actuation_vector(DEFAULT_HAND, scene.config.actuation))
    free.advance(4.0)
    scene.advance(2.0)
    diff = np.abs(scene.read() - free.read()) / nominal_ranges(DEFAULT_HAND, scene.model)
    for finger in FINGERS:
        rows = [i for i, n in enumerate(scene.sensors) if n.startswith(f"{finger}.strain.")]
        if finger in touching:
            assert diff[rows].max() > 0.05, (finger, diff[rows])
        else:
            assert diff[rows].max() < 0.001, (finger, diff[rows])
    scene.close()
    free.close()


def _holds(width_m: float, inclination: float, drift_m: float, hand: str = DEFAULT_HAND_NAME) -> None:
    scene = CubeScene(CubeSceneConfig(grasp="pinch", cube_width_m=width_m, palm_inclination_deg=inclination, hand=hand))
    start = scene.cube_pose().position_m
    scene.advance(10.0)
    assert np.linalg.norm(scene.cube_pose().position_m - start) < drift_m
    touching = set(scene.contacts(CUBE))
    assert "palm" not in touching  # held off the palm
    if width_m < NARROW_PINCH_M:  # between the thumb and the ring pad; the middle finger stands back
        assert {"thumb", "ring"} <= touching and "middle" not in touching, touching
    else:
        assert {"thumb", "ring", "middle"} <= touching, touching
    scene.close()


@pytest.mark.parametrize("inclination", [float(d) for d in range(30, 360, 90)])
def test_pinch_grasp_holds_the_cube_for_ten_seconds_between_the_right_angles(inclination):
    _holds(0.045, inclination, 0.003)


@pytest.mark.parametrize("inclination", [0.0, 90.0, 180.0, 270.0])
@pytest.mark.parametrize("width_m", [0.028, 0.032, 0.036, 0.045, 0.050, 0.060])
def test_the_clamp_holds_the_papers_widths_at_four_inclinations_for_ten_seconds(width_m, inclination):
    """The pinch holds: drift under 3 mm, off the palm, between thumb and the middle and ring pads."""
    _holds(width_m, inclination, 0.003)


def test_demonstrated_rotation_twists_the_pinching_fingers_and_translation_strains_the_ring():
    """A rotation about the palm normal drags the pads sideways: the twist of a pinching finger shows it
    (with the pads stuck, μ 3.6; hand v3: 0.065 of a twist's span for 20°; v2.3, which pinched the cube
    lower: the middle finger's −0.46, the ring's −0.07)."""
    ranges = nominal_ranges(DEFAULT_HAND, HandSimulation().model)
    twists = [DEFAULT_HAND.sensors.index(f"{finger}.strain.twist") for finger in ("middle", "ring")]
    scene = CubeScene(CubeSceneConfig(grasp="pinch"))  # the grasp the sequences use
    before = scene.read()
    after = demonstrate(scene, CUBE, Demonstration(rotate_deg=20.0, axis="z"))[-1]
    assert np.max(np.abs(after[twists] - before[twists]) / ranges[twists]) > 0.04
    scene.close()
    scene = CubeScene(CubeSceneConfig(grasp="pinch"))
    before = scene.read()
    after = demonstrate(scene, CUBE, Demonstration(translate_m=0.01, axis="x"))[-1]
    ring = [i for i, n in enumerate(DEFAULT_HAND.sensors) if n.startswith("ring.strain.")]
    assert np.max(np.abs(after[ring] - before[ring]) / ranges[ring]) > 0.03
    # it really moved, and some of it stays once let go: the stuck pads spring it back with the rest (hand v3:
    # 0.9 mm of the 10 stay; v2.3, pinching it lower: 3.9 mm, and at μ 1.0 more than 4 mm)
    assert scene.cube_pose().position_m[0] - scene.start_pose.position_m[0] > 0.0005
    scene.close()


def test_same_seed_same_sensor_trajectory_bit_for_bit():
    def run() -> np.ndarray:
        scene = CubeScene(CubeSceneConfig(sensor_noise_std=1e-4), seed=7)
        rng = np.random.default_rng(3)
        out = []
        for _ in range(10):
            scene.command(np.clip(scene.actuation() + rng.uniform(-0.05, 0.05, 16), 0, 1))
            scene.advance(0.2)
            out.append(scene.read())
        scene.close()
        return np.array(out)

    np.testing.assert_array_equal(run(), run())


def test_runaway_joint_raises_a_plant_fault_with_a_reason():
    sim = HandSimulation()
    sim.client.resetJointState(sim.hand, sim._joint_ids[0], 0.0, 500.0)
    with pytest.raises(PlantFault, match="unstable"):
        sim.advance(0.1)
    sim.close()


def test_demonstrated_push_deforms_the_hand_and_the_grasp_survives_it():
    scene = CubeScene()
    before = scene.read()
    after = demonstrate(scene, CUBE, Demonstration(push_n=1.0, axis="x", over_s=1.0))[-1]
    assert np.abs(after - before).max() > 1e-3
    assert not scene.client.getNumConstraints()  # a push holds nothing
    assert "thumb" in scene.contacts(CUBE)
    scene.close()


def test_a_push_the_grasp_gives_way_to_stops_with_a_fault_that_says_so():
    """A 3.2 cm cube held by the ring pad alone slips past the pad's edge under a 1 N push (hand v3; v2.3's
    narrow pinch resisted 1 N and gave way to 2 N): the operator's finger follows it no further than
    PUSH_TRAVEL_M, instead of pushing it out of the world."""
    from hand.demonstrator import PUSH_TRAVEL_M

    scene = CubeScene(CubeSceneConfig(grasp="pinch", cube_width_m=0.032))
    start = scene.cube_pose().position_m
    try:
        with pytest.raises(PlantFault, match=r"gave way under the operator's push of 1 N along y.*push_n"):
            demonstrate(scene, CUBE, Demonstration(push_n=1.0, axis="y", over_s=1.5))
        moved = scene.cube_pose().position_m - start
        assert PUSH_TRAVEL_M < moved[1] < 3 * PUSH_TRAVEL_M, moved
    finally:
        scene.close()
    scene = CubeScene(CubeSceneConfig(grasp="pinch", cube_width_m=0.032))  # the same grasp resists 0.5 N
    try:
        demonstrate(scene, CUBE, Demonstration(push_n=0.5, axis="y", over_s=1.5))
        assert {"thumb", "ring"} <= set(scene.contacts(CUBE))
    finally:
        scene.close()


def test_cube_teleported_into_the_palm_is_a_penetration_fault():
    scene = CubeScene()
    position, orientation = scene.palm_to_world(np.array([0.0, 0.0, 0.012]), scene.cube_pose().rotation)
    scene.client.resetBasePositionAndOrientation(scene.objects[CUBE], position, orientation)
    with pytest.raises(PlantFault, match="penetration"):
        scene.check_penetration()
    scene.close()


def test_frames_render_headless_to_png_and_gif(tmp_path):
    from PIL import Image

    from funnels.images import save_gif, save_png
    from hand.render import render_frame

    scene = CubeScene()
    frames = []
    index = scene.actuators.index("index.proximal")
    for k in range(3):  # the index finger curls between frames, so no two frames are alike
        frames.append(render_frame(scene, 96, 72))
        a = scene.actuation()
        a[index] = 0.4 * (k + 1)
        scene.command(a)
        scene.advance(0.2)
    assert frames[0].shape == (72, 96, 3) and frames[0].std() > 5  # not a blank image
    save_png(frames[0], tmp_path / "a.png")
    save_gif(frames, tmp_path / "a.gif")
    assert Image.open(tmp_path / "a.png").size == (96, 72)
    assert Image.open(tmp_path / "a.gif").n_frames == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.gif", "a.png"]  # no temporary files left
    scene.close()


def test_unknown_grasp_is_refused():
    with pytest.raises(ValueError, match="grasp must be one of palm, pinch"):
        CubeSceneConfig(grasp="claw")


def test_a_simulation_writes_nothing_to_stdout():
    """stdout carries the CLI's JSON results; Bullet's own `argv[0]=` on connecting must not reach it."""
    import subprocess
    import sys

    code = "from hand.simulation import HandSimulation; HandSimulation().close(); print('done')"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout == "done\n"


def test_pad_kinematics_put_a_vented_fingers_pad_at_its_tip_facing_out_of_the_palm():
    from hand.reach import PadKinematics

    sim = HandSimulation(gravity=False)
    pads = PadKinematics(sim).pads(np.zeros(len(sim.actuators)))
    index = DEFAULT_HAND.fingers[0]
    length = index.link_length_m * sum(index.compartments)
    position, normal = pads["index"]
    origin, palm = sim.palm_pose_world()
    local = palm.inv().apply(position - origin)
    expected = np.array(index.mount_xyz) + [0.0, length - 0.4 * index.link_length_m, index.thickness_m / 2]
    np.testing.assert_allclose(local, expected, atol=1e-3)
    np.testing.assert_allclose(palm.inv().apply(normal), [0.0, 0.0, 1.0], atol=1e-3)  # straight, pad up
    sim.close()


def test_free_motion_lanes_follow_the_kinematic_tree_and_sampling_them_at_once_is_sampling_them_apart():
    """The calibration walks independent branches in one world; each group must read as in its own."""
    from hand.free_motion import free_groups, free_motion_lanes, free_motion_samples, free_motion_samples_at_once

    groups = free_groups(DEFAULT_HAND)
    sim = HandSimulation(DEFAULT_HAND)
    try:
        lanes = [[g.actuators[0] for g in lane] for lane in free_motion_lanes(sim, groups)]
    finally:
        sim.close()
    # every finger hangs from the rigid palm on its own; the thumb's chambers are stacked, one lane
    assert sorted(lanes) == sorted([["index.proximal"], ["middle.proximal"], ["ring.proximal"], ["little.proximal"],
                                    ["thumb.tip", "thumb.scaffold.1", "thumb.scaffold.2", "thumb.scaffold.3"]])
    chosen = [g for g in groups if g.actuators[0] in ("index.proximal", "thumb.tip", "thumb.scaffold.1")]
    rng = np.random.default_rng(3)
    points = {g: [tuple(rng.uniform(0.0, 1.0, len(g.actuators))) for _ in range(4)] for g in chosen}
    together: dict = {g: [] for g in chosen}
    for group, a, s in free_motion_samples_at_once(DEFAULT_HAND, chosen, points):
        together[group].append((a, s))
    span = nominal_ranges(DEFAULT_HAND, sim.model)
    for group in chosen:  # the scaffold starts after the tip, in a restarted branch
        apart = list(free_motion_samples(DEFAULT_HAND, group.actuators, points[group]))
        assert len(together[group]) == len(apart) == 4
        for (a1, s1), (a2, s2) in zip(together[group], apart, strict=True):
            np.testing.assert_array_equal(a1, a2)
            assert np.max(np.abs(s1 - s2) / span) < 1e-4, group.actuators  # the solver's tolerance, not physics
        moved = np.ptp([s for _, s in together[group]], axis=0) / span
        assert moved.max() > 0.1  # the group really moved its sensors


@pytest.mark.parametrize("width_m", [0.028, 0.03, 0.034, 0.045, 0.06])
def test_an_open_loop_swing_shifts_the_pinched_cube_a_centimetre_and_the_gait_passes_it_to_the_little_finger(width_m):
    """The plant can do what the shift and gait funnels must learn, at the paper's
    narrowest and widest cubes too (a cube under 3.8 cm is pinched by the ring pad alone, 9-12 mm higher)."""
    from hand.open_loop import find_shift, replay_shift_and_pass

    swing = find_shift(width_m)
    assert swing is not None and 0.0 < swing <= 0.6
    result = replay_shift_and_pass(width_m, swing)
    shift, passed = result["shift"], result["pass"]
    # judged by the cube: a centimetre towards the little finger, untilted, still pinched after a second's hold
    assert shift["dx_mm"] >= 10.0 and shift["tilt_deg"] < 15.0 and abs(shift["yaw_deg"]) < 15.0 and shift["held"], shift
    assert {"thumb", "ring"} <= set(shift["contacts_n"])
    # after the ring finger deflates the cube rests on the little finger, off the ring finger, not dropped
    assert "little" in passed["contacts_n"] and "ring" not in passed["contacts_n"], passed
    assert passed["held"] and passed["dz_mm"] > -10.0 and passed["tilt_deg"] < 15.0


@pytest.mark.parametrize("finger", ["index", "middle", "ring", "little"])
def test_the_thumb_tip_pad_meets_every_fingertip_pad_face_to_face_in_free_motion(finger):
    """The Kapandji test on the hand (v3; v2.3's 12 mm metacarpal meets the little finger only,
    `test_a_longer_metacarpal_...`): within 2 mm, the pads at least 120° apart, inside the actuators' range."""
    from hand.reach import OPPOSED, thumb_reach

    sim = HandSimulation(gravity=False)
    try:
        reach = thumb_reach(sim, finger)
    finally:
        sim.close()
    assert reach.distance_m < 0.002 and reach.facing < OPPOSED, reach
    assert all(0.0 <= v <= 1.0 for v in reach.actuation.values()), reach


@pytest.mark.parametrize("width_m, middle", [(0.029, 0.51), (0.035, 0.51), (0.045, 0.813)])  # hand v3's pinches
def test_funnels_scene_hold_prints_the_grasp_it_formed_and_whether_it_held(width_m, middle, calibration_cache, capsys):
    """`funnels scene FILE --hold-s S` ends with one JSON line (held, drift_m, contacts_n);
    it names the actuation the grasp was formed with, which for a cube under 3.8 cm is the narrow pinch."""
    from funnels.cli import main

    shift = str(Path(__file__).resolve().parents[1] / "sequences" / "shift.yaml")
    code = main(["scene", shift, "--hold-s", "2", "--cache", str(calibration_cache),
                 "--set", f"scene.cube_width_m={width_m}", "--set", "scene.palm_inclination_deg=160"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["held"] and summary["drift_m"] < 0.003, summary
    assert summary["actuation"]["middle.proximal"] == middle
    touching = set(summary["contacts_n"])
    assert {"thumb", "ring"} <= touching and ("middle" in touching) == (width_m >= NARROW_PINCH_M), touching


def test_another_thumb_is_a_copy_with_that_many_tip_joints_its_base_nearer_the_wrist():
    """`HandSpec.with_thumb`, which `python -m hand.reach --thumb-links/--thumb-back-mm` measures: the copy is
    another hand (its own calibration), and the hand itself is untouched."""
    from hand.model import build_hand

    longer = DEFAULT_HAND.with_thumb(tip_links=10, back_m=0.018)
    tip = [j for j in build_hand(longer).joints if j.chain == "thumb" and j.kind == "bend"]
    assert len(tip) == 10 and len([j for j in build_hand(DEFAULT_HAND).joints
                                   if j.chain == "thumb" and j.kind == "bend"]) == 6
    assert longer.thumb.mount_xyz[1] == pytest.approx(DEFAULT_HAND.thumb.mount_xyz[1] - 0.018)
    assert longer.fingerprint() != DEFAULT_HAND.fingerprint() and DEFAULT_HAND.thumb.tip.compartments == (6,)


def test_the_registry_holds_the_hands_a_sequence_may_name_and_the_bare_spec_is_the_default_hand(calibration_cache,
                                                                                                  capsys):
    """One registry (`hand.spec.HANDS`): each variant owns its spec, pinch and pass, `scene.hand` takes exactly its
    names, and `HandSpec()` builds the default hand, v3. `scene.hand: v4` forms v3's pinch on v4's body, its side
    chambers vented; an unknown name is a validation error naming the field."""
    from funnels.cli import main
    from funnels.tree.loader import SequenceError, load_sequence
    from hand.spec import DEFAULT_HAND_NAME, HANDS, HandSpec

    assert DEFAULT_HAND_NAME == "v3" and HANDS["v3"].spec == HandSpec() == DEFAULT_HAND
    assert DEFAULT_HAND.thumb.metacarpal_length_m == pytest.approx(0.036)
    assert all(name == variant.name for name, variant in HANDS.items())
    assert len({v.spec.fingerprint() for v in HANDS.values()}) == len(HANDS)  # each hand its own calibration
    shift = Path(__file__).parents[1] / "sequences" / "shift.yaml"
    for name in HANDS:
        assert load_sequence(shift, [f"scene.hand={name}"]).head.scene.hand == name
    with pytest.raises(SequenceError, match=r"scene\.hand"):
        load_sequence(shift, ["scene.hand=v2.3"])  # a retired hand
    cache = str(calibration_cache)
    assert main(["scene", str(shift), "--hold-s", "2", "--cache", cache, "--set", "scene.hand=v4"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["held"] and summary["actuation"] == HANDS["v3"].pinch.wide, summary
    assert {"thumb", "ring", "middle"} <= set(summary["contacts_n"]), summary


@pytest.mark.parametrize(("width_m", "inclination"), [(0.028, 270.0), (0.036, 90.0)])
def test_hand_v3s_narrow_pinch_holds_a_narrow_cube_and_the_swing_and_its_pass_move_it(width_m, inclination):
    """Hand v3's narrow pinch (21.5 mm higher than a wide cube): the cube holds between the thumb and the ring pad
    (the middle finger stands back), a swing shifts it 1 cm and v3's pass leaves it on the little finger,
    untilted, judged by the cube."""
    from hand.open_loop import find_shift, replay_shift_and_pass
    from hand.scenes import grasp_actuation, pinch_raise_m
    from hand.spec import HANDS

    assert grasp_actuation("pinch", width_m, "v3") == HANDS["v3"].pinch.narrow
    assert pinch_raise_m(width_m, "v3") == pytest.approx(0.0215) and pinch_raise_m(0.045, "v3") == pytest.approx(0.0257)
    _holds(width_m, inclination, 0.003, hand="v3")
    swing = find_shift(width_m, hand="v3")
    assert swing is not None and 0.0 < swing <= 0.6
    result = replay_shift_and_pass(width_m, swing, hand="v3")
    shift, passed = result["shift"], result["pass"]
    assert shift["dx_mm"] >= 10.0 and shift["tilt_deg"] < 15.0 and shift["held"], shift
    assert passed["succeeded"] and "little" in passed["contacts_n"] and "ring" not in passed["contacts_n"], passed
    assert passed["tilt_deg"] < 15.0 and passed["dz_mm"] > -10.0, passed  # not dropped onto the palm


def test_a_world_twenty_times_larger_holds_the_same_hand_in_the_same_poses():
    """`world_scale` (SoMo's way): lengths ×20 in PyBullet, forces ×20, torques and inertias ×400. Free motion is
    then the same to rounding, and the pinch forms where it does at 1, with the same forces to within a fifth,
    read back in the hand's units (the middle pad's 0.45 N at 1 is 0.52 N at 20, the ring's 0.44 N 0.37 N: 16 and
    15 % apart; the thumb's the same): the contact solver's answer depends on the scale, not the hand's physics."""
    readings, held = {}, {}
    for scale in (1.0, 20.0):
        sim = HandSimulation(DEFAULT_HAND, world_scale=scale)
        sim.command(np.full(len(sim.actuators), 0.3))
        sim.advance(1.0)
        readings[scale] = sim.read()
        sim.close()
        scene = CubeScene(CubeSceneConfig(grasp="pinch"), world_scale=scale)
        start = scene.cube_pose().position_m
        scene.advance(1.0)
        held[scale] = (start, scene.cube_pose().position_m, scene.contacts(CUBE), scene.wrist_wrench())
        scene.close()
    np.testing.assert_allclose(readings[20.0], readings[1.0], atol=1e-9)
    (start1, end1, contacts1, wrench1), (start20, end20, contacts20, wrench20) = held[1.0], held[20.0]
    assert np.linalg.norm(start20 - start1) < 0.001  # formed where it is at 1
    assert np.linalg.norm(end20 - start20) < 0.0005 and np.linalg.norm(end1 - start1) < 0.0005  # and held
    assert set(contacts20) == set(contacts1) == {"thumb", "middle", "ring"}
    for finger, force in contacts1.items():
        assert abs(contacts20[finger] - force) < 0.2 * force, (contacts1, contacts20)
    # the wrist carries the hand's and the cube's weight in newtons, not 20 times it
    assert abs(wrench20[2] - wrench1[2]) < 0.01 * abs(wrench1[2]), (wrench1, wrench20)
