"""The sequence file, as pydantic models: what `validate` checks and `funnels schema` publishes.

Every model forbids unknown keys. Tree nodes are a tagged union keyed by their one composite key
(`sequence`, `fallback`, `parallel`, `retry`, `timeout`, `subtree`, `include`) or a plain name;
`funnels/tree/loader.py` dispatches on that key so each error names one node kind, not all of them.
"""

from __future__ import annotations

import re
from typing import Annotated, Any, Literal, Union

from pydantic import AfterValidator, BaseModel, ConfigDict, Discriminator, Field, Tag, create_model, model_validator


class Strict(BaseModel):
    # YAML reads .nan and .inf as numbers; no field of a sequence file wants them
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


Fraction = Annotated[float, Field(ge=0.0, le=1.0)]
NAME_PATTERN = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,79}")


def _a_name(name: str) -> str:
    """Sequence and skill names become file names (memories/<sequence>.<skill>.npz): no paths in them."""
    if not NAME_PATTERN.fullmatch(name):
        raise ValueError(f"{name!r} is not a name: up to 80 letters, digits, '_', '-' or '.', not starting "
                         f"with '.' or '-' (it names files)")
    return name


Name = Annotated[str, AfterValidator(_a_name)]


class SceneBase(Strict):
    """What every task's scene has. A task's own model adds `task: Literal[<name>]` and its fields
    (`funnels/task.py`); a field the chosen task does not use is then an unknown field."""

    disabled_actuators: list[str] = Field(default_factory=list, description="stay vented, ignore commands")


class Control(Strict):
    rate_hz: float = Field(5.0, gt=0.0, le=100.0, description="ticks per simulated second (the paper: 5 Hz)")
    max_jacobians: int = Field(5, ge=1, le=100, description="default for every funnel")
    max_ticks: int = Field(3000, ge=1, le=1_000_000, description="the whole run stops after this many ticks")
    contact_threshold: float = Field(0.01, gt=0.0, le=1.0, description="normalised |Δs| that counts as contact")


class Step(Strict):
    set: dict[str, Fraction] = Field(default_factory=dict, description="actuator set-points, normalised air "
                                     "mass; none: hold the actuation as it is for hold_s")
    over_s: float = Field(1.0, ge=0.0, le=60.0, description="linear ramp from the present actuation")
    hold_s: float = Field(0.0, ge=0.0, le=60.0)

    @model_validator(mode="after")
    def _does_something(self) -> Step:
        if not self.set and self.hold_s <= 0.0:
            raise ValueError("a step sets actuators, or holds (hold_s > 0), or both")
        return self


class Demo(Strict):
    """The operator's motion of the object, in the palm frame, with the actuation held (the paper's)."""

    model_config = ConfigDict(extra="forbid", frozen=True, json_schema_extra={"oneOf": [
        {"required": ["translate_m"]}, {"required": ["rotate_deg"]}, {"required": ["push_n"]}]})

    translate_m: float = Field(0.0, ge=-0.05, le=0.05)
    rotate_deg: float = Field(0.0, ge=-180.0, le=180.0)
    push_n: float = Field(0.0, ge=-5.0, le=5.0)
    axis: Literal["x", "y", "z"] = "x"
    over_s: float = Field(2.0, gt=0.0, le=30.0)

    @model_validator(mode="after")
    def _one_motion(self) -> Demo:
        if sum(v != 0.0 for v in (self.translate_m, self.rotate_deg, self.push_n)) != 1:
            raise ValueError("give exactly one of translate_m, rotate_deg, push_n")
        return self


class ActuationDemo(Strict):
    """A demonstration by actuation (teleoperation): the operator drives chosen actuators along a path of
    set-points, and the skill's target is the Δs at its end. `lead_in` first brings the hand to where the skill
    starts (the skills before it, open loop); it is not part of the demonstration, and with
    `target_mode: change` the change is counted from its end. Why a second kind: an operator who turns the
    object by hand drags the pads round with it and winds the fingers' twists one way; the hand's own turn,
    with its pads driven by the chambers, winds them the other. A target the hand's actuators can reach comes
    from the hand moving itself."""

    lead_in: list[Step] = Field(default_factory=list, description="open-loop steps to the skill's start")
    drive: list[Step] = Field(min_length=1, description="the demonstrated path; the target is its last Δs")


def _demo_kind(value: Any) -> str:
    """Which kind of demonstration a `demo:` mapping is: by actuation if it drives actuators, else by object."""
    if isinstance(value, dict):
        return "actuation" if {"drive", "lead_in"} & set(value) else "object"
    return "actuation" if isinstance(value, ActuationDemo) else "object"


AnyDemo = Annotated[Annotated[Demo, Tag("object")] | Annotated[ActuationDemo, Tag("actuation")],
                    Discriminator(_demo_kind)]


class Entry(Strict):
    contact: list[str] = Field(default_factory=list, description="fingers that must touch the object")
    max_error: float | None = Field(None, gt=0.0, description="the funnel's entry radius on ‖e‖")


class FunnelSpec(Strict):
    model_config = ConfigDict(extra="forbid", frozen=True,
                              json_schema_extra={
                                  "anyOf": [{"required": ["demo"]}, {"required": ["target"]},
                                            {"required": ["target_from"]}],
                                  "if": {"properties": {"target_mode": {"const": "change"}},
                                         "required": ["target_mode"]},
                                  "then": {"anyOf": [{"required": ["demo"]}, {"required": ["target_from"]}]}})

    type: Literal["funnel"]
    demo: AnyDemo | None = Field(None, description="the operator moves the object (translate_m, rotate_deg or "
                                 "push_n), or drives the actuators (drive, lead_in)")
    target: dict[str, float] | None = Field(None, description="an explicit Δs target per dimension")
    target_dims: list[str] = Field(min_length=1, description="sensor names; * and ? match")
    actuators: list[str] = Field(min_length=1)
    threshold: float = Field(0.05, gt=0.0, le=10.0, description="success when ‖e‖ (normalised) is below")
    entry: Entry = Entry()
    memory: str | None = Field(None, description="the funnel's .npz, relative to this file")
    max_jacobians: int | None = Field(None, ge=1, le=100)
    max_ticks: int | None = Field(None, ge=1, le=1_000_000)
    probe_amplitude: float = Field(0.04, ge=-0.5, le=0.5,
                                   description="Δa of the probes; a negative one explores downwards first")
    max_step: float | None = Field(None, gt=0.0, le=1.0)
    track: bool = Field(False, description="keep regulating after success (for parallels)")
    patience: int | None = Field(None, ge=1, le=100, description="ticks without progress before a new Jacobian")
    broyden: bool = Field(False, description="refine the Jacobian after every step (Broyden's secant update); "
                          "the same as jacobian: broyden")
    jacobian: Literal["probe", "broyden", "rls", "kalman"] = Field(
        "probe", description="how the funnel's Jacobians are estimated: probe (explore and return, the paper's), "
                             "or a probe refined after every step by broyden, rls (recursive least squares with "
                             "forgetting) or kalman (the entries as a Kalman filter's state)")
    step: Literal["transpose", "columns", "damped"] = Field(
        "transpose", description="transpose: a ← a − α·Jᵀe with Buss's α (the paper); columns: the same on J with "
                                 "unit columns, so a weak actuator takes its share; damped: damped least squares")
    damping: float = Field(0.1, gt=0.0, le=10.0, description="the damped step's λ, a fraction of J's largest "
                           "singular value")
    settle_tolerance: float = Field(0.02, gt=0.0, le=1.0, description="a probe reads once the change over the "
                                    "last period is under this fraction of the change since its command")
    settle_max_periods: int = Field(8, ge=1, le=100, description="or after this many control periods")
    key_dims: list[str] | None = Field(None, min_length=1, description="the sensors a stored Jacobian is found "
                                       "by (their s and Δs; * and ? match); default all")
    reuse_radius: float = Field(0.5, gt=0.0, le=100.0, description="a stored Jacobian is reused only when its "
                                "normalised (s, Δs) key lies this near the present state; else probe")
    target_from: str | None = Field(None, description="use that funnel's target and memory (the same funnel)")
    target_mode: Literal["absolute", "change"] = Field(
        "absolute", description="absolute: reach the demonstration's last Δs (the paper); change: add the "
                                "demonstration's change of Δs to the Δs the skill starts from")

    @model_validator(mode="after")
    def _has_target(self) -> FunnelSpec:
        if self.probe_amplitude == 0.0:
            raise ValueError("probe_amplitude must not be 0")
        if self.broyden and self.jacobian not in ("probe", "broyden"):
            raise ValueError(f"broyden: true and jacobian: {self.jacobian} name two estimators: give one")
        if self.demo is None and self.target is None and self.target_from is None:
            raise ValueError("a funnel needs a target: give demo, target or target_from")
        if self.target_mode == "change" and self.demo is None and self.target_from is None:
            raise ValueError("target_mode: change needs a demo (the change is the demonstration's)")
        return self


class OpenLoopSpec(Strict):
    type: Literal["open_loop"]
    steps: list[Step] = Field(min_length=1)


class ErrorBelow(Strict):
    skill: str
    bound: float = Field(gt=0.0)


class ConditionSpec(Strict):
    model_config = ConfigDict(extra="forbid", frozen=True, json_schema_extra={"oneOf": [
        {"required": ["contact"]}, {"required": ["no_contact"]}, {"required": ["error_below"]}]})

    type: Literal["condition"]
    contact: list[str] | None = Field(None, description="SUCCESS while all these fingers touch the object")
    no_contact: list[str] | None = Field(None, description="SUCCESS while none of these touch it")
    error_below: ErrorBelow | None = None

    @model_validator(mode="after")
    def _one_test(self) -> ConditionSpec:
        if sum(x is not None for x in (self.contact, self.no_contact, self.error_below)) != 1:
            raise ValueError("give exactly one of contact, no_contact, error_below")
        return self


Skill = Annotated[FunnelSpec | OpenLoopSpec | ConditionSpec, Field(discriminator="type")]


# ---------------------------------------------------------------------------------- tree nodes
class SequenceNode(Strict):
    sequence: list[Node] = Field(min_length=1)
    name: str | None = None


class FallbackNode(Strict):
    fallback: list[Node] = Field(min_length=1)
    name: str | None = None


class ParallelNode(Strict):
    parallel: list[Node] = Field(min_length=1)
    policy: Literal["success_on_all", "success_on_one"] = "success_on_all"
    name: str | None = None


class RetryNode(Strict):
    retry: Node
    times: int = Field(2, ge=1, le=100, description="attempts in all")
    name: str | None = None


class TimeoutNode(Strict):
    timeout: Node
    ticks: int = Field(ge=1, le=1_000_000)
    name: str | None = None


class SubtreeNode(Strict):
    subtree: str


class IncludeNode(Strict):
    include: str = Field(description="another sequence file; its tree, skills and subtrees")


Node = str | SequenceNode | FallbackNode | ParallelNode | RetryNode | TimeoutNode | SubtreeNode | IncludeNode
NODE_KINDS: dict[str, type[Strict]] = {
    "sequence": SequenceNode, "fallback": FallbackNode, "parallel": ParallelNode, "retry": RetryNode,
    "timeout": TimeoutNode, "subtree": SubtreeNode, "include": IncludeNode,
}
for _model in NODE_KINDS.values():
    _model.model_rebuild()


Range = tuple[float, float]


class SkillExpectation(Strict):
    """How the object must have moved over one skill, and what must touch it as the skill ends, for the skill
    to count as done (in simulation the truth is the object, not the controller's error)."""

    turn_deg: Range | None = Field(None, description="[low, high]: its turn about the palm normal, degrees, "
                                   "counter-clockwise positive")
    max_tilt_deg: float | None = Field(None, ge=0.0, le=180.0, description="its tilt out of the palm's plane")
    moved_m: dict[Literal["x", "y", "z"], Range] = Field(default_factory=dict, description="axis → [low, high]: "
                                                          "its translation, palm frame")
    touching: list[str] = Field(default_factory=list, description="fingers that touch it as the skill ends")
    not_touching: list[str] = Field(default_factory=list, description="fingers that do not")

    @model_validator(mode="after")
    def _ranges_in_order(self) -> SkillExpectation:
        for name, pair in [("turn_deg", self.turn_deg), *((f"moved_m.{a}", r) for a, r in self.moved_m.items())]:
            if pair is not None and pair[0] > pair[1]:
                raise ValueError(f"{name}: [low, high] with low ≤ high, not {list(pair)}")
        return self


class Expectations(Strict):
    """What the run must do to the object (`funnels run` judges it; exit 1 when it did not)."""

    skills: dict[Name, SkillExpectation] = Field(default_factory=dict)
    max_drop_m: float | None = Field(None, gt=0.0, le=1.0, description="how far the object may sink below its "
                                     "start over the whole run (where the task measures it)")


class SequenceHead(Strict):
    """The file without its tree nodes (the loader parses those itself, one kind at a time).

    `scene` is read as a mapping here and validated by the model of the task it names; after
    loading it holds that model.
    """

    sequence: Name
    scene: Any = Field(default_factory=dict)
    control: Control = Control()
    skills: dict[Name, Skill] = Field(default_factory=dict)
    subtrees: dict[Name, Any] = Field(default_factory=dict)
    tree: Any
    expect: Expectations | None = None


def sequence_file_model(scene_models: list[type[BaseModel]]) -> type[BaseModel]:
    """The whole file as one model, its scene a union of the tasks' scene models (for the schema)."""
    scene: Any = scene_models[0] if len(scene_models) == 1 else Annotated[Union[tuple(scene_models)],  # noqa: UP007
                                                                           Field(discriminator="task")]
    return create_model("SequenceFile", __base__=Strict, __doc__="A whole sequence file.",
                        sequence=(Name, Field(description="the sequence's name")),
                        scene=(scene, Field(description="where the skills run: `task` names the plant")),
                        control=(Control, Control()), skills=(dict[Name, Skill], Field(default_factory=dict)),
                        subtrees=(dict[Name, Node], Field(default_factory=dict)), tree=(Node, ...),
                        expect=(Expectations | None, Field(None, description="the object's motion the run must "
                                                                 "make, judged after it")))


def json_schema(scene_models: list[type[BaseModel]]) -> dict[str, Any]:
    schema = sequence_file_model(scene_models).model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "funnels sequence file"
    return schema
