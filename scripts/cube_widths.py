"""The whole cube reconfiguration at other cube widths, on the memories learnt at 4.5 cm, judged by the cube.

    python scripts/cube_widths.py [--widths 0.028 0.032 ...] [--out docs/results] [--workers 2]

It learns the sequence once at the width the file gives (4.5 cm), then runs it at each width with those
memories frozen, as `funnels run --frozen --set scene.cube_width_m=W` would, and judges every run by the
file's `expect:` block. It writes `cube-widths.csv` (one row per width: the verdict, the spin's turn and tilt,
the shift's travel, who holds the cube after the gait, the largest drop) and `cube-widths.png`.
"""

from __future__ import annotations

import argparse
import csv
import io
import tempfile
from pathlib import Path
from typing import Any

from funnels.experiments import map_jobs
from funnels.files import SOFTWARE, atomic_write, atomic_write_text, picture_of_ours, starts_with
from funnels.tree.executor import RunOptions, run_sequence
from funnels.tree.loader import load_sequence

SEQUENCE = Path(__file__).resolve().parents[1] / "sequences" / "cube_reconfiguration.yaml"
WIDTHS_M = (0.028, 0.032, 0.036, 0.040, 0.043, 0.045, 0.047, 0.050, 0.055, 0.060)  # the paper's span, 2.8-6 cm
FIELDS = ("width_m", "verdict", "spin_turn_deg", "spin_tilt_deg", "shift_dx_mm", "after_gait", "max_drop_mm",
          "reason")


def _run(job: tuple[str, float, str, str, bool]) -> dict[str, Any]:
    file, width, memories, cache, frozen = job
    names = [n for n, s in load_sequence(Path(file)).skills.items() if getattr(s, "type", "") == "funnel"]
    sequence = load_sequence(Path(file), [f"scene.cube_width_m={width}",
                                          *(f"skills.{n}.memory={memories}/{n}.npz" for n in names)])
    report = run_sequence(sequence, RunOptions(cache_dir=Path(cache), frozen=frozen, echo=lambda line: None))
    skills = {s["name"]: s for s in report["skills"]}
    spin, shift, gait = (skills.get(n, {}).get("object_delta") or {} for n in ("spin", "shift", "gait"))
    verdict = report.get("verdict", {"status": report["status"], "reason": report["reason"]})
    holders = sorted(skills.get("gait", {}).get("contacts_after_n") or {})
    return {"width_m": width, "verdict": verdict["status"], "spin_turn_deg": spin.get("yaw_deg"),
            "spin_tilt_deg": spin.get("tilt_deg"),
            "shift_dx_mm": None if not shift else round(shift["translation_m"][0] * 1000, 1),
            "after_gait": " ".join(holders) if gait else "", "max_drop_mm":
            None if report.get("object_max_drop_m") is None else round(report["object_max_drop_m"] * 1000, 1),
            "reason": verdict["reason"] if report["status"] == "SUCCESS" and verdict["status"] != "SUCCESS"
            else report["reason"]}


def _plot(rows: list[dict[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (turn, moved) = plt.subplots(1, 2, figsize=(10, 3.6), dpi=110)
    widths = [r["width_m"] * 100 for r in rows]
    ok = [r["verdict"] == "SUCCESS" for r in rows]
    for ax, key, label, band in ((turn, "spin_turn_deg", "the spin's turn (°)", (75, 105)),
                                 (moved, "shift_dx_mm", "the shift's travel along +x (mm)", (10, 50))):
        values = [float("nan") if r[key] is None else r[key] for r in rows]
        ax.plot(widths, values, "-", color="grey", lw=0.8)
        ax.scatter([w for w, good in zip(widths, ok, strict=True) if good],
                   [v for v, good in zip(values, ok, strict=True) if good], color="C2", label="met every expectation")
        ax.scatter([w for w, good in zip(widths, ok, strict=True) if not good],
                   [v for v, good in zip(values, ok, strict=True) if not good], color="C3", marker="x", label="did not")
        ax.axhspan(*band, color="C2", alpha=0.08)
        ax.set_xlabel("cube width (cm); memories learnt at 4.5 cm")
        ax.set_ylabel(label)
    turn.legend(fontsize=7)
    fig.suptitle("the cube reconfiguration by cube width, judged by the cube", fontsize=10)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", metadata={"Software": SOFTWARE})
    plt.close(fig)
    atomic_write(path, lambda f: f.write(buffer.getvalue()), picture_of_ours, "plot")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--widths", type=float, nargs="+", default=list(WIDTHS_M), help="cube widths, metres")
    parser.add_argument("--out", type=Path, default=Path("docs/results"), help="folder for the CSV and the plot")
    parser.add_argument("--workers", type=int, default=2, help="processes")
    parser.add_argument("--cache", type=Path, default=None, help="calibration cache folder")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as memories:
        cache = str(args.cache or Path(memories) / "cache")
        learnt = _run((str(SEQUENCE), load_sequence(SEQUENCE).head.scene.cube_width_m, memories, cache, False))
        print(f"learnt: {learnt['verdict']} ({learnt['reason']})")
        rows = map_jobs(_run, [(str(SEQUENCE), w, memories, cache, True) for w in args.widths], args.workers)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, FIELDS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(args.out / "cube-widths.csv", buffer.getvalue(), starts_with(",".join(FIELDS) + "\n"), "CSV")
    _plot(rows, args.out / "cube-widths.png")
    for row in rows:
        print(f"{row['width_m'] * 100:4.1f} cm  {row['verdict']:8s} turn {row['spin_turn_deg']}  "
              f"shift {row['shift_dx_mm']} mm  after the gait: {row['after_gait']}  {row['reason'][:80]}")


if __name__ == "__main__":
    main()
