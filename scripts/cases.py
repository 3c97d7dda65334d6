"""What the open-loop scripts share: run a list of cases on a pool of workers and print one JSON line each."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any


def print_cases(run: Callable[..., dict[str, object]], cases: Sequence[Any], description: str,
                width: bool = True) -> None:
    """`run(case, width_m)` (or `run(case)` with `width=False`) for every case, in order, `--workers` at once."""
    parser = argparse.ArgumentParser(description=description)
    if width:
        parser.add_argument("--width", type=float, default=0.045, help="cube width, m")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    extra = [[args.width] * len(cases)] if width else []
    print_rows(run, cases, args.workers, *extra)


def print_rows(run: Callable[..., dict[str, object]], cases: Sequence[Any], workers: int,
               *extra: Sequence[Any]) -> None:
    """`run(case, *extra)` for every case on `workers` processes; one JSON line each, in the cases' order."""
    with ProcessPoolExecutor(workers) as pool:
        for row in pool.map(run, cases, *extra):
            print(json.dumps(row))
