"""A sequence's rig, built by its task (`funnels.task.Rig`: the plant with what the tree needs around it), and the
target dimensions a skill's patterns select. Validating a file never builds a rig, so never starts physics."""

from __future__ import annotations

import fnmatch
from pathlib import Path
from typing import TYPE_CHECKING

from funnels.task import Rig

if TYPE_CHECKING:
    from funnels.tree.loader import Sequence


def select_dims(sensors: tuple[str, ...], patterns: list[str]) -> tuple[str, ...]:
    """Sensor names matching the patterns, in the plant's order."""
    return tuple(s for s in sensors if any(fnmatch.fnmatch(s, p) for p in patterns))


def build_rig(sequence: Sequence, seed: int, cache_dir: Path | None = None, show_progress: bool = True) -> Rig:
    """The rig of the sequence's task, for its scene."""
    return sequence.task.build_rig(sequence.head.scene, seed, cache_dir, show_progress)
