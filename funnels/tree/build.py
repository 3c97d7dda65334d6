"""From a checked sequence to a py_trees tree of leaves on a rig.

Subtrees are expanded where they are referenced (each reference is its own instance); every node
gets a stable id from its position (`0`, `0.1`, `0.1.2`), which the log and `inspect` use.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import ParallelPolicy

from funnels.controller import FunnelSkill
from funnels.jacobian import Settling
from funnels.memory import FunnelMemory
from funnels.task import Rig
from funnels.tree.leaves import ConditionLeaf, FunnelLeaf, OpenLoopLeaf, RigLeaf, TickTimeout
from funnels.tree.loader import Sequence
from funnels.tree.rig import select_dims
from funnels.tree.schema import (
    ConditionSpec,
    FallbackNode,
    FunnelSpec,
    Node,
    OpenLoopSpec,
    ParallelNode,
    RetryNode,
    SequenceNode,
    SubtreeNode,
    TimeoutNode,
)


@dataclass(frozen=True)
class NodeInfo:
    """A node of the built tree, as the log records it once."""

    id: str
    name: str
    kind: str
    depth: int


def funnel_skill(name: str, spec: FunnelSpec, sequence: Sequence, target_full: np.ndarray | None,
                 demo_start: np.ndarray | None = None) -> FunnelSkill:
    """The controller's view of a funnel: dims resolved, target from the file or the demonstration.

    With `target_mode: change` the target is the demonstration's change of Δs (its last Δs minus
    the Δs it began from); the controller adds it to the Δs the skill starts from.
    """
    dims = select_dims(sequence.names.sensors, spec.target_dims)
    rows = [sequence.names.sensors.index(d) for d in dims]
    change = spec.target_mode == "change"
    if spec.target is not None:
        target = np.array([spec.target[d] for d in dims])
    else:
        assert target_full is not None, f"skill {name} has no recorded demonstration target"
        target = target_full[rows]
    if change:
        if demo_start is None:
            raise ValueError(f"skill {name}: target_mode: change, but its memory has no demonstration start "
                             "(recorded before target_mode existed): record the demonstration again with --fresh")
        target = target - demo_start[rows]
    control = sequence.head.control
    return FunnelSkill(name, dims, tuple(spec.actuators), target, spec.threshold,
                       spec.max_jacobians or control.max_jacobians, spec.max_ticks or control.max_ticks,
                       spec.probe_amplitude, spec.max_step, spec.track, spec.patience, spec.broyden,
                       target_is_change=change,
                       settling=Settling(spec.settle_tolerance, max_periods=spec.settle_max_periods),
                       reuse_radius=spec.reuse_radius, step_rule=spec.step, damping=spec.damping,
                       estimator=spec.jacobian)


class TreeBuilder:
    def __init__(self, sequence: Sequence, rig: Rig, memories: dict[str, FunnelMemory],
                 skills: dict[str, FunnelSkill]):
        self.sequence, self.rig, self.memories, self.skills = sequence, rig, memories, skills
        self.nodes: dict[int, NodeInfo] = {}  # id(behaviour) -> info
        self.leaves: list[RigLeaf] = []

    def build(self) -> Behaviour:
        return self._node(self.sequence.tree, "0", 0)

    def _node(self, node: Node, node_id: str, depth: int) -> Behaviour:
        seq = self.sequence
        if isinstance(node, str) and node in seq.subtrees and node not in seq.skills:
            node = SubtreeNode(subtree=node)
        if isinstance(node, SubtreeNode):
            inner = self._node(seq.subtrees[node.subtree], node_id, depth)
            return inner
        if isinstance(node, str):
            return self._leaf(node, node_id, depth)
        children: list[Behaviour]
        if isinstance(node, SequenceNode | FallbackNode | ParallelNode):
            kind = {SequenceNode: "sequence", FallbackNode: "fallback", ParallelNode: "parallel"}[type(node)]
            items = getattr(node, kind)
            children = [self._node(c, f"{node_id}.{i}", depth + 1) for i, c in enumerate(items)]
            name = node.name or kind
            if kind == "sequence":
                behaviour: Behaviour = py_trees.composites.Sequence(name, memory=True, children=children)
            elif kind == "fallback":
                behaviour = py_trees.composites.Selector(name, memory=True, children=children)
            else:
                assert isinstance(node, ParallelNode)
                policy = (ParallelPolicy.SuccessOnAll(synchronise=True) if node.policy == "success_on_all"
                          else ParallelPolicy.SuccessOnOne())
                behaviour = py_trees.composites.Parallel(name, policy=policy, children=children)
                kind = f"parallel ({node.policy})"
        elif isinstance(node, RetryNode):
            child = self._node(node.retry, f"{node_id}.0", depth + 1)
            behaviour = py_trees.decorators.Retry(node.name or f"retry ×{node.times}", child, node.times)
            kind = "retry"
        else:
            assert isinstance(node, TimeoutNode)
            child = self._node(node.timeout, f"{node_id}.0", depth + 1)
            behaviour = TickTimeout(node.name or f"timeout {node.ticks} ticks", child, node.ticks)
            kind = "timeout"
        self.nodes[id(behaviour)] = NodeInfo(node_id, behaviour.name, kind, depth)
        return behaviour

    def _leaf(self, name: str, node_id: str, depth: int) -> RigLeaf:
        spec = self.sequence.skills[name]
        threshold = self.sequence.head.control.contact_threshold
        leaf: RigLeaf
        if isinstance(spec, FunnelSpec):
            leaf = FunnelLeaf(name, self.rig, self.skills[name], self.memories[name], spec.entry, threshold)
        elif isinstance(spec, OpenLoopSpec):
            leaf = OpenLoopLeaf(name, self.rig, spec, self.sequence.head.control.rate_hz)
        else:
            assert isinstance(spec, ConditionSpec)
            leaf = ConditionLeaf(name, self.rig, spec, threshold, self.skills)
        self.nodes[id(leaf)] = NodeInfo(node_id, name, leaf.kind, depth)
        self.leaves.append(leaf)
        return leaf


def skills_the_tree_uses(sequence: Sequence) -> set[str]:
    """The skills a run needs: the tree's leaves, the funnels their conditions read, and the funnels
    whose demonstrated target they share. A skill the file declares but the tree leaves out (as
    `--set "tree={sequence: [clamp, shift, gait]}"` does) is neither demonstrated nor built."""
    used = {node["name"] for node in describe_tree(sequence) if node["name"] in sequence.skills
            and node["kind"] == sequence.skills[node["name"]].type}
    for name in list(used):
        spec = sequence.skills[name]
        if isinstance(spec, ConditionSpec) and spec.error_below is not None:
            used.add(spec.error_below.skill)
    for name in list(used):
        spec = sequence.skills[name]
        if isinstance(spec, FunnelSpec) and spec.target_from is not None:
            used.add(spec.target_from)
    return used


def describe_tree(sequence: Sequence) -> list[dict[str, Any]]:
    """The tree's nodes (id, name, kind, depth) in drawing order, without building a plant.

    The same ids and names as `TreeBuilder` gives the nodes it builds (a test holds them equal), so
    `funnels show` draws what `funnels run` logs.
    """
    out: list[dict[str, Any]] = []

    def walk(node: Node, node_id: str, depth: int) -> None:
        if isinstance(node, str) and node in sequence.subtrees and node not in sequence.skills:
            node = SubtreeNode(subtree=node)
        if isinstance(node, SubtreeNode):
            walk(sequence.subtrees[node.subtree], node_id, depth)
            return
        if isinstance(node, str):
            out.append({"id": node_id, "name": node, "kind": sequence.skills[node].type, "depth": depth})
            return
        for kind, cls in (("sequence", SequenceNode), ("fallback", FallbackNode), ("parallel", ParallelNode)):
            if isinstance(node, cls):
                label = f"parallel ({node.policy})" if kind == "parallel" else kind
                out.append({"id": node_id, "name": node.name or kind, "kind": label, "depth": depth})
                for i, child in enumerate(getattr(node, kind)):
                    walk(child, f"{node_id}.{i}", depth + 1)
                return
        if isinstance(node, RetryNode):
            out.append({"id": node_id, "name": node.name or f"retry ×{node.times}", "kind": "retry", "depth": depth})
            walk(node.retry, f"{node_id}.0", depth + 1)
        elif isinstance(node, TimeoutNode):
            out.append({"id": node_id, "name": node.name or f"timeout {node.ticks} ticks", "kind": "timeout",
                        "depth": depth})
            walk(node.timeout, f"{node_id}.0", depth + 1)

    walk(sequence.tree, "0", 0)
    return out


def ordered_nodes(root: Behaviour, nodes: dict[int, NodeInfo]) -> list[tuple[NodeInfo, Behaviour]]:
    """Depth-first, parents before children: the order the tree is drawn in."""
    return [(nodes[id(b)], b) for b in _preorder(root)]


def _preorder(root: Behaviour) -> list[Behaviour]:
    out = [root]
    for child in root.children:
        out += _preorder(child)
    return out
