"""The funnel: every (s, Δs, J) a skill has probed, and the nearest-neighbour lookup over them.

Sec. V-D of the paper: whenever a Jacobian is probed, the absolute sensor state s and the
deformation state Δs it was probed at are stored with it; later the Jacobian whose (s, Δs) is
nearest to the present one is reused. The set tiles the skill's funnel and grows with every run.
Raw values are stored; lookups use the memory's normaliser, so keys and queries always agree.
The memory file also keeps the skill's demonstration targets, so one file is one skill, and with each
target what was demonstrated, in which scene and from which grasp (`demonstrations`): a target recorded for another
demonstration is recorded again, not silently reused (`funnels.tree.executor.prepare_memories`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from funnels.deformation import FileCheck, Normaliser, atomic_savez, read_npz

KIND = "funnel_memory"
EXACT_BELOW = 2000  # up to this many tuples the lookup computes every distance
PROJECTED_DIMS = 8
CANDIDATES = 4


def _demonstration(check: FileCheck, skill: str) -> str:
    """A stored demonstration record: JSON of a mapping with its `demo` and its `scene`."""
    key = f"demonstration:{skill}"
    text = check.text(key)
    try:
        record = json.loads(text)
    except ValueError:
        raise check.fail(f"{key} is not JSON") from None
    if not (isinstance(record, dict) and {"demo", "scene"} <= set(record)):
        raise check.fail(f"{key} must be a mapping with a demo and a scene")
    return text


@dataclass
class FunnelMemory:
    """D = {(s_i, Δs_i, J_i)} for one plant's sensors and actuators. J is ∂Δs/∂a in raw units."""

    sensors: tuple[str, ...]
    actuators: tuple[str, ...]
    normaliser: Normaliser
    s: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    ds: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    J: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 0)))
    skill: list[str] = field(default_factory=list)  # which skill probed each Jacobian
    targets: dict[str, np.ndarray] = field(default_factory=dict)  # skill -> target Δs (full vector, raw)
    demo_starts: dict[str, np.ndarray] = field(default_factory=dict)  # skill -> Δs when its demonstration began
    demonstrations: dict[str, str] = field(default_factory=dict)  # skill -> its demo, scene and grasp (JSON)
    fingerprint: str = ""
    normaliser_fallback: list[str] = field(default_factory=list)  # sensors whose range is nominal, not measured
    # the sensors a tuple is found by (None: all). The paper keys its shift on the thumb's bend sensors and the
    # ring and thumb strains; a skill's `key_dims` sets it for a run (the stored s and Δs are whole vectors)
    key_sensors: tuple[str, ...] | None = None
    _tree: cKDTree | None = field(default=None, repr=False)
    _keys: np.ndarray | None = field(default=None, repr=False)
    _projection: tuple[np.ndarray, np.ndarray] | None = field(default=None, repr=False)
    _squared_norms: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        n_s, n_a = len(self.sensors), len(self.actuators)
        if self.s.size == 0:
            self.s, self.ds, self.J = np.zeros((0, n_s)), np.zeros((0, n_s)), np.zeros((0, n_s, n_a))

    def __len__(self) -> int:
        return len(self.s)

    @property
    def key_rows(self) -> list[int]:
        return list(range(len(self.sensors))) if self.key_sensors is None else \
            [self.sensors.index(name) for name in self.key_sensors]

    def key_by(self, sensors: tuple[str, ...] | None) -> None:
        """Find tuples by these sensors' (s, Δs) from now on (None: by all); the index is built again."""
        if sensors != self.key_sensors:
            self.key_sensors, self._keys = sensors, None

    def key(self, s: np.ndarray, ds: np.ndarray) -> np.ndarray:
        """The normalised (s, Δs) point a tuple is found by, on the key sensors."""
        rows = self.key_rows
        return np.hstack([self.normaliser.absolute(s)[..., rows], self.normaliser.difference(ds)[..., rows]])

    def add(self, s: np.ndarray, ds: np.ndarray, J: np.ndarray, skill: str = "") -> int:
        """Stores one tuple; a non-finite one is refused (it would poison every later lookup and the file)."""
        if not (np.all(np.isfinite(s)) and np.all(np.isfinite(ds)) and np.all(np.isfinite(J))):
            raise ValueError("a funnel memory stores only finite (s, Δs, J)")
        self.s = np.vstack([self.s, s[None]])
        self.ds = np.vstack([self.ds, ds[None]])
        self.J = np.concatenate([self.J, J[None]])
        self.skill.append(skill)
        self._keys = None  # the index is built again at the next lookup
        return len(self) - 1

    def distance(self, i: int, s: np.ndarray, ds: np.ndarray) -> float:
        """How far tuple i's key lies from (s, Δs), in the normalised units of the lookup."""
        return float(np.linalg.norm(self.key(self.s[i], self.ds[i]) - self.key(s, ds)))

    def nearest(self, s: np.ndarray, ds: np.ndarray, exclude: set[int] | frozenset[int] = frozenset()) -> int | None:
        """Index of the stored tuple nearest to (s, Δs), skipping `exclude`; None if none is left."""
        if len(self) == len(exclude) or len(self) == 0:
            return None
        if self._keys is None:
            self._build_index()
        assert self._keys is not None
        point = self.key(s, ds)
        if self._tree is None:  # small memories: every distance, which is faster than a tree in 80-D
            assert self._squared_norms is not None
            distance = self._squared_norms - 2.0 * (self._keys @ point)  # |k - p|² less |p|²
            if exclude:
                distance[list(exclude)] = np.inf
            return int(np.argmin(distance))
        for i in self._projected_candidates(point, len(exclude)):
            if int(i) not in exclude:
                return int(i)
        return None

    def _projected_candidates(self, point: np.ndarray, n_excluded: int) -> np.ndarray:
        """Large memories: stored tuples in order of exact distance, enough of them to hold the answer.

        A k-d tree over the keys' principal components (funnel data lies near a low-dimensional
        manifold: a few actuators and the object's pose) proposes the nearest candidates, which are
        re-ranked by exact distance. The projection never lengthens a distance, so when the last
        candidate's projected distance is at least the exact distance r of the best one left after
        `exclude`, no tuple outside the candidates can be nearer, and the answer is exact. When it is
        not, every tuple within r in the projection is ranked too. Exact either way.
        """
        assert self._tree is not None and self._keys is not None and self._projection is not None
        mean, basis = self._projection
        projected = (point - mean) @ basis
        k = min(len(self), n_excluded + CANDIDATES)
        bound, idx = self._tree.query(projected, k=k)
        idx, bound = np.atleast_1d(idx), float(np.atleast_1d(bound)[-1])
        distance = np.linalg.norm(self._keys[idx] - point, axis=1)
        order = np.argsort(distance, kind="stable")
        r = float(distance[order[min(n_excluded, k - 1)]])  # no farther than the nearest one `exclude` leaves
        if k == len(self) or bound >= r:
            return idx[order]
        within = np.union1d(idx, self._tree.query_ball_point(projected, r)).astype(int)
        distance = np.linalg.norm(self._keys[within] - point, axis=1)
        return within[np.argsort(distance, kind="stable")]

    def _build_index(self) -> None:
        rows = self.key_rows
        self._keys = np.hstack([self.normaliser.absolute(self.s)[:, rows], (self.ds / self.normaliser.span)[:, rows]])
        if len(self) < EXACT_BELOW or self._keys.shape[1] <= PROJECTED_DIMS:
            self._projection, self._tree = None, None
            self._squared_norms = np.einsum("ij,ij->i", self._keys, self._keys)
            return
        mean = self._keys.mean(0)
        _, _, vt = np.linalg.svd(self._keys[:: max(1, len(self) // 5000)] - mean, full_matrices=False)
        basis = vt[:PROJECTED_DIMS].T
        self._projection = (mean, basis)
        self._tree = cKDTree((self._keys - mean) @ basis)

    # -------------------------------------------------------------- persistence
    def save(self, path: str | Path) -> None:
        arrays = {
            "version": np.array(1), "kind": np.array(KIND), "fingerprint": np.array(self.fingerprint),
            "sensors": np.array(self.sensors), "actuators": np.array(self.actuators),
            "lo": self.normaliser.lo, "hi": self.normaliser.hi, "s": self.s, "ds": self.ds, "J": self.J,
            "skill": np.array(self.skill, dtype=str), "target_names": np.array(list(self.targets), dtype=str),
        }
        for name, target in self.targets.items():
            arrays[f"target:{name}"] = target
        arrays["start_names"] = np.array(list(self.demo_starts), dtype=str)
        arrays["normaliser_fallback"] = np.array(self.normaliser_fallback, dtype=str)
        for name, start in self.demo_starts.items():
            arrays[f"start:{name}"] = start
        arrays["demonstration_names"] = np.array(list(self.demonstrations), dtype=str)
        for name, record in self.demonstrations.items():
            arrays[f"demonstration:{name}"] = np.array(record)
        atomic_savez(path, arrays, what="funnel memory")  # never over a file of the user's

    @classmethod
    def load(cls, path: str | Path, sensors: tuple[str, ...] | None = None,
             actuators: tuple[str, ...] | None = None, fingerprint: str | None = None) -> FunnelMemory:
        """Loads and validates; a corrupt or mismatched file is an error, never silently replaced."""
        remedy = "delete it, or run with --fresh, to learn the funnel again"
        check = FileCheck(path, read_npz(path, KIND, remedy), "funnel memory", remedy)
        names, acts = check.names("sensors"), check.names("actuators")
        n_s, n_a = len(names), len(acts)
        skill = check.names("skill")
        n = len(skill)
        lo, hi = check.numbers("lo", (n_s,)), check.numbers("hi", (n_s,))
        if not np.all(hi > lo):
            raise check.fail("the normaliser's hi must exceed its lo on every sensor")
        memory = cls(names, acts, Normaliser(lo, hi), check.numbers("s", (n, n_s)), check.numbers("ds", (n, n_s)),
                     check.numbers("J", (n, n_s, n_a)), list(skill),
                     {t: check.numbers(f"target:{t}", (n_s,)) for t in check.names("target_names")},
                     check.text("fingerprint"))
        if "start_names" in check.arrays:  # files written before target_mode: change existed lack it
            memory.demo_starts = {t: check.numbers(f"start:{t}", (n_s,)) for t in check.names("start_names")}
        if "demonstration_names" in check.arrays:  # older files lack it
            memory.demonstrations = {t: _demonstration(check, t) for t in check.names("demonstration_names")}
        if "normaliser_fallback" in check.arrays:
            memory.normaliser_fallback = list(check.names("normaliser_fallback"))
        if sensors is not None and memory.sensors != tuple(sensors):
            raise check.fail("it was made for other sensors than this plant's")
        if actuators is not None and memory.actuators != tuple(actuators):
            raise check.fail("it was made for other actuators than this plant's")
        if fingerprint is not None and memory.fingerprint and memory.fingerprint != fingerprint:
            raise check.fail(f"it was made on plant {memory.fingerprint}, this is {fingerprint}")
        return memory
