"""The run judged by the object: a sequence's `expect:` block checked against its report.

In simulation the truth is the object. A funnel that met its threshold while the cube stayed where it was has
not done its skill; an open-loop step that ran to its end has done nothing if the cube fell. A sequence file
says what each skill must do to the object (its turn about the palm normal, its tilt, its translation, which
fingers touch it as the skill ends) and how far the object may sink over the run; `judge` checks the report's
measures of the object against that. It knows no task: it reads the report's `object_delta`,
`contacts_after_n` and `object_max_drop_m`, which any task with an object fills in.
"""

from __future__ import annotations

from typing import Any

from funnels.tree.schema import Expectations

AXES = "xyz"


def _check(what: str, value: float | None, low: float | None, high: float | None) -> dict[str, Any]:
    met = value is not None and (low is None or value >= low) and (high is None or value <= high)
    return {"check": what, "value": None if value is None else round(value, 4),
            "low": low, "high": high, "met": bool(met)}


def judge(report: dict[str, Any], expect: Expectations) -> dict[str, Any]:
    """The verdict: SUCCESS when the run's tree succeeded and every expectation was met, with every check.

    A skill that ran more than once (in a retry) is judged by its last execution. A skill that never ran fails
    each of its checks (value None)."""
    last = {skill["name"]: skill for skill in report.get("skills", [])}
    checks: list[dict[str, Any]] = []
    for name, wanted in expect.skills.items():
        skill = last.get(name, {})
        delta = skill.get("object_delta") or {}
        contacts = skill.get("contacts_after_n")
        if wanted.turn_deg is not None:
            checks.append(_check(f"{name}: turn about the palm normal (deg)", delta.get("yaw_deg"), *wanted.turn_deg))
        if wanted.max_tilt_deg is not None:
            checks.append(_check(f"{name}: tilt (deg)", delta.get("tilt_deg"), None, wanted.max_tilt_deg))
        for axis, (low, high) in wanted.moved_m.items():
            moved = delta.get("translation_m")
            checks.append(_check(f"{name}: moved along {axis} (m)", None if moved is None else
                                 moved[AXES.index(axis)], low, high))
        for finger in wanted.touching:
            checks.append({"check": f"{name}: {finger} touches the object", "met": bool(contacts) and
                           finger in contacts, "value": None if contacts is None else contacts.get(finger)})
        for finger in wanted.not_touching:
            checks.append({"check": f"{name}: {finger} does not touch the object", "met": contacts is not None
                           and finger not in contacts, "value": None if contacts is None else contacts.get(finger)})
    if expect.max_drop_m is not None:
        checks.append(_check("the object's largest drop over the run (m)", report.get("object_max_drop_m"), None,
                             expect.max_drop_m))
    missed = [c["check"] for c in checks if not c["met"]]
    if report.get("status") != "SUCCESS":
        status, reason = report.get("status", "FAILURE"), f"the tree ended {report.get('status')}"
    elif missed:
        status, reason = "FAILURE", "not as expected: " + "; ".join(missed)
    else:
        status, reason = "SUCCESS", f"all {len(checks)} expectations met"
    return {"status": status, "reason": reason, "checks": checks}


MIN_MOVE_M = 0.005  # a variation succeeds only when the object moved as demonstrated, at least this far,
MAX_TILT_DEG = 15.0  # not tilted past this,
MAX_OFF_AXIS_M = 0.010  # and not dropped: it left the grasp if it went this far across the demonstrated axis


def judged_by_the_object(controller_status: str, reason: str, delta: dict[str, Any] | None,
                         demo: Any) -> tuple[str, str]:
    """A variation's verdict: the controller's SUCCESS counts only if the object moved as demonstrated.

    In simulation the truth is the object, not the controller's own error. Without an object pose
    (an analytic plant) or a demonstrated translation there is nothing to judge by, and the
    controller's status stands.
    """
    if controller_status != "SUCCESS" or delta is None or demo is None or not getattr(demo, "translate_m", 0.0):
        return controller_status, reason
    axis = "xyz".index(demo.axis)
    moved = delta["translation_m"][axis] * (1.0 if demo.translate_m > 0 else -1.0)
    across = max(abs(v) for k, v in enumerate(delta["translation_m"]) if k != axis)
    if moved < MIN_MOVE_M:
        return "FAILURE", f"the cube moved {moved * 1000:+.1f} mm along the demonstrated {demo.axis} " \
                          f"(< {MIN_MOVE_M * 1000:.0f} mm); the controller: {reason}"
    if delta["tilt_deg"] > MAX_TILT_DEG:
        return "FAILURE", f"the cube tilted {delta['tilt_deg']:.0f}° (> {MAX_TILT_DEG:.0f}°)"
    if across > MAX_OFF_AXIS_M:
        return "FAILURE", f"the cube left the grasp: {across * 1000:.0f} mm across {demo.axis}"
    return "SUCCESS", reason
