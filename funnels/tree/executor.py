"""The tree executor: tick the tree at `control.rate_hz`, let the plant advance one period after each tick.

    record missing demonstrations → restart the scene → build the tree → loop:
        tick the root · log every node's status · show it · stop if the root left RUNNING
        · advance the plant by 1/rate_hz
    → save the memories (the funnels, refined) → write the log and the report

Same seed, same file: same ticks, statuses and report (wall time aside). A SIGINT is turned into a
clean stop: the running leaves are terminated, the log and report are written, status INTERRUPTED.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import py_trees
from py_trees.common import Status

from funnels.deformation import ModelFileError
from funnels.demo import run_actuation_demo, target_from_demonstration
from funnels.files import ForeignFileError, atomic_write_text, npz_of_kind, refuse_foreign
from funnels.geometry import turn_figures_deg
from funnels.images import annotate, kept_frames, save_gif
from funnels.memory import KIND as MEMORY_KIND
from funnels.memory import FunnelMemory
from funnels.plant import PlantFault
from funnels.task import Rig
from funnels.tree.build import TreeBuilder, funnel_skill, ordered_nodes, skills_the_tree_uses
from funnels.tree.leaves import Execution, FunnelLeaf
from funnels.tree.loader import Sequence
from funnels.tree.rig import build_rig, select_dims
from funnels.tree.schema import ActuationDemo, FunnelSpec
from funnels.tree.status import LOG_FORMAT, NodeState, coloured, tick_view
from funnels.verdict import judge

RECORD_SIZE = (480, 360)  # `--record` frames, pixels


@dataclass
class RunOptions:
    seed: int = 0
    log: Path | None = None
    report: Path | None = None
    live: bool = False
    fresh: bool = False  # ignore stored memories (and their targets)
    frozen: bool = False  # never write memories
    record: Path | None = None  # GIF of the run
    cache_dir: Path | None = None
    echo: Callable[[str], None] = field(default=lambda line: print(line, flush=True))
    should_stop: Callable[[], bool] = lambda: False
    defer_interrupts: Callable[[], contextlib.AbstractContextManager[None]] = contextlib.nullcontext  # Sigint.deferring
    on_view: Callable[[int, str], None] | None = None  # receives the tree exactly as the live view draws it
    # called as each funnel finishes, before the plant moves on: (skill name, its controller, the rig); the
    # estimators experiment probes a reference J there (and rewinds the plant, so the run goes on unchanged)
    on_funnel_exit: Callable[[str, Any, Rig], None] | None = None
    on_record: Callable[[dict[str, Any]], None] | None = None  # every log record as it is written (`--serve`)


def memory_provenance(path: Path, memory: FunnelMemory | None) -> dict[str, Any]:
    """Where a funnel's memory came from: the report says which funnel a run started from."""
    if memory is None:
        return {"path": str(path), "loaded": False, "tuples": 0, "sha256": None}
    return {"path": str(path), "loaded": True, "tuples": len(memory),
            "sha256": hashlib.sha256(path.read_bytes()).hexdigest()}


def demonstration_record(spec: FunnelSpec, scene: Any, grasp: dict[str, float]) -> str:
    """What the operator demonstrates for a skill, in which scene, from which grasp (the actuation the scene forms
    and holds through the demonstration), as JSON with its keys sorted: stored with the skill's target."""
    scene_fields = scene.model_dump(mode="json") if hasattr(scene, "model_dump") else dict(scene)
    demo = spec.demo.model_dump(mode="json") if spec.demo is not None else None
    return json.dumps({"demo": demo, "scene": scene_fields, "grasp": {k: round(v, 6) for k, v in grasp.items()}},
                      sort_keys=True)


def _changed(old: dict[str, Any], new: dict[str, Any]) -> str:
    """The fields two parts of a record differ in, as `field old → new`."""
    return "; ".join(f"{key} {old.get(key)} → {new.get(key)}" for key in sorted(set(old) | set(new))
                     if old.get(key) != new.get(key))


def _stored_demonstration(name: str, memory: FunnelMemory, record: str, options: RunOptions) -> bool:
    """Whether the stored target may be used for this run's demonstration; says why when it may not, or may only so.

    The target is the last Δs of the operator's demonstration. Another demonstration (a push of 0.5 N
    instead of 1 N, a shift over 1 cm instead of 1.5) is another target: it is recorded again, and the
    stored Jacobians are kept, since they describe the plant, not the demonstration. So is the same scene
    formed with another grasp (the hand's pinch changed since: a stored clamp target whose start Δs lay 0.036
    from the pinch's made the clamp run out of Jacobians). Another scene (a cube of another width, another
    palm inclination) keeps the target: that is how a funnel generalises.
    """
    stored = memory.demonstrations.get(name)
    if stored is None:
        options.echo(f"the target of {name} was stored without the demonstration it came from (a memory written "
                     "by an older version): it is used as it is; run with --fresh if the demonstration changed")
        return True
    old, new = json.loads(stored), json.loads(record)
    if old["demo"] != new["demo"]:
        changed = _changed(old["demo"], new["demo"])
        options.echo(f"the demonstration of {name} changed since its target was stored ({changed}): "
                     f"recording it again; the {len(memory)} stored Jacobians are kept")
        return False
    if old["scene"] == new["scene"] and "grasp" in old and old["grasp"] != new["grasp"]:
        changed = _changed(old["grasp"], new["grasp"])
        options.echo(f"the scene forms another grasp than the one {name}'s target was demonstrated from ({changed}): "
                     f"recording it again; the {len(memory)} stored Jacobians are kept")
        return False
    if old["scene"] != new["scene"]:
        changed = _changed(old["scene"], new["scene"])
        options.echo(f"the target of {name} was demonstrated in another scene ({changed}): "
                     "used as it is, as a learnt funnel generalises; --fresh records it in this scene")
    return True


def refuse_foreign_memory(sequence: Sequence, name: str) -> None:
    """ForeignFileError if skill `name`'s memory path holds a file that is not a funnel memory: `--fresh`
    ignores stored memories, and a file that is not one is the user's, never replaced."""
    refuse_foreign(sequence.memory_path(name), npz_of_kind(MEMORY_KIND), "funnel memory",
                   f"point skills.{name}.memory in {sequence.path} elsewhere")


def prepare_memories(sequence: Sequence, rig: Rig, options: RunOptions, only: set[str] | None = None,
                     provenance: dict[str, dict[str, Any]] | None = None) -> tuple[dict[str, FunnelMemory], list[str]]:
    """Each funnel's memory (loaded, or new), with a target; records missing demonstrations.

    `only` limits it to those skills (`funnels demo` records one); `provenance` receives where each
    memory came from.
    """
    memories: dict[str, FunnelMemory] = {}
    by_path: dict[Path, FunnelMemory] = {}
    provenance_by_path: dict[Path, dict[str, Any]] = {}
    recorded: list[str] = []
    plant = rig.plant
    for name, spec in sequence.skills.items():
        if not isinstance(spec, FunnelSpec) or spec.target_from is not None or (only is not None and name not in only):
            continue
        path = sequence.memory_path(name)
        refuse_foreign_memory(sequence, name)
        shared = path in by_path  # skills that name one memory file share one funnel (a chain of waypoints)
        memory = by_path.get(path)
        if not shared and path.exists() and not options.fresh:
            memory = FunnelMemory.load(path, tuple(plant.sensors), tuple(plant.actuators), rig.fingerprint)
        elif not shared and options.frozen and not options.fresh:  # asked to use a memory, and none is there
            options.echo(f"no memory for {name} at {path} (a skill's memory is relative to the sequence file): "
                         "it learns from an empty memory, and --frozen keeps none of it")
        if provenance is not None:  # a shared memory has the provenance of the skill that loaded it
            provenance[name] = dict(provenance_by_path[path]) if shared else memory_provenance(path, memory)
            provenance_by_path.setdefault(path, provenance[name])
        wants_change = any(isinstance(s, FunnelSpec) and s.target_mode == "change" and (s.target_from or n) == name
                           for n, s in sequence.skills.items())  # itself, or a funnel sharing its target
        held = plant.actuation()  # the grasp the scene formed, held through a demonstration
        record = demonstration_record(spec, sequence.head.scene, dict(zip(plant.actuators, held.tolist(), strict=True)))
        needs_demo = spec.target is None and (memory is None or name not in memory.targets
                                              or (wants_change and name not in memory.demo_starts)
                                              or not _stored_demonstration(name, memory, record, options))
        readings: list[np.ndarray] = []
        ended_at = held  # the actuation at the demonstration's end: held, unless the operator drove it
        if needs_demo:
            assert spec.demo is not None
            options.echo(f"recording the demonstration of {name} ({_describe(spec.demo)})")
            start = rig.deformation.state(plant.read(), held)
            try:
                if isinstance(spec.demo, ActuationDemo):  # any plant: the operator drives its actuators
                    run = run_actuation_demo(plant, spec.demo.lead_in, spec.demo.drive, sequence.head.control.rate_hz)
                    start = rig.deformation.state(run.start_reading, run.start_actuation)
                    readings, ended_at = run.readings, run.end_actuation
                elif rig.demonstrate is None:
                    raise ValueError(f"skills.{name}.demo: the {sequence.task.name} task has no operator to move "
                                     "the object; demonstrate by actuation (drive)")
                else:
                    readings = rig.demonstrate(spec.demo)
            except PlantFault as fault:
                field = f" (skills.{name}.demo.{fault.demo_field})" if fault.demo_field else ""
                raise PlantFault(f"during the demonstration of {name}: {fault.reason}{field}") from fault
            recorded.append(name)
            rig.restart()
        if memory is None:  # a new funnel: its normaliser from the calibration and its demonstration
            normaliser, fallback = rig.normaliser_for(readings)
            memory = FunnelMemory(tuple(plant.sensors), tuple(plant.actuators), normaliser,
                                  fingerprint=rig.fingerprint,
                                  normaliser_fallback=[s for s, f in zip(plant.sensors, fallback, strict=True) if f])
        if needs_demo:
            memory.demo_starts[name] = start
            memory.targets[name] = target_from_demonstration(readings, ended_at, rig.deformation.free)
            memory.demonstrations[name] = record
        if provenance is not None:  # the sensors whose range is nominal, and what the target was demonstrated with
            stored = memory.demonstrations.get(name)
            provenance[name].update(normaliser_nominal_fallback=list(memory.normaliser_fallback),
                                    demonstrated_with=json.loads(stored) if stored else None)
        if spec.key_dims:  # the sensors its stored Jacobians are found by
            memory.key_by(select_dims(tuple(plant.sensors), spec.key_dims))
        memories[name] = by_path[path] = memory
    for name, spec in sequence.skills.items():  # funnels that share another's target share its memory
        if isinstance(spec, FunnelSpec) and spec.target_from in memories:
            memories[name] = memories[spec.target_from]
    return memories, recorded


def _describe(demo: Any) -> str:
    if isinstance(demo, ActuationDemo):
        seconds = sum(step.over_s + step.hold_s for step in demo.drive)
        driven = sorted({name for step in demo.drive for name in step.set})
        lead = f" after a lead-in of {len(demo.lead_in)} step(s)" if demo.lead_in else ""
        return f"drive {', '.join(driven)} over {seconds:g} s{lead}"
    if demo.translate_m:
        return f"translate {demo.translate_m * 100:g} cm along {demo.axis} over {demo.over_s:g} s"
    if demo.rotate_deg:
        return f"rotate {demo.rotate_deg:g}° about {demo.axis} over {demo.over_s:g} s"
    return f"push {demo.push_n:g} N along {demo.axis} over {demo.over_s:g} s"


class _LogWriter:
    """JSON Lines, one record a line, kept in memory and written atomically when the run ends: a run
    stopped by anything (a second Ctrl-C included) leaves the previous log or none, never half a one."""

    def __init__(self, path: Path | None, on_record: Callable[[dict[str, Any]], None] | None = None):
        self._path = path
        self._on_record = on_record
        self._lines: list[str] = []

    def write(self, record: dict[str, Any]) -> None:
        if self._path is not None:
            self._lines.append(json.dumps(record, separators=(",", ":")) + "\n")
        if self._on_record is not None:  # `run --serve`: the live page follows the log as it is written
            self._on_record(record)

    def close(self) -> None:
        if self._path is not None:
            atomic_write_text(self._path, "".join(self._lines))


def run_sequence(sequence: Sequence, options: RunOptions, rig: Rig | None = None) -> dict[str, Any]:
    """Runs the sequence to its end; returns the report (also written where options say)."""
    py_trees.blackboard.Blackboard.clear()
    wall_start = time.perf_counter()
    own_rig = rig is None
    try:
        rig = rig or build_rig(sequence, options.seed, options.cache_dir, show_progress=options.live)
    except (ModelFileError, ForeignFileError):
        raise  # bad input (a crafted calibration, a file of the user's in the cache): exit 2, nothing written
    except (Exception, KeyboardInterrupt) as error:  # a plant fault (the grasp did not hold), Ctrl-C, or a bug
        return _failed_before_the_tree(sequence, options, wall_start, *_stopped_by(
            error, "plant fault while forming the scene", "while forming the scene (calibration included)"))
    try:
        return _run(sequence, options, rig, wall_start)
    finally:
        if own_rig:
            rig.close()


def _stopped_by(error: BaseException, plant_fault: str, stage: str) -> tuple[str, str]:
    """(reason, status) of a run that `error` stopped before its first tick, at `stage`."""
    if isinstance(error, PlantFault):
        return f"{plant_fault}: {error.reason}", "FAILURE"
    if isinstance(error, KeyboardInterrupt):
        return f"interrupted (SIGINT) {stage}", "INTERRUPTED"
    return f"{stage}: {type(error).__name__}: {error}", "ERROR"


def _failed_before_the_tree(sequence: Sequence, options: RunOptions, wall_start: float,
                            reason: str, status: str = "FAILURE") -> dict[str, Any]:
    """FAILURE (or ERROR, INTERRUPTED) with its reason, a log and a report as every run leaves them,
    but no tick run."""
    report = {"sequence": sequence.name, "status": status, "reason": reason, "seed": options.seed, "ticks": 0,
              "sim_time_s": 0.0, "wall_time_s": round(time.perf_counter() - wall_start, 2),
              "demonstrations_recorded": [], "overrides": sequence.overrides, "skills": []}
    if sequence.head.expect is not None:
        report["verdict"] = judge(report, sequence.head.expect)
    log = _LogWriter(options.log, options.on_record)
    log.write({"record": "tree", "format": LOG_FORMAT, "sequence": sequence.name, "seed": options.seed, "nodes": []})
    log.write({"record": "end", "status": status, "reason": reason, "ticks": 0, "summary": log_summary(report)})
    log.close()
    if options.report is not None:
        atomic_write_text(options.report, json.dumps(report, indent=2) + "\n")
    options.echo(reason)
    return report


def _run(sequence: Sequence, options: RunOptions, rig: Rig, wall_start: float) -> dict[str, Any]:
    control = sequence.head.control
    provenance: dict[str, dict[str, Any]] = {}
    try:
        memories, recorded = prepare_memories(sequence, rig, options, only=skills_the_tree_uses(sequence),
                                              provenance=provenance)
    except (ModelFileError, ForeignFileError):
        raise  # bad input (a crafted memory, a file of the user's): exit 2, nothing written
    except (Exception, KeyboardInterrupt) as error:
        return _failed_before_the_tree(sequence, options, wall_start, *_stopped_by(
            error, "plant fault", "while preparing the memories (demonstrations included); nothing stored"))
    skills = {name: funnel_skill(name, spec, sequence, memories[name].targets.get(spec.target_from or name),
                                 memories[name].demo_starts.get(spec.target_from or name))
              for name, spec in sequence.skills.items() if isinstance(spec, FunnelSpec) and name in memories}
    builder = TreeBuilder(sequence, rig, memories, skills)
    root = builder.build()
    ordered = ordered_nodes(root, builder.nodes)
    tree_record = [{"id": i.id, "name": i.name, "kind": i.kind, "depth": i.depth} for i, _ in ordered]
    log = _LogWriter(options.log, options.on_record)
    funnels = {name: {"actuators": list(spec.actuators), "threshold": spec.threshold}
               for name, spec in sequence.skills.items() if isinstance(spec, FunnelSpec)}
    log.write({"record": "tree", "format": LOG_FORMAT, "sequence": sequence.name, "seed": options.seed,
               "nodes": tree_record,
               "actuators": list(rig.plant.actuators), "funnels": funnels})  # what `funnels plot` labels
    period = 1.0 / control.rate_hz
    view = _View(options, tree_record)
    recorder = _TickRecorder(builder, ordered, rig, log, view, period, options.record is not None,
                             options.on_funnel_exit)
    tree = py_trees.trees.BehaviourTree(root)
    tree.add_pre_tick_handler(recorder.before)  # the leaves' clock
    tree.add_post_tick_handler(recorder.after)  # the log, the task's observer, the live view, the frames
    status, reason, tick, kept = "RUNNING", "", 0, True
    try:
        with options.defer_interrupts():  # the first Ctrl-C is read before the next tick
            for tick in range(1, control.max_ticks + 1):
                if options.should_stop():
                    root.stop(Status.INVALID)
                    status, reason, tick = "INTERRUPTED", "interrupted (SIGINT)", tick - 1
                    break
                tree.tick()
                if root.status != Status.RUNNING:
                    status = root.status.value
                    reason = root.feedback_message or _last_reason(builder)
                    break
                try:
                    rig.plant.advance(period)
                except PlantFault as fault:
                    root.stop(Status.INVALID)
                    status, reason = "FAILURE", f"plant fault: {fault.reason}"
                    _mark_running(builder, reason)
                    break
            else:
                root.stop(Status.INVALID)
                status, reason = "FAILURE", f"tick limit {control.max_ticks} reached"
    except Exception as error:  # a bug, or a plant that broke in a way it did not report: the run still
        status, reason, kept = "ERROR", f"{type(error).__name__}: {error}", False  # leaves its log and report
        with contextlib.suppress(Exception):
            root.stop(Status.INVALID)
        _mark_running(builder, reason, "ERROR")
    except KeyboardInterrupt:  # a second Ctrl-C (or one nobody deferred): at once, mid-tick, so a
        # funnel may be half-updated and its memory is not kept
        status, reason, kept = "INTERRUPTED", "interrupted (SIGINT) mid-tick: no memory kept", False
        with contextlib.suppress(Exception):
            root.stop(Status.INVALID)
    finally:
        view.close()
    view.finish(status, reason)
    if status == "INTERRUPTED":
        _mark_running(builder, "interrupted (SIGINT)", "INTERRUPTED")
    if not options.frozen and kept:  # a funnel learnt in a broken run is not kept
        saved: set[Path] = set()
        for name, memory in memories.items():
            path = sequence.memory_path(name)  # a memory shared by several skills is saved once
            if not sequence.skills[name].target_from and path not in saved:
                memory.save(path)
                saved.add(path)
    report = _report(sequence, options, status, reason, tick, tick * period, wall_start, builder, recorded,
                     provenance)
    if rig.summary is not None:
        report.update(rig.summary())
    if sequence.head.expect is not None:  # judged by the object, as the file asks
        report["verdict"] = judge(report, sequence.head.expect)
    end: dict[str, Any] = {"record": "end", "status": status, "reason": reason, "ticks": tick,
                           "summary": log_summary(report)}
    if options.record is not None and recorder.frames:
        save_gif(kept_frames(recorder.frames), options.record, fps=10)
        end["frames"] = {"gif": str(options.record), "ticks": kept_frames(recorder.frame_ticks)}
    log.write(end)
    log.close()
    if options.report is not None:
        atomic_write_text(options.report, json.dumps(report, indent=2) + "\n")
    return report


def log_summary(report: dict[str, Any]) -> dict[str, Any]:
    """What the log's end record keeps of the report, so that a log replays alone (`funnels view`): the
    object's motion, each skill's outcome and Jacobians, and the verdict by the object."""
    keep = ("name", "kind", "status", "reason", "ticks", "jacobians_probed", "jacobians_reused",
            "jacobians_updated", "final_error", "threshold", "object_delta", "contacts_after_n")
    summary: dict[str, Any] = {"sim_time_s": report["sim_time_s"],
                               "skills": [{k: s[k] for k in keep if k in s} for s in report["skills"]]}
    for key in ("verdict", "object_max_drop_m"):
        if key in report:
            summary[key] = report[key]
    return summary


def _caption(record: dict[str, Any], running: list[str]) -> str:
    """A recorded frame's overlay: the tick, the active skill and, for a funnel, its error against
    its threshold."""
    caption = f"tick {record['tick']}  t {record['time_s']:.1f} s"
    if "active" in record:
        return caption + f"   {record['active']}   error {record['error']:.3f} / {record['threshold']:g}"
    return caption + (f"   {', '.join(running)}" if running else "")


def _mark_running(builder: TreeBuilder, reason: str, status: str = "FAILURE") -> None:
    for leaf in builder.leaves:
        for run in leaf.executions:
            if run.status in ("RUNNING", "INTERRUPTED"):
                run.status, run.reason = status, reason


def _last_reason(builder: TreeBuilder) -> str:
    runs = [r for leaf in builder.leaves for r in leaf.executions if r.reason]
    return runs[-1].reason if runs else ""


def _tick_record(tick: int, time_s: float, states: dict[str, NodeState], builder: TreeBuilder, rig: Rig,
                 seen_events: dict[int, int]) -> dict[str, Any]:
    active = next((leaf for leaf in builder.leaves if isinstance(leaf, FunnelLeaf)
                   and leaf.status == Status.RUNNING), None)
    events = []
    for leaf in builder.leaves:
        if isinstance(leaf, FunnelLeaf) and leaf.controller is not None:
            c = leaf.controller
            start = seen_events.get(id(c), 0)
            events += [{"skill": leaf.name, "kind": e.kind, "jacobian": e.jacobian, "detail": e.detail}
                       for e in c.events[start:] if e.kind != "step"]
            seen_events[id(c)] = len(c.events)
    record: dict[str, Any] = {
        "record": "tick", "tick": tick, "time_s": round(time_s, 6),
        "nodes": [{"id": k, "status": v.status, "message": v.message} for k, v in states.items()],
        "actuation": [round(float(x), 6) for x in rig.plant.actuation()],
        "events": events,
    }
    if rig.measure is not None:
        record["measure"] = rig.measure()
    if active is not None and active.controller is not None:
        c = active.controller
        record.update(active=active.name, **_funnel_state(active, c.current_error()))
    # a funnel that finished on this tick: its exit, where the paper's Fig. 5 lines end, with the error it
    # stopped at (in a sequence the next skill may already be the active one on the same tick)
    exits = [{"skill": leaf.name, "status": leaf.executions[-1].status,
              **_funnel_state(leaf, leaf.controller.error_vector)}
             for leaf in builder.leaves if isinstance(leaf, FunnelLeaf) and leaf.controller is not None
             and leaf.executions and leaf.executions[-1].end_tick == tick
             and leaf.controller.error_vector is not None]
    if exits:
        record["exits"] = exits
    return record


def _funnel_state(leaf: FunnelLeaf, error: np.ndarray) -> dict[str, Any]:
    """A funnel's error (its last tick's), Δs and target on its target dimensions (normalised), given an
    error vector."""
    c = leaf.controller
    assert c is not None
    dims, target_n = leaf.skill.target_dims, c.target_normalised
    return {"error": round(c.error, 6), "threshold": leaf.skill.threshold, "jacobians": c.jacobians_used,
            "deformation": {d: round(float(v), 6) for d, v in zip(dims, error + target_n, strict=True)},
            "target": {d: round(float(v), 6) for d, v in zip(dims, target_n, strict=True)}}


def _delta(run: Execution) -> dict[str, Any] | None:
    if run.start_pose is None or run.end_pose is None:
        return None
    (p0, r0), (p1, r1) = run.start_pose, run.end_pose
    turn = r1 * r0.inv()  # type: ignore[attr-defined]
    yaw, tilt = turn_figures_deg(r0, r1)  # type: ignore[arg-type]
    return {"translation_m": [round(float(v), 5) for v in p1 - p0],
            "rotation_deg": [round(float(v), 3) for v in turn.as_rotvec(degrees=True)],
            "yaw_deg": round(yaw, 2), "tilt_deg": round(tilt, 2)}


def _report(sequence: Sequence, options: RunOptions, status: str, reason: str, ticks: int, sim_time_s: float,
            wall_start: float, builder: TreeBuilder, recorded: list[str],
            provenance: dict[str, dict[str, Any]]) -> dict[str, Any]:
    period = 1.0 / sequence.head.control.rate_hz
    runs = sorted((r for leaf in builder.leaves for r in leaf.executions), key=lambda r: r.start_tick)
    skills = []
    for run in runs:
        entry: dict[str, Any] = {"name": run.name, "kind": run.kind, "status": run.status, "reason": run.reason,
                                 "ticks": run.ticks}
        if run.kind == "funnel":
            spec = sequence.skills[run.name]
            entry.update(jacobians_probed=run.jacobians_probed, jacobians_reused=run.jacobians_reused,
                         jacobians_updated=run.jacobians_updated, probe_time_s=round(run.probe_ticks * period, 3),
                         final_error=None if run.final_error is None else round(run.final_error, 6),
                         threshold=run.threshold, memory=provenance.get(spec.target_from or run.name))
        delta = _delta(run)
        if delta is not None:
            entry["object_delta"] = delta
        if run.contacts_after is not None:
            entry["contacts_after_n"] = run.contacts_after  # what touches the object as the skill ends
        skills.append(entry)
    return {"sequence": sequence.name, "status": status, "reason": reason, "seed": options.seed, "ticks": ticks,
            "sim_time_s": round(sim_time_s, 3), "wall_time_s": round(time.perf_counter() - wall_start, 2),
            "demonstrations_recorded": recorded, "overrides": sequence.overrides, "skills": skills}


class _TickRecorder:
    """The tree's tick handlers (py_trees' pre- and post-tick handlers): before a tick, the leaves' clock; after
    it, the tick's record (statuses, actuation, events, the active funnel and any that exited) to the log, the
    task's observer, the live view and, when recording, a frame with its caption."""

    def __init__(self, builder: TreeBuilder, ordered: list[tuple[Any, Any]], rig: Rig, log: _LogWriter,
                 view: _View, period: float, recording: bool,
                 on_funnel_exit: Callable[[str, Any, Rig], None] | None = None):
        self.builder, self.ordered, self.rig, self.log, self.view = builder, ordered, rig, log, view
        self.period, self.recording, self.on_funnel_exit = period, recording, on_funnel_exit
        self.names_by_id = {info.id: info.name for info, _ in ordered}
        self.seen_events: dict[int, int] = {}
        self.frames: list[np.ndarray] = []
        self.frame_ticks: list[int] = []

    def before(self, tree: py_trees.trees.BehaviourTree) -> None:
        self.rig.clock = tree.count + 1  # the tree counts the ticks it has finished

    def after(self, tree: py_trees.trees.BehaviourTree) -> None:
        builder, rig, tick = self.builder, self.rig, tree.count + 1
        states = {info.id: NodeState(b.status.value, b.feedback_message) for info, b in self.ordered}
        record = _tick_record(tick, tick * self.period, states, builder, rig, self.seen_events)
        self.log.write(record)
        if self.on_funnel_exit is not None:
            exited = {e["skill"] for e in record.get("exits", ())}
            for leaf in builder.leaves:
                if isinstance(leaf, FunnelLeaf) and leaf.name in exited:
                    self.on_funnel_exit(leaf.name, leaf.controller, rig)
        if rig.observe is not None:
            rig.observe(record, frozenset(self.names_by_id[k] for k, v in states.items() if v.status == "RUNNING"))
        self.view.show(tick, states, builder, record)
        if self.recording and rig.frame is not None:
            running = [leaf.name for leaf in builder.leaves if leaf.status == Status.RUNNING]
            self.frames.append(annotate(rig.frame(*RECORD_SIZE), _caption(record, running)))
            self.frame_ticks.append(tick)


class _View:
    """Live tree (rich) on a terminal, plain progress lines elsewhere."""

    def __init__(self, options: RunOptions, nodes: list[dict[str, Any]]):
        self.nodes = nodes
        self.echo = options.echo
        self.on_view = options.on_view
        self.live = None
        self._last: dict[str, str] = {}
        if options.live and sys.stdout.isatty():
            from rich.live import Live

            self.live = Live(refresh_per_second=8, transient=False)
            self.live.start()

    def show(self, tick: int, states: dict[str, NodeState], builder: TreeBuilder, record: dict[str, Any]) -> None:
        view = tick_view(tick, self.nodes, states, record)
        if self.on_view is not None:
            self.on_view(tick, view)
        if self.live is not None:
            self.live.update(coloured(view))
            return
        for leaf in builder.leaves:
            info = builder.nodes[id(leaf)]
            state = states[info.id]
            changed = self._last.get(info.id) != state.status
            if (changed and state.status != "INVALID") or (state.status == "RUNNING" and tick % 25 == 0):
                self.echo(f"tick {tick:5d}  {leaf.name:<16} {state.status:<8} {state.message}")
            self._last[info.id] = state.status

    def close(self) -> None:
        if self.live is not None:
            self.live.stop()

    def finish(self, status: str, reason: str) -> None:
        """The run's end, and why: a plant fault or a tick limit shows here, not only in the report."""
        self.echo(f"run ended: {status} — {reason}")
