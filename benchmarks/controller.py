"""Controller tick and memory lookup cost, the plant's own time excluded. Prints one JSON line.

A tick: 6 actuators × 40 sensors, a free model of six 5-3 MLPs (one per actuator, four sensors
each). Two figures: `tick_stepping_us`, every tick a Jacobian-transpose step with one stored
Jacobian (it never gives up on it); `tick_probing_us`, the target out of reach and the memory
empty, so the controller probes again and again (explore, settle, return, settle) and steps once
between probes. A lookup: nearest (s, Δs) among 10³, 10⁴, 10⁵ tuples of funnel-like data (80-D
keys driven by 8 latent causes), with the share of exact answers.
"""

from __future__ import annotations

import json
import time

import numpy as np

from funnels.controller import Deformation, FunnelController, FunnelSkill, Status
from funnels.deformation import FreeGroup, FreeMotionModel, Normaliser, fit_free_model
from funnels.memory import FunnelMemory
from funnels.plant import linear_plant

N_S, N_A = 40, 6


def tick_us(rng: np.random.Generator, probing: bool) -> float:
    J = rng.normal(size=(N_S, N_A)) * 0.1
    plant = linear_plant(J, start=np.full(N_A, 0.2))
    groups = [FreeGroup((f"a{i}",), tuple(f"s{4 * i + k}" for k in range(4))) for i in range(N_A)]
    a = rng.uniform(0, 1, size=(40, N_A))
    samples = {g: (a, np.tanh(a @ rng.normal(size=(N_A, N_S)))) for g in groups}
    free: FreeMotionModel = fit_free_model(plant.actuators, plant.sensors, groups, samples, "bench")
    normaliser = Normaliser(np.full(N_S, -1.0), np.full(N_S, 1.0))
    memory = FunnelMemory(plant.sensors, plant.actuators, normaliser)
    if not probing:
        memory.add(plant.read(), np.zeros(N_S), J)
    target = np.zeros(12) + 5.0  # unreachable: the controller keeps stepping, or probing
    skill = FunnelSkill("bench", tuple(f"s{i}" for i in range(12)), plant.actuators, target,
                        threshold=1e-9, max_jacobians=10**6, max_ticks=10**6,
                        patience=1 if probing else 10**9)
    controller = FunnelController(plant, skill, Deformation(free, normaliser), memory)
    n = 2000
    start = time.perf_counter()
    for _ in range(n):
        if controller.tick() is not Status.RUNNING:
            raise RuntimeError(controller.reason)
    total = time.perf_counter() - start
    start = time.perf_counter()
    for _ in range(n):  # the plant's share of a tick: two reads of state and one command
        plant.read(), plant.actuation(), plant.command(plant.actuation())
    return (total - (time.perf_counter() - start)) / n * 1e6


def funnel_like(rng: np.random.Generator, n: int, mixing: np.ndarray) -> np.ndarray:
    """(s, Δs) rows driven by 8 latent causes (6 actuators, the object's pose) plus sensor noise."""
    latent = rng.uniform(0, 1, size=(n, mixing.shape[0]))
    return np.tanh(latent @ mixing) + rng.normal(0, 0.01, size=(n, mixing.shape[1]))


def lookup(rng: np.random.Generator, n: int) -> tuple[float, float]:
    """µs per lookup, and how often it returns the exact nearest neighbour (brute force)."""
    sensors, actuators = tuple(f"s{i}" for i in range(N_S)), tuple(f"a{i}" for i in range(N_A))
    memory = FunnelMemory(sensors, actuators, Normaliser(np.full(N_S, -1.0), np.full(N_S, 1.0)))
    mixing = rng.normal(size=(8, 2 * N_S))
    rows = funnel_like(rng, n, mixing)
    memory.s, memory.ds = rows[:, :N_S], rows[:, N_S:]
    memory.J = np.zeros((n, N_S, N_A))
    memory.skill = ["bench"] * n
    memory.nearest(memory.s[0], memory.ds[0])  # builds the index once
    queries = funnel_like(rng, 200, mixing)
    start = time.perf_counter()
    found = [memory.nearest(q[:N_S], q[N_S:]) for q in queries]
    elapsed = (time.perf_counter() - start) / len(queries) * 1e6
    keys = np.hstack([memory.normaliser.absolute(memory.s), memory.ds / memory.normaliser.span])
    exact = [int(np.argmin(np.linalg.norm(keys - memory.key(q[:N_S], q[N_S:]), axis=1))) for q in queries]
    return elapsed, float(np.mean([f == e for f, e in zip(found, exact, strict=True)]))


def main() -> None:
    rng = np.random.default_rng(0)
    stepping, probing = tick_us(rng, probing=False), tick_us(rng, probing=True)
    lookups = {str(n): lookup(rng, n) for n in (1000, 10000, 100000)}
    print(json.dumps({"tick_stepping_us": round(stepping, 1), "tick_probing_us": round(probing, 1),
                      "lookup_us": {n: round(us, 1) for n, (us, _) in lookups.items()},
                      "lookup_exact_fraction": {n: round(hit, 3) for n, (_, hit) in lookups.items()},
                      "sensors": N_S, "actuators": N_A}))


if __name__ == "__main__":
    main()
