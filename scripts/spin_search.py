"""Random open-loop spins, each run as the spin of the whole cube reconfiguration and judged by the cube.

Each candidate replaces `spin` in `sequences/cube_reconfiguration.yaml` with a one- to three-step
open-loop trajectory: one change of the thumb's swing, tip and roll, the middle and ring distal
chambers, abduction 2 and the index finger, then, 60 % of the time, the swing partly back with the
tip changed, and a reseat. It then runs clamp → spin → shift → shift → gait with fresh memories.
One JSON line per candidate gives the run's status and, per skill, the status, the cube's yaw and
tilt (degrees), and its x translation and height change (mm). docs/experiments.md (Spin) reports
900 of them on hand v2.3, from `--seed 1` and `--seed 2`, and 100 on hand v3 (`--seed 1`; the sequence's hand).

    python scripts/spin_search.py --seed 2 --candidates 500 --workers 2 > spins.jsonl
"""

from __future__ import annotations

import argparse
import copy
import json
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from funnels.tree.executor import RunOptions, run_sequence
from funnels.tree.loader import load_sequence

ROOT = Path(__file__).resolve().parents[1]
SEQUENCE = ROOT / "sequences" / "cube_reconfiguration.yaml"


def candidate(seed: int, index: int) -> list[dict[str, Any]]:
    """The open-loop steps of candidate `index`, the same for a given seed."""
    rng = np.random.default_rng(seed * 100000 + index)

    def u(low: float, high: float) -> float:
        return round(float(rng.uniform(low, high)), 3)

    turn = {"thumb.scaffold.2": u(0.4, 1.0), "thumb.tip": u(0.0, 0.5), "thumb.scaffold.3": u(0.0, 0.5),
            "middle.distal": u(0.0, 0.6), "ring.distal": u(0.0, 0.6), "abduction.2": u(0.0, 0.6),
            "index.proximal": u(0.0, 0.8)}
    steps = [{"set": turn, "over_s": u(0.5, 4.0), "hold_s": 0.4}]
    if rng.uniform() < 0.6:
        back = round(turn["thumb.scaffold.2"] * float(rng.uniform(0.0, 1.0)), 3)
        steps.append({"set": {"thumb.scaffold.2": back, "thumb.tip": u(0.0, 0.5)}, "over_s": u(0.5, 3.0),
                      "hold_s": 0.2})
    steps.append({"set": {"middle.distal": 0.15, "ring.distal": 0.15, "thumb.tip": u(0.2, 0.5),
                          "thumb.scaffold.3": 0.0, "index.proximal": 0.0, "abduction.2": 0.0},
                  "over_s": 1.0, "hold_s": 0.4})
    return steps


def run_candidate(job: tuple[int, int, str | None]) -> dict[str, Any]:
    seed, index, cache = job
    steps = candidate(seed, index)
    doc = yaml.safe_load(SEQUENCE.read_text())
    doc["skills"]["spin"] = {"type": "open_loop", "steps": copy.deepcopy(steps)}
    doc["tree"] = {"sequence": ["clamp", "spin", "shift", "shift", "gait"]}
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "spin_candidate.yaml"
        path.write_text(yaml.safe_dump(doc, sort_keys=False))
        report = run_sequence(load_sequence(path), RunOptions(cache_dir=Path(cache) if cache else None,
                                                              echo=lambda line: None))
    skills = []
    for skill in report["skills"]:
        delta = skill.get("object_delta") or {}
        moved = delta.get("translation_m") or [0.0, 0.0, 0.0]
        skills.append([skill["name"], skill["status"], delta.get("yaw_deg"), delta.get("tilt_deg"),
                       round(moved[0] * 1000, 1), round(moved[2] * 1000, 1)])
    return {"index": index, "status": report["status"], "skills": skills, "steps": steps}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--candidates", type=int, default=100)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--cache", type=str, default=None, help="calibration cache folder")
    args = parser.parse_args()
    jobs = [(args.seed, i, args.cache) for i in range(args.candidates)]
    with ProcessPoolExecutor(args.workers) as pool:
        for row in pool.map(run_candidate, jobs):
            print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
