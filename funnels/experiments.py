"""The paper's generalisation experiments (Sec. V-E, Fig. 5): object size, palm inclination, disabled actuators.

A skill is first learnt in the base scene (the file as written, with a fresh memory); every variation
then starts from a copy of that memory, probes new Jacobians when it makes no progress and stops
after `max_jacobians`, as in the paper. Variations never write the memory back, so each result
depends only on the variation, and the CSV is the same for any number of worker processes.
The robustness sweep runs a whole sequence from seeded, perturbed cube starts instead.
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import random
import signal
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any, TypeVar

from funnels.calibration import default_cache_dir
from funnels.cluster import JobError, map_on_ray
from funnels.files import (
    SOFTWARE,
    Recogniser,
    atomic_write,
    atomic_write_text,
    npz_of_kind,
    picture_of_ours,
    refuse_foreign,
    starts_with,
)
from funnels.memory import KIND as MEMORY_KIND
from funnels.task import Sweep
from funnels.tree.executor import RunOptions, run_sequence
from funnels.tree.loader import load_sequence
from funnels.tree.rig import select_dims
from funnels.tree.schema import FunnelSpec
from funnels.verdict import judged_by_the_object

EXPERIMENTS = ("object-size", "inclination", "disabled")  # a task's sweeps, by name, and disabled actuators
T = TypeVar("T")


@dataclass(frozen=True)
class Variation:
    label: str
    overrides: tuple[str, ...]


def the_funnel(file: Path, overrides: tuple[str, ...] = ()) -> tuple[str, FunnelSpec]:
    sequence = load_sequence(file, overrides)
    funnels = [(n, s) for n, s in sequence.skills.items() if isinstance(s, FunnelSpec)]
    if len(funnels) != 1:
        raise ValueError(f"{file}: an experiment needs a sequence with exactly one funnel skill, found {len(funnels)}")
    return funnels[0]


def variations(name: str, file: Path, overrides: tuple[str, ...] = ()) -> list[Variation]:
    """The experiment's variations of the file's scene: every set of 1–3 of the funnel's actuators disabled, or
    the grid the file's task declares for `name` (`funnels.task.Sweep`)."""
    if name not in EXPERIMENTS:
        raise ValueError(f"unknown experiment {name!r}: choose one of {', '.join(EXPERIMENTS)}")
    if name == "disabled":
        _, spec = the_funnel(file, overrides)
        out = []
        for k in (1, 2, 3):
            for combo in itertools.combinations(spec.actuators, k):
                out.append(Variation(" + ".join(combo), (f"scene.disabled_actuators=[{', '.join(combo)}]",)))
        return out
    sweep = _sweep(name, file, overrides)
    return [Variation(sweep.label_of(v), (f"scene.{sweep.field}={v}",)) for v in sweep.values]


def _sweep(name: str, file: Path, overrides: tuple[str, ...]) -> Sweep:
    task = load_sequence(file, overrides).task
    if name not in task.sweeps:
        raise ValueError(f"the {task.name} task has no {name} experiment (it has: "
                         f"{', '.join(task.sweeps) or 'none'}, and disabled)")
    return task.sweeps[name]


def varied_field(name: str, file: Path, overrides: tuple[str, ...] = ()) -> str:
    """The scene field the experiment sets (a `--set` must leave it alone)."""
    return "scene.disabled_actuators" if name == "disabled" else f"scene.{_sweep(name, file, overrides).field}"


def plotted_dim(sequence: Any, spec: FunnelSpec) -> str:
    """The Δs dimension the experiment's plot draws: the task's choice, else the funnel's first target dimension."""
    dim = sequence.task.plotted_dim
    return dim if dim is not None and dim in sequence.names.sensors else select_dims(sequence.names.sensors,
                                                                                      spec.target_dims)[0]


def chosen(varied: list[Variation], only: tuple[str, ...]) -> list[Variation]:
    """The variations `--only` names (all when it names none), in the experiment's order.

    A name is a label as the table prints it ("2.8 cm", "270°", "thumb.tip + little.distal") or the
    label without its unit ("2.8", "270").
    """
    if not only:
        return varied
    names = {v.label: v for v in varied} | {v.label.removesuffix(" cm").removesuffix("°"): v for v in varied}
    unknown = [name for name in only if name.strip() not in names]
    if unknown:
        raise ValueError(f"--only {unknown[0]!r} is not one of its variations: {', '.join(v.label for v in varied)}")
    wanted = {names[name.strip()].label for name in only}
    return [v for v in varied if v.label in wanted]


def _run(file: Path, overrides: tuple[str, ...], seed: int, cache_dir: Path | None, memory: Path,
         frozen: bool) -> dict[str, Any]:
    """One run in this process; returns its row and the plotted dimension's trace."""
    name, _ = the_funnel(file, overrides)
    sequence = load_sequence(file, [*overrides, f"skills.{name}.memory={memory}"])
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "run.jsonl"
        report = _run_sequence(sequence, RunOptions(seed=seed, cache_dir=cache_dir, frozen=frozen, log=log,
                                                   echo=lambda line: None))
        records = [json.loads(line) for line in log.read_text().splitlines()]
    dim = plotted_dim(sequence, sequence.skills[name])
    ticks = [state for r in records if r["record"] == "tick"  # while it ran, and the tick it exited on
             for state in [*(e for e in r.get("exits", ()) if e["skill"] == name),
                           *([r] if r.get("active") == name and "error" in r else [])]]
    trace = [r["deformation"].get(dim) for r in ticks]
    target = ticks[0]["target"].get(dim) if ticks else None
    skill = next((s for s in report["skills"] if s["name"] == name), {})
    delta = skill.get("object_delta", {}).get("translation_m", [float("nan")] * 3)
    controller_status = skill.get("status", report["status"])
    status, reason = judged_by_the_object(controller_status, skill.get("reason", report["reason"]),
                                          skill.get("object_delta"), sequence.skills[name].demo)
    moved, _ = judged_by_the_object("SUCCESS", "", skill.get("object_delta"), sequence.skills[name].demo)
    return {
        "status": status, "controller_status": controller_status, "reason": reason, "seed": seed,
        "cube_moved": moved == "SUCCESS" and skill.get("object_delta") is not None,  # as demonstrated, whatever
        # the controller said
        "tilt_deg": skill.get("object_delta", {}).get("tilt_deg", float("nan")),
        "jacobians": skill.get("jacobians_probed", 0) + skill.get("jacobians_reused", 0),
        "jacobians_probed": skill.get("jacobians_probed", 0), "iterations": skill.get("ticks", 0),
        "sim_time_s": report["sim_time_s"], "dx_m": delta[0], "dy_m": delta[1], "dz_m": delta[2],
        "final_error": skill.get("final_error"), "threshold": skill.get("threshold"),
        "trace": trace, "target": target, "plotted_dim": dim,
    }


def _error_row(error: JobError, seed: int) -> dict[str, Any]:
    """The row of a variation whose job failed twice on the cluster: ERROR and why, no figures."""
    nan = float("nan")
    return {"status": "ERROR", "controller_status": "ERROR", "reason": error.reason, "seed": seed,
            "tilt_deg": nan, "jacobians": 0, "jacobians_probed": 0, "iterations": 0, "sim_time_s": nan,
            "dx_m": nan, "dy_m": nan, "dz_m": nan, "final_error": None, "threshold": None, "trace": [],
            "target": None, "cube_moved": False}


def _run_sequence(sequence: Any, options: RunOptions) -> dict[str, Any]:
    """run_sequence, but a Ctrl-C (which the executor turns into an INTERRUPTED report) stops the
    whole experiment instead of going on to the next variation."""
    report = run_sequence(sequence, options)
    if report["status"] == "INTERRUPTED":
        raise KeyboardInterrupt
    return report


def map_jobs(worker: Callable[[Any], T], jobs: list[Any], workers: int,
             progress: Callable[[int, int], None] | None = None, cluster: str | None = None,
             shipped: tuple[Path | str | None, ...] = ()) -> list[T | JobError]:
    """`worker` over `jobs`, in order, in this process, in `workers` spawned ones, or as Ray tasks at
    `cluster` (funnels/cluster.py; `shipped` are the files the jobs name that the nodes need): the
    same results. Only on Ray is a job that failed twice a JobError; here it raises.

    The workers ignore SIGINT: a Ctrl-C reaches the parent, which terminates them and re-raises, so
    the command ends at once with no stray processes and no half-written outputs.
    """
    if cluster is not None:
        return map_on_ray(worker, jobs, cluster, shipped, progress, cpus=workers)
    workers = min(workers, len(jobs))  # more would only start idle processes, each importing the simulator
    if workers <= 1:
        results: list[T] = []
        for k, job in enumerate(jobs):
            results.append(worker(job))
            if progress:
                progress(k + 1, len(jobs))
        return results
    pool = None
    try:
        with _sigint_blocked():  # the workers start with Ctrl-C held back, so none dies of it while importing
            pool = get_context("spawn").Pool(workers, initializer=_ignore_sigint)
        results = []
        for k, result in enumerate(pool.imap(worker, jobs)):
            results.append(result)
            if progress:
                progress(k + 1, len(jobs))
        pool.close()
    except BaseException:
        if pool is not None:
            pool.terminate()
        raise
    finally:
        if pool is not None:
            pool.join()
    return results


@contextmanager
def _sigint_blocked() -> Iterator[None]:
    """SIGINT blocked in this thread while the pool spawns its workers; the workers inherit the mask.

    A Ctrl-C that arrives meanwhile stays pending: the parent takes it as soon as the pool exists (and
    terminates it), while each worker discards it once it ignores SIGINT. Without this, a worker still
    importing when the terminal's SIGINT reached the process group would die of it while the pool was
    starting (the likelier of two causes of a hang seen once in a test run; not reproduced since).
    """
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})  # a pending Ctrl-C is discarded now


def _worker(job: tuple[str, tuple[str, ...], int, str | None, str]) -> dict[str, Any]:
    file, overrides, seed, cache, memory = job
    return _run(Path(file), overrides, seed, Path(cache) if cache else None, Path(memory), frozen=True)


def check_overrides(name: str, file: Path, overrides: tuple[str, ...]) -> None:
    """A `--set` may change anything but the field the experiment varies (it would be overwritten)."""
    field = varied_field(name, file, overrides)
    for override in overrides:
        if override.split("=", 1)[0].strip() == field:
            raise ValueError(f"--set {override}: the {name} experiment sets {field} itself")


def run_experiment(name: str, file: Path, out: Path, workers: int, seed: int = 0, cache_dir: Path | None = None,
                   progress: Callable[[int, int], None] | None = None,
                   overrides: tuple[str, ...] = (), cluster: str | None = None,
                   only: tuple[str, ...] = ()) -> list[dict[str, Any]]:
    """Learns the skill in the base scene, then runs every variation (or those `only` names) from that memory.

    `overrides` (`--set`) change the file for the learning and for every variation alike; each
    variation's own field is applied after them. They may not set the field the experiment varies.
    """
    check_overrides(name, file, overrides)
    varied = chosen(variations(name, file, overrides), only)  # a bad name fails before anything runs
    check_outputs(name, out)  # a file of the user's in the way: refused before any work, nothing written
    out.mkdir(parents=True, exist_ok=True)
    memory = (out / "memory-learnt.npz").resolve()
    if memory.exists():  # ours (check_outputs): the learning run starts from an empty memory
        memory.unlink()
    cache_dir = cache_dir or default_cache_dir()  # named in every job, so a cluster can be sent it
    learnt = _run(file, overrides, seed, cache_dir, memory, frozen=False)
    jobs = [(str(file), (*overrides, *v.overrides), seed, str(cache_dir), str(memory)) for v in varied]
    results = map_jobs(_worker, jobs, workers, progress, cluster, shipped=(cache_dir, memory))
    rows = [{"variation": v.label, **(_error_row(r, seed) if isinstance(r, JobError) else r)}
            for v, r in zip(varied, results, strict=True)]
    write_outputs(name, out, rows, learnt)
    return rows


CSV_FIELDS = ("variation", "status", "controller_status", "jacobians", "jacobians_probed", "iterations",
              "sim_time_s", "dx_m", "dy_m", "dz_m", "tilt_deg", "final_error", "seed", "reason", "cube_moved")
ROBUSTNESS_FIELDS = ("seed", "offset_x_mm", "offset_y_mm", "yaw_deg", "run_status", "skill", "status",
                     "jacobians_probed", "jacobians_reused", "ticks", "dx_mm", "dy_mm", "dz_mm", "turn_deg",
                     "tilt_deg", "reason", "run_reason")
SLIDE_FIELDS = ("sequence", "object", "status", "distance_m", "target_n", "mean_n", "min_n", "max_n", "in_band",
                "contact_lost_ticks", "max_penetration_m")
SLIDE_OBJECTS = ("low", "mid", "tall")
ESTIMATOR_FIELDS = ("estimator", "variation", "seed", "skill", "status", "controller_status", "ticks", "probe_ticks",
                    "jacobians_probed", "jacobians_reused", "jacobians_updated", "dx_mm", "dy_mm", "dz_mm", "tilt_deg",
                    "jacobian_angle_deg", "reference_angle_deg", "reason")  # `funnels.estimators`


def _csv_of(fields: tuple[str, ...]) -> Recogniser:
    return starts_with(",".join(fields) + "\n")


def experiment_outputs(name: str, out: Path) -> list[tuple[Path, Recogniser, str]]:
    """Every file the experiment `name` writes in `out`, with how to tell it is ours and what it is."""
    memory = npz_of_kind(MEMORY_KIND)
    if name == "robustness":
        return [(out / "robustness.csv", _csv_of(ROBUSTNESS_FIELDS), "robustness CSV"),
                (out / "robustness.md", starts_with("**robustness**"), "robustness table")]
    if name == "estimators":
        return [(out / "estimators.csv", _csv_of(ESTIMATOR_FIELDS), "estimators CSV"),
                (out / "estimators.md", starts_with("**estimators**"), "estimators table"),
                (out / "estimators.png", picture_of_ours, "estimators plot")]
    if name == "table-sliding":
        return [(out / "table-sliding.csv", _csv_of(SLIDE_FIELDS), "table-sliding CSV"),
                (out / "table-sliding.png", picture_of_ours, "table-sliding plot"),
                *((out / f"memory-{k}-{obj}.npz", memory, "funnel memory") for k in (0, 1) for obj in SLIDE_OBJECTS)]
    return [(out / f"{name}.csv", _csv_of(CSV_FIELDS), f"{name} CSV"),
            (out / f"{name}.md", starts_with(f"**{name}**"), f"{name} table"),
            (out / f"{name}.png", picture_of_ours, f"{name} plot"),
            (out / "memory-learnt.npz", memory, "funnel memory")]


def csv_text(fields: tuple[str, ...], rows: list[dict[str, Any]]) -> str:
    """A sweep's rows as CSV, these fields in this order, floats to two decimals."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fields, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: (f"{row[k]:.2f}" if isinstance(row[k], float) else row[k]) for k in fields})
    return buffer.getvalue()


def check_outputs(name: str, out: Path) -> None:
    """Refuses (ForeignFileError) before any work if a file the experiment would write is not ours."""
    for path, ours, what in experiment_outputs(name, out):
        refuse_foreign(path, ours, what)


def _write(name: str, out: Path, filename: str, text: str) -> None:
    path, ours, what = next(o for o in experiment_outputs(name, out) if o[0].name == filename)
    atomic_write_text(path, text, ours, what)


def write_outputs(name: str, out: Path, rows: list[dict[str, Any]], learnt: dict[str, Any]) -> None:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, CSV_FIELDS, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: (f"{row[k]:.5f}" if isinstance(row[k], float) else row[k]) for k in CSV_FIELDS})
    _write(name, out, f"{name}.csv", buffer.getvalue())
    _write(name, out, f"{name}.md", summary_table(name, rows, learnt))
    plot(name, out / f"{name}.png", rows)


def summary_table(name: str, rows: list[dict[str, Any]], learnt: dict[str, Any]) -> str:
    ok = sum(r["status"] == "SUCCESS" for r in rows)
    said = sum(r["controller_status"] == "SUCCESS" for r in rows)
    false_successes = sum(r["controller_status"] == "SUCCESS" and not r.get("cube_moved") for r in rows)
    missed = sum(r["controller_status"] != "SUCCESS" and r.get("cube_moved") for r in rows)
    lines = [f"**{name}**: {ok}/{len(rows)} succeeded. Learning run: {learnt['status']}, "
             f"{learnt['jacobians_probed']} Jacobians probed, {learnt['iterations']} iterations, object "
             f"{_mm(learnt['dx_m'])} mm along x.", "",
             f"The controller said SUCCESS {said} times; {false_successes} of them false (the cube did not move as "
             f"demonstrated). It failed {missed} times with the cube moved as demonstrated.", "",
             "| variation | status (by the cube) | controller | Jacobians (probed) | iterations | sim s | "
             "cube Δx mm | tilt ° | note |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        note = "" if r["status"] == "SUCCESS" else r["reason"]
        tilt = "n/a" if r["tilt_deg"] != r["tilt_deg"] else f"{r['tilt_deg']:.0f}"
        lines.append(f"| {r['variation']} | {r['status']} | {r['controller_status']} | {r['jacobians']} "
                     f"({r['jacobians_probed']}) | {r['iterations']} | {r['sim_time_s']:.1f} | {_mm(r['dx_m'])} | "
                     f"{tilt} | {note} |")
    return "\n".join(lines) + "\n"


def _mm(metres: float) -> str:
    return "n/a" if metres != metres else f"{metres * 1000:+.1f}"  # NaN: the plant has no object


def plot(name: str, path: Path, rows: list[dict[str, Any]]) -> None:
    """Fig. 5 of the paper: the twist over iterations for each variation, target and threshold."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    crowded = len(rows) > 14  # the legend goes beside the plot (41 disabled sets would hide it)
    fig, ax = plt.subplots(figsize=(11.5 if crowded else 7.5, 4.8 if crowded else 4.2), dpi=140)
    colours = plt.cm.viridis([i / max(1, len(rows) - 1) for i in range(len(rows))])
    target = next((r["target"] for r in rows if r["target"] is not None), None)
    thresholds = [r["threshold"] for r in rows if r.get("threshold")]
    for row, colour in zip(rows, colours, strict=True):
        # with `target_mode: change` each variation's target is its own start plus the demonstrated
        # change: each trace is shifted by its target's offset, so every target is the red line
        offset = target - row["target"] if target is not None and row["target"] is not None else 0.0
        trace = [v + offset for v in row["trace"] if v is not None]
        style = "-" if row["status"] == "SUCCESS" else "--"
        label = row["variation"] if row["status"] == "SUCCESS" else f"{row['variation']} ✘ {row['status'].lower()}"
        ax.plot(range(len(trace)), trace, style, color=colour, lw=1.2, label=label)
    if target is not None:
        ax.axhline(target, color="red", lw=1.5, label="target")  # solid red, as in the paper's Fig. 5
        if thresholds:
            for sign in (-1, 1):
                ax.axhline(target + sign * thresholds[0], color="red", lw=1, ls=":",
                           label="success threshold" if sign > 0 else None)
    ax.set_xlabel("iteration (control ticks, 5 Hz)")
    dim = next((r["plotted_dim"] for r in rows if r.get("plotted_dim")), "Δs")
    ax.set_ylabel(f"{dim} Δs (normalised; each\nvariation shifted onto one target)")
    ax.set_title(f"shift: {name} (dashed, ✘: failed, judged by the cube)")
    if crowded:
        ax.legend(fontsize=5, ncol=2, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    else:
        ax.legend(fontsize=6, ncol=2, loc="best")
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", metadata={"Software": SOFTWARE})
    plt.close(fig)
    atomic_write(path, lambda f: f.write(buffer.getvalue()), picture_of_ours, "plot")


# ------------------------------------------------------------------------------------ robustness
START_OFFSET_M, START_YAW_DEG = 0.003, 5.0  # the cube's start perturbed by ±3 mm and ±5°


def start_perturbation(seed: int) -> tuple[float, float, float]:
    """The cube's start offset (x, y, m) and yaw (°) for one seed of the sweep: uniform, reproducible."""
    rng = random.Random(seed)
    return (rng.uniform(-START_OFFSET_M, START_OFFSET_M), rng.uniform(-START_OFFSET_M, START_OFFSET_M),
            rng.uniform(-START_YAW_DEG, START_YAW_DEG))


def start_overrides(sequence: Any, seed: int) -> list[str]:
    """The `--set`s that move the object's start by this seed's perturbation (`start_perturbation`), around the
    file's own start, with the seed's own jitter off: where the sequence's task says its start is."""
    start = sequence.task.start_fields
    if start is None:
        raise ValueError(f"the {sequence.task.name} task declares no start to perturb (Task.start_fields)")
    x, y, yaw = start_perturbation(seed)
    ox, oy, oz = getattr(sequence.head.scene, start.offset)
    return [f"scene.{start.offset}=[{ox + x}, {oy + y}, {oz}]", f"scene.{start.jitter}=0",
            f"scene.{start.yaw_deg}={getattr(sequence.head.scene, start.yaw_deg) + yaw}"]


def _robust_job(job: tuple[str, int, str | None, str, tuple[str, ...]]) -> list[dict[str, Any]]:
    """The whole sequence from one perturbed start, every funnel with a fresh memory of its own."""
    file, seed, cache, folder, overrides = job
    x, y, yaw = start_perturbation(seed)
    base = load_sequence(Path(file), overrides)
    memories = [f"skills.{n}.memory={Path(folder) / f'seed{seed}-{n}.npz'}" for n, spec in base.skills.items()
                if isinstance(spec, FunnelSpec) and spec.target_from is None]
    sequence = load_sequence(Path(file), [*overrides, *start_overrides(base, seed), *memories])
    report = _run_sequence(sequence, RunOptions(seed=seed, cache_dir=Path(cache) if cache else None, fresh=True,
                                               echo=lambda line: None))
    rows = []
    skills = report["skills"] or [{"name": "-", "status": report["status"], "reason": report["reason"]}]
    verdicts = [sequence.task.judge_skill(sequence, skill, report) for skill in skills]
    outcome = report.get("verdict", report)  # the file's expectations of the object, if it has any
    run_status, run_reason = outcome["status"], outcome["reason"]
    if run_status == "SUCCESS" and any(status != "SUCCESS" for status, _ in verdicts):
        run_status = "FAILURE"  # the controller's success, but the cube did not move as demonstrated
        run_reason = next(reason for status, reason in verdicts if status != "SUCCESS")
    for skill, (status, reason) in zip(skills, verdicts, strict=True):
        delta = skill.get("object_delta") or {}
        t = delta.get("translation_m", [float("nan")] * 3)
        rows.append({"seed": seed, "offset_x_mm": x * 1000, "offset_y_mm": y * 1000, "yaw_deg": yaw,
                     "run_status": run_status, "skill": skill["name"], "status": status,
                     "jacobians_probed": skill.get("jacobians_probed", ""),
                     "jacobians_reused": skill.get("jacobians_reused", ""),
                     "ticks": skill.get("ticks", ""), "dx_mm": t[0] * 1000, "dy_mm": t[1] * 1000, "dz_mm": t[2] * 1000,
                     "turn_deg": delta.get("yaw_deg", float("nan")), "tilt_deg": delta.get("tilt_deg", float("nan")),
                     "reason": reason, "run_reason": run_reason})
    return rows


def _robust_error_row(error: JobError, seed: int) -> dict[str, Any]:
    """The robustness row of a start whose job failed twice on the cluster: the start it was given
    (a seed's start is known without running it), ERROR and why, no figures."""
    nan = float("nan")
    x, y, yaw = start_perturbation(seed)
    return {"seed": seed, "offset_x_mm": x * 1000, "offset_y_mm": y * 1000, "yaw_deg": yaw, "run_status": "ERROR",
            "skill": "-",
            "status": "ERROR", "jacobians_probed": "", "jacobians_reused": "", "ticks": "", "dx_mm": nan, "dy_mm": nan,
            "dz_mm": nan, "turn_deg": nan, "tilt_deg": nan, "reason": error.reason, "run_reason": error.reason}


def run_robustness(file: Path, out: Path, seeds: int, workers: int, cache_dir: Path | None = None,
                   progress: Callable[[int, int], None] | None = None,
                   overrides: tuple[str, ...] = (), first_seed: int = 0,
                   cluster: str | None = None) -> list[dict[str, Any]]:
    """The robustness sweep: the sequence (with `overrides`) from `seeds` perturbed starts, seeds
    `first_seed` onwards (a held-out set is a later first seed); a CSV row per seed and skill, and a table."""
    check_outputs("robustness", out)
    out.mkdir(parents=True, exist_ok=True)
    cache_dir = cache_dir or default_cache_dir()
    with tempfile.TemporaryDirectory() as folder:
        jobs = [(str(file), k, str(cache_dir), folder, overrides) for k in range(first_seed, first_seed + seeds)]
        results = map_jobs(_robust_job, jobs, workers, progress, cluster, shipped=(cache_dir,))
    rows: list[dict[str, Any]] = []
    for job, result in zip(jobs, results, strict=True):
        rows += [_robust_error_row(result, job[1])] if isinstance(result, JobError) else result
    _write("robustness", out, "robustness.csv", csv_text(ROBUSTNESS_FIELDS, rows))
    _write("robustness", out, "robustness.md", robustness_table(rows, seeds, overrides))
    return rows


def runs_succeeded(rows: list[dict[str, Any]]) -> int:
    """How many seeds of a sweep succeeded whole (judged by the object, `Task.judge_skill`)."""
    return len({r["seed"] for r in rows if r["run_status"] == "SUCCESS"})


def robustness_table(rows: list[dict[str, Any]], seeds: int, overrides: tuple[str, ...] = ()) -> str:
    """Per skill: how many seeds it succeeded in, its Jacobians and ticks, how the cube moved."""
    runs_ok = runs_succeeded(rows)
    setting = f" with {', '.join(f'`{o}`' for o in overrides)}" if overrides else ""
    lines = [f"**robustness**{setting}: {runs_ok}/{seeds} runs succeeded (start ±{START_OFFSET_M * 1000:g} mm, "
             f"±{START_YAW_DEG:g}°).", "",
             "| skill | succeeded | Jacobians probed (min–max) | ticks (min–max) | cube Δx mm (min–max) "
             "| turn ° (min–max) |",
             "|---|---|---|---|---|---|"]
    for name in dict.fromkeys(r["skill"] for r in rows):
        mine = [r for r in rows if r["skill"] == name]
        ok = sum(r["status"] == "SUCCESS" for r in mine)
        lines.append(f"| {name} | {ok}/{len(mine)} | {_span(mine, 'jacobians_probed')} | {_span(mine, 'ticks')} | "
                     f"{_span(mine, 'dx_mm', '{:+.1f}')} | {_span(mine, 'turn_deg', '{:+.0f}')} |")
    return "\n".join(lines) + "\n"


def _span(rows: list[dict[str, Any]], key: str, fmt: str = "{:.0f}") -> str:
    values = [float(r[key]) for r in rows if r[key] != "" and r[key] == r[key]]  # skip blanks and NaN
    return f"{fmt.format(min(values))}–{fmt.format(max(values))}" if values else "n/a"


# ------------------------------------------------------------------------------------ table sliding

def _slide_job(job: tuple[str, str, int, str | None, str, bool, tuple[str, ...]]) -> dict[str, Any]:
    file, obj, seed, cache, memory, feedback, overrides = job
    sequence = load_sequence(Path(file), [*overrides, f"scene.object={obj}",
                                          *(f"skills.{n}.memory={memory}" for n, s in
                                            load_sequence(Path(file), overrides).skills.items()
                                            if isinstance(s, FunnelSpec) and s.target_from is None)])
    report = _run_sequence(sequence, RunOptions(seed=seed, cache_dir=Path(cache) if cache else None, frozen=True,
                                               echo=lambda line: None))
    probed = {s["name"]: s.get("jacobians_probed") for s in report["skills"]}
    return {"object": obj, "sequence": sequence.name, "feedback": feedback,
            "period_s": 1.0 / sequence.head.control.rate_hz, "status": report["status"], "reason": report["reason"],
            "slide": report.get("slide"), "press_jacobians_probed": probed.get("press"),
            "hold_jacobians_probed": probed.get("hold")}


def run_table_sliding(file: Path, baseline: Path, out: Path, workers: int, seed: int = 0,
                      cache_dir: Path | None = None, overrides: tuple[str, ...] = ()) -> list[dict[str, Any]]:
    """Each object with the feedback (FILE) and without (the baseline), a CSV and Fig. 7's force plot;
    `overrides` (`--set`, e.g. scene.hand=v5) change both files alike, but not the object, which it varies."""
    if any(o.split("=", 1)[0].strip() == "scene.object" for o in overrides):
        raise ValueError("--set scene.object: the experiment slides each object in turn; leave it out")
    check_outputs("table-sliding", out)
    out.mkdir(parents=True, exist_ok=True)
    jobs = [(str(f), obj, seed, str(cache_dir) if cache_dir else None, str((out / f"memory-{k}-{obj}.npz").resolve()),
             f == file, overrides) for k, f in enumerate((file, baseline)) for obj in SLIDE_OBJECTS]
    rows = map_jobs(_slide_job, jobs, workers)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(SLIDE_FIELDS)
    for r in rows:
        s = r["slide"] or {}
        f = s.get("force_n", {})
        in_band = bool(f) and f["min"] >= f["target"] - 1.0 and f["max"] <= f["target"] + 1.0
        writer.writerow([r["sequence"], r["object"], r["status"], s.get("distance_m"), f.get("target"), f.get("mean"),
                         f.get("min"), f.get("max"), in_band, s.get("contact_lost_ticks"), s.get("max_penetration_m")])
    _write("table-sliding", out, "table-sliding.csv", buffer.getvalue())
    _plot_slides(rows, out / "table-sliding.png")
    return rows


def _plot_slides(rows: list[dict[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(SLIDE_OBJECTS), figsize=(10, 3.4), dpi=110, sharey=True)
    heights = {"low": "3 cm", "mid": "5 cm", "tall": "8 cm"}
    for ax, obj in zip(axes, SLIDE_OBJECTS, strict=True):
        for r in (r for r in rows if r["object"] == obj and r["slide"]):
            s = r["slide"]
            t = [k * r["period_s"] for k in range(len(s["force_series_n"]))]
            feedback = r["feedback"]
            ax.plot(t, s["force_series_n"], "-" if feedback else "--", color="C0" if feedback else "C3",
                    label="deformation feedback" if feedback else "open loop (no feedback)")
            if feedback:
                target = s["force_n"]["target"]
                ax.axhline(target, color="k", lw=0.8)
                ax.axhspan(target - 1, target + 1, color="C0", alpha=0.08)
        ax.set_title(f"{obj} object ({heights[obj]})")
        ax.set_xlabel("time during the slide (s)")
    axes[0].set_ylabel("wrist normal force (N)")
    axes[0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", metadata={"Software": SOFTWARE})
    plt.close(fig)
    atomic_write(path, lambda f: f.write(buffer.getvalue()), picture_of_ours, "plot")
