"""Reads sequence files: YAML (safe_load only) → checked models, with every error at once.

Each error reads `FILE:LINE: path.to.field: message`. The loader composes the YAML once to learn
the line of every key and item, validates with the pydantic models of `schema.py`, parses tree
nodes one kind at a time, resolves `include`s (relative to the including file), and then checks
what the schema cannot: names of skills, subtrees, actuators, sensors and fingers, and cycles.
"""

from __future__ import annotations

import fnmatch
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from pydantic import TypeAdapter, ValidationError

from funnels.names import did_you_mean
from funnels.task import PlantNames, Task, UnknownTask, get_task, registered_tasks
from funnels.tree.schema import (
    NODE_KINDS,
    ActuationDemo,
    ConditionSpec,
    Control,
    FunnelSpec,
    IncludeNode,
    Node,
    OpenLoopSpec,
    SequenceHead,
    Skill,
    SubtreeNode,
)

DEMO_TAGS = ("object", "actuation")  # the tags of `schema.AnyDemo`
SKILL_TAGS = ("funnel", "open_loop", "condition")


class SequenceError(ValueError):
    """Everything wrong with a sequence file, one `FILE:LINE: path: message` per line."""

    def __init__(self, errors: list[str]):
        super().__init__("\n".join(errors))
        self.errors = errors


@dataclass
class Sequence:
    """A checked sequence: the head (scene, control, skills), the parsed tree, where it came from."""

    path: Path
    head: SequenceHead
    skills: dict[str, Any]
    subtrees: dict[str, Node]
    tree: Node
    names: PlantNames
    task: Task
    overrides: list[str] = field(default_factory=list)

    @property
    def name(self) -> str:
        return self.head.sequence

    def memory_path(self, skill: str) -> Path:
        spec = self.skills[skill]
        if getattr(spec, "target_from", None):
            return self.memory_path(spec.target_from)
        relative = spec.memory or f"memories/{self.name}.{skill}.npz"
        return (self.path.parent / relative).resolve()


# ------------------------------------------------------------------------------ YAML with lines
MAX_DEPTH = 64  # a sequence file nests a few levels; deeper is a mistake or an attack
MAX_NODES = 20_000  # after aliases are expanded: an alias bomb expands exponentially
MAX_BYTES = 1_000_000  # a sequence file is a few kB; /dev/zero or a stray data file is not one


class _Lines:
    """Line of every mapping key and sequence item, by path; and duplicate keys found on the way.

    The walk is iterative and bounded: more than MAX_DEPTH levels, more than MAX_NODES nodes once
    aliases are expanded, or an alias that contains itself is an error, found before anything
    expands the document (pydantic would, and so would this walk).
    """

    def __init__(self, root: yaml.Node | None):
        self.lines: dict[tuple[Any, ...], int] = {}
        self.values: dict[tuple[Any, ...], int] = {}  # where a key's value starts (a node's own line)
        self.duplicates: list[tuple[tuple[Any, ...], int]] = []
        self.problem: tuple[int, str] | None = None  # (line, what is wrong): the document must not be used
        if root is not None:
            self._walk(root)

    def _walk(self, root: yaml.Node) -> None:
        stack: list[tuple[yaml.Node, tuple[Any, ...], tuple[int, ...]]] = [(root, (), ())]
        count = 0
        while stack:
            node, path, ancestors = stack.pop()
            count += 1
            line = node.start_mark.line + 1
            if id(node) in ancestors:
                self.problem = (line, "an alias that contains itself (a recursive document) is not allowed")
                return
            if len(path) > MAX_DEPTH:
                self.problem = (line, f"nested deeper than {MAX_DEPTH} levels")
                return
            if count > MAX_NODES:
                self.problem = (line, f"more than {MAX_NODES} nodes once aliases are expanded (an alias bomb?)")
                return
            self.lines.setdefault(path, line)
            inner = (*ancestors, id(node))
            if isinstance(node, yaml.MappingNode):
                seen: set[str] = set()
                for key, value in node.value:
                    name = key.value if isinstance(key, yaml.ScalarNode) else str(key.value)
                    if name in seen:
                        self.duplicates.append((path + (name,), key.start_mark.line + 1))
                    seen.add(name)
                    self.lines[path + (name,)] = key.start_mark.line + 1
                    self.values[path + (name,)] = value.start_mark.line + 1
                    stack.append((value, path + (name,), inner))
            elif isinstance(node, yaml.SequenceNode):
                for i, item in enumerate(node.value):
                    self.lines[path + (i,)] = item.start_mark.line + 1
                    stack.append((item, path + (i,), inner))

    def line(self, path: tuple[Any, ...]) -> int:
        for n in range(len(path), -1, -1):
            if path[:n] in self.lines:
                return self.lines[path[:n]]
        return 1


def _dotted(path: tuple[Any, ...]) -> str:
    return ".".join(str(p) for p in path) if path else "(file)"


@dataclass
class _Errors:
    file: Path
    lines: _Lines
    out: list[str] = field(default_factory=list)
    overridden: dict[tuple[Any, ...], str] = field(default_factory=dict)  # path → the `--set` that wrote it

    def add(self, path: tuple[Any, ...], message: str, line: int | None = None) -> None:
        """An error where it was made: the `--set` argument that wrote the field, else FILE:LINE."""
        for key, assignment in self.overridden.items():
            inside = path[:len(key)] == key
            created = key[:len(path)] == path and path not in self.lines.lines  # the `--set` made this node
            if inside or created:
                self.out.append(f"--set {assignment}: {_dotted(path)}: {message}")
                return
        self.out.append(f"{self.file}:{line or self.lines.line(path)}: {_dotted(path)}: {message}")

    def add_at_value(self, path: tuple[Any, ...], message: str) -> None:
        """For an error about a whole node: the line where the node itself starts."""
        self.add(path, message, self.lines.values.get(path))

    def pydantic(self, error: ValidationError, prefix: tuple[Any, ...] = (), extra: str = "unknown field") -> None:
        for item in error.errors():
            loc = list(item["loc"])
            if len(loc) >= 3 and loc[0] == "skills" and loc[2] in SKILL_TAGS:
                del loc[2]  # the discriminated union's tag is not part of the file's path
            if len(loc) >= 4 and loc[0] == "skills" and loc[2] == "demo" and loc[3] in DEMO_TAGS:
                del loc[3]  # nor is the demonstration's kind
            message = item["msg"].removeprefix("Value error, ")
            if item["type"] == "extra_forbidden":
                message = extra
            elif item["type"] == "missing":
                message = "required field missing"
            elif item["type"] == "union_tag_not_found":
                message = f"a skill needs a type: one of {', '.join(SKILL_TAGS)}"
            elif item["type"] == "union_tag_invalid":
                message = f"unknown skill type {item['input'].get('type')!r} (one of {', '.join(SKILL_TAGS)})"
            self.add(prefix + tuple(loc), message)


# ------------------------------------------------------------------------------ entry points
def _bounded_yaml(text: str) -> tuple[Any, _Lines]:
    """YAML text parsed within MAX_DEPTH and MAX_NODES, or `_YamlProblem(line, message)` (no path: the caller's)."""
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
        lines = _Lines(root)
        if lines.problem is not None:
            raise _YamlProblem(*lines.problem)
        return yaml.safe_load(text), lines
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None) or getattr(error, "context_mark", None)
        problem = getattr(error, "problem", None) or str(error)
        raise _YamlProblem(mark.line + 1 if mark else 1, f"YAML syntax: {problem}") from None
    except RecursionError:  # PyYAML's composer recurses once per level
        raise _YamlProblem(1, "nested deeper than the YAML parser can follow "
                              f"(a sequence file needs a few levels, at most {MAX_DEPTH})") from None


class _YamlProblem(Exception):
    def __init__(self, line: int, message: str):
        super().__init__(message)
        self.line, self.message = line, message


def read_yaml(path: Path, text: str | None = None) -> tuple[Any, _Lines]:
    if text is None:
        try:
            if path.exists() and not path.is_file():
                raise SequenceError([f"{path}:1: (file): not a regular file (a sequence file is YAML text)"])
            with path.open("rb") as f:
                raw = f.read(MAX_BYTES + 1)
        except OSError as error:
            raise SequenceError([f"{path}:1: (file): cannot read: {error.strerror or error}"]) from None
        if len(raw) > MAX_BYTES:
            raise SequenceError([f"{path}:1: (file): larger than {MAX_BYTES // 1000} kB; a sequence file is a few kB"])
        try:
            text = raw.decode("utf-8")  # YAML is UTF-8 here, whatever the machine's locale
        except UnicodeDecodeError as error:
            line = raw[:error.start].count(b"\n") + 1
            raise SequenceError([f"{path}:{line}: (file): not UTF-8 text (byte 0x{raw[error.start]:02x} at "
                                 f"offset {error.start}); a sequence file is YAML in UTF-8"]) from None
    try:
        return _bounded_yaml(text)
    except _YamlProblem as problem:
        raise SequenceError([f"{path}:{problem.line}: (file): {problem.message}"]) from None


def apply_override(data: dict[str, Any], assignment: str) -> tuple[Any, ...]:
    """`--set a.b.0.c=value`: value is read as YAML (numbers, lists, booleans), nothing executed.

    Returns the path it wrote (list indices as ints), so errors there can name the `--set`."""
    if "=" not in assignment:
        raise SequenceError([f"--set {assignment}: expected key=value"])
    key, raw = assignment.split("=", 1)
    parts = [p for p in key.strip().split(".") if p]
    if not parts:
        raise SequenceError([f"--set {assignment}: empty key"])
    try:  # with the file's own bounds: a value nested 3000 deep or an alias bomb is no more welcome here
        value, _ = _bounded_yaml(raw)
    except _YamlProblem as problem:
        said = "is not valid YAML" if problem.message.startswith("YAML syntax") else problem.message
        raise SequenceError([f"--set {assignment}: value {said}"]) from None
    node: Any = data
    written: list[Any] = []
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise SequenceError([f"--set {key}: {part!r} is not an index of the list at {'.'.join(parts[:i])}"])
            written.append(int(part))
            if last:
                node[int(part)] = value
            else:
                node = node[int(part)]
        elif isinstance(node, dict):
            written.append(part)
            if last:
                node[part] = value
            else:
                node = node.setdefault(part, {})
        else:
            raise SequenceError([f"--set {key}: {'.'.join(parts[:i])} is not a mapping or list"])
    return tuple(written)


def load_sequence(path: str | Path, overrides: list[str] | tuple[str, ...] = (),
                  _stack: tuple[Path, ...] = ()) -> Sequence:
    """Reads, validates and resolves a sequence file, or raises SequenceError with every error."""
    path = Path(path)
    data, lines = read_yaml(path)
    errors = _Errors(path, lines)
    for dup_path, line in lines.duplicates:
        errors.add(dup_path, "duplicate key", line)
    if not isinstance(data, dict):
        errors.add((), "a sequence file is a mapping with sequence, scene, control, skills and tree")
        raise SequenceError(errors.out)
    for assignment in overrides:
        errors.overridden[apply_override(data, assignment)] = assignment
    # Every stage runs on what the stages before it could check, so one pass finds every error: a
    # skill that fails its schema is left out of the name checks, but its name still counts as known.
    try:
        head, broken = SequenceHead.model_validate(data), set()
    except ValidationError as error:
        errors.pydantic(error)
        head, broken = _salvage(data)
    task, scene = _scene_of(head.scene, errors)
    if scene is not None and not errors.out:
        head = head.model_copy(update={"scene": scene})

    skills = dict(head.skills)
    subtrees: dict[str, Node] = {}
    resolver = _Resolver(path, errors, skills, subtrees, (*_stack, path.resolve()))
    for name, raw in head.subtrees.items():
        parsed = resolver.node(raw, ("subtrees", name))
        if parsed is not None:
            subtrees[name] = parsed
    tree = resolver.node(head.tree, ("tree",)) if "tree" in data else None
    if task is not None:
        names = task.names(scene)
        _check_names(skills, subtrees, tree, names, errors, broken, resolver.complete)
        _check_expectations(getattr(head, "expect", None), skills, names, errors, broken)
        for where, message in task.check(scene, skills, names):
            errors.add(where, message)
    if errors.out:
        raise SequenceError(errors.out)
    assert tree is not None and task is not None
    return Sequence(path, head, skills, subtrees, tree, names, task, list(overrides))


def _salvage(data: dict[str, Any]) -> tuple[SequenceHead, set[str]]:
    """The parts of a head that failed validation that are valid on their own, for the later checks;
    and the names of the skills that were not (their errors are already reported)."""
    adapter = TypeAdapter(Skill)
    skills, broken = {}, set()
    raw_skills = data.get("skills")
    for name, raw in (raw_skills.items() if isinstance(raw_skills, dict) else ()):
        try:
            skills[str(name)] = adapter.validate_python(raw)
        except ValidationError:
            broken.add(str(name))
    try:
        control = Control.model_validate(data.get("control", {}))
    except ValidationError:
        control = Control()
    subtrees = data.get("subtrees")
    sequence = data.get("sequence")
    head = SequenceHead.model_construct(
        sequence=sequence if isinstance(sequence, str) and sequence else "(invalid)",
        scene=data.get("scene", {}), control=control, skills=skills,
        subtrees=subtrees if isinstance(subtrees, dict) else {}, tree=data.get("tree"))
    return head, broken


def _scene_of(raw: Any, errors: _Errors) -> tuple[Task | None, Any]:
    """The scene validated by the model of the task it names (the one task installed, when it names none)."""
    if not isinstance(raw, dict):
        errors.add_at_value(("scene",), "a scene is a mapping with `task` and that task's fields")
        return None, None
    name = raw.get("task")
    if name is None:
        installed = tuple(registered_tasks())
        if len(installed) != 1:
            errors.add(("scene", "task"), f"required field missing: the task the scene is of, one of "
                       f"{', '.join(installed) or 'none installed'}")
            return None, None
        name = installed[0]
    try:
        task = get_task(name) if isinstance(name, str) else get_task(repr(name))
    except UnknownTask as error:
        errors.add(("scene", "task"), str(error).replace("\n", " "))
        return None, None
    try:
        return task, task.scene_model.model_validate({"task": name, **raw})
    except ValidationError as error:
        errors.pydantic(error, ("scene",), extra=f"not a field of the {name} task's scene")
    try:  # the task's default scene, so the names of skills and the tree can still be checked
        return task, task.scene_model.model_validate({"task": name})
    except ValidationError:
        return None, None


@dataclass
class _Resolver:
    """Parses tree nodes one kind at a time and replaces `include`s by the included file's tree."""

    path: Path
    errors: _Errors
    skills: dict[str, Any]
    subtrees: dict[str, Node]
    stack: tuple[Path, ...]
    complete: bool = True  # False once an include failed: its skills and subtrees are unknown here

    def node(self, raw: Any, where: tuple[Any, ...]) -> Node | None:
        if isinstance(raw, str):
            return raw
        if not isinstance(raw, dict):
            self.errors.add_at_value(where, f"a tree node is a skill name or a mapping, not {type(raw).__name__}")
            return None
        kinds = [k for k in raw if k in NODE_KINDS]
        if len(kinds) != 1:
            found = "none" if not kinds else ", ".join(kinds)
            self.errors.add_at_value(where, f"a tree node has exactly one of {', '.join(NODE_KINDS)} (found {found})")
            return None
        kind = kinds[0]
        fields = dict(raw)
        child = fields[kind]
        if kind in ("sequence", "fallback", "parallel"):
            if not isinstance(child, list) or not child:
                self.errors.add(where + (kind,), "must be a non-empty list of tree nodes")
                return None
            parsed = [self.node(c, where + (kind, i)) for i, c in enumerate(child)]
            if any(p is None for p in parsed):  # reported; the rest is still checked, at its own index
                if all(p is None for p in parsed):
                    return None
                return NODE_KINDS[kind].model_construct(**{**fields, kind: parsed})
            fields[kind] = parsed
        elif kind in ("retry", "timeout"):
            parsed_child = self.node(child, where + (kind,))
            if parsed_child is None:
                return None
            fields[kind] = parsed_child
        try:
            node = NODE_KINDS[kind].model_validate(fields)
        except ValidationError as error:
            self.errors.pydantic(error, where)
            return None
        if isinstance(node, IncludeNode):
            return self.include(node, where)
        return node

    def include(self, node: IncludeNode, where: tuple[Any, ...]) -> Node | None:
        target = (self.path.parent / node.include).resolve()
        if target in self.stack:
            cycle = " -> ".join(p.name for p in (*self.stack, target))
            self.errors.add(where + ("include",), f"include cycle: {cycle}")
            self.complete = False
            return None
        if not target.exists():
            self.errors.add(where + ("include",), f"no such file: {node.include}")
            self.complete = False
            return None
        try:
            included = load_sequence(target, (), self.stack)
        except SequenceError as error:
            self.errors.out.extend(error.errors)
            self.complete = False
            return None
        merges = (("skills", self.skills, included.skills), ("subtrees", self.subtrees, included.subtrees))
        for kind, mine, theirs in merges:
            for name, value in theirs.items():
                if name in mine and mine[name] != value:
                    self.errors.add(where + ("include",), f"{node.include} defines {kind[:-1]} {name!r} differently")
                mine.setdefault(name, value)
        return included.tree


def _child_paths(node: Node, path: tuple[Any, ...]) -> list[tuple[Node, tuple[Any, ...]]]:
    for kind in ("sequence", "fallback", "parallel"):
        if hasattr(node, kind):
            return [(c, path + (kind, i)) for i, c in enumerate(getattr(node, kind))]
    for kind in ("retry", "timeout"):
        if hasattr(node, kind):
            return [(getattr(node, kind), path + (kind,))]
    return []


def _references(node: Node, path: tuple[Any, ...] = ()) -> list[tuple[str, bool, tuple[Any, ...]]]:
    """(name, is_explicit_subtree, where) of every reference below node."""
    if node is None:  # a node that failed to parse (its error is reported)
        return []
    if isinstance(node, str):
        return [(node, False, path)]
    if isinstance(node, SubtreeNode):
        return [(node.subtree, True, path + ("subtree",))]
    return [ref for child, where in _child_paths(node, path) for ref in _references(child, where)]


def _check_names(skills: dict[str, Any], subtrees: dict[str, Node], tree: Node | None, names: PlantNames,
                 errors: _Errors, broken: set[str], references_complete: bool) -> None:
    """Names the schema cannot know. `broken` skills failed their schema (reported already) but exist;
    when an include failed, references are not checked, since its names are unknown."""
    actuators, sensors, fingers = set(names.actuators), names.sensors, set(names.fingers)

    def check_actuators(items: Any, where: tuple[Any, ...]) -> None:
        for i, name in enumerate(items):
            if name not in actuators:
                errors.add(where + (i,) if isinstance(items, list) else where + (name,),
                           f"unknown actuator {name!r}{did_you_mean(name, actuators)}")

    for name, skill in skills.items():
        where = ("skills", name)
        if isinstance(skill, FunnelSpec):
            for key in ("target_dims", "key_dims"):
                for i, pattern in enumerate(getattr(skill, key) or []):
                    if not fnmatch.filter(sensors, pattern):
                        errors.add(where + (key, i), f"{pattern!r} matches no sensor{did_you_mean(pattern, sensors)}")
            check_actuators(skill.actuators, where + ("actuators",))
            if isinstance(skill.demo, ActuationDemo):
                for part in ("lead_in", "drive"):
                    for k, step in enumerate(getattr(skill.demo, part)):
                        check_actuators(step.set, where + ("demo", part, k, "set"))
            for i, finger in enumerate(skill.entry.contact):
                if finger not in fingers:
                    errors.add(where + ("entry", "contact", i),
                               f"unknown finger {finger!r}{did_you_mean(finger, fingers)}")
            for dim in skill.target or {}:
                if dim not in sensors:
                    errors.add(where + ("target", dim), f"unknown sensor {dim!r}{did_you_mean(dim, sensors)}")
                elif not any(fnmatch.fnmatch(dim, p) for p in skill.target_dims):
                    errors.add(where + ("target", dim), f"{dim!r} is not one of the target_dims")
            if skill.target is not None and skill.demo is None and skill.target_from is None:
                missing = [d for p in skill.target_dims for d in fnmatch.filter(sensors, p) if d not in skill.target]
                if missing:
                    errors.add(where + ("target",), f"no target value for {', '.join(missing)}")
            if skill.target_from in broken:
                pass
            elif skill.target_from is not None and not isinstance(skills.get(skill.target_from), FunnelSpec):
                funnels = [n for n, s in skills.items() if isinstance(s, FunnelSpec)]
                errors.add(where + ("target_from",), f"{skill.target_from!r} is not a funnel skill"
                           f"{did_you_mean(skill.target_from, funnels)}")
            elif skill.target_from is not None:
                source = skills[skill.target_from]
                if skill.target_from == name or source.target_from is not None:
                    errors.add(where + ("target_from",), f"{skill.target_from!r} takes its own target from "
                               f"{source.target_from!r}: name the funnel that has the demonstration")
                elif source.demo is None:
                    errors.add(where + ("target_from",), f"{skill.target_from!r} has no demo to share "
                               "(target_from shares a demonstrated target and its memory)")
        elif isinstance(skill, OpenLoopSpec):
            for k, step in enumerate(skill.steps):
                check_actuators(step.set, where + ("steps", k, "set"))
        elif isinstance(skill, ConditionSpec):
            for key in ("contact", "no_contact"):
                for i, finger in enumerate(getattr(skill, key) or []):
                    if finger not in fingers:
                        errors.add(where + (key, i), f"unknown finger {finger!r}{did_you_mean(finger, fingers)}")
            if skill.error_below and skill.error_below.skill not in broken \
                    and not isinstance(skills.get(skill.error_below.skill), FunnelSpec):
                errors.add(where + ("error_below", "skill"), f"{skill.error_below.skill!r} is not a funnel skill")
    roots = ([] if tree is None else [(("tree",), tree)]) + [(("subtrees", n), t) for n, t in subtrees.items()]
    for where, node in roots if references_complete else []:
        for ref, explicit, ref_path in _references(node, where):
            if ref in broken:
                continue
            if explicit and ref not in subtrees:
                errors.add(ref_path, f"unknown subtree {ref!r}{did_you_mean(ref, subtrees)}")
            elif not explicit and ref not in skills and ref not in subtrees:
                errors.add(ref_path, f"unknown skill or subtree {ref!r}{did_you_mean(ref, [*skills, *subtrees])}")
    _check_cycles(subtrees, skills, errors)


def _check_expectations(expect: Any, skills: dict[str, Any], names: PlantNames, errors: _Errors,
                        broken: set[str]) -> None:
    """An expectation names a skill of the file and fingers of the plant."""
    if expect is None:
        return
    fingers = set(names.fingers)
    for name, wanted in expect.skills.items():
        where = ("expect", "skills", name)
        if name not in skills and name not in broken:
            errors.add(where, f"unknown skill {name!r}{did_you_mean(name, skills)}")
        for key in ("touching", "not_touching"):
            for i, finger in enumerate(getattr(wanted, key)):
                if finger not in fingers:
                    errors.add(where + (key, i), f"unknown finger {finger!r}{did_you_mean(finger, fingers)}")


def _check_cycles(subtrees: dict[str, Node], skills: dict[str, Any], errors: _Errors) -> None:
    graph = {name: {ref for ref, _, _ in _references(node) if ref in subtrees and ref not in skills}
             for name, node in subtrees.items()}
    reported: set[frozenset[str]] = set()

    def visit(name: str, trail: list[str]) -> None:
        for nxt in sorted(graph[name]):
            if nxt in trail:
                cycle = trail[trail.index(nxt):] + [nxt]
                key = frozenset(cycle)
                if key not in reported:
                    reported.add(key)
                    errors.add(("subtrees", cycle[0]), f"subtree cycle: {' -> '.join(cycle)}")
                continue
            visit(nxt, [*trail, nxt])

    for name in sorted(graph):
        visit(name, [name])
