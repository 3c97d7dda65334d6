"""The tree's status as text: one renderer for the live view, the plain progress lines and `inspect`.

A log (JSON Lines) starts with a `tree` record (every node's id, name, kind, depth, in drawing
order) followed by one `tick` record per tick with every node's status and message; so the view at
any tick can be drawn again exactly as it was shown.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

SYMBOLS = {
    "unicode": {"SUCCESS": "✔", "FAILURE": "✘", "RUNNING": "●", "INVALID": "·", "INTERRUPTED": "■"},
    "ascii": {"SUCCESS": "+", "FAILURE": "x", "RUNNING": "*", "INVALID": "-", "INTERRUPTED": "#"},
}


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


@dataclass
class RunLog:
    """A log read back: the tree and every tick's record."""

    nodes: list[dict[str, Any]]
    ticks: list[dict[str, Any]]
    end: dict[str, Any] | None

    @classmethod
    def read(cls, path: str | Path) -> RunLog:
        nodes: list[dict[str, Any]] | None = None
        ticks, end = [], None
        with open(path) as f:
            for number, line in enumerate(f, start=1):
                try:
                    record = json.loads(line)
                except json.JSONDecodeError:
                    raise ValueError(f"{path}:{number}: not a JSON record") from None
                kind = record.get("record")
                if kind == "tree":
                    nodes = record["nodes"]
                elif kind == "tick":
                    ticks.append(record)
                elif kind == "end":
                    end = record
        if nodes is None:
            raise ValueError(f"{path}:1: not a funnels run log (no tree record)")
        return cls(nodes, ticks, end)

    def states_at(self, tick: int) -> dict[str, NodeState]:
        for record in self.ticks:
            if record["tick"] == tick:
                return {n["id"]: NodeState(n["status"], n["message"]) for n in record["nodes"]}
        raise KeyError(tick)
