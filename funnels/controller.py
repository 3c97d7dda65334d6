"""One funnel skill's feedback loop as a tick-driven state machine (Sec. IV and Fig. 4 of the paper).

Each `tick()` is one control period: it reads the plant, decides, commands the next actuation and
returns. The caller lets the plant advance; nothing here steps a simulation, so the same loop runs
on the simulator, an analytic plant or a real hand.

    entry check ─▶ choose Jacobian ─▶ (probe: explore, settle, return, settle) ─▶ step a ← a − α·Jᵀe ─▶ ...
                         ▲                                                             │ ‖e‖ did not fall
                         └── the nearest stored one within `reuse_radius`, else probe a new one

The paper's rule, with two guards: a stored Jacobian is reused only near where it was measured
(its (s, Δs) key within `reuse_radius`), and one that was reused and did not lower the error by
2 % is followed by a probe, not by another stored one. So a memory full of stale Jacobians costs one
wasted choice, not the whole budget. Every Jacobian probed or Broyden-updated is kept.

SUCCESS when ‖e‖ < threshold; FAILURE when the entry condition fails, after `max_jacobians`
Jacobians used in this execution without success, after `max_ticks`, on non-finite readings or
actuation, or on a plant fault, always with a reason.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from funnels.deformation import AnalyticFreeModel, FreeMotionModel, Normaliser
from funnels.jacobian import JacobianEstimator, ProbeRun, Settling, deformation_jacobian, estimator_for
from funnels.memory import FunnelMemory
from funnels.plant import Plant, PlantFault


class Status(Enum):
    RUNNING = "RUNNING"
    SUCCESS = "SUCCESS"
    FAILURE = "FAILURE"


@dataclass(frozen=True)
class FunnelSkill:
    """What a funnel skill names. `target` is raw Δs on `target_dims` (from a demonstration)."""

    name: str
    target_dims: tuple[str, ...]
    actuators: tuple[str, ...]
    target: np.ndarray
    threshold: float = 0.05  # on ‖e‖ in normalised units
    max_jacobians: int = 5
    max_ticks: int = 200
    probe_amplitude: float = 0.04
    max_step: float | None = None  # per actuator and tick; default: the probe amplitude
    track: bool = False  # keep regulating after reaching the target (RUNNING until stopped from outside)
    patience: int | None = None  # ticks without progress before another Jacobian; default 1, tracking 5
    broyden: bool = False  # refine the Jacobian after every step with Broyden's secant update (= estimator "broyden")
    estimator: str = "probe"  # "probe" (the paper's), "broyden", "rls" or "kalman": `funnels.jacobian.ESTIMATORS`
    target_is_change: bool = False  # `target` is a change of Δs, added to the Δs the controller starts from
    settling: Settling = field(default_factory=Settling)  # when a probe's readings count as settled
    reuse_radius: float = 0.5  # a stored Jacobian is reused only this near (normalised (s, Δs) key distance)
    step_rule: str = "transpose"  # "transpose" (the paper's), "columns" (column-scaled) or "damped" (least squares)
    damping: float = 0.1  # the damped rule's λ, as a fraction of J's largest singular value

    @property
    def ticks_without_progress(self) -> int:
        """A tracked target moves under the funnel's feet: one bad tick is no verdict on the Jacobian."""
        return self.patience or (5 if self.track else 1)


def buss_step(J: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Δa = −α·Jᵀe with Buss's α = ⟨e, JJᵀe⟩/⟨JJᵀe, JJᵀe⟩: the best step along the transpose direction."""
    g = J.T @ e
    Jg = J @ g
    denominator = float(Jg @ Jg)
    if denominator <= 1e-300:
        return np.zeros(J.shape[1])
    return -(float(e @ Jg) / denominator) * g


def column_scaled_step(J: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Buss's transpose step on J with every column scaled to unit length, scaled back: each actuator moves by
    how well it points along the error, not by how strongly it acts. With the plain transpose step an actuator
    with a column three times another's takes nine times its share (Δa_j ∝ ‖J_j‖²): on the spin the thumb's
    swing took nearly all of it and the side chambers, weak but the ones that turn the cube, stayed put."""
    norms = np.linalg.norm(J, axis=0)
    scale = np.where(norms > 1e-12, 1.0 / np.maximum(norms, 1e-12), 0.0)
    return scale * buss_step(J * scale, e)


def damped_least_squares_step(J: np.ndarray, e: np.ndarray, damping: float) -> np.ndarray:
    """Δa = −Jᵀ(JJᵀ + λ²I)⁻¹e with λ = damping·σ_max(J) (Wampler; Nakamura and Hanafusa): the Gauss-Newton step,
    kept short where J is near singular. Unlike the transpose step it corrects every error dimension at once."""
    sigma = float(np.linalg.norm(J, 2)) if J.size else 0.0
    if sigma <= 1e-300:
        return np.zeros(J.shape[1])
    lam = damping * sigma
    return -J.T @ np.linalg.solve(J @ J.T + lam**2 * np.eye(J.shape[0]), e)


STEP_RULES = ("transpose", "columns", "damped")


def step_for(rule: str, J: np.ndarray, e: np.ndarray, damping: float) -> np.ndarray:
    """The actuation change a step rule takes on Jacobian J for error e (both normalised)."""
    if rule == "transpose":
        return buss_step(J, e)
    if rule == "columns":
        return column_scaled_step(J, e)
    if rule == "damped":
        return damped_least_squares_step(J, e, damping)
    raise ValueError(f"step rule must be one of {', '.join(STEP_RULES)}, not {rule!r}")


MEANINGFUL_GAIN = 0.02  # a reused Jacobian "lowered the error" only if by at least 2 % (not by rounding)
# A tick makes progress only if it takes the error 0.5 % below where the last progress left it. Compared
# tick to tick, an error that circles a plateau (down, down, up: a limit cycle of the steps and the
# plant's answer) is "falling" two ticks in three and never runs out of patience: the 5.5 cm shift held
# one for 770 ticks at error 0.0197 against 0.018 until the run's tick limit (docs/experiments.md).
PROGRESS_GAIN = 0.005


def limit_step(da: np.ndarray, max_step: float) -> np.ndarray:
    """Scales the whole step so no actuator moves more than `max_step`: it keeps the direction of
    Jᵀe that Buss's α was computed for (clipping each component would turn it)."""
    largest = float(np.max(np.abs(da))) if da.size else 0.0
    return da * (max_step / largest) if largest > max_step else da


@dataclass
class Deformation:
    """Δs and its normalisation for one plant: the free-motion model and the normaliser."""

    free: FreeMotionModel | AnalyticFreeModel
    normaliser: Normaliser

    def state(self, s: np.ndarray, a: np.ndarray) -> np.ndarray:
        return self.free.deformation(s, a)


@dataclass
class Event:
    """Something a log should show: a probe started or ended, a Jacobian was reused, a step."""

    tick: int
    kind: str  # "probe", "probed", "reused", "updated" (an online estimator refined J), "switch", "step"
    jacobian: int | None = None
    detail: str = ""


@dataclass
class FunnelController:
    """Runs one skill on one plant. Create one per execution of the skill; `memory` outlives it."""

    plant: Plant
    skill: FunnelSkill
    deformation: Deformation
    memory: FunnelMemory
    entry: Callable[[], str | None] = lambda: None  # returns a reason when the entry condition fails

    status: Status = field(default=Status.RUNNING, init=False)
    reason: str = field(default="", init=False)
    ticks: int = field(default=0, init=False)
    error: float = field(default=float("nan"), init=False)
    error_vector: np.ndarray | None = field(default=None, init=False)  # e of the last tick, whose norm is `error`
    jacobians_probed: int = field(default=0, init=False)
    jacobians_reused: int = field(default=0, init=False)
    jacobians_updated: int = field(default=0, init=False)  # Broyden updates stored back
    probe_ticks: int = field(default=0, init=False)
    events: list[Event] = field(default_factory=list, init=False)
    errors: list[float] = field(default_factory=list, init=False)
    last_actuation: np.ndarray | None = field(default=None, init=False)  # as its last tick read it

    def __post_init__(self) -> None:
        sensors, actuators = tuple(self.plant.sensors), tuple(self.plant.actuators)
        if len(self.skill.target) != len(self.skill.target_dims):
            raise ValueError(f"skill {self.skill.name}: target has {len(self.skill.target)} values "
                             f"for {len(self.skill.target_dims)} target dimensions")
        self._dims = np.array([sensors.index(d) for d in self.skill.target_dims])
        self._cols = [actuators.index(a) for a in self.skill.actuators]
        target = np.asarray(self.skill.target, float)
        if self.skill.target_is_change:  # the demonstration's change, from wherever this execution starts
            target = target + self.deformation.state(self.plant.read(), self.plant.actuation())[self._dims]
        self._target_n = target / self.deformation.normaliser.span[self._dims]
        self._max_step = self.skill.max_step or abs(self.skill.probe_amplitude)
        self._phase = "entry"
        self._J: np.ndarray | None = None
        self._jacobian_id: int | None = None
        self._tried: set[int] = set()
        self._used = 0
        self._progress_mark: float | None = None  # the error at the last progress; None: judge afresh
        self._probe: ProbeRun | None = None
        self._stalled = 0
        self._last_step: tuple[np.ndarray, np.ndarray] | None = None
        self._reused_current = False
        self._error_at_choice = float("inf")
        self._best_error = float("inf")
        self._estimator: JacobianEstimator | None = None  # refines the present J after each step, if the skill asks

    # ------------------------------------------------------------------ public
    @property
    def jacobian(self) -> np.ndarray | None:
        """The Jacobian the funnel steps on now (raw units, sensors × all actuators), refined or not; None
        before its first."""
        return None if self._J is None else self._J.copy()

    @property
    def jacobians_used(self) -> int:
        return self._used

    def tick(self) -> Status:
        """One control period. Never blocks, never advances the plant."""
        if self.status is not Status.RUNNING:
            return self.status
        try:
            self._tick()
        except PlantFault as fault:
            self.fail(f"plant fault: {fault.reason}")
        return self.status

    def fail(self, reason: str) -> None:
        self.status, self.reason = Status.FAILURE, reason

    @property
    def target_normalised(self) -> np.ndarray:
        """The target on the skill's dimensions, in normalised units (what ‖e‖ is measured in)."""
        return self._target_n.copy()

    def current_error(self) -> np.ndarray:
        s, a = self.plant.read(), self.plant.actuation()
        ds = self.deformation.state(s, a)
        return self.deformation.normaliser.difference(ds)[self._dims] - self._target_n

    # ------------------------------------------------------------------ the machine
    def _tick(self) -> None:
        self.ticks += 1
        s, a = self.plant.read(), self.plant.actuation()
        self.last_actuation = a
        if not (np.all(np.isfinite(s)) and np.all(np.isfinite(a))):
            self.fail(f"non-finite {'readings' if not np.all(np.isfinite(s)) else 'actuation'} from the plant")
            return
        ds = self.deformation.state(s, a)
        e = self.deformation.normaliser.difference(ds)[self._dims] - self._target_n
        self.error, self.error_vector = float(np.linalg.norm(e)), e
        self.errors.append(self.error)
        self._best_error = min(self._best_error, self.error)
        if self._phase == "entry":
            reason = self.entry()
            if reason:
                self.fail(f"entry condition failed: {reason}")
                return
            self._phase = "choose"
        if self._phase == "choose":
            if self._done(e):
                return
            self._choose_jacobian(s, ds, a)
            return
        if self._phase == "probe":
            assert self._probe is not None
            command = self._probe.tick(s, a)
            self.probe_ticks += 1
            if not self._probe.done:
                self.plant.command(command)
                return
            self._finish_probe(s, ds, a)
        self._refine(s, ds, a)
        if self._done(e):
            return
        if self.ticks >= self.skill.max_ticks and not self.skill.track:
            self.fail(f"out of ticks ({self.skill.max_ticks}) at error {self.error:.3f}")
            return
        if self._progress_mark is not None:
            if self._progressed():
                self._progress_mark, self._stalled = self.error, 0
            else:
                self._stalled += 1
        if self._stalled >= self.skill.ticks_without_progress:
            self.events.append(Event(self.ticks, "switch", self._jacobian_id, f"error {self.error:.4f} did not fall"))
            self._choose_jacobian(s, ds, a)  # steps at once with a stored one, or starts a probe
            return
        self._step(a, ds, e)

    def _progressed(self) -> bool:
        """A reaching skill's target stands still: progress is an error PROGRESS_GAIN below the last
        progress. A tracked target moves under the funnel's feet, so there any fall since the last step
        is progress (the error rises with the target and falls with the correction)."""
        assert self._progress_mark is not None
        if self.skill.track:
            return self.error < self._progress_mark
        return self.error <= (1.0 - PROGRESS_GAIN) * self._progress_mark

    def _done(self, e: np.ndarray) -> bool:
        if self.error < self.skill.threshold and self.skill.track:
            self._progress_mark = None  # on target: hold, and judge progress afresh when it drifts
            self._stalled = 0
            return True
        if self.error < self.skill.threshold:
            self.status = Status.SUCCESS
            self.reason = (f"error {self.error:.4f} < {self.skill.threshold} after {self.ticks} ticks, "
                           f"{self._used} Jacobian(s) ({self.jacobians_probed} probed)")
            return True
        return False

    def _stored_candidate(self, s: np.ndarray, ds: np.ndarray) -> int | None:
        """The nearest stored Jacobian not yet tried, if it was measured near here; None: probe.

        After a reused Jacobian that never lowered the error by MEANINGFUL_GAIN below where it was
        chosen, probe: the memory's nearest answer was wrong here, and the next nearest (often a
        Broyden update of the same one) is no better.
        """
        if self._reused_current and self._best_error > (1.0 - MEANINGFUL_GAIN) * self._error_at_choice:
            return None
        found = self.memory.nearest(s, ds, exclude=self._tried)
        if found is None or self.memory.distance(found, s, ds) > self.skill.reuse_radius:
            return None
        return found

    def _choose_jacobian(self, s: np.ndarray, ds: np.ndarray, a: np.ndarray) -> None:
        """The nearest stored Jacobian within reach, else a new probe; the budget counts this execution's."""
        if self._used >= self.skill.max_jacobians:
            self.fail(f"no progress after {self._used} Jacobians (error {self.error:.4f}, "
                      f"threshold {self.skill.threshold})")
            return
        self._used += 1
        self._progress_mark = None
        self._stalled = 0
        found = self._stored_candidate(s, ds)
        self._error_at_choice, self._best_error = self.error, self.error
        self._reused_current = found is not None
        if found is not None:
            self._tried.add(found)
            self._jacobian_id, self._J = found, self.memory.J[found]
            self._estimator = estimator_for(self._estimator_name)
            self.jacobians_reused += 1
            self.events.append(Event(self.ticks, "reused", found,
                                     f"key distance {self.memory.distance(found, s, ds):.3f}"))
            self._phase = "step"
            self._step(a, ds, self.deformation.normaliser.difference(ds)[self._dims] - self._target_n)
            return
        self._probe = ProbeRun(a, self._cols, self.skill.probe_amplitude, self.deformation.normaliser.span,
                               self.skill.settling)
        detail = f"{len(self._cols)} actuators ±{abs(self.skill.probe_amplitude)}"
        self.events.append(Event(self.ticks, "probe", None, detail))
        self._phase = "probe"
        self.plant.command(self._probe.tick(s, a))
        self.probe_ticks += 1

    def _finish_probe(self, s: np.ndarray, ds: np.ndarray, a: np.ndarray) -> None:
        assert self._probe is not None
        probe = self._probe
        J = deformation_jacobian(probe.ds_da, self.deformation.free.jacobian(probe.base), probe.columns,
                                 probe.moved, len(self.plant.actuators))
        if not np.all(np.isfinite(J)):
            self.fail("the probe gave a non-finite Jacobian; nothing stored")
            return
        self._jacobian_id = self.memory.add(s, ds, J, self.skill.name)
        self._tried.add(self._jacobian_id)
        self._J = J
        self._estimator = estimator_for(self._estimator_name)
        self.jacobians_probed += 1
        self.events.append(Event(self.ticks, "probed", self._jacobian_id))
        self._phase = "step"
        self._progress_mark = None

    @property
    def _estimator_name(self) -> str:
        return "broyden" if self.skill.broyden and self.skill.estimator == "probe" else self.skill.estimator

    def _refine(self, s: np.ndarray, ds: np.ndarray, a: np.ndarray) -> None:
        """An online estimator (Broyden, RLS, Kalman): the step just taken says how Δs really answered; fold
        that into J (raw units), and keep the updated J in the memory at the state it now describes (the paper
        keeps every computed or updated Jacobian). A new Jacobian (probed or reused) starts a new estimator."""
        if self._estimator is None or self._last_step is None or self._J is None:
            return
        a_before, ds_before = self._last_step
        self._last_step = None
        updated = self._estimator.update(self._J, a - a_before, ds - ds_before)
        if updated is self._J or not np.all(np.isfinite(updated)):
            return
        self._J = updated
        self._jacobian_id = self.memory.add(s, ds, updated, self.skill.name)
        self._tried.add(self._jacobian_id)
        self.jacobians_updated += 1
        self.events.append(Event(self.ticks, "updated", self._jacobian_id, self._estimator_name))

    def _step(self, a: np.ndarray, ds: np.ndarray, e: np.ndarray) -> None:
        """a ← a − α·Jᵀe on the skill's actuators; (a, Δs) are this tick's, already read."""
        assert self._J is not None
        if self._estimator is not None:
            self._last_step = (a.copy(), ds.copy())
        J = self.deformation.normaliser.difference(self._J)[np.ix_(self._dims, self._cols)]
        da = limit_step(step_for(self.skill.step_rule, J, e, self.skill.damping), self._max_step)
        if not np.all(np.isfinite(da)):
            self.fail("non-finite step from the Jacobian; nothing commanded")
            return
        new = a.copy()
        new[self._cols] = np.clip(a[self._cols] + da, 0.0, 1.0)
        self.plant.command(new)
        if self._progress_mark is None or self.skill.track:
            self._progress_mark = self.error
        self.events.append(Event(self.ticks, "step", self._jacobian_id, f"|da|={np.abs(da).max():.4f}"))


def probe_jacobian(plant: Plant, deformation: Deformation, columns: list[int], amplitude: float,
                   settling: Settling, period_s: float, base: np.ndarray | None = None) -> np.ndarray:
    """A Deformation Jacobian probed from the plant's present state exactly as a funnel probes one: explore and
    return on `columns` from `base` (default: the present actuation), each reading taken once settled, the free
    model's ∂f/∂a taken off. It advances the plant: a caller that wants the state back snapshots it first (the
    estimators experiment's reference J, at a funnel's exit)."""
    base = plant.actuation() if base is None else np.asarray(base, float)
    probe = ProbeRun(base, list(columns), amplitude, deformation.normaliser.span, settling)
    command = probe.tick(plant.read(), plant.actuation())
    while not probe.done:
        plant.command(command)
        plant.advance(period_s)
        command = probe.tick(plant.read(), plant.actuation())
    return deformation_jacobian(probe.ds_da, deformation.free.jacobian(probe.base), probe.columns, probe.moved,
                                len(plant.actuators))
