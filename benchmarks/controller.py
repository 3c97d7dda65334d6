"""Controller tick and memory lookup cost, the plant's own time excluded. Prints one JSON line.

A tick: 6 actuators × 40 sensors, a free model of six 5-3 MLPs (one per actuator, four sensors
each), stepping with a stored Jacobian. A lookup: nearest (s, Δs) among 10³, 10⁴, 10⁵ tuples.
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


def tick_us(rng: np.random.Generator) -> float:
    J = rng.normal(size=(N_S, N_A)) * 0.1
    plant = linear_plant(J, start=np.full(N_A, 0.2))
    groups = [FreeGroup((f"a{i}",), tuple(f"s{4 * i + k}" for k in range(4))) for i in range(N_A)]
    a = rng.uniform(0, 1, size=(40, N_A))
    samples = {g: (a, np.tanh(a @ rng.normal(size=(N_A, N_S)))) for g in groups}
    free: FreeMotionModel = fit_free_model(plant.actuators, plant.sensors, groups, samples, "bench")
    normaliser = Normaliser(np.full(N_S, -1.0), np.full(N_S, 1.0))
    memory = FunnelMemory(plant.sensors, plant.actuators, normaliser)
    memory.add(plant.read(), np.zeros(N_S), J)
    target = np.zeros(12) + 5.0  # unreachable: the controller keeps stepping
    skill = FunnelSkill("bench", tuple(f"s{i}" for i in range(12)), plant.actuators, target,
                        threshold=1e-9, max_jacobians=10**6, max_ticks=10**6)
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


def lookup_us(rng: np.random.Generator, n: int) -> float:
    sensors, actuators = tuple(f"s{i}" for i in range(N_S)), tuple(f"a{i}" for i in range(N_A))
    memory = FunnelMemory(sensors, actuators, Normaliser(np.zeros(N_S), np.ones(N_S)))
    memory.s, memory.ds = rng.normal(size=(n, N_S)), rng.normal(size=(n, N_S))
    memory.J = np.zeros((n, N_S, N_A))
    memory.skill = ["bench"] * n
    memory.nearest(memory.s[0], memory.ds[0])  # builds the tree once
    queries = [(rng.normal(size=N_S), rng.normal(size=N_S)) for _ in range(200)]
    start = time.perf_counter()
    for s, ds in queries:
        memory.nearest(s, ds)
    return (time.perf_counter() - start) / len(queries) * 1e6


def main() -> None:
    rng = np.random.default_rng(0)
    print(json.dumps({"tick_us": round(tick_us(rng), 1),
                      "lookup_us": {str(n): round(lookup_us(rng, n), 1) for n in (1000, 10000, 100000)},
                      "sensors": N_S, "actuators": N_A}))


if __name__ == "__main__":
    main()
