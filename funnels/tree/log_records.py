"""What each record of a run log must hold to be read back: `inspect`, `plot` and `view` name the line of a
record that lacks a field or holds the wrong kind of value, and never crash on it.

The shapes are those the executor writes (`funnels/tree/executor.py`); a field marked optional may be absent,
but when present it must have its shape. A shape is a type, a tuple of types, a one-item list (a list of
that shape), a dict of field → shape (a JSON object), or `MAP_OF_NUMBERS`.
"""

from __future__ import annotations

from typing import Any

NUMBER = (int, float)
MAP_OF_NUMBERS = "an object of numbers"
STATUSES = ("SUCCESS", "FAILURE", "RUNNING", "INVALID", "INTERRUPTED")

FUNNEL_STATE = {"error": NUMBER, "threshold": NUMBER, "jacobians": int, "deformation": MAP_OF_NUMBERS,
                "target": MAP_OF_NUMBERS}
REQUIRED: dict[str, dict[str, Any]] = {
    "tree": {"nodes": [{"id": str, "name": str, "kind": str, "depth": int}]},
    "tick": {"tick": int, "time_s": NUMBER, "nodes": [{"id": str, "status": str, "message": str}],
             "actuation": [NUMBER], "events": [{"skill": str, "kind": str}]},
    "end": {"status": str, "reason": str},
}
OPTIONAL: dict[str, dict[str, Any]] = {
    "tree": {"actuators": [str], "funnels": dict, "sequence": str},
    "tick": {"active": str, **FUNNEL_STATE, "measure": dict, "exits": [{"skill": str, "status": str, **FUNNEL_STATE}]},
    "end": {"ticks": int, "summary": {"skills": [{"name": str, "kind": str, "status": str, "reason": str}]},
            "frames": {"gif": str, "ticks": [int]}},
}


def malformed(record: Any) -> str:
    """What the record lacks to be read back, or nothing."""
    kind = record.get("record") if isinstance(record, dict) else None
    if kind not in REQUIRED:
        return "not a run-log record (a JSON object with record: tree, tick or end)"
    for key, shape in REQUIRED[kind].items():
        if key not in record:
            return f"a {kind} record needs {key} ({_name(shape)})"
        problem = _misfit(record[key], shape, key)
        if problem:
            return f"a {kind} record's {problem}"
    for key, shape in OPTIONAL[kind].items():
        problem = _misfit(record[key], shape, key) if key in record else ""
        if problem:
            return f"a {kind} record's {problem}"
    if kind == "tick":
        bad = next((n["status"] for n in record["nodes"] if n["status"] not in STATUSES), None)
        if bad is not None:
            return f"a node's status {bad!r} is not one of " + ", ".join(STATUSES)
        states = list(record.get("exits", ()))
        if "active" in record and "error" in record:  # the active funnel's state: all of it, or none
            lacking = next((key for key in FUNNEL_STATE if key not in record), None)
            if lacking:
                return f"a tick record with an active funnel's error needs {lacking}"
            states.append(record)
        if any(set(state["deformation"]) != set(state["target"]) for state in states):
            return "a tick record's deformation and target name different dimensions"
    return ""


def _misfit(value: Any, shape: Any, where: str) -> str:
    """Where `value` departs from `shape` (e.g. "events[2].kind is not text"), or nothing."""
    if shape == MAP_OF_NUMBERS:
        ok = isinstance(value, dict) and all(_is(v, NUMBER) for v in value.values())
        return "" if ok else f"{where} is not {MAP_OF_NUMBERS}"
    if isinstance(shape, list):
        if not isinstance(value, list):
            return f"{where} is not a list"
        return next((p for i, item in enumerate(value) if (p := _misfit(item, shape[0], f"{where}[{i}]"))), "")
    if isinstance(shape, dict):
        if not isinstance(value, dict):
            return f"{where} is not an object"
        for key, inner in shape.items():
            if key not in value:
                return f"{where} needs {key}"
            if problem := _misfit(value[key], inner, f"{where}.{key}"):
                return problem
        return ""
    return "" if _is(value, shape) else f"{where} is not {_name(shape)}"


def _is(value: Any, kind: type | tuple[type, ...]) -> bool:
    return isinstance(value, kind) and not isinstance(value, bool)  # JSON's true is no number


def _name(shape: Any) -> str:
    if isinstance(shape, list):
        return "a list"
    if isinstance(shape, dict) or shape is dict:
        return "an object"
    if shape == MAP_OF_NUMBERS:
        return shape
    return {str: "text", int: "a whole number", NUMBER: "a number"}.get(shape, "?")
