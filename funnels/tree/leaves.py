"""Behaviour-tree leaves: a funnel, an open-loop trajectory, conditions; and a tick-counted timeout.

They follow py_trees' lifecycle: `initialise` runs when a leaf is ticked while not RUNNING,
`update` runs on every tick and never blocks, `terminate(new_status)` runs when the leaf stops
(finished, or pre-empted by its parent) and never sets a status. One tick is one control period;
the executor advances the plant after each tick, never a leaf.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import py_trees
from py_trees.common import Status

from funnels.controller import Deformation, FunnelController, FunnelSkill
from funnels.controller import Status as ControllerStatus
from funnels.demo import step_plan
from funnels.memory import FunnelMemory
from funnels.task import Rig
from funnels.tree.schema import ConditionSpec, Entry, OpenLoopSpec


@dataclass
class Execution:
    """What one run of a leaf did, for the report."""

    name: str
    kind: str
    start_tick: int = 0
    end_tick: int | None = None  # the tick it finished on
    status: str = "RUNNING"
    reason: str = ""
    ticks: int = 0
    jacobians_probed: int = 0
    jacobians_reused: int = 0
    jacobians_updated: int = 0
    probe_ticks: int = 0
    final_error: float | None = None
    threshold: float | None = None
    ended: bool = False
    start_pose: tuple[np.ndarray, object] | None = field(default=None, repr=False)
    end_pose: tuple[np.ndarray, object] | None = field(default=None, repr=False)
    contacts_after: dict[str, float] | None = None  # true contact forces (N) when it ended, in simulation


class RigLeaf(py_trees.behaviour.Behaviour):
    """A leaf acting on a rig; keeps the record of each of its executions."""

    kind = "leaf"

    def __init__(self, name: str, rig: Rig):
        super().__init__(name)
        self.rig = rig
        self.executions: list[Execution] = []

    def _begin(self, **fields: object) -> Execution:
        run = Execution(self.name, self.kind, self.rig.clock, **fields)  # type: ignore[arg-type]
        run.start_pose = self.rig.object_pose() if self.rig.object_pose else None
        self.executions.append(run)
        return run

    def _end(self, new_status: Status) -> None:
        """Closes the present execution once: a later stop of the whole tree must not move its end."""
        if not self.executions or self.executions[-1].ended:
            return
        run = self.executions[-1]
        run.ended, run.end_tick = True, self.rig.clock
        run.end_pose = self.rig.object_pose() if self.rig.object_pose else None
        if self.rig.true_contacts:
            run.contacts_after = {k: round(v, 3) for k, v in sorted(self.rig.true_contacts().items())}
        if run.status == "RUNNING":
            run.status = "INTERRUPTED" if new_status == Status.INVALID else new_status.value
            run.reason = run.reason or ("stopped by its parent" if new_status == Status.INVALID else "")


class FunnelLeaf(RigLeaf):
    """Runs one funnel skill: a fresh controller each time it starts, the same memory always."""

    kind = "funnel"

    def __init__(self, name: str, rig: Rig, skill: FunnelSkill, memory: FunnelMemory, entry: Entry,
                 contact_threshold: float):
        super().__init__(name, rig)
        self.skill, self.memory, self.entry, self.contact_threshold = skill, memory, entry, contact_threshold
        self.controller: FunnelController | None = None

    def _entry_failure(self) -> str | None:
        missing = [f for f in self.entry.contact if f not in self.rig.touching(self.contact_threshold)]
        if missing:
            return f"no contact on {', '.join(missing)}"
        if self.entry.max_error is not None and self.controller is not None:
            error = float(np.linalg.norm(self.controller.current_error()))
            if error > self.entry.max_error:
                return f"error {error:.3f} outside the funnel's entry radius {self.entry.max_error}"
        return None

    def initialise(self) -> None:
        """Checks nothing yet: the entry condition is the controller's first tick."""
        deformation = Deformation(self.rig.deformation.free, self.memory.normaliser)  # the funnel's own units
        self.controller = FunnelController(self.rig.plant, self.skill, deformation, self.memory,
                                           entry=self._entry_failure)
        self._begin(threshold=self.skill.threshold)

    def update(self) -> Status:
        assert self.controller is not None
        c = self.controller
        result = c.tick()
        run = self.executions[-1]
        run.ticks, run.final_error = c.ticks, c.error
        run.jacobians_probed, run.jacobians_reused = c.jacobians_probed, c.jacobians_reused
        run.jacobians_updated, run.probe_ticks = c.jacobians_updated, c.probe_ticks
        if result is ControllerStatus.RUNNING:
            self.feedback_message = (f"error {c.error:.4f} / {self.skill.threshold} · "
                                     f"J {c.jacobians_used}/{self.skill.max_jacobians}")
            return Status.RUNNING
        run.status, run.reason = result.value, c.reason
        self.feedback_message = c.reason
        return Status.SUCCESS if result is ControllerStatus.SUCCESS else Status.FAILURE

    def terminate(self, new_status: Status) -> None:
        """Holds the actuation where it is: the hand keeps the object as the funnel left it."""
        self._end(new_status)


class OpenLoopLeaf(RigLeaf):
    """Set-points reached by linear ramps over `over_s`, then held for `hold_s`; SUCCESS at the end."""

    kind = "open_loop"

    def __init__(self, name: str, rig: Rig, spec: OpenLoopSpec, rate_hz: float):
        super().__init__(name, rig)
        self.spec, self.rate_hz = spec, rate_hz
        self._plan: list[np.ndarray] = []
        self._columns: list[int] = []

    def initialise(self) -> None:
        """Plans the ramps of its own actuators only: in a parallel, others move the rest."""
        self._columns, self._plan = step_plan(self.rig.plant.actuators, self.rig.plant.actuation(), self.spec.steps,
                                              self.rate_hz)
        self._begin()

    def update(self) -> Status:
        run = self.executions[-1]
        if run.ticks >= len(self._plan):
            run.status, run.reason = "SUCCESS", f"trajectory done after {run.ticks} ticks"
            self.feedback_message = run.reason
            return Status.SUCCESS
        command = self.rig.plant.actuation()
        command[self._columns] = self._plan[run.ticks]
        self.rig.plant.command(command)
        run.ticks += 1
        self.feedback_message = f"step {run.ticks}/{len(self._plan)}"
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        self._end(new_status)


class ConditionLeaf(RigLeaf):
    """SUCCESS or FAILURE at once: contact on fingers, no contact, or a funnel's error under a bound."""

    kind = "condition"

    def __init__(self, name: str, rig: Rig, spec: ConditionSpec, contact_threshold: float,
                 skills: dict[str, FunnelSkill]):
        super().__init__(name, rig)
        self.spec, self.contact_threshold, self.skills = spec, contact_threshold, skills

    def update(self) -> Status:
        ok, reason = self._evaluate()
        self.feedback_message = reason
        run = self._begin(ticks=1)
        run.status, run.reason = ("SUCCESS" if ok else "FAILURE"), reason
        return Status.SUCCESS if ok else Status.FAILURE

    def _evaluate(self) -> tuple[bool, str]:
        spec = self.spec
        if spec.contact is not None:
            touching = self.rig.touching(self.contact_threshold)
            missing = [f for f in spec.contact if f not in touching]
            return (not missing, "contact on " + ", ".join(spec.contact) if not missing
                    else "no contact on " + ", ".join(missing))
        if spec.no_contact is not None:
            touching = self.rig.touching(self.contact_threshold)
            present = [f for f in spec.no_contact if f in touching]
            return (not present, "no contact on " + ", ".join(spec.no_contact) if not present
                    else "contact on " + ", ".join(present))
        assert spec.error_below is not None
        skill = self.skills[spec.error_below.skill]
        rows = [tuple(self.rig.plant.sensors).index(d) for d in skill.target_dims]
        e = self.rig.deformation_n()[rows] - skill.target / self.rig.deformation.normaliser.span[rows]
        error = float(np.linalg.norm(e))
        bound = spec.error_below.bound
        return error < bound, f"{skill.name} error {error:.4f} {'<' if error < bound else '>='} {bound}"


class TickTimeout(py_trees.decorators.Decorator):
    """FAILURE when the child is still RUNNING after `ticks` ticks (counted, so runs are reproducible)."""

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, ticks: int):
        super().__init__(name=name, child=child)
        self.limit = ticks
        self.count = 0

    def initialise(self) -> None:
        self.count = 0

    def update(self) -> Status:
        self.count += 1
        if self.decorated.status == Status.RUNNING and self.count >= self.limit:
            self.feedback_message = f"timeout after {self.limit} ticks"
            return Status.FAILURE
        self.feedback_message = f"tick {self.count}/{self.limit}"
        return self.decorated.status
