"""`funnels view LOG --out run.html`: a run replayed in a browser, from one self-contained HTML page.

The page holds everything it shows: the log's data as JSON, its script and styles, and the recorded
frames as PNG data URIs. It loads nothing and needs no server, so it can be mailed, archived beside a
paper's figures, or opened from a cluster's scratch folder. What it draws is what `inspect --tick` and
`plot` draw, from the same records: the tree with each node's status and message at the selected tick
(py_trees' colours), the funnels' error, Δs against target and actuation with the tick marked, the probes,
reuses and refinements where they happened, the frame of that tick, and the run's summary.

`run.html#tick=42` opens at tick 42; moving the slider updates the fragment, so a tick can be linked. Each
node's element carries `data-node` (its name), `data-id` and `data-status` (at the selected tick), which is
what a browser test reads.
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
import re
from pathlib import Path
from typing import Any

from funnels.files import SOFTWARE, atomic_write_text, starts_with
from funnels.images import kept_frames
from funnels.plotting import actuation_channels, funnel_ticks
from funnels.tree.status import LOG_FORMAT, STATUS_COLOURS, SYMBOLS, RunLog

TEMPLATE = Path(__file__).with_name("replay.html")
HEAD = f"<!DOCTYPE html>\n<!-- {SOFTWARE} view: a run log replayed -->"  # how a later write knows the page is ours
STATUSES = tuple(SYMBOLS["unicode"])  # a tick's statuses are stored as indices into this
# py_trees' status colours (STATUS_COLOURS), in shades that read on white
SHADES = {"green": "#2e8b3e", "red": "#c62828", "yellow": "#b59300", "blue": "#1565c0", "magenta": "#a626a4"}


class ReplayError(ValueError):
    """The log or its frames cannot be replayed; the message names the file (and line)."""


def page_of_ours(path: Path) -> bool:
    return starts_with(HEAD)(path)


def replay_data(log: RunLog, frames: list[dict[str, Any]]) -> dict[str, Any]:
    """Everything the page shows, as JSON-ready data: the tree, each tick's statuses and messages, each
    funnel's series and events, the run's end and summary, the frames."""
    ids = [node["id"] for node in log.nodes]
    ticks = []
    for record in log.ticks:
        states = {n["id"]: n for n in record["nodes"]}
        ticks.append({"tick": record["tick"], "time_s": record["time_s"],
                      "status": [STATUSES.index(states[i]["status"]) if i in states else STATUSES.index("INVALID")
                                 for i in ids],
                      "message": [states[i]["message"] if i in states else "" for i in ids],
                      "funnels": _funnels_at(record)})
    return {"format": LOG_FORMAT, "sequence": log.tree.get("sequence", "run"), "seed": log.tree.get("seed"),
            "nodes": log.nodes, "statuses": STATUSES, "symbols": [SYMBOLS["unicode"][s] for s in STATUSES],
            "ticks": ticks, "funnels": _funnel_series(log), "run": _run_series(log), "end": log.end,
            "frames": frames}


def finite(value: Any) -> Any:
    """The data with every NaN and infinity as None (null): JSON has no NaN, and the page's JSON.parse would fail
    on one (a log may hold them: Python's json writes and reads NaN)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [finite(v) for v in value]
    return value


def _run_series(log: RunLog) -> dict[str, Any]:
    """The whole run, open-loop skills included: every actuator that moved, and what the task measures of the
    object each tick (`measure`: the table's contact force, say), where every tick has it."""
    if not log.ticks:  # a live run that has not ticked yet
        return {"time_s": [], "actuation": {}, "measure": {}}
    measured = [set(r["measure"]) for r in log.ticks if isinstance(r.get("measure"), dict)]
    common = set.intersection(*measured) if measured and len(measured) == len(log.ticks) else set()
    keys = [k for k in log.ticks[0].get("measure", {}) if k in common]  # in the task's own order
    channels = actuation_channels(log.ticks, log.tree.get("actuators"), None)
    return {"time_s": [r["time_s"] for r in log.ticks],
            "actuation": {label: [r["actuation"][i] for r in log.ticks] for label, i in channels},
            "measure": {k: [r["measure"][k] for r in log.ticks] for k in keys
                        if all(isinstance(r["measure"][k], int | float) for r in log.ticks)}}


def _funnels_at(record: dict[str, Any]) -> list[dict[str, Any]]:
    """The funnels at work on a tick, as `inspect --tick` lists them: any that exited on it, then the active one."""
    states = [{**e, "name": e["skill"]} for e in record.get("exits", ())]
    if record.get("active") and "error" in record:
        states.append({**{k: record[k] for k in ("error", "threshold", "jacobians", "deformation", "target")},
                       "name": record["active"], "status": "RUNNING"})
    return states


def _funnel_series(log: RunLog) -> list[dict[str, Any]]:
    """Per funnel skill, in order of first activity: its ticks' times, error, Δs and target per target
    dimension, its actuators, and its Jacobian events (probe, probed, reused, updated, switch) with their times."""
    names, declared = log.tree.get("actuators"), log.tree.get("funnels", {})
    times = {r["tick"]: r["time_s"] for r in log.ticks}
    out = []
    for name, ticks in funnel_ticks(log).items():
        dims = list(ticks[0]["deformation"])
        channels = actuation_channels(ticks, names, declared.get(name, {}).get("actuators"))
        events = [{"tick": r["tick"], "time_s": times[r["tick"]], "kind": e["kind"], "detail": e.get("detail") or ""}
                  for r in log.ticks for e in r["events"] if e["skill"] == name]
        out.append({"name": name, "threshold": ticks[0]["threshold"],
                    "ticks": [r["tick"] for r in ticks], "time_s": [r["time_s"] for r in ticks],
                    "error": [r["error"] for r in ticks],
                    "deformation": {d: [r["deformation"][d] for r in ticks] for d in dims},
                    "target": {d: [r["target"][d] for r in ticks] for d in dims},
                    "actuation": {label: [r["actuation"][i] for r in ticks] for label, i in channels},
                    "events": events})
    return out


# ------------------------------------------------------------------------------ frames
def frames_path(log: RunLog, log_path: Path, given: Path | None) -> Path | None:
    """The GIF to show: the one given, else the one the log names (as the run was given it, so relative to
    where it ran, or failing that to the log's folder), else none."""
    if given is not None:
        return given
    named = (log.end or {}).get("frames", {}).get("gif")
    if not named:
        return None
    path = Path(named)
    if path.is_absolute() or path.exists():
        return path
    beside = log_path.parent / path.name
    return beside if beside.exists() else path


def load_frames(gif: Path, log: RunLog) -> list[dict[str, Any]]:
    """The GIF's frames as PNG data URIs (lossless, and smaller than JPEG for these flat renders), each with the
    tick it shows: the ticks the log's end record names,
    or for a GIF given without them, every k-th tick from the first, as `run --record` keeps them."""
    from PIL import Image, ImageSequence, UnidentifiedImageError

    try:
        with Image.open(gif) as image:
            if image.format != "GIF":
                raise ReplayError(f"{gif}: not a GIF (frames are the GIF `funnels run --record` writes)")
            pictures = [frame.convert("RGB") for frame in ImageSequence.Iterator(image)]
    except (OSError, UnidentifiedImageError) as error:
        if isinstance(error, FileNotFoundError):
            raise ReplayError(f"{gif}: no such file (the run's frames); give them with --frames GIF, or "
                              "leave them out with --no-frames") from None
        raise ReplayError(f"{gif}: not a readable GIF ({error})") from None
    recorded = (log.end or {}).get("frames", {}).get("ticks")
    ticks = [r["tick"] for r in log.ticks]
    if recorded is None:
        recorded = kept_frames(ticks)
    if len(recorded) != len(pictures):
        raise ReplayError(f"{gif}: {len(pictures)} frames, but the log's run recorded {len(recorded)}: "
                          "the GIF is of another run")
    out = []
    for tick, picture in zip(recorded, pictures, strict=True):
        buffer = io.BytesIO()
        picture.save(buffer, format="PNG")
        out.append({"tick": tick, "src": "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode()})
    return out


# ------------------------------------------------------------------------------ the page
def replay_page(log: RunLog, frames: list[dict[str, Any]] | None = None, log_name: str = "",
                live: bool = False) -> str:
    """The page's HTML. The log must be of the current format and hold at least one tick (ReplayError), unless
    the page is `live` (`run --serve`): then it may be a run that has not ticked yet, and the page follows it."""
    if log.format != LOG_FORMAT:
        raise ReplayError(f"{log_name}:{log.tree_line}: a run log of format {log.format}, written by an older "
                          f"funnels (this one replays format {LOG_FORMAT}, which records each funnel's exit and "
                          "the run's summary): run the sequence again with --log")
    if not log.ticks and not live:
        reason = f" ({log.end['status']}: {log.end['reason']})" if log.end else ""
        raise ReplayError(f"{log_name}: the run ended before its first tick{reason}: there is nothing to replay")
    data = {**replay_data(log, frames or []), "live": live}
    first = data["ticks"][0] if data["ticks"] else {"tick": 0, "status": [STATUSES.index("INVALID")] * len(log.nodes),
                                                     "message": [""] * len(log.nodes)}
    title = f"{data['sequence']} — funnels view"
    fill = {
        "head": HEAD, "title": html.escape(title), "heading": html.escape(str(data["sequence"])),
        "tree": _tree_html(log.nodes, first),
        "summary": _checked_summary(log, log_name) if log.end or not live else "<p>The run is going on.</p>",
        "colours": "\n".join(f"[data-status={s}] {{ --status: {SHADES[STATUS_COLOURS[s]]}; }}" for s in STATUSES),
        "last": str(data["ticks"][-1]["tick"] if data["ticks"] else 0), "first": str(first["tick"]),
        "data": json.dumps(finite(data), separators=(",", ":"), ensure_ascii=False,
                           allow_nan=False).replace("</", "<\\/"),
    }
    # one pass, so that nothing filled in (a node's name, a message) is itself read as a slot
    return re.sub(r"\{\{(\w+)\}\}", lambda slot: fill[slot.group(1)], TEMPLATE.read_text(encoding="utf-8"))


def write_replay(log: RunLog, out: Path, frames: list[dict[str, Any]] | None = None, named: bool = True,
                 log_name: str = "") -> int:
    """Writes the page to `out` atomically (a page the user did not name replaces only a page of ours); returns
    its size in bytes."""
    try:
        page = replay_page(log, frames, log_name)
    except (KeyError, IndexError, TypeError) as error:  # records each well formed, that do not fit together
        raise ReplayError(f"{log_name}: its records do not fit together as funnels writes them "
                          f"({type(error).__name__}: {error})") from None
    atomic_write_text(out, page, None if named else page_of_ours, "replay page")
    return len(page.encode())


def _tree_html(nodes: list[dict[str, Any]], tick: dict[str, Any]) -> str:
    """The tree as `funnels show` draws it, indented by depth, with the first tick's statuses (the script
    then follows the selected tick)."""
    rows = []
    for i, node in enumerate(nodes):
        status = STATUSES[tick["status"][i]]
        message = tick["message"][i]
        rows.append(
            f'<div class="node" data-node="{html.escape(node["name"])}" data-id="{html.escape(node["id"])}" '
            f'data-status="{status}" style="padding-left:{1.6 * node["depth"]:.1f}em">'
            f'<span class="symbol">{SYMBOLS["unicode"][status]}</span> '
            f'<span class="name">{html.escape(node["name"])}</span> <span class="kind">[{html.escape(node["kind"])}]'
            f'</span><span class="message">{" — " + html.escape(message) if message and status != "INVALID" else ""}'
            '</span></div>')
    return "\n".join(rows)


def summary_html(log: RunLog) -> str:
    """The summary as the page shows it (the live page fetches it once the run has ended)."""
    return _checked_summary(log, "live run")


def _checked_summary(log: RunLog, log_name: str) -> str:
    """The summary's HTML, or ReplayError naming the end record's line when its summary is not as funnels
    writes it (the reader checks the records' fields the tree and the ticks need; the summary's are many)."""
    try:
        return _summary_html(log)
    except (KeyError, TypeError, ValueError, IndexError, AttributeError) as error:
        raise ReplayError(f"{log_name}:{log.end_line}: the end record's summary is not as funnels writes it "
                          f"({type(error).__name__}: {error})") from None


def _summary_html(log: RunLog) -> str:
    """The run's end: status, reason, verdict by the object, and per skill its outcome, Jacobians and the
    object's motion (the report's figures, which the log's end record keeps)."""
    end = log.end or {}
    if not end:
        return '<p class="warning">The log has no end record: the run was cut off.</p>'
    summary = end.get("summary", {})
    e = html.escape
    parts = [f'<p><b data-status="{e(end["status"])}" class="status">{e(end["status"])}</b> — {e(end["reason"])}'
             f' · {end.get("ticks", len(log.ticks))} ticks, {summary.get("sim_time_s", 0):g} s simulated'
             f' · seed {e(str(log.tree.get("seed")))}</p>']
    verdict = summary.get("verdict")
    if verdict:
        parts.append(f'<p>By the object: <b data-status="{e(verdict["status"])}" class="status">'
                     f'{e(verdict["status"])}</b> — {e(verdict["reason"])}</p><ul class="checks">')
        for check in verdict["checks"]:
            bounds = "".join(f" {word} {check[key]:g}" for word, key in (("≥", "low"), ("≤", "high"))
                             if check.get(key) is not None)
            value = "—" if check.get("value") is None else f"{check['value']:g}"
            parts.append(f'<li class="{"met" if check["met"] else "missed"}">{"✔" if check["met"] else "✘"} '
                         f'{e(check["check"])}: {value}{bounds}</li>')
        parts.append("</ul>")
    if "object_max_drop_m" in summary:
        parts.append(f"<p>The object's largest drop: {1000 * summary['object_max_drop_m']:.2f} mm</p>")
    rows = []
    for s in summary.get("skills", []):
        delta = s.get("object_delta")
        moved = ("—" if delta is None else " ".join(f"{1000 * v:+.1f}" for v in delta["translation_m"])
                 + f" mm, turn {delta['yaw_deg']:+.1f}°, tilt {delta['tilt_deg']:.1f}°")
        jacobians = "—"
        if s["kind"] == "funnel":
            jacobians = (f"{s['jacobians_probed']} probed, {s['jacobians_reused']} reused, "
                         f"{s['jacobians_updated']} updated")
        error = "—" if s.get("final_error") is None else f"{s['final_error']:.4f} / {s['threshold']:g}"
        rows.append(f'<tr><td>{e(s["name"])}</td><td>{e(s["kind"])}</td><td data-status="{e(s["status"])}" '
                    f'class="status">{e(s["status"])}</td><td>{s["ticks"]}</td><td>{jacobians}</td><td>{error}</td>'
                    f'<td>{moved}</td><td class="reason">{e(s["reason"])}</td></tr>')
    if rows:
        parts.append('<table class="skills"><thead><tr><th>skill</th><th>kind</th><th>status</th><th>ticks</th>'
                     "<th>Jacobians</th><th>error / threshold</th><th>the object moved (x y z), turned, tilted</th>"
                     "<th>reason</th></tr></thead><tbody>" + "".join(rows) + "</tbody></table>")
    return "\n".join(parts)
