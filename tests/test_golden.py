"""A run's log and report for a fixed seed, byte for byte as the executor wrote them before it became a py_trees
`BehaviourTree` with tick handlers: the loop may change shape, what it records may not.

The reference files were written by the executor of commit 0b431cb, and written again for the log's format 2
(the tree record's `format`, the ticks' `updated` events and the cube's `measure`, the end record's `summary`),
with every other field of every record unchanged. `FUNNELS_WRITE_GOLDEN=1 pytest tests/test_golden.py` writes
them again; only do that for a change of the log's content that is meant.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest

from funnels.tree.executor import RunOptions, run_sequence
from funnels.tree.loader import load_sequence

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "data" / "golden"


def _normalised_run(tmp_path: Path, sequence_file: str, seed: int, cache: Path | None) -> tuple[str, str]:
    """The run's log and report, with this run's folder and its wall time taken out."""
    shutil.copy(ROOT / "sequences" / sequence_file, tmp_path / sequence_file)
    log, report = tmp_path / "run.jsonl", tmp_path / "report.json"
    run_sequence(load_sequence(tmp_path / sequence_file),
                 RunOptions(seed=seed, log=log, report=report, cache_dir=cache, echo=lambda line: None))
    written = json.loads(report.read_text())
    written["wall_time_s"] = None
    text = json.dumps(written, indent=2) + "\n"
    return log.read_text().replace(str(tmp_path), "<RUN>"), text.replace(str(tmp_path), "<RUN>")


def _compare(name: str, log: str, report: str) -> None:
    if os.environ.get("FUNNELS_WRITE_GOLDEN"):
        GOLDEN.mkdir(parents=True, exist_ok=True)
        (GOLDEN / f"{name}.jsonl").write_text(log)
        (GOLDEN / f"{name}.json").write_text(report)
    assert log == (GOLDEN / f"{name}.jsonl").read_text()
    assert report == (GOLDEN / f"{name}.json").read_text()


def test_the_linear_demos_log_and_report_for_seed_3_are_what_they_were(tmp_path):
    """A fallback whose first funnel fails, a condition, a timeout around a trajectory: every kind of node."""
    _compare("linear_demo", *_normalised_run(tmp_path, "linear_demo.yaml", 3, None))


@pytest.mark.sim
def test_the_shifts_log_and_report_for_seed_0_are_what_they_were(tmp_path, calibration_cache):
    """The demonstration, the probe, the steps and the cube's motion, on the simulated hand."""
    _compare("shift", *_normalised_run(tmp_path, "shift.yaml", 0, calibration_cache))
