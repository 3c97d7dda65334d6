"""The paper's generalisation experiments (Sec. V-E, Fig. 5): object size, palm inclination, disabled actuators.

A skill is first learnt in the base scene (the file as written, with a fresh memory); every variation
then starts from a copy of that memory, probes new Jacobians when it makes no progress and stops
after `max_jacobians`, as in the paper. Variations never write the memory back, so each result
depends only on the variation, and the CSV is the same for any number of worker processes.
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import tempfile
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from funnels.files import atomic_write_text
from funnels.tree.executor import RunOptions, run_sequence
from funnels.tree.loader import load_sequence
from funnels.tree.schema import FunnelSpec

WIDTHS_M = (0.028, 0.032, 0.036, 0.040, 0.045, 0.050, 0.055, 0.060)
INCLINATIONS_DEG = tuple(range(0, 360, 30))
EXPERIMENTS = ("object-size", "inclination", "disabled")
PLOT_DIM = "ring.strain.twist"  # the paper plots the most variable strain dimension, the twist


@dataclass(frozen=True)
class Variation:
    label: str
    overrides: tuple[str, ...]


def the_funnel(file: Path) -> tuple[str, FunnelSpec]:
    sequence = load_sequence(file)
    funnels = [(n, s) for n, s in sequence.skills.items() if isinstance(s, FunnelSpec)]
    if len(funnels) != 1:
        raise ValueError(f"{file}: an experiment needs a sequence with exactly one funnel skill, found {len(funnels)}")
    return funnels[0]


def variations(name: str, file: Path) -> list[Variation]:
    if name == "object-size":
        return [Variation(f"{w * 100:.1f} cm", (f"scene.cube_width_m={w}",)) for w in WIDTHS_M]
    if name == "inclination":
        return [Variation(f"{d}°", (f"scene.palm_inclination_deg={d}",)) for d in INCLINATIONS_DEG]
    if name == "disabled":
        _, spec = the_funnel(file)
        out = []
        for k in (1, 2, 3):
            for combo in itertools.combinations(spec.actuators, k):
                out.append(Variation(" + ".join(combo), (f"scene.disabled_actuators=[{', '.join(combo)}]",)))
        return out
    raise ValueError(f"unknown experiment {name!r}: choose one of {', '.join(EXPERIMENTS)}")


def _run(file: Path, overrides: tuple[str, ...], seed: int, cache_dir: Path | None, memory: Path,
         frozen: bool) -> dict[str, Any]:
    """One run in this process; returns its row and the plotted dimension's trace."""
    name, _ = the_funnel(file)
    sequence = load_sequence(file, [*overrides, f"skills.{name}.memory={memory}"])
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "run.jsonl"
        report = run_sequence(sequence, RunOptions(seed=seed, cache_dir=cache_dir, frozen=frozen, log=log,
                                                   echo=lambda line: None))
        records = [json.loads(line) for line in log.read_text().splitlines()]
    ticks = [r for r in records if r["record"] == "tick" and r.get("active") == name]
    trace = [r["deformation"].get(PLOT_DIM) for r in ticks]
    target = ticks[0]["target"].get(PLOT_DIM) if ticks else None
    skill = next((s for s in report["skills"] if s["name"] == name), {})
    delta = skill.get("object_delta", {}).get("translation_m", [float("nan")] * 3)
    return {
        "status": skill.get("status", report["status"]), "reason": skill.get("reason", report["reason"]),
        "jacobians": skill.get("jacobians_probed", 0) + skill.get("jacobians_reused", 0),
        "jacobians_probed": skill.get("jacobians_probed", 0), "iterations": skill.get("ticks", 0),
        "sim_time_s": report["sim_time_s"], "dx_m": delta[0], "dy_m": delta[1], "dz_m": delta[2],
        "final_error": skill.get("final_error"), "threshold": skill.get("threshold"),
        "trace": trace, "target": target,
    }


def _worker(job: tuple[str, tuple[str, ...], int, str | None, str]) -> dict[str, Any]:
    file, overrides, seed, cache, memory = job
    return _run(Path(file), overrides, seed, Path(cache) if cache else None, Path(memory), frozen=True)


def run_experiment(name: str, file: Path, out: Path, workers: int, seed: int = 0, cache_dir: Path | None = None,
                   progress: Callable[[int, int], None] | None = None) -> list[dict[str, Any]]:
    """Learns the skill in the base scene, then runs every variation from that memory."""
    out.mkdir(parents=True, exist_ok=True)
    memory = (out / "memory-learnt.npz").resolve()
    if memory.exists():
        memory.unlink()
    learnt = _run(file, (), seed, cache_dir, memory, frozen=False)
    jobs = [(str(file), v.overrides, seed, str(cache_dir) if cache_dir else None, str(memory))
            for v in variations(name, file)]
    results: list[dict[str, Any]] = []
    if workers <= 1:
        for k, job in enumerate(jobs):
            results.append(_worker(job))
            if progress:
                progress(k + 1, len(jobs))
    else:
        with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool:
            for k, result in enumerate(pool.map(_worker, jobs)):
                results.append(result)
                if progress:
                    progress(k + 1, len(jobs))
    rows = [{"variation": v.label, **r} for v, r in zip(variations(name, file), results, strict=True)]
    write_outputs(name, out, rows, learnt)
    return rows


CSV_FIELDS = ("variation", "status", "jacobians", "jacobians_probed", "iterations", "sim_time_s", "dx_m", "dy_m",
              "dz_m", "final_error", "reason")


def write_outputs(name: str, out: Path, rows: list[dict[str, Any]], learnt: dict[str, Any]) -> None:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, CSV_FIELDS, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: (f"{row[k]:.5f}" if isinstance(row[k], float) else row[k]) for k in CSV_FIELDS})
    atomic_write_text(out / f"{name}.csv", buffer.getvalue())
    atomic_write_text(out / f"{name}.md", summary_table(name, rows, learnt))
    plot(name, out / f"{name}.png", rows)


def summary_table(name: str, rows: list[dict[str, Any]], learnt: dict[str, Any]) -> str:
    ok = sum(r["status"] == "SUCCESS" for r in rows)
    lines = [f"**{name}**: {ok}/{len(rows)} succeeded. Learning run: {learnt['status']}, "
             f"{learnt['jacobians_probed']} Jacobians probed, {learnt['iterations']} iterations, object "
             f"{_mm(learnt['dx_m'])} mm along x.", "",
             "| variation | status | Jacobians (probed) | iterations | sim s | cube Δx mm | note |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        note = "" if r["status"] == "SUCCESS" else r["reason"]
        lines.append(f"| {r['variation']} | {r['status']} | {r['jacobians']} ({r['jacobians_probed']}) | "
                     f"{r['iterations']} | {r['sim_time_s']:.1f} | {_mm(r['dx_m'])} | {note} |")
    return "\n".join(lines) + "\n"


def _mm(metres: float) -> str:
    return "n/a" if metres != metres else f"{metres * 1000:+.1f}"  # NaN: the plant has no object


def plot(name: str, path: Path, rows: list[dict[str, Any]]) -> None:
    """Fig. 5 of the paper: the twist over iterations for each variation, target and threshold."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.2), dpi=110)
    colours = plt.cm.viridis([i / max(1, len(rows) - 1) for i in range(len(rows))])
    target = next((r["target"] for r in rows if r["target"] is not None), None)
    thresholds = [r["threshold"] for r in rows if r.get("threshold")]
    for row, colour in zip(rows, colours, strict=True):
        trace = [v for v in row["trace"] if v is not None]
        style = "-" if row["status"] == "SUCCESS" else "--"
        ax.plot(range(len(trace)), trace, style, color=colour, lw=1.2, label=row["variation"])
    if target is not None:
        ax.axhline(target, color="red", lw=1.5, label="target")
        if thresholds:
            for sign in (-1, 1):
                ax.axhline(target + sign * thresholds[0], color="red", lw=1, ls=":")
    ax.set_xlabel("iteration (control ticks, 5 Hz)")
    ax.set_ylabel(f"{PLOT_DIM} Δs (normalised)")
    ax.set_title(f"shift: {name} (dashed: failed)")
    ax.legend(fontsize=6, ncol=2, loc="best")
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    plt.close(fig)
    from funnels.files import atomic_write

    atomic_write(path, lambda f: f.write(buffer.getvalue()))


# ------------------------------------------------------------------------------------ table sliding
SLIDE_OBJECTS = ("low", "mid", "tall")


def _slide_job(job: tuple[str, str, int, str | None, str]) -> dict[str, Any]:
    file, obj, seed, cache, memory = job
    sequence = load_sequence(Path(file), [f"scene.object={obj}",
                                          *(f"skills.{n}.memory={memory}" for n, s in
                                            load_sequence(Path(file)).skills.items()
                                            if isinstance(s, FunnelSpec) and s.target_from is None)])
    report = run_sequence(sequence, RunOptions(seed=seed, cache_dir=Path(cache) if cache else None, frozen=True,
                                               echo=lambda line: None))
    probed = {s["name"]: s.get("jacobians_probed") for s in report["skills"]}
    return {"object": obj, "sequence": sequence.name, "status": report["status"], "reason": report["reason"],
            "slide": report.get("slide"), "press_jacobians_probed": probed.get("press"),
            "hold_jacobians_probed": probed.get("hold")}


def run_table_sliding(file: Path, baseline: Path, out: Path, workers: int, seed: int = 0,
                      cache_dir: Path | None = None) -> list[dict[str, Any]]:
    """Each object with the feedback (FILE) and without (the baseline), a CSV and Fig. 7's force plot."""
    out.mkdir(parents=True, exist_ok=True)
    jobs = [(str(f), obj, seed, str(cache_dir) if cache_dir else None, str((out / f"memory-{k}-{obj}.npz").resolve()))
            for k, f in enumerate((file, baseline)) for obj in SLIDE_OBJECTS]
    if workers <= 1:
        rows = [_slide_job(job) for job in jobs]
    else:
        with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool:
            rows = list(pool.map(_slide_job, jobs))
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["sequence", "object", "status", "distance_m", "target_n", "mean_n", "min_n", "max_n",
                     "in_band", "contact_lost_ticks", "max_penetration_m"])
    for r in rows:
        s = r["slide"] or {}
        f = s.get("force_n", {})
        in_band = bool(f) and f["min"] >= f["target"] - 1.0 and f["max"] <= f["target"] + 1.0
        writer.writerow([r["sequence"], r["object"], r["status"], s.get("distance_m"), f.get("target"), f.get("mean"),
                         f.get("min"), f.get("max"), in_band, s.get("contact_lost_ticks"), s.get("max_penetration_m")])
    atomic_write_text(out / "table-sliding.csv", buffer.getvalue())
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
            t = [k * 0.2 for k in range(len(s["force_series_n"]))]
            feedback = "open_loop" not in r["sequence"]
            ax.plot(t, s["force_series_n"], "-" if feedback else "--", color="C0" if feedback else "C3",
                    label="deformation feedback" if feedback else "open loop (no feedback)")
            if feedback:
                target = s["force_n"]["target"]
                ax.axhline(target, color="k", lw=0.8)
                ax.axhspan(target - 1, target + 1, color="C0", alpha=0.08)
        ax.set_title(f"{obj} object ({heights[obj]})")
        ax.set_xlabel("time during the 25 cm slide (s)")
    axes[0].set_ylabel("wrist normal force (N)")
    axes[0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    plt.close(fig)
    from funnels.files import atomic_write

    atomic_write(path, lambda f: f.write(buffer.getvalue()))
