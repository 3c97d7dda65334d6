"""The cube reconfiguration on hand v5, judged by the cube's pose; and what v5's soft pads change."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from funnels.tree.executor import RunOptions, run_sequence
from funnels.tree.loader import load_sequence
from hand.scenes import CUBE, CubeScene, CubeSceneConfig
from hand.spec import HANDS

pytestmark = pytest.mark.sim  # every test here runs the simulated hand

ROOT = Path(__file__).resolve().parents[1]
SEQUENCE = ROOT / "sequences" / "cube_reconfiguration.yaml"


def _reconfigure(tmp_path: Path, *overrides: str) -> dict:
    """The README's first command, on memories of this test's own."""
    memories = [f"skills.{name}.memory={tmp_path}/{name}.npz" for name in ("clamp",)]
    sequence = load_sequence(SEQUENCE, [*memories, *overrides])
    return run_sequence(sequence, RunOptions(cache_dir=tmp_path / "cache", echo=lambda line: None))


def test_the_cube_reconfiguration_turns_shifts_and_passes_the_cube_judged_by_its_pose(tmp_path):
    """A fresh run at 4.5 cm, from an empty memory and calibration cache: clamp, spin, shift, gait, and the
    cube's pose after each, not the controller's error, says whether each did its work."""
    report = _reconfigure(tmp_path)
    assert report["status"] == "SUCCESS", report["reason"]
    assert report["verdict"]["status"] == "SUCCESS", report["verdict"]
    skills = {s["name"]: s for s in report["skills"]}
    assert list(skills) == ["clamp", "spin", "shift", "gait"]
    clamp, spin, shift, gait = skills.values()
    assert clamp["jacobians_probed"] >= 1 and clamp["jacobians_probed"] + clamp["jacobians_reused"] <= 5
    assert clamp["contacts_after_n"]["thumb"] > 1.0  # it squeezed: the thumb presses over 1 N
    assert 75.0 <= spin["object_delta"]["yaw_deg"] <= 105.0, spin["object_delta"]  # counter-clockwise
    assert spin["object_delta"]["tilt_deg"] < 15.0, spin["object_delta"]
    assert {"thumb", "ring"} <= set(spin["contacts_after_n"])  # still pinched after the turn
    assert shift["object_delta"]["translation_m"][0] >= 0.01, shift["object_delta"]  # towards the little finger
    assert "little" in gait["contacts_after_n"] and "ring" not in gait["contacts_after_n"], gait["contacts_after_n"]
    assert "thumb" in gait["contacts_after_n"]  # held, not dropped onto the palm
    assert 0.0 <= report["object_max_drop_m"] < 0.01
    assert report["sim_time_s"] < 60.0


def test_the_second_run_reuses_the_clamps_stored_jacobian(tmp_path):
    """From the stored memory the clamp probes nothing. (Its quicker squeeze leaves the cube slightly otherwise,
    and the open-loop turn that follows is sensitive to that: docs/results.md gives the figures.)"""
    first = _reconfigure(tmp_path)
    again = _reconfigure(tmp_path)
    probed = [sum(s.get("jacobians_probed", 0) for s in r["skills"]) for r in (first, again)]
    assert probed[1] < probed[0], probed
    clamp = again["skills"][0]
    assert clamp["status"] == "SUCCESS" and clamp["jacobians_reused"] >= 1


@pytest.mark.parametrize("hand", ["v4", "v5"])
def test_the_pads_indent_by_the_contact_force_over_their_stiffness(hand):
    """The pinch's contact points: PyBullet's penetration at each is its normal force over the contact
    stiffness (plus the solver's slop), so v5's silicone-soft pads (1000 N/m) sink about ten times as far
    as v4's (1e4 N/m) for the same force: 1 N indents a v5 pad about 1 mm."""
    scene = CubeScene(CubeSceneConfig(grasp="pinch", hand=hand))
    try:
        scene.advance(1.0)
        client, body = scene.client, scene.objects[CUBE]
        points = [p for p in client.getContactPoints(bodyA=body, bodyB=scene.hand) if p[9] > 0.05]
        assert points, "the pinch holds the cube"
        force = np.array([p[9] for p in points]) / scene.world_scale
        depth = -np.array([p[8] for p in points]) / scene.world_scale
        compliance = float(np.sum(depth * force) / np.sum(force**2))  # least squares: depth ≈ force · 1/k
        stiffness = HANDS[hand].spec.materials.contact_stiffness_n_per_m
        assert compliance == pytest.approx(1.0 / stiffness, rel=0.5), (compliance, 1.0 / stiffness)
    finally:
        scene.close()
