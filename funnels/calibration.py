"""Calibration: free-motion sampling and fitting, once per hand, cached under its fingerprint.

A later run with the same hand loads the cached model at once; a changed hand (another
fingerprint) finds no cache entry and recalibrates by itself. The sampler is passed in, so this
module knows nothing of how a plant is simulated (or built).
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np
from rich.progress import Progress

from funnels.deformation import MODEL_KIND, FreeGroup, FreeMotionModel, StaleFormatError, fit_free_model
from funnels.files import npz_of_kind, refuse_foreign

# Given the groups, yields (group, actuation, sensors) in any order: a plant whose groups move
# independently may sample them at once.
Sampler = Callable[[list[FreeGroup]], Iterable[tuple[FreeGroup, np.ndarray, np.ndarray]]]
Samples = dict[FreeGroup, tuple[np.ndarray, np.ndarray]]


def default_cache_dir() -> Path:
    return Path(os.environ.get("FUNNELS_CACHE", Path.home() / ".cache" / "funnels"))


def sample_total(groups: list[FreeGroup], sample_count: Callable[[FreeGroup], int]) -> int:
    return sum(sample_count(g) for g in groups)


def cache_path(cache_dir: Path, fingerprint: str) -> Path:
    return cache_dir / f"free-motion-{fingerprint}.npz"


def calibrate(actuators: tuple[str, ...], sensors: tuple[str, ...], groups: list[FreeGroup], sample: Sampler,
              sample_count: Callable[[FreeGroup], int], fingerprint: str, cache_dir: Path | None = None,
              show_progress: bool = True, hidden: tuple[int, ...] = (5, 3),
              say: Callable[[str], None] | None = None) -> tuple[FreeMotionModel, Samples]:
    """The free-motion model for this plant: from the cache, or sampled and fitted (then cached).

    Returns the model and the samples it was fitted on (empty when it came from the cache). `say`
    (default: stderr) is told why a calibration runs: no cache, or only stale ones.
    """
    folder = cache_dir or default_cache_dir()
    path = cache_path(folder, fingerprint)
    # a file of the user's under our name in the cache folder is theirs: refused, before minutes of sampling
    refuse_foreign(path, npz_of_kind(MODEL_KIND), "free-motion model", "give another cache folder (--cache)")
    if path.exists():
        try:  # a damaged or crafted entry is an error (ModelFileError, exit 2): it says to delete it
            model = FreeMotionModel.load(path, fingerprint=fingerprint)
            if model.sample_range is not None:
                return model, {}
        except StaleFormatError:
            pass  # of an older format: made again below
    stale = sorted(p.name for p in folder.glob("free-motion-*.npz")) if folder.exists() else []
    (say or (lambda line: print(line, file=sys.stderr, flush=True)))(
        f"calibrating the free-motion model ({sample_total(groups, sample_count)} free poses): "
        + (f"the {len(stale)} cached model(s) in {folder} were made for another hand or code" if stale
           else f"none cached in {folder}"))
    rows: dict[FreeGroup, list[tuple[np.ndarray, np.ndarray]]] = {g: [] for g in groups}
    bar = show_progress and sys.stderr.isatty()  # a bar on a terminal; one line per stage otherwise
    stage = (say or (lambda line: print(line, file=sys.stderr, flush=True))) if not bar else (lambda line: None)
    started, done = time.perf_counter(), 0
    with Progress(disable=not bar, transient=True) as progress:
        task = progress.add_task("calibrating free motion", total=sum(sample_count(g) for g in groups))
        for group, a, s in sample(groups):
            rows[group].append((a, s))
            progress.advance(task)
            if len(rows[group]) == sample_count(group):
                done += 1
                stage(f"calibration {done}/{len(groups) + 1}: sampled {', '.join(group.actuators)} "
                      f"({len(rows[group])} poses, {time.perf_counter() - started:.0f} s)")
    samples = {g: (np.array([a for a, _ in r]), np.array([s for _, s in r])) for g, r in rows.items()}
    model = fit_free_model(actuators, sensors, groups, samples, fingerprint, hidden)
    model.save(path)
    stage(f"calibration {len(groups) + 1}/{len(groups) + 1}: fitted the free-motion model, cached in {path} "
          f"({time.perf_counter() - started:.0f} s)")
    return model, samples
