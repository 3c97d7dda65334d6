"""The `funnels` command. Sub-commands grow with the project; bad input exits 2 with FILE:LINE."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import yaml

EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT = 0, 1, 2

SCENE_FIELDS = {"task", "cube_width_m", "palm_inclination_deg", "disabled_actuators", "cube_offset_m",
                "cube_yaw_deg", "sensor_noise_std", "initial_actuation"}


class BadInput(Exception):
    """Input a user must fix; the message names file, line and field."""


def _line_of(node: yaml.Node, key: str) -> int:
    if isinstance(node, yaml.MappingNode):
        for k, _ in node.value:
            if isinstance(k, yaml.ScalarNode) and k.value == key:
                return k.start_mark.line + 1
    return node.start_mark.line + 1


def read_scene(path: Path) -> dict:
    """The `scene:` block of a sequence file, checked field by field."""
    try:
        text = path.read_text()
    except OSError as error:
        raise BadInput(f"{path}: cannot read: {error.strerror}") from None
    try:
        document = yaml.safe_load(text)
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        line = mark.line + 1 if mark else 1
        raise BadInput(f"{path}:{line}: YAML syntax: {getattr(error, 'problem', error)}") from None
    if not isinstance(document, dict) or "scene" not in document:
        raise BadInput(f"{path}:1: scene: missing (a sequence file needs a scene block)")
    scene = document["scene"]
    scene_node = next(v for k, v in root.value if k.value == "scene")
    if not isinstance(scene, dict):
        raise BadInput(f"{path}:{scene_node.start_mark.line + 1}: scene: must be a mapping")
    errors = []
    for key in scene:
        if key not in SCENE_FIELDS:
            errors.append(f"{path}:{_line_of(scene_node, key)}: scene.{key}: unknown field")
    width = scene.get("cube_width_m", 0.045)
    if not isinstance(width, int | float) or not 0.02 <= width <= 0.07:
        errors.append(f"{path}:{_line_of(scene_node, 'cube_width_m')}: scene.cube_width_m: "
                      f"must be a number in 0.02..0.07 m, got {width!r}")
    if errors:
        raise BadInput("\n".join(errors))
    return scene


def cmd_scene(args: argparse.Namespace) -> int:
    from hand.render import render_frame, save_png
    from hand.scenes import CUBE, CubeScene, CubeSceneConfig

    scene = read_scene(Path(args.file))
    config = CubeSceneConfig(
        cube_width_m=float(scene.get("cube_width_m", 0.045)),
        palm_inclination_deg=float(scene.get("palm_inclination_deg", 0.0)),
        disabled_actuators=tuple(scene.get("disabled_actuators", ())),
    )
    sim = CubeScene(config)
    save_png(render_frame(sim, args.width, args.height), args.png)
    pose = sim.cube_pose()
    print(json.dumps({
        "png": str(args.png), "cube_width_m": config.cube_width_m,
        "palm_inclination_deg": config.palm_inclination_deg,
        "cube_position_palm_m": [round(float(v), 5) for v in pose.position_m],
        "contacts_n": {k: round(v, 3) for k, v in sorted(sim.contacts(CUBE).items())},
    }))
    sim.close()
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="funnels", description="Feedback funnels for a soft hand.")
    sub = parser.add_subparsers(dest="command", required=True)
    scene = sub.add_parser("scene", help="render the sequence's scene at its start to a PNG")
    scene.add_argument("file", help="sequence YAML file")
    scene.add_argument("--png", required=True, type=Path, help="output PNG")
    scene.add_argument("--width", type=int, default=640)
    scene.add_argument("--height", type=int, default=480)
    scene.set_defaults(run=cmd_scene)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except BadInput as error:
        print(error, file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
