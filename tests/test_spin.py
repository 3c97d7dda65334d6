"""Hand v4's side chambers and the open-loop 90° turn they make possible."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from hand.reach import PadKinematics
from hand.scenes import CubeScene, CubeSceneConfig
from hand.simulation import HandSimulation
from hand.spec import HANDS

pytestmark = pytest.mark.sim  # every test here runs the simulated hand


def test_a_side_chamber_moves_its_fingers_pad_towards_the_index_finger_and_no_other_pad():
    sim = HandSimulation(HANDS["v4"].spec, gravity=False)
    try:
        pads, actuators = PadKinematics(sim), sim.actuators
        vented = np.zeros(len(actuators))
        curled = vented.copy()
        for finger in ("middle", "ring"):  # as in the pinch: the pads face the thumb
            curled[actuators.index(f"{finger}.proximal")] = 0.8
        _, palm = sim.palm_pose_world()
        for finger in ("middle", "ring"):
            sided = curled.copy()
            sided[actuators.index(f"{finger}.side")] = 1.0
            before, after = pads.pads(curled), pads.pads(sided)
            moved = {name: palm.inv().apply(after[name][0] - before[name][0]) for name in before}
            assert moved[finger][0] < -0.01, moved[finger]  # over a centimetre towards the index (−x)
            for other in set(moved) - {finger}:
                np.testing.assert_allclose(moved[other], 0.0, atol=1e-6)
    finally:
        sim.close()


def test_vented_side_chambers_leave_v3s_pinch_as_it_was():
    """v4 is v3 with two more chambers: vented, they hold the cube where v3 does, and the grasp is v3's."""
    poses = {}
    for hand in ("v3", "v4"):
        scene = CubeScene(CubeSceneConfig(grasp="pinch", hand=hand))
        poses[hand] = scene.cube_pose().position_m
        scene.close()
    np.testing.assert_allclose(poses["v4"], poses["v3"], atol=2e-4)


@pytest.mark.parametrize("width_m", [0.044, 0.045, 0.046])
def test_the_side_chambers_against_the_swing_turn_the_pinched_cube_90_degrees_and_keep_it(width_m):
    """Item 5 (a), judged by the cube: 90° ± 10° counter-clockwise, tilted under 10°, its centre under 1 cm
    from where it was, still pinched between the thumb and a finger 2 s after the ramp; not at one width only."""
    from hand.spin import V4_SPIN, replay_spin

    outcome = replay_spin(V4_SPIN, width_m)
    end = outcome.end
    assert end is not None, outcome.fault
    assert 80.0 <= end.yaw_deg <= 100.0, end
    assert end.tilt_deg < 10.0 and outcome.drift_m < 0.01 and end.held, end
    assert {"thumb", "ring"} <= set(end.contacts_n)
    assert outcome.turned


def test_each_half_of_the_couple_alone_carries_the_cube_off_and_together_they_turn_it_in_place():
    """The thumb's half alone (its swing pushes the near face towards the little finger) carries the cube that way
    on v3, hardly turned; the side chambers alone pull the far face towards the index finger and carry it the other
    way; only together, a couple about the palm normal, do they turn it about its centre."""
    from dataclasses import replace

    from hand.spin import V4_SPIN, replay_spin

    thumb_alone = replay_spin(replace(V4_SPIN, middle_side=0.0, ring_side=0.0), hand="v3")
    sides_alone = replay_spin(replace(V4_SPIN, swing=0.0, roll=0.0, flex=0.0, tip=0.0))
    both = replay_spin(V4_SPIN)
    assert thumb_alone.end is not None and sides_alone.end is not None and both.end is not None
    assert thumb_alone.end.dx_m > 0.01 and thumb_alone.end.yaw_deg < 20.0, thumb_alone.as_dict()
    assert sides_alone.end.dx_m < -0.005 and not sides_alone.turned, sides_alone.as_dict()
    assert both.turned and abs(both.end.dx_m) < min(thumb_alone.end.dx_m, -sides_alone.end.dx_m)
    assert both.end.yaw_deg > max(thumb_alone.end.yaw_deg, sides_alone.end.yaw_deg)


def test_a_sequence_may_name_v4s_side_chambers_on_v4_and_is_refused_them_on_v3():
    from funnels.tree.loader import SequenceError, load_sequence

    on_v4 = ("scene.hand=v4", "skills.shift.actuators=[thumb.scaffold.2, middle.side, ring.side]")
    file = Path(__file__).parents[1] / "sequences" / "shift.yaml"
    sequence = load_sequence(file, on_v4)
    assert sequence.skills["shift"].actuators[1:] == ["middle.side", "ring.side"]
    with pytest.raises(SequenceError) as refused:
        load_sequence(file, ("scene.hand=v3", on_v4[1]))
    assert "skills.shift.actuators.1: unknown actuator 'middle.side'" in str(refused.value.errors)
    with pytest.raises(SequenceError) as refused:  # the cube reconfiguration's own turn, on a hand without them
        load_sequence(file.with_name("cube_reconfiguration.yaml"), ("scene.hand=v3",))
    assert any("skills.spin.steps.0.set.middle.side: unknown actuator" in e for e in refused.value.errors)


@pytest.mark.parametrize("width_m", [0.040, 0.042, 0.043])
def test_a_cube_that_the_45_mm_path_tips_is_turned_by_a_path_of_its_own(width_m):
    """Item 5 (d) asks for the turn at other widths: each width may have its own path (hand.spin.SPIN_BY_WIDTH)."""
    from hand.spin import SPIN_BY_WIDTH, V4_SPIN, replay_spin

    borrowed, own = replay_spin(V4_SPIN, width_m), replay_spin(SPIN_BY_WIDTH[width_m], width_m)
    assert borrowed.end is not None and borrowed.end.tilt_deg > 10.0 and not borrowed.turned, borrowed.as_dict()
    assert own.end is not None and own.turned, own.as_dict()
    assert 80.0 <= own.end.yaw_deg <= 100.0 and own.end.tilt_deg < 10.0 and own.drift_m < 0.01 and own.end.held


def test_the_28_mm_cube_snaps_past_the_turn_and_settles_at_90_degrees_when_the_pinch_eases_back():
    """Item 5 (d) at the paper's narrowest cube: the ramp alone overshoots; easing back lets it settle on new faces."""
    from dataclasses import replace

    from hand.spin import SPIN_BY_WIDTH, replay_spin

    path = SPIN_BY_WIDTH[0.028]
    ramp_only, eased = replay_spin(replace(path, ease=0.0), 0.028), replay_spin(path, 0.028)
    assert ramp_only.end is not None and ramp_only.end.yaw_deg > 100.0, ramp_only.as_dict()
    assert eased.end is not None and eased.turned, eased.as_dict()
    assert 80.0 <= eased.end.yaw_deg <= 100.0 and eased.end.tilt_deg < 10.0 and eased.drift_m < 0.01
    assert eased.end.held and {"thumb", "ring"} <= set(eased.end.contacts_n)


@pytest.mark.parametrize("width_m", [0.028, 0.060])
def test_v4_shifts_the_papers_narrowest_and_widest_cube_and_its_own_pass_hands_it_to_the_little_finger(
        width_m, monkeypatch):
    """Items 5 (b)-(d) on hand v4, judged by the cube: a swing shifts the cube 1 cm towards the little finger, and v4's
    pass (`PASSES["v4"]`) leaves it on the little finger, off the ring, untilted. v3's pass, which v4 used until its
    side chambers were made smaller, tips the 2.8 cm cube on v4."""
    from hand.open_loop import find_shift, replay_shift_and_pass

    swing = find_shift(width_m, hand="v4")
    assert swing is not None and 0.0 < swing <= 0.6
    result = replay_shift_and_pass(width_m, swing, hand="v4")
    shift, passed = result["shift"], result["pass"]
    assert shift["dx_mm"] >= 10.0 and shift["tilt_deg"] < 15.0 and shift["held"], shift
    assert passed["succeeded"] and "little" in passed["contacts_n"] and "ring" not in passed["contacts_n"], passed
    assert passed["tilt_deg"] < 10.0 and passed["dz_mm"] > -10.0, passed
    if width_m < 0.03:
        assert HANDS["v4"].little_pass != HANDS["v3"].little_pass
        monkeypatch.setitem(HANDS, "v4", replace(HANDS["v4"], little_pass=HANDS["v3"].little_pass))
        borrowed = replay_shift_and_pass(width_m, swing, hand="v4")["pass"]
        assert not borrowed["succeeded"] and borrowed["tilt_deg"] > 15.0, borrowed


def test_the_local_search_takes_a_kept_path_by_name_and_refuses_anything_else_with_exit_2():
    """`scripts/spin_side_bend.py --search local --around`: a path kept in hand.spin, or one as JSON; else exit 2."""
    import importlib.util
    import subprocess
    import sys

    script = Path(__file__).parents[1] / "scripts" / "spin_side_bend.py"
    loaded = importlib.util.spec_from_file_location("spin_side_bend", script)
    module = importlib.util.module_from_spec(loaded)
    loaded.loader.exec_module(module)
    from hand.spin import V4_SPIN_42, SpinPath

    assert module.kept_or_given("V4_SPIN_42") == V4_SPIN_42
    assert module.kept_or_given('{"middle_side": 0.5, "ring_side": 0.4, "swing": 0.3}') == SpinPath(0.5, 0.4, 0.3)
    for around in ("V4_SPIN_99", '{"middle_side": 0.5}', "SIDES", "[0.5, 0.4, 0.3]",
                   '{"middle_side": "high", "ring_side": 0.4, "swing": 0.3}'):
        refused = subprocess.run([sys.executable, str(script), "--search", "local", "--around", around, "--widths",
                                  "0.045"], capture_output=True, text=True)
        assert refused.returncode == 2 and "--around" in refused.stderr, refused.stderr
    missing = subprocess.run([sys.executable, str(script), "--search", "local", "--widths", "0.045"],
                             capture_output=True, text=True)
    assert missing.returncode == 2 and "needs --around and --widths" in missing.stderr
