"""`funnels experiment estimators FILE`: the Jacobian estimators compared on the same skill, judged by the object.

Every funnel of the file is run with each estimator of `funnels.jacobian.ESTIMATORS` (the paper's probes, and
probes refined online by Broyden, recursive least squares or a Kalman filter), from `seeds` starts (perturbed
as the robustness sweep perturbs them, where the task says how), each from an empty memory. Per run and funnel
it records what the object did, the plant interactions (control periods, and of them those spent probing), the
Jacobians probed and refined, and the angle between the Jacobian the funnel ended on and two references at its
exit: the true one where the task knows it (an analytic plant's), and one probed there with the paper's method
where the plant can be snapshot and rewound (a simulator's: the run then goes on unchanged).
"""

from __future__ import annotations

import io
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from funnels.controller import FunnelController, probe_jacobian
from funnels.experiments import (
    ESTIMATOR_FIELDS,
    START_OFFSET_M,
    Variation,
    _run_sequence,
    _write,
    check_outputs,
    check_overrides,
    chosen,
    csv_text,
    map_jobs,
    start_overrides,
    variations,
)
from funnels.files import SOFTWARE, atomic_write, picture_of_ours
from funnels.jacobian import ESTIMATORS, angle_deg
from funnels.task import Rig
from funnels.tree.executor import RunOptions
from funnels.tree.loader import load_sequence
from funnels.tree.schema import FunnelSpec


def _job(job: tuple[str, str, int, str | None, str, tuple[str, ...], str]) -> list[dict[str, Any]]:
    file, estimator, seed, cache, folder, overrides, variation = job
    base = load_sequence(Path(file), overrides)
    funnels = [n for n, s in base.skills.items() if isinstance(s, FunnelSpec)]
    own = [n for n in funnels if base.skills[n].target_from is None]  # the others share their source's memory
    tag = "".join(c if c.isalnum() else "_" for c in variation)
    memory = {n: Path(folder) / f"{estimator}-{seed}-{tag}-{n}.npz" for n in own}
    settings = [f"skills.{n}.{key}" for n in funnels for key in (f"jacobian={estimator}", "broyden=false")]
    moved = start_overrides(base, seed) if seed and base.task.start_fields else []  # seed 0: the file's own start
    sequence = load_sequence(Path(file), [*overrides, *moved, *settings,
                                          *(f"skills.{n}.memory={memory[n]}" for n in own)])
    period = 1.0 / sequence.head.control.rate_hz
    exits = ExitJacobians(sequence, period)
    report = _run_sequence(sequence, RunOptions(seed=seed, cache_dir=Path(cache) if cache else None, fresh=True,
                                               echo=lambda line: None, on_funnel_exit=exits))
    rows = []
    for skill in (s for s in report["skills"] if s["name"] in funnels):
        status, reason = sequence.task.judge_skill(sequence, skill, report)
        delta = skill.get("object_delta") or {}
        t = delta.get("translation_m", [float("nan")] * 3)
        angles = exits.angles.get(skill["name"], {})
        rows.append({"estimator": estimator, "variation": variation, "seed": seed, "skill": skill["name"],
                     "status": status,
                     "controller_status": skill["status"], "ticks": skill["ticks"],
                     "probe_ticks": round(skill.get("probe_time_s", 0.0) / period),
                     "jacobians_probed": skill.get("jacobians_probed", 0),
                     "jacobians_reused": skill.get("jacobians_reused", 0),
                     "jacobians_updated": skill.get("jacobians_updated", 0),
                     "dx_mm": t[0] * 1000, "dy_mm": t[1] * 1000, "dz_mm": t[2] * 1000,
                     "tilt_deg": delta.get("tilt_deg", float("nan")),
                     "jacobian_angle_deg": angles.get("true", float("nan")),
                     "reference_angle_deg": angles.get("reference", float("nan")),
                     "reason": reason})
    return rows


class ExitJacobians:
    """At each funnel's exit, the Jacobian it was stepping on against two references, on its target dimensions
    and actuators: the plant's true J where the task knows it (an analytic plant's), and a J probed there and
    then with the paper's explore-and-return, the funnel's own amplitude and settling, where the rig can
    snapshot its plant and rewind it (a simulator), so the run goes on as it would have without the probe."""

    def __init__(self, sequence: Any, period_s: float):
        self.sequence, self.period_s = sequence, period_s
        self.angles: dict[str, dict[str, float]] = {}

    def __call__(self, name: str, controller: FunnelController, rig: Rig) -> None:
        J = controller.jacobian
        if J is None:
            return
        sensors, actuators = tuple(rig.plant.sensors), tuple(rig.plant.actuators)
        skill = controller.skill
        rows = [sensors.index(d) for d in skill.target_dims]
        cols = [actuators.index(a) for a in skill.actuators]
        block = np.ix_(rows, cols)
        angles: dict[str, float] = {}
        truth = self.sequence.task.true_jacobian(self.sequence.head.scene, rig.clock * self.period_s)
        if truth is not None:
            angles["true"] = angle_deg(J[block], truth[block])
        if rig.snapshot is not None and rig.rewind is not None:
            snapshot = rig.snapshot()
            try:
                reference = probe_jacobian(rig.plant, rig.deformation, cols, skill.probe_amplitude, skill.settling,
                                           self.period_s, base=controller.last_actuation)
            finally:
                rig.rewind(snapshot)
            angles["reference"] = angle_deg(J[block], reference[block])
        self.angles[name] = angles


def run_estimators(file: Path, out: Path, workers: int, seeds: int, cache_dir: Path | None = None,
                   overrides: tuple[str, ...] = (), over: str | None = None,
                   only: tuple[str, ...] = ()) -> list[dict[str, Any]]:
    """Each estimator from `seeds` starts, in the file's scene or, `over` an experiment's variations (object-size,
    inclination, disabled; those `only` names), in each of them, every run learning from an empty memory; a CSV
    row per run and funnel, a table and a plot."""
    if over is not None:
        check_overrides(over, file, overrides)  # a --set of the field it varies: refused
    varied = [Variation("", ())] if over is None else chosen(variations(over, file, overrides), only)
    check_outputs("estimators", out)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as folder:
        jobs = [(str(file), e, k, str(cache_dir) if cache_dir else None, folder, (*overrides, *v.overrides), v.label)
                for e in ESTIMATORS for v in varied for k in range(seeds)]
        rows = [row for result in map_jobs(_job, jobs, workers) for row in result]
    _write("estimators", out, "estimators.csv", csv_text(ESTIMATOR_FIELDS, rows))
    task = load_sequence(file, overrides).task
    _write("estimators", out, "estimators.md", table(rows, seeds, task.start_fields is not None, task.seed_effect,
                                                     over, len(varied)))
    plot(rows, out / "estimators.png", file.name)
    return rows


def _failed(rows: list[dict[str, Any]]) -> str:
    """Which runs failed, by variation and seed (— when none did)."""
    failed = [(r.get("variation") or "", r["seed"]) for r in rows if r["status"] != "SUCCESS"]
    return "; ".join(f"{v + ', ' if v else ''}seed {k}" for v, k in failed) or "—"


def _split_mean(rows: list[dict[str, Any]], key: str) -> str:
    """The mean over the runs that succeeded, and over those that failed (a failed funnel may end on a J that
    points the other way: averaged together, the two say nothing)."""
    ok = _mean([r[key] for r in rows if r["status"] == "SUCCESS"])
    failed = [r[key] for r in rows if r["status"] != "SUCCESS"]
    return f"{ok} / {_mean(failed)}" if failed else ok


def _mean(values: list[float]) -> str:
    finite = [v for v in values if v == v]
    return f"{np.mean(finite):.1f}" if finite else "n/a"


def table(rows: list[dict[str, Any]], seeds: int, perturbed: bool, seed_effect: str = "", over: str | None = None,
          variations_run: int = 1) -> str:
    start = (f"seed 0 the file's own, the others perturbed ±{START_OFFSET_M * 1000:g} mm and ±5°" if perturbed
             else f"seeds 0 to {seeds - 1}: {seed_effect}" if seeds > 1 and seed_effect
             else "the file's own")
    scope = f" in each of {variations_run} {over} variations" if over else ""
    lines = [f"**estimators**: each from {seeds} start(s) ({start}){scope}, judged by the object.",
             "", "| estimator | skill | succeeded | control periods (mean) | of them probing (mean) | Jacobians probed "
             "(mean) | refined (mean) | at its exit: angle to the true J, ° (mean) | to a J probed there, ° (mean: "
             "runs that succeeded / failed) | failed |", "|---|---|---|---|---|---|---|---|---|---|"]
    for estimator in ESTIMATORS:
        for skill in dict.fromkeys(r["skill"] for r in rows):
            mine = [r for r in rows if r["estimator"] == estimator and r["skill"] == skill]
            if not mine:
                continue
            ok = sum(r["status"] == "SUCCESS" for r in mine)
            lines.append(f"| {estimator} | {skill} | {ok}/{len(mine)} | {_mean([r['ticks'] for r in mine])} | "
                         f"{_mean([r['probe_ticks'] for r in mine])} | {_mean([r['jacobians_probed'] for r in mine])} "
                         f"| {_mean([r['jacobians_updated'] for r in mine])} | "
                         f"{_mean([r['jacobian_angle_deg'] for r in mine])} | "
                         f"{_split_mean(mine, 'reference_angle_deg')} | {_failed(mine)} |")
    return "\n".join(lines) + "\n"


def plot(rows: list[dict[str, Any]], path: Path, title: str) -> None:
    """Per estimator: the share of runs that succeeded, and the control periods spent, probing and stepping."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(ESTIMATORS)
    angles = [[r["reference_angle_deg"] for r in rows if r["estimator"] == e and r["reference_angle_deg"] == r[
        "reference_angle_deg"]] for e in names]  # NaN (no snapshot to probe from) left out
    fig, panels = plt.subplots(1, 3 if any(angles) else 2, figsize=(13 if any(angles) else 9, 3.4), dpi=120)
    success, periods = panels[0], panels[1]
    share = [np.mean([r["status"] == "SUCCESS" for r in rows if r["estimator"] == e] or [0.0]) for e in names]
    probing = [np.mean([r["probe_ticks"] for r in rows if r["estimator"] == e] or [0.0]) for e in names]
    total = [np.mean([r["ticks"] for r in rows if r["estimator"] == e] or [0.0]) for e in names]
    success.bar(names, share, color="C2")
    success.set_ylim(0, 1.05)
    success.set_ylabel("runs that succeeded, by the object")
    periods.bar(names, probing, color="C1", label="probing")
    periods.bar(names, [t - p for t, p in zip(total, probing, strict=True)], bottom=probing, color="C0",
                label="stepping")
    periods.set_ylabel("control periods (mean)")
    periods.legend(fontsize=7)
    if any(angles):
        panels[2].boxplot([a or [float("nan")] for a in angles])
        panels[2].set_xticks(range(1, len(names) + 1), names)
        panels[2].set_ylabel("at the exit: angle to a J probed there (°)")
    fig.suptitle(f"Jacobian estimators: {title}", fontsize=10)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", metadata={"Software": SOFTWARE})
    plt.close(fig)
    atomic_write(path, lambda f: f.write(buffer.getvalue()), picture_of_ours, "plot")
