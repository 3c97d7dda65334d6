"""Thumb opposition (the Kapandji test the RH3 passes): can the thumb-tip pad reach each fingertip pad?

Free motion only, so the pose of every joint is fixed by the air masses alone
(`ChamberLayout.free_joint_angles`, no gravity, no contact); the pads' positions then follow from
the kinematics, read from PyBullet with the joints set to those angles (nothing is simulated).
A bounded search over the thumb's four actuators, the finger's two chambers and the palm bellows
finds the actuation that brings the two pad centres closest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import differential_evolution, minimize

from hand.simulation import HandSimulation

OPPOSED = -0.5  # the pads face each other: their normals at more than 120° (cosine below this)


@dataclass(frozen=True)
class Reach:
    finger: str
    distance_m: float  # between the two pad centres
    facing: float  # cosine between the pad normals: −1 face to face
    actuation: dict[str, float]


class PadKinematics:
    """Pad centres of the thumb tip and of every fingertip for a given actuation, in free motion."""

    def __init__(self, sim: HandSimulation):
        self.sim = sim
        self.layout, self.k = sim.model.layout, sim.model.stiffness
        self.vented = self.layout.vented_air_mass()
        self.full = self.layout.max_air_mass(sim.spec.pneumatics.max_gauge_pressure_pa, self.k)
        c = sim.client
        self.link = {c.getJointInfo(sim.hand, i)[12].decode(): i for i in range(c.getNumJoints(sim.hand))}

    def _tip(self, chain: str) -> str:
        bends = [j.name for j in self.sim.model.joints if j.chain == chain and j.kind == "bend"]
        return bends[-1]

    def pads(self, actuation: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Each chain's pad: the centre of its last link's pad face, and that face's outward normal."""
        m = self.vented + np.clip(actuation, 0.0, 1.0) * (self.full - self.vented)
        theta = self.layout.free_joint_angles(m, self.k)
        c, hand = self.sim.client, self.sim.hand
        for joint_id, angle in zip(self.sim._joint_ids, theta, strict=True):
            c.resetJointState(hand, joint_id, float(angle))
        out = {}
        for chain in [f.name for f in self.sim.spec.fingers] + ["thumb"]:
            spec = next(f for f in (*self.sim.spec.fingers, self.sim.spec.thumb.tip) if f.name == chain)
            state = c.getLinkState(hand, self.link[self._tip(chain)], computeForwardKinematics=True)
            frame_position, frame_orientation = np.array(state[4]), state[5]
            rotation = np.array(c.getMatrixFromQuaternion(frame_orientation)).reshape(3, 3)
            local = np.array([0.0, 0.6 * spec.link_length_m, spec.thickness_m / 2])  # towards the tip, on the pad
            out[chain] = (frame_position + rotation @ local, rotation[:, 2])
        return out


def thumb_reach(sim: HandSimulation, finger: str, generations: int = 40, seed: int = 0,
                opposed: float = OPPOSED) -> Reach:
    """The closest the thumb-tip pad comes to `finger`'s pad, over thumb, finger and palm actuation.

    The pads must face each other: the cosine between their normals at most `opposed` (−0.5: 120°).
    """
    kin = PadKinematics(sim)
    names = ["thumb.tip", "thumb.scaffold.1", "thumb.scaffold.2", "thumb.scaffold.3",
             f"{finger}.proximal", f"{finger}.distal", "palm"]
    names += [b.name for b in sim.spec.abduction if finger in b.fingers]  # the bellows that move it sideways
    index = [sim.actuators.index(n) for n in names]

    def measure(x: np.ndarray) -> tuple[float, float]:
        a = np.zeros(len(sim.actuators))
        a[index] = x
        pads = kin.pads(a)
        (p_thumb, n_thumb), (p_finger, n_finger) = pads["thumb"], pads[finger]
        return float(np.linalg.norm(p_thumb - p_finger)), float(n_thumb @ n_finger)

    def distance(x: np.ndarray) -> float:  # pads that do not face each other are not an opposition
        d, facing = measure(x)
        return d + 0.05 * max(0.0, facing - opposed)

    # global first (the distance has local minima: the thumb can come round either side), then polished
    found = differential_evolution(distance, [(0.0, 1.0)] * len(names), seed=seed, maxiter=generations,
                                   tol=1e-8, polish=False)
    best = minimize(distance, found.x, method="L-BFGS-B", bounds=[(0.0, 1.0)] * len(names))
    x = best.x if best.fun < found.fun else found.x
    d, facing = measure(x)
    return Reach(finger, d, facing, {n: round(float(v), 3) for n, v in zip(names, x, strict=True)})


def main() -> None:
    """python -m hand.reach [--hand H] [--opposed C] [--thumb-links N] [--thumb-link-mm L] [--thumb-stiffness K]
    [--thumb-back-mm B] [--metacarpal-mm M]: the closest thumb-to-fingertip pad opposition for every finger, as JSON.

    `--opposed 1` drops the facing condition (where the pad centres can meet at all, however the pads face).
    `--hand` is one of `hand.spec.HANDS` (the default hand unless given). `--thumb-links`, `--thumb-link-mm` and
    `--thumb-stiffness` measure a copy of it with another thumb tip (both hands: 6 joints of 11 mm, 0.30 N·m/rad
    each), `--thumb-back-mm` with the thumb's base that much nearer the wrist, `--metacarpal-mm` with a longer or
    shorter rigid link between the scaffold and the tip (v3: 36 mm, v2.3: 12 mm).
    """
    import argparse
    import json

    from hand.spec import DEFAULT_HAND_NAME, HANDS

    parser = argparse.ArgumentParser(description=main.__doc__.splitlines()[0])
    parser.add_argument("--hand", choices=sorted(HANDS), default=DEFAULT_HAND_NAME, help="the hand to copy")
    parser.add_argument("--opposed", type=float, default=OPPOSED,
                        help="largest cosine between the pad normals (-0.5: at least 120° apart; 1: any)")
    parser.add_argument("--thumb-links", type=int, default=None, help="bend joints of the thumb tip (6)")
    parser.add_argument("--thumb-link-mm", type=float, default=None, help="length of each, mm (11)")
    parser.add_argument("--thumb-stiffness", type=float, default=None, help="each tip joint's, N·m/rad (0.30)")
    parser.add_argument("--thumb-back-mm", type=float, default=0.0, help="the thumb's base nearer the wrist, mm")
    parser.add_argument("--metacarpal-mm", type=float, default=None,
                        help="the rigid link between the scaffold and the tip, mm (v3: 36, v2.3: 12)")
    args = parser.parse_args()
    spec = HANDS[args.hand].spec.with_thumb(args.thumb_links, args.thumb_link_mm / 1000 if args.thumb_link_mm else None,
                                        args.thumb_back_mm / 1000, args.thumb_stiffness,
                                        args.metacarpal_mm / 1000 if args.metacarpal_mm else None)
    sim = HandSimulation(spec, gravity=False)
    try:
        for finger in (f.name for f in sim.spec.fingers):
            r = thumb_reach(sim, finger, opposed=args.opposed)
            print(json.dumps({"finger": finger, "distance_mm": round(r.distance_m * 1000, 2),
                              "facing_cos": round(r.facing, 3),
                              "reached": r.distance_m < 0.002 and r.facing < args.opposed,
                              "thumb_tip": {"links": spec.thumb.tip.compartments[0],
                                            "link_mm": round(spec.thumb.tip.link_length_m * 1000, 2),
                                            "stiffness_nm_per_rad": spec.thumb.tip.bend_stiffness_nm_per_rad,
                                            "back_mm": args.thumb_back_mm,
                                            "metacarpal_mm": round(spec.thumb.metacarpal_length_m * 1000, 2)},
                              "actuation": r.actuation}))
    finally:
        sim.close()


if __name__ == "__main__":
    main()
