"""Wall time of a robustness sweep: on 1 worker, on 2 local workers, on Ray with 2 CPUs.

The sweep is `funnels experiment robustness FILE --seeds N`: the sequence from N perturbed starts,
each with fresh memories. The calibration is made first and is not timed. Prints a table, then as
its last line one JSON object with the three wall times and whether the CSVs are byte-identical.
    python benchmarks/sweep.py [--file sequences/shift.yaml] [--seeds 30]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from funnels.experiments import run_robustness
from hand.free_motion import calibrate_hand

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--file", type=Path, default=ROOT / "sequences" / "shift.yaml")
    parser.add_argument("--seeds", type=int, default=30)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        cache = Path(tmp) / "cache"
        calibrate_hand(cache_dir=cache, show_progress=False)
        runs = {"1 worker": (1, None), "2 workers": (2, None), "Ray, 2 CPUs": (2, "local")}
        walls, csvs = {}, {}
        for label, (workers, cluster) in runs.items():
            out = Path(tmp) / label.replace(" ", "_").replace(",", "")
            start = time.perf_counter()
            run_robustness(args.file, out, args.seeds, workers, cache, cluster=cluster)
            walls[label] = round(time.perf_counter() - start, 1)
            csvs[label] = (out / "robustness.csv").read_bytes()
    print(f"robustness sweep of {args.file.name}, {args.seeds} starts")
    print("| run | wall s | starts per minute |\n|---|---|---|")
    for label, wall in walls.items():
        print(f"| {label} | {wall} | {60 * args.seeds / wall:.1f} |")
    print(json.dumps({"seeds": args.seeds, "wall_s": walls, "csv_identical": len(set(csvs.values())) == 1}))


if __name__ == "__main__":
    main()
