"""`funnels plot LOG`: a run as the paper plots its funnels, one row of panels per funnel skill.

Each row: the error ‖e‖ against the success threshold; every target dimension's Δs against its
target (normalised, the units the controller works in); the funnel's own actuators. Time is the
run's simulated time, so rows line up; a dotted line marks each probed Jacobian.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

from funnels.files import SOFTWARE, atomic_write, picture_of_ours, refuse_foreign
from funnels.tree.status import RunLog


def funnel_ticks(log: RunLog) -> dict[str, list[dict[str, Any]]]:
    """The tick records of each funnel skill while it was the active one, and the tick it exited on (its
    error, Δs and target there), in order of first activity."""
    out: dict[str, list[dict[str, Any]]] = {}
    for record in log.ticks:
        for exit_ in record.get("exits", ()):  # it finished on this tick, while another may have begun
            out.setdefault(exit_["skill"], []).append({**record, **exit_, "active": exit_["skill"]})
        if record.get("active") and "error" in record:
            out.setdefault(record["active"], []).append(record)
    return out


def plot_run(log: RunLog, path: str | Path, width_px: int = 1400, named: bool = True) -> list[str]:
    """Draws the run into a PNG at `path` (atomically); returns the funnels drawn. A run in which no
    funnel ran has nothing to draw: ValueError. A `path` the user did not name replaces only a plot of ours."""
    if not named:
        refuse_foreign(path, picture_of_ours, "plot", "name the plot with --out")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    by_funnel = funnel_ticks(log)
    if not by_funnel:
        raise ValueError("no funnel skill ran in this log: nothing to plot")
    names = log.tree.get("actuators")
    dpi = 100
    fig, axes = plt.subplots(len(by_funnel), 3, figsize=(width_px / dpi, 2.6 * len(by_funnel) + 0.6), dpi=dpi,
                             squeeze=False)
    for row, (name, ticks) in zip(axes, by_funnel.items(), strict=True):
        t = [r["time_s"] for r in ticks]
        error, deform, actuation = row
        error.plot(t, [r["error"] for r in ticks], color="black", lw=1.3, label="‖e‖")
        error.axhline(ticks[0]["threshold"], color="red", ls=":", lw=1.2, label="threshold")
        error.set_ylabel(f"{name}\nerror (normalised)")
        for dim in ticks[0]["deformation"]:
            line, = deform.plot(t, [r["deformation"][dim] for r in ticks], lw=1.2, label=dim)
            deform.plot(t, [r["target"][dim] for r in ticks], color=line.get_color(), ls="--", lw=1.0)
        deform.set_ylabel("Δs (normalised)\n— reading, -- target")
        own = log.tree.get("funnels", {}).get(name, {}).get("actuators")
        channels = actuation_channels(ticks, names, own)
        for label, index in channels:
            actuation.plot(t, [r["actuation"][index] for r in ticks], lw=1.2, label=label)
        actuation.set_ylabel("actuation (air mass, 0..1)")
        probed = [r["time_s"] for r in ticks for e in r["events"] if e["kind"] == "probed" and e["skill"] == name]
        for panel in row:
            for when in probed:
                panel.axvline(when, color="grey", ls=":", lw=0.8)
            panel.legend(fontsize=7, loc="best")
            panel.set_xlabel("simulated time (s)")
    title = log.tree.get("sequence", "run")
    status = f"{log.end['status']}: {log.end['reason']}" if log.end else "no end record"
    fig.suptitle(f"{title} — {status}  (dotted: a Jacobian probed, as its probe ended)", fontsize=10)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", metadata={"Software": SOFTWARE})
    plt.close(fig)
    atomic_write(path, lambda f: f.write(buffer.getvalue()), None if named else picture_of_ours, "plot")
    return list(by_funnel)


def actuation_channels(ticks: list[dict[str, Any]], names: list[str] | None,
                        own: list[str] | None) -> list[tuple[str, int]]:
    """(label, index) of the actuators to draw: the funnel's own when the log names them, else every
    channel that moved while it ran."""
    if names and own:
        return [(a, names.index(a)) for a in own if a in names]
    count = len(ticks[0]["actuation"])
    moved = [i for i in range(count) if max(r["actuation"][i] for r in ticks) > min(r["actuation"][i] for r in ticks)]
    return [((names[i] if names else f"actuator {i}"), i) for i in moved]
