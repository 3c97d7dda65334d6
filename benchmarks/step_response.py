"""Can a 5 Hz controller read this hand? Step responses of every actuator, free and in the clamp.

For each actuator and each step size, the hand is brought to rest, then that one actuator's
command is stepped and the readings are compared with an unstepped twin (same state restored):
the difference is the step's own effect. For every sensor that the step moves by more than 2 % of
its nominal span, it prints the fraction of the settled change (2 s later) made within one 0.2 s
control period, and whether the change ever went the wrong way first (a sign reversal: more than
5 % of the settled change against it). The last line is one JSON object with the worst figures.

    python benchmarks/step_response.py [--steps 0.05 0.2] [--conditions free clamp]
        [--hz 480 --floor 6.25e-6 --damping 0.001 --angular-damping 12 --valve 0.1]   (to compare settings)
        [--twist-stiffness 0.06 --twist-decay 120]   (hand v2.2's twist knots; docs/hand.md, "v2.3")
        [--valve-ramp 0.08]   (the valves' flow builds up over 80 ms for the steps; the grasp is formed as always)
        [--world-scale 20]   (the same hand in a world 20 times larger, as SoMo runs Bullet)
        [--hand v3]   (another hand of hand.spec.HANDS, in its own pinch)
        [--hand v4 --side-fill 0.3]   (v4's side chambers on slower valves of their own)
        [--hand v4 --side-area 0.9e-4 1.3e-4]   (v4's side chambers with other areas: one for both, or middle and ring)
        [--metacarpal-mm 36 --pinch thumb.scaffold.1=0.35 thumb.tip=0.2]   (another thumb, another clamp)
        [--trace ACTUATOR SENSOR]...   (instead of the table: how that sensor moves, every 10 ms)
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Iterator
from dataclasses import replace

import numpy as np

from hand.scenes import CUBE, CubeScene, CubeSceneConfig, grasp_actuation, initial_actuation_vector
from hand.sensors import nominal_ranges
from hand.simulation import HandSimulation
from hand.spec import DEFAULT_HAND_NAME, HANDS, HandSpec

PERIOD_S, SETTLED_S, SAMPLE_S = 0.2, 2.0, 0.01
MOVED = 0.02  # of the nominal span: smaller changes are not judged
REVERSAL = 0.05  # of the settled change, against it


def trajectory(sim: HandSimulation, command: np.ndarray) -> np.ndarray:
    """Readings every SAMPLE_S for SETTLED_S after commanding `command`."""
    sim.command(command)
    out = []
    for _ in range(round(SETTLED_S / SAMPLE_S)):
        sim.advance(SAMPLE_S)
        out.append(sim.read())
    return np.array(out)


def responses(sim: HandSimulation, base: np.ndarray, steps: list[float], actuators: list[int],
              valve_ramp_s: float = 0.0) -> Iterator[tuple[int, float, np.ndarray]]:
    """(actuator, step, stepped − unstepped readings over time) for each actuator and step."""
    sim.command(base)
    sim.advance(1.5)  # at rest
    sim.valves.flow_ramp_s = valve_ramp_s
    start = sim.snapshot()
    twin = trajectory(sim, base)
    for i in actuators:
        for step in steps:
            sim.restore(start)
            command = base.copy()
            command[i] = base[i] + step if base[i] + step <= 1.0 else base[i] - step
            yield i, step, trajectory(sim, command) - twin


def judge(change: np.ndarray, span: np.ndarray) -> list[tuple[int, float, bool]]:
    """(sensor, fraction in one period, reversed) for the sensors the step moved."""
    settled = change[-1]
    at_period = change[round(PERIOD_S / SAMPLE_S) - 1]
    out = []
    for k in np.flatnonzero(np.abs(settled) > MOVED * span):
        against = -np.sign(settled[k]) * change[:, k]
        out.append((int(k), float(at_period[k] / settled[k]), bool(against.max() > REVERSAL * abs(settled[k]))))
    return out


def scenes(conditions: list[str], spec: HandSpec, world_scale: float = 1.0,
           pinch: dict[str, float] | None = None,
           hand: str = DEFAULT_HAND_NAME) -> Iterator[tuple[str, HandSimulation, np.ndarray]]:
    """The free hand and the 4.5 cm pinch, formed as `hand`'s; `pinch` changes some of its actuation (another grasp)."""
    if "free" in conditions:
        sim = HandSimulation(spec, gravity=True, world_scale=world_scale)
        yield "free", sim, np.full(len(spec.actuators), 0.3)
        sim.close()
    if "clamp" in conditions:
        actuation = {**grasp_actuation("pinch", 0.045, hand), **pinch} if pinch else None
        scene = CubeScene(CubeSceneConfig(grasp="pinch", initial_actuation=actuation, hand=hand), spec,
                          world_scale=world_scale)
        yield "clamp", scene, initial_actuation_vector(spec, scene.config.actuation)
        scene.close()


def trace(spec: HandSpec, conditions: list[str], steps: list[float], pairs: list[list[str]],
          valve_ramp_s: float = 0.0, world_scale: float = 1.0, pinch: dict[str, float] | None = None,
          hand: str = DEFAULT_HAND_NAME) -> None:
    """Print each (actuator, sensor) pair's response, sample by sample; the last line is JSON."""
    traces: dict[str, dict[str, object]] = {}
    for condition, sim, base in scenes(conditions, spec, world_scale, pinch, hand):
        span = nominal_ranges(spec, sim.model)
        for actuator, sensor in pairs:
            k = spec.sensors.index(sensor)
            for _, step, change in responses(sim, base, steps, [spec.actuators.index(actuator)], valve_ramp_s):
                key = f"{condition}:{actuator}+{step:g}:{sensor}"
                fractions = [round(float(v), 2) for v in change[:round(0.25 / SAMPLE_S), k] / change[-1, k]]
                traces[key] = {"settled_of_span": round(float(change[-1, k] / span[k]), 4), "fractions": fractions}
                print(key, traces[key]["settled_of_span"], fractions)
    print(json.dumps({"sample_s": SAMPLE_S, "traces": traces}))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=float, nargs="+", default=[0.05, 0.2])
    parser.add_argument("--conditions", nargs="+", default=["free", "clamp"], choices=["free", "clamp"])
    parser.add_argument("--hz", type=float, help="physics rate, Hz (default: the hand's)")
    parser.add_argument("--iterations", type=int, help="solver iterations (default: the hand's)")
    parser.add_argument("--floor", type=float, help="inertia floor, kg·m² (default: the hand's)")
    parser.add_argument("--damping", type=float, help="joint damping, N·m·s/rad (default: the hand's)")
    parser.add_argument("--angular-damping", type=float, help="links' angular damping, 1/s (default: the hand's)")
    parser.add_argument("--valve", type=float, help="full fill time, s (default: the hand's)")
    parser.add_argument("--side-fill", type=float, default=None, help="hand v4: the side chambers' full fill time, s")
    parser.add_argument("--side-area", type=float, nargs="+", default=None,
                        help="hand v4: the side chambers' area, m² (one for both, or one each: middle, ring)")
    parser.add_argument("--twist-stiffness", type=float,
                        help="every finger's and the thumb tip's twist knots, N·m/rad (default: the hand's)")
    parser.add_argument("--twist-decay", type=float, help="the twist knots' velocity decay, 1/s (default: the hand's)")
    parser.add_argument("--valve-ramp", type=float, default=0.0,
                        help="the valves' flow builds up over this long, s (0: at once, as the hand runs)")
    parser.add_argument("--world-scale", type=float, default=1.0,
                        help="PyBullet's lengths this many times the hand's (forces ×X, torques and inertias ×X²)")
    parser.add_argument("--hand", choices=sorted(HANDS), default=DEFAULT_HAND_NAME,
                        help="the simulated hand (hand.spec.HANDS), in its own pinch")
    parser.add_argument("--metacarpal-mm", type=float, default=None,
                        help="a copy of the hand with this rigid link between the thumb's scaffold and tip "
                             "(v3: 36, v2.3: 12)")
    parser.add_argument("--pinch", nargs="+", metavar="ACTUATOR=VALUE", default=[],
                        help="the clamp formed with these actuations instead of the pinch's own")
    parser.add_argument("--trace", nargs=2, action="append", metavar=("ACTUATOR", "SENSOR"),
                        help="instead of the table: the sensor's change after each step of the actuator, every "
                             f"{SAMPLE_S * 1000:.0f} ms for 0.25 s, as fractions of its settled change (repeatable)")
    args = parser.parse_args()

    hand = HANDS[args.hand].spec
    if args.twist_stiffness is not None:
        hand = hand.with_soft_chains(twist_stiffness_nm_per_rad=args.twist_stiffness)
    if args.metacarpal_mm:
        hand = hand.with_thumb(metacarpal_length_m=args.metacarpal_mm / 1000)
    if args.side_fill is not None:  # hand v4: the side chambers' own valves
        hand = replace(hand, side_bends=tuple(replace(s, full_fill_time_s=args.side_fill) for s in hand.side_bends))
    if args.side_area is not None:  # hand v4: weaker (or stronger) side chambers
        areas = args.side_area * len(hand.side_bends) if len(args.side_area) == 1 else args.side_area
        if len(areas) != len(hand.side_bends):
            parser.error(f"--side-area: hand {args.hand} has {len(hand.side_bends)} side chambers, not {len(areas)}")
        sides = tuple(replace(s, area_m2=a) for s, a in zip(hand.side_bends, areas, strict=True))
        hand = replace(hand, side_bends=sides)
    pinch = {name: float(value) for name, value in (kv.split("=", 1) for kv in args.pinch)}
    integration, pneumatics = hand.integration, hand.pneumatics

    def given(value: float | None, default: float) -> float:
        return default if value is None else value

    valve = given(args.valve, pneumatics.full_fill_time_s)
    spec = replace(hand, pneumatics=replace(pneumatics, full_fill_time_s=valve),
                   integration=replace(
                       integration, physics_hz=given(args.hz, integration.physics_hz),
                       solver_iterations=int(given(args.iterations, integration.solver_iterations)),
                       inertia_floor_kgm2=given(args.floor, integration.inertia_floor_kgm2),
                       joint_damping_nms_per_rad=given(args.damping, integration.joint_damping_nms_per_rad),
                       link_angular_damping=given(args.angular_damping, integration.link_angular_damping),
                       velocity_decay_twist_per_s=given(args.twist_decay, integration.velocity_decay_twist_per_s)))
    names = spec.sensors
    if args.trace:
        trace(spec, args.conditions, args.steps, args.trace, args.valve_ramp, args.world_scale, pinch, args.hand)
        return
    t0 = time.perf_counter()
    worst, reversals, judged = 1.0, [], 0
    print(f"{'condition':<7} {'actuator':<18} {'step':>5}  {'sensors':>7}  {'min fraction':>12}  worst sensor"
          f"{'':<14} reversals")
    formed: dict[str, float] = {}
    for condition, sim, base in scenes(args.conditions, spec, args.world_scale, pinch, args.hand):
        span = nominal_ranges(spec, sim.model)
        if isinstance(sim, CubeScene):
            formed = {k: round(v, 2) for k, v in sim.contacts(CUBE).items()}  # the clamp as formed, at rest
        for i, step, change in responses(sim, base, args.steps, list(range(len(spec.actuators))), args.valve_ramp):
            rows = judge(change, span)
            judged += len(rows)
            if not rows:
                print(f"{condition:<7} {spec.actuators[i]:<18} {step:>5.2f}  {0:>7}  {'-':>12}")
                continue
            k, fraction, _ = min(rows, key=lambda r: r[1])
            flipped = [names[r[0]] for r in rows if r[2]]
            reversals += [f"{condition}:{spec.actuators[i]}+{step:g}:{n}" for n in flipped]
            worst = min(worst, fraction)
            print(f"{condition:<7} {spec.actuators[i]:<18} {step:>5.2f}  {len(rows):>7}  {fraction:>12.3f}  "
                  f"{names[k]:<26} {', '.join(flipped) or '-'}")
    print(json.dumps({"settled_fraction_min": round(worst, 3), "sign_reversals": len(reversals),
                      "clamp_contacts_n": formed,
                      "reversed": reversals[:20], "responses_judged": judged,
                      "physics_hz": spec.integration.physics_hz,
                      "inertia_floor_kgm2": spec.integration.inertia_floor_kgm2,
                      "joint_damping": spec.integration.joint_damping_nms_per_rad,
                      "angular_damping": spec.integration.link_angular_damping,
                      "valve_full_fill_s": spec.pneumatics.full_fill_time_s,
                      "twist_stiffness": spec.fingers[0].twist_stiffness_nm_per_rad,
                      "twist_decay": spec.integration.velocity_decay_twist_per_s,
                      "side_areas_m2": [side.area_m2 for side in spec.side_bends],
                      "valve_ramp_s": args.valve_ramp, "world_scale": args.world_scale,
                      "hand": args.hand, "metacarpal_mm": round(spec.thumb.metacarpal_length_m * 1000, 2),
                      "pinch": pinch,
                      "wall_s": round(time.perf_counter() - t0, 1)}))


if __name__ == "__main__":
    main()
