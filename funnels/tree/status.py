"""The tree's status as text: one renderer for the live view, the plain progress lines and `inspect`.

A log (JSON Lines) starts with a `tree` record (its `format`, every node's id, name, kind, depth, in
drawing order) followed by one `tick` record per tick with every node's status and message, and an
`end` record (the run's status, reason and summary); so the view at any tick can be drawn again
exactly as it was shown.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from funnels.tree.log_records import malformed

SYMBOLS = {
    "unicode": {"SUCCESS": "✔", "FAILURE": "✘", "RUNNING": "●", "INVALID": "·", "INTERRUPTED": "■"},
    "ascii": {"SUCCESS": "+", "FAILURE": "x", "RUNNING": "*", "INVALID": "-", "INTERRUPTED": "#"},
}


# The log's format. 2: the tree record says its format, ticks record each funnel's exit and the
# Jacobians an online estimator refined ("updated" events), the end record the run's summary and its
# frames. A log without `format` is format 1: `inspect` and `plot` read it, `view` needs format 2.
LOG_FORMAT = 2

# The colours py_trees' `display.unicode_tree(show_status=True)` gives each status (a test holds
# them to py_trees' own table); INTERRUPTED is ours.
STATUS_COLOURS = {"SUCCESS": "green", "FAILURE": "red", "INVALID": "yellow", "RUNNING": "blue",
                  "INTERRUPTED": "magenta"}


@dataclass(frozen=True)
class NodeState:
    status: str
    message: str


def render_tree(nodes: list[dict[str, Any]], states: dict[str, NodeState] | None = None,
                style: str = "unicode") -> str:
    """The tree, indented by depth; with `states`, each node's status symbol and message."""
    symbols = SYMBOLS[style]
    lines = []
    for node in nodes:
        indent = "    " * node["depth"]
        if states is None:
            lines.append(f"{indent}{node['name']} [{node['kind']}]")
            continue
        state = states.get(node["id"], NodeState("INVALID", ""))
        message = f" — {state.message}" if state.message and state.status != "INVALID" else ""
        dash = "—" if style == "unicode" else "-"
        lines.append(f"{indent}{symbols[state.status]} {node['name']} [{node['kind']}]{message.replace('—', dash)}")
    return "\n".join(lines)


def coloured(view: str) -> Any:
    """The live view as rich Text: each node's status symbol in its py_trees colour."""
    from rich.text import Text

    text = Text(view)
    for status, symbol in SYMBOLS["unicode"].items():
        text.highlight_regex(rf"(?m)^\s*{re.escape(symbol)}(?= )", STATUS_COLOURS[status])
    return text


@dataclass
class RunLog:
    """A log read back: the tree and every tick's record."""

    nodes: list[dict[str, Any]]
    ticks: list[dict[str, Any]]
    end: dict[str, Any] | None
    tree: dict[str, Any] = field(default_factory=dict)  # the whole tree record (actuator names, funnels)
    format: int = 1
    tree_line: int = 1  # the tree record's line, which an error about the log's format names
    end_line: int = 0  # the end record's, which an error about the run's summary names

    @classmethod
    def read(cls, path: str | Path) -> RunLog:
        """The log at `path`; ValueError naming the file and line where it cannot be read (not JSON, not a
        record, a tick before the tree or out of order, a node the tree does not have, a newer format)."""
        tree: dict[str, Any] | None = None
        ticks, end, tree_line, end_line = [], None, 1, 0
        if Path(path).exists() and not Path(path).is_file():  # a device or a pipe may never end a line
            raise ValueError(f"{path}: not a regular file (a run log is JSON lines written by `funnels run --log`)")
        with open(path, "rb") as f:
            for number, raw in enumerate(f, start=1):
                try:
                    record = json.loads(raw.decode("utf-8"))
                except UnicodeDecodeError:
                    raise ValueError(f"{path}:{number}: not UTF-8 text (a run log is JSON lines)") from None
                except json.JSONDecodeError:
                    raise ValueError(f"{path}:{number}: not a JSON record") from None
                kind = record.get("record") if isinstance(record, dict) else None
                problem = malformed(record)
                if problem:
                    raise ValueError(f"{path}:{number}: {problem}")
                problem = _out_of_place(record, kind, tree, ticks, end)
                if problem:
                    raise ValueError(f"{path}:{number}: {problem}")
                if kind == "tree":
                    tree, tree_line = record, number
                elif kind == "tick":
                    ticks.append(record)
                elif kind == "end":
                    end, end_line = record, number
        if tree is None:
            raise ValueError(f"{path}:1: not a funnels run log (no tree record)")
        return cls(tree["nodes"], ticks, end, tree, tree.get("format", 1), tree_line, end_line)

    def states_at(self, tick: int) -> dict[str, NodeState]:
        for record in self.ticks:
            if record["tick"] == tick:
                return {n["id"]: NodeState(n["status"], n["message"]) for n in record["nodes"]}
        raise KeyError(tick)


def _out_of_place(record: dict[str, Any], kind: str, tree: dict[str, Any] | None, ticks: list[dict[str, Any]],
                  end: dict[str, Any] | None) -> str:
    """What makes a well-formed record wrong where it stands (a damaged or spliced log), given the tree record,
    ticks and end record read before it, or nothing."""
    if kind == "tree":
        version = record.get("format", 1)
        if tree is not None:
            return "a second tree record (two logs in one file?)"
        if not isinstance(version, int) or isinstance(version, bool) or version < 1:
            return f"format {version!r} is not a log format (a whole number)"
        if version > LOG_FORMAT:
            return f"a log of format {version}, newer than this funnels reads ({LOG_FORMAT}): upgrade funnels"
        return ""
    if tree is None:
        return f"a {kind} record before the tree record (a log starts with the tree)"
    if end is not None:
        return f"a {kind} record after the end record"
    if kind == "tick":
        if ticks and record["tick"] <= ticks[-1]["tick"]:
            return f"tick {record['tick']} after tick {ticks[-1]['tick']} (ticks only go forward)"
        unknown = sorted({n["id"] for n in record["nodes"]} - {n["id"] for n in tree["nodes"]})
        if unknown:
            return f"node {unknown[0]!r} is not in the tree record"
        named = tree.get("actuators")
        if named is not None and len(record["actuation"]) != len(named):
            return f"{len(record['actuation'])} actuation values for the tree record's {len(named)} actuators"
    return ""


def funnel_lines(record: dict[str, Any]) -> list[str]:
    """A tick's funnels: the active one, and any that exited on it, each with its error against its
    threshold and every target dimension's Δs against its target (normalised)."""
    states = [(record["active"], "RUNNING", record)] if "error" in record and record.get("active") else []
    states = [(e["skill"], e["status"], e) for e in record.get("exits", ())] + states
    lines = []
    for name, status, state in states:
        lines.append(f"{name}: {status}, error {state['error']:.4f} / threshold {state['threshold']:g}, "
                     f"{state['jacobians']} Jacobian(s)" + (" (its exit)" if status != "RUNNING" else ""))
        lines += [f"  {dim}: Δs {value:+.4f}, target {state['target'][dim]:+.4f}"
                  for dim, value in state["deformation"].items()]
    return lines


def tick_view(tick: int, nodes: list[dict[str, Any]], states: dict[str, Any], record: dict[str, Any]) -> str:
    """What the live view shows at a tick and `funnels inspect --tick` shows again: the tree, each node with
    its status and message, then the funnels at work on it (`funnel_lines`)."""
    return "\n".join([f"tick {tick}", render_tree(nodes, states), *funnel_lines(record)])
