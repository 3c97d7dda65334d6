"""Labelled renders of the simulated hand for docs/hand.md: a top view and a side view.

The hand holds the 4.5 cm cube in the pinch grasp. Every actuator is named at the link it moves
(a chamber at the middle of its compartment, a bellows at its joint); the labels are placed by
projecting those links through the same camera TinyRenderer used.

    python scripts/hand_views.py [--out docs] [--hand v5]
"""

from __future__ import annotations

import argparse
import io
from pathlib import Path

import numpy as np

from funnels.files import atomic_write
from hand.bullet import pb
from hand.scenes import CubeScene, CubeSceneConfig
from hand.spec import HANDS

WIDTH, HEIGHT = 1000, 750
VIEWS = {  # camera eye and target in the palm frame (z out of the palm, y to the fingertips)
    "top": (np.array([0.0, 0.02, 0.34]), np.array([0.0, 0.03, 0.02]), np.array([0.0, 1.0, 0.0])),
    "side": (np.array([0.30, 0.00, 0.07]), np.array([0.0, 0.03, 0.02]), np.array([0.0, 0.0, 1.0])),
}


def anchors(scene: CubeScene) -> dict[str, np.ndarray]:
    """World position of the link each actuator moves."""
    c, hand = scene.client, scene.hand
    link = {c.getJointInfo(hand, i)[12].decode(): i for i in range(c.getNumJoints(hand))}

    def at(name: str) -> np.ndarray:
        return np.array(c.getLinkState(hand, link[name])[0])

    out: dict[str, np.ndarray] = {}
    for finger in scene.spec.fingers:
        first, second = finger.compartments
        out[f"{finger.name}.proximal"] = at(f"{finger.name}.bend.{(first + 1) // 2}")
        out[f"{finger.name}.distal"] = at(f"{finger.name}.bend.{first + (second + 1) // 2}")
    out["thumb.tip"] = at(f"thumb.bend.{(scene.spec.thumb.tip.compartments[0] + 1) // 2}")
    for i, _ in enumerate(scene.spec.thumb.scaffold, start=1):
        out[f"thumb.scaffold.{i}"] = at(f"thumb.scaffold.{i}" if i < 3 else "thumb.metacarpal")
    out["palm"] = at("palm.plate")
    for bellows in scene.spec.abduction:
        a, b = bellows.fingers
        out[bellows.name] = (at(f"{a}.lateral.1") + at(f"{b}.lateral.1")) / 2
    for side in scene.spec.side_bends:  # hand v4 and v5: along the finger's lateral knots
        out[side.name] = (at(f"{side.finger}.lateral.1") + at(f"{side.finger}.lateral.2")) / 2
    return out


def render(scene: CubeScene, view: str) -> tuple[np.ndarray, dict[str, tuple[float, float]]]:
    eye_p, target_p, up_p = VIEWS[view]
    origin, palm = scene.palm_pose_world()
    eye, target, up = origin + palm.apply(eye_p), origin + palm.apply(target_p), palm.apply(up_p)
    c = scene.client
    V = c.computeViewMatrix(list(eye), list(target), list(up))
    P = c.computeProjectionMatrixFOV(fov=35, aspect=WIDTH / HEIGHT, nearVal=0.01, farVal=2.0)
    _, _, rgba, _, _ = c.getCameraImage(WIDTH, HEIGHT, V, P, renderer=pb.ER_TINY_RENDERER,
                                        lightDirection=list(palm.apply([0.3, -0.4, 1.0])), shadow=0)
    image = np.asarray(rgba, np.uint8).reshape(HEIGHT, WIDTH, 4)[:, :, :3]
    M = np.array(P).reshape(4, 4).T @ np.array(V).reshape(4, 4).T  # pybullet's matrices are column-major
    pixels = {}
    for name, point in anchors(scene).items():
        clip = M @ np.append(point, 1.0)
        x, y = clip[:2] / clip[3]
        pixels[name] = ((x + 1) / 2 * WIDTH, (1 - y) / 2 * HEIGHT)
    return image, pixels


def labelled_png(image: np.ndarray, pixels: dict[str, tuple[float, float]], title: str) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(WIDTH / 100, HEIGHT / 100), dpi=100)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.imshow(image)
    ax.set_axis_off()
    centre = np.mean(list(pixels.values()), axis=0)
    for name, (x, y) in sorted(pixels.items()):
        away = np.array([x, y]) - centre
        away = away / (np.linalg.norm(away) + 1e-9) * 60
        ax.annotate(name, (x, y), (x + away[0], y + away[1]), fontsize=8, color="black",
                    bbox={"boxstyle": "round,pad=0.2", "fc": "white", "alpha": 0.8, "lw": 0},
                    arrowprops={"arrowstyle": "-", "color": "black", "lw": 0.7})
    ax.text(10, 25, title, fontsize=11, color="black")
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    plt.close(fig)
    return buffer.getvalue()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=Path("docs"), help="folder for hand_top.png, hand_side.png")
    parser.add_argument("--hand", choices=sorted(HANDS), default="v5", help="the hand to render (the cube's: v5)")
    args = parser.parse_args()
    scene = CubeScene(CubeSceneConfig(grasp="pinch", hand=args.hand))
    try:
        for view in VIEWS:
            image, pixels = render(scene, view)
            title = f"hand {scene.config.hand}, {view} view: the 4.5 cm cube in the pinch grasp"
            png = labelled_png(image, pixels, title)
            atomic_write(args.out / f"hand_{view}.png", lambda f, png=png: f.write(png))
            print(args.out / f"hand_{view}.png")
    finally:
        scene.close()


if __name__ == "__main__":
    main()
