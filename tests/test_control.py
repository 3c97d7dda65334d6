"""The control core on analytic plants: Jacobians, the free model, the funnel loop, the memory."""

from pathlib import Path

import numpy as np
import pytest

from funnels.controller import Deformation, FunnelController, FunnelSkill, Status, buss_step
from funnels.deformation import MLP, FreeGroup, FreeMotionModel, ModelFileError, Normaliser, fit_free_model
from funnels.jacobian import BroydenUpdate, ProbeRun, deformation_jacobian
from funnels.memory import FunnelMemory
from funnels.plant import AnalyticPlant, linear_plant


def no_free_model(plant) -> FreeMotionModel:
    """A plant with no free motion of its own: f_free ≡ 0, so Δs = s."""
    return FreeMotionModel(plant.actuators, plant.sensors, [], [], np.zeros(len(plant.sensors)), "analytic")


def run(plant, skill, memory=None, free=None, normaliser=None, max_ticks=400):
    free = free or no_free_model(plant)
    normaliser = normaliser or Normaliser(np.zeros(len(plant.sensors)), np.ones(len(plant.sensors)))
    memory = memory if memory is not None else FunnelMemory(plant.sensors, plant.actuators, normaliser)
    controller = FunnelController(plant, skill, Deformation(free, normaliser), memory)
    for _ in range(max_ticks):
        if controller.tick() is not Status.RUNNING:
            break
        plant.advance(0.2)
    return controller, memory


def probe(plant, columns, amplitude=0.05):
    p = ProbeRun(plant.actuation(), columns, amplitude)
    while not p.done:
        plant.command(p.tick(plant.read(), plant.actuation()))
        plant.advance(0.2)
    return p


def test_probed_jacobian_of_a_linear_plant_is_exact():
    rng = np.random.default_rng(0)
    J = rng.normal(size=(7, 4))
    plant = linear_plant(J, offset=rng.normal(size=7), start=np.full(4, 0.5))
    p = probe(plant, [0, 1, 2, 3])
    np.testing.assert_allclose(p.ds_da, J, atol=1e-9)
    assert p.moved.all()


def test_probe_at_the_upper_bound_explores_downwards_and_disabled_columns_are_zero():
    J = np.array([[1.0, 2.0, 3.0], [0.5, -1.0, 4.0]])
    plant = linear_plant(J, start=np.array([1.0, 0.3, 0.3]))
    plant.disable("a2")
    p = probe(plant, [0, 1, 2])
    np.testing.assert_allclose(p.ds_da[:, :2], J[:, :2], atol=1e-9)
    assert list(p.moved) == [True, True, False]
    full = deformation_jacobian(p.ds_da, np.ones((2, 3)), [0, 1, 2], p.moved, 3)
    np.testing.assert_allclose(full[:, 2], 0.0)
    np.testing.assert_allclose(full[:, :2], J[:, :2] - 1.0, atol=1e-9)


def test_mlp_derivative_matches_finite_differences_and_fits_a_smooth_map():
    rng = np.random.default_rng(1)
    x = rng.uniform(0, 1, size=(200, 2))
    y = np.column_stack([np.tanh(2 * x[:, 0]) + 0.3 * x[:, 1] ** 2, np.sin(x[:, 0] + x[:, 1])])
    net = MLP.fit(x, y, hidden=(5, 3))
    test = rng.uniform(0, 1, size=(100, 2))
    truth = np.column_stack([np.tanh(2 * test[:, 0]) + 0.3 * test[:, 1] ** 2, np.sin(test[:, 0] + test[:, 1])])
    residual = net.predict(test) - truth
    assert 1 - np.sum(residual**2) / np.sum((truth - truth.mean(0)) ** 2) > 0.999
    for point in test[:5]:
        h = 1e-6
        numeric = np.column_stack([(net.predict(point + h * e)[0] - net.predict(point - h * e)[0]) / (2 * h)
                                   for e in np.eye(2)])
        np.testing.assert_allclose(net.derivative(point), numeric, atol=1e-6)


def test_free_model_round_trips_and_refuses_another_plant(tmp_path):
    rng = np.random.default_rng(2)
    a = rng.uniform(0, 1, size=(50, 2))
    s = np.column_stack([a[:, 0] ** 2, a[:, 0] * a[:, 1], np.zeros(50)])
    group = FreeGroup(("a0", "a1"), ("s0", "s1"))
    model = fit_free_model(("a0", "a1"), ("s0", "s1", "s2"), [group], {group: (a, s)}, "hand-A")
    model.save(tmp_path / "free.npz")
    loaded = FreeMotionModel.load(tmp_path / "free.npz", fingerprint="hand-A")
    np.testing.assert_array_equal(loaded.predict(a[3]), model.predict(a[3]))
    np.testing.assert_array_equal(loaded.jacobian(a[3]), model.jacobian(a[3]))
    assert np.all(model.jacobian(a[3])[2] == 0)  # no group predicts s2
    with pytest.raises(ModelFileError, match=r"another|recalibrate"):
        FreeMotionModel.load(tmp_path / "free.npz", fingerprint="hand-B")


def test_error_falls_monotonically_on_a_linear_plant_with_buss_step():
    rng = np.random.default_rng(3)
    J = rng.normal(size=(4, 3))
    plant = linear_plant(J, start=np.full(3, 0.5))
    target = J @ np.array([0.6, 0.45, 0.55])
    skill = FunnelSkill("lin", ("s0", "s1", "s2", "s3"), ("a0", "a1", "a2"), target, threshold=1e-3,
                        max_step=1.0)
    controller, _ = run(plant, skill)
    assert controller.status is Status.SUCCESS and controller.jacobians_probed == 1
    stepping = controller.errors[controller.probe_ticks:]  # after the probe
    assert np.all(np.diff(stepping) < 0)


def test_buss_step_is_the_exact_minimiser_along_the_transpose_direction():
    J = np.array([[2.0, 0.0], [0.0, 0.5]])
    e = np.array([1.0, 1.0])
    da = buss_step(J, e)
    residuals = [np.linalg.norm(e + J @ (k * da)) for k in (0.9, 1.0, 1.1)]
    assert residuals[1] < residuals[0] and residuals[1] < residuals[2]


def coupled_plant(start):
    def g(a):
        return np.array([np.tanh(1.5 * a[0] - 0.5 * a[1]), np.tanh(a[1] + 0.8 * a[0] * a[2]), a[2] ** 2 + 0.3 * a[0]])
    return AnalyticPlant(("a0", "a1", "a2"), ("s0", "s1", "s2"), g, start)


def test_coupled_nonlinear_plant_converges_within_five_jacobians():
    plant = coupled_plant(np.array([0.2, 0.2, 0.2]))
    goal = np.array([0.7, 0.6, 0.8])
    target = coupled_plant(goal).read()
    skill = FunnelSkill("coupled", ("s0", "s1", "s2"), ("a0", "a1", "a2"), target, threshold=0.01)
    controller, memory = run(plant, skill)
    assert controller.status is Status.SUCCESS, controller.reason
    assert controller.jacobians_used <= 5 and len(memory) == controller.jacobians_probed


class FlippingPlant(AnalyticPlant):
    """s = 0.5·(a − a₀) until `flip_s`, then the response reverses (the object rolled over):
    from there s = s_flip − 0.5·(a − a_flip). Continuous, but every Jacobian learned before is wrong."""

    def __init__(self, flip_s: float):
        super().__init__(("a0", "a1"), ("s0", "s1"), self._g, np.array([0.2, 0.2]))
        self.flip_s = flip_s
        self.flipped: tuple[np.ndarray, np.ndarray] | None = None

    def _g(self, a):
        if self.flipped is None:
            return 0.5 * (a - 0.2)
        s_flip, a_flip = self.flipped
        return s_flip - 0.5 * (a - a_flip)

    def advance(self, seconds):
        super().advance(seconds)
        if self.flipped is None and self.time_s >= self.flip_s:
            self.flipped = (self.read(), self.actuation())


def test_jacobian_changing_sign_half_way_triggers_a_new_probe_and_still_converges():
    plant = FlippingPlant(flip_s=2.4)  # after the 9-tick probe (1.8 s), while it steps
    skill = FunnelSkill("sign", ("s0", "s1"), ("a0", "a1"), np.array([0.2, 0.2]), threshold=0.01)
    controller, _ = run(plant, skill)
    assert plant.flipped is not None
    assert controller.status is Status.SUCCESS, controller.reason
    assert controller.jacobians_probed == 2
    assert any(ev.kind == "switch" for ev in controller.events)


def test_unreachable_target_fails_after_five_jacobians():
    plant = linear_plant(np.array([[1.0, 0.5]]), start=np.array([0.5, 0.5]))
    skill = FunnelSkill("far", ("s0",), ("a0", "a1"), np.array([5.0]), threshold=0.01)
    controller, _ = run(plant, skill)
    assert controller.status is Status.FAILURE
    assert "no progress after 5 Jacobians" in controller.reason
    assert controller.jacobians_used == 5


def test_one_of_three_actuators_disabled_still_reaches_a_reachable_target():
    J = np.array([[1.0, 0.4, 0.8], [0.2, 1.0, 0.6]])
    plant = linear_plant(J, start=np.array([0.3, 0.3, 0.3]))
    plant.disable("a1")
    target = J @ np.array([0.7, 0.0, 0.5])
    skill = FunnelSkill("disabled", ("s0", "s1"), ("a0", "a1", "a2"), target, threshold=1e-3)
    controller, memory = run(plant, skill)
    assert controller.status is Status.SUCCESS, controller.reason
    assert np.all(memory.J[0][:, 1] == 0)


def test_entry_condition_failure_is_reported_with_its_reason():
    plant = linear_plant(np.eye(2), start=np.zeros(2))
    normaliser = Normaliser(np.zeros(2), np.ones(2))
    memory = FunnelMemory(plant.sensors, plant.actuators, normaliser)
    skill = FunnelSkill("x", ("s0",), ("a0",), np.array([0.5]))
    controller = FunnelController(plant, skill, Deformation(no_free_model(plant), normaliser), memory,
                                  entry=lambda: "no contact on ring")
    assert controller.tick() is Status.FAILURE
    assert controller.reason == "entry condition failed: no contact on ring"


def test_stored_jacobian_is_reused_by_the_next_run():
    J = np.array([[1.0, 0.3], [0.2, 0.9]])
    target = J @ np.array([0.6, 0.7])
    skill = FunnelSkill("reuse", ("s0", "s1"), ("a0", "a1"), target, threshold=1e-3)
    first, memory = run(linear_plant(J, start=np.array([0.2, 0.2])), skill)
    second, _ = run(linear_plant(J, start=np.array([0.25, 0.2])), skill, memory=memory)
    assert first.jacobians_probed == 1 and second.jacobians_probed == 0 and second.jacobians_reused == 1
    assert second.status is Status.SUCCESS and second.ticks < first.ticks


def test_change_target_is_reached_from_wherever_the_skill_starts():
    """target_mode: change — the same demonstrated change of Δs, added to each execution's start."""
    J = np.array([[1.0, 0.3], [0.2, 0.9]])
    change = np.array([0.15, -0.1])
    skill = FunnelSkill("shift", ("s0", "s1"), ("a0", "a1"), change, threshold=1e-3, target_is_change=True)
    for start in (np.array([0.2, 0.5]), np.array([0.6, 0.3])):
        plant = linear_plant(J, start=start)
        controller, _ = run(plant, skill)
        assert controller.status is Status.SUCCESS
        np.testing.assert_allclose(plant.read(), J @ start + change, atol=2e-3)


def test_broyden_update_explains_the_last_step():
    J = np.zeros((2, 2))
    da, dds = np.array([0.1, 0.0]), np.array([0.3, -0.1])
    np.testing.assert_allclose(BroydenUpdate().update(J, da, dds) @ da, dds)


def test_memory_round_trip_returns_the_same_neighbours_and_refuses_a_truncated_file(tmp_path):
    rng = np.random.default_rng(4)
    sensors, actuators = tuple(f"s{i}" for i in range(6)), ("a0", "a1")
    memory = FunnelMemory(sensors, actuators, Normaliser(np.zeros(6), np.full(6, 2.0)))
    for _ in range(50):
        memory.add(rng.normal(size=6), rng.normal(size=6), rng.normal(size=(6, 2)), "shift")
    memory.targets["shift"] = rng.normal(size=6)
    memory.demo_starts["shift"] = rng.normal(size=6)
    memory.demonstrations["shift"] = '{"demo": {"translate_m": 0.01}, "scene": {"cube_width_m": 0.045}}'
    path = tmp_path / "shift.npz"
    memory.save(path)
    loaded = FunnelMemory.load(path, sensors, actuators)
    for _ in range(20):
        s, ds = rng.normal(size=6), rng.normal(size=6)
        exclude = {int(i) for i in rng.integers(0, 50, 5)}
        assert loaded.nearest(s, ds, exclude) == memory.nearest(s, ds, exclude)
        keys = np.hstack([memory.s / 2, memory.ds / 2])
        brute = np.argsort(np.linalg.norm(keys - np.hstack([s / 2, ds / 2]), axis=1))
        assert memory.nearest(s, ds) == brute[0]
    np.testing.assert_array_equal(loaded.targets["shift"], memory.targets["shift"])
    np.testing.assert_array_equal(loaded.demo_starts["shift"], memory.demo_starts["shift"])
    assert loaded.demonstrations == memory.demonstrations
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(ModelFileError, match="not a readable"):
        FunnelMemory.load(path)
    path.unlink()  # a damaged file is not recognisably ours: a save never replaces it
    with pytest.raises(ModelFileError, match="other sensors"):
        memory.save(path)
        FunnelMemory.load(path, sensors[:5], actuators)


def _brute_force_nearest(memory: FunnelMemory, s: np.ndarray, ds: np.ndarray, exclude: set[int]) -> int:
    keys = np.hstack([memory.normaliser.absolute(memory.s), memory.ds / memory.normaliser.span])
    distance = np.linalg.norm(keys - memory.key(s, ds), axis=1)
    distance[list(exclude)] = np.inf
    return int(np.argmin(distance))


@pytest.mark.parametrize("latent", [6, None], ids=["funnel-like", "no-structure"])
def test_large_memory_lookup_is_exact_whatever_the_data(latent):
    """Above EXACT_BELOW tuples the lookup searches principal components, yet returns the exact neighbour.

    On funnel-like keys (6 latent causes plus noise) the candidates usually certify themselves; on
    keys with no low-dimensional structure the projection says little and the fallback must rank
    everything within reach. Both must agree with brute force, with and without excluded tuples.
    """
    rng = np.random.default_rng(5)
    n, n_s = 4000, 20
    if latent is None:
        rows = rng.uniform(-1, 1, size=(n, 2 * n_s))
        queries = rng.uniform(-1, 1, size=(30, 2 * n_s))
    else:
        mixing = rng.normal(size=(latent, 2 * n_s))
        rows = np.tanh(rng.uniform(0, 1, size=(n, latent)) @ mixing) + rng.normal(0, 0.01, size=(n, 2 * n_s))
        queries = np.tanh(rng.uniform(0, 1, size=(30, latent)) @ mixing)
    memory = FunnelMemory(tuple(f"s{i}" for i in range(n_s)), ("a0",), Normaliser(np.full(n_s, -1.0), np.ones(n_s)))
    memory.s, memory.ds, memory.J = rows[:, :n_s], rows[:, n_s:], np.zeros((n, n_s, 1))
    memory.skill = ["x"] * n
    for k, q in enumerate(queries):
        s, ds = q[:n_s], q[n_s:]
        exclude = set() if k % 2 else {_brute_force_nearest(memory, s, ds, set())}  # the nearest one ruled out
        assert memory.nearest(s, ds, exclude) == _brute_force_nearest(memory, s, ds, exclude)
    assert memory._projection is not None  # the projected path was taken


def test_single_input_fast_path_equals_batch_prediction():
    rng = np.random.default_rng(6)
    x = rng.uniform(0, 1, size=(60, 2))
    net = MLP.fit(x, np.column_stack([x[:, 0] ** 2, np.sin(3 * x[:, 1])]), restarts=1)
    for point in x[:5]:
        np.testing.assert_allclose(net.predict_one(point), net.predict(point)[0], rtol=1e-12, atol=1e-12)


def test_normaliser_from_data_spans_the_data_and_widens_a_channel_that_did_not_move():
    data = np.array([[0.0, 1.0, 5.0], [2.0, 1.0, 7.0]])
    normaliser = Normaliser.from_data(data, min_span=0.5)
    np.testing.assert_allclose(normaliser.lo, [0.0, 0.75, 5.0])
    np.testing.assert_allclose(normaliser.hi, [2.0, 1.25, 7.0])
    np.testing.assert_allclose(normaliser.absolute(np.array([1.0, 1.0, 6.0])), [0.5, 0.5, 0.5])
    np.testing.assert_allclose(normaliser.difference(np.array([1.0, 0.5, 1.0])), [0.5, 1.0, 0.5])


# ------------------------------------------------------------------ control: entry, stall, tracking
def _probe_lagged(J: np.ndarray, tau_s: float, wrong_way: float = 0.0) -> np.ndarray:
    from funnels.plant import FirstOrderLag

    plant = FirstOrderLag(linear_plant(J, start=np.full(J.shape[1], 0.5)), tau_s, wrong_way)
    p = probe(plant, list(range(J.shape[1])), amplitude=0.04)
    return p.ds_da


@pytest.mark.parametrize("tau_s", [0.0, 0.1, 0.3])
def test_a_probe_waits_for_a_lagged_plant_and_gets_its_jacobian_within_5_percent(tau_s):
    J = np.array([[1.0, -0.4, 0.2], [0.3, 0.8, -0.6]])
    estimate = _probe_lagged(J, tau_s)
    assert np.linalg.norm(estimate - J) / np.linalg.norm(J) < 0.05


def test_reading_one_period_after_the_step_would_miss_that_by_far():
    """What the settling wait is for: the old one-period probe on τ = 0.3 s (the bar the test above clears)."""
    from funnels.jacobian import Settling

    J = np.array([[1.0, -0.4, 0.2], [0.3, 0.8, -0.6]])
    from funnels.plant import FirstOrderLag

    plant = FirstOrderLag(linear_plant(J, start=np.full(3, 0.5)), 0.3)
    p = ProbeRun(plant.actuation(), [0, 1, 2], 0.04, settling=Settling(max_periods=1))
    while not p.done:
        plant.command(p.tick(plant.read(), plant.actuation()))
        plant.advance(0.2)
    assert np.linalg.norm(p.ds_da - J) / np.linalg.norm(J) > 0.3


def test_a_plant_that_first_moves_the_wrong_way_is_estimated_right():
    J = np.array([[1.0, -0.4, 0.2], [0.3, 0.8, -0.6]])
    estimate = _probe_lagged(J, tau_s=0.2, wrong_way=0.6)
    assert np.linalg.norm(estimate - J) / np.linalg.norm(J) < 0.05


def _stale_memory(plant, normaliser, J, near: bool) -> FunnelMemory:
    """5 Jacobians of the wrong sign, stored at the start state (near) or far from it."""
    memory = FunnelMemory(plant.sensors, plant.actuators, normaliser)
    s0 = plant.read()
    for k in range(5):
        shift = np.zeros_like(s0) if near else np.full_like(s0, 3.0 + k)
        memory.add(s0 + shift, s0 + shift, -J * (1 + 0.1 * k))
    return memory


@pytest.mark.parametrize("near", [False, True])
def test_a_memory_of_five_stale_jacobians_no_longer_stops_a_skill(near):
    J = np.array([[1.0, 0.5], [0.2, 1.0]])
    plant = linear_plant(J, start=np.array([0.3, 0.3]))
    normaliser = Normaliser(np.zeros(2), np.ones(2))
    memory = _stale_memory(plant, normaliser, J, near)
    skill = FunnelSkill("stale", ("s0", "s1"), ("a0", "a1"), J @ np.array([0.6, 0.5]), threshold=1e-3)
    controller, _ = run(plant, skill, memory=memory, normaliser=normaliser)
    assert controller.status is Status.SUCCESS, controller.reason
    assert controller.jacobians_probed == 1
    assert controller.jacobians_reused == (1 if near else 0)  # a stale one nearby costs one choice, no more


def test_a_stored_jacobian_near_the_present_state_is_reused_without_a_probe():
    J = np.array([[1.0, 0.5], [0.2, 1.0]])
    plant = linear_plant(J, start=np.array([0.3, 0.3]))
    normaliser = Normaliser(np.zeros(2), np.ones(2))
    memory = FunnelMemory(plant.sensors, plant.actuators, normaliser)
    s0 = plant.read()
    memory.add(s0 + 0.05, s0 + 0.05, J)
    skill = FunnelSkill("near", ("s0", "s1"), ("a0", "a1"), J @ np.array([0.6, 0.5]), threshold=1e-3)
    controller, _ = run(plant, skill, memory=memory, normaliser=normaliser)
    assert controller.status is Status.SUCCESS and controller.jacobians_probed == 0


def test_the_step_limit_scales_the_whole_step_and_keeps_its_direction():
    from funnels.controller import limit_step

    np.testing.assert_allclose(limit_step(np.array([0.1, -0.01, 0.02]), 0.05), [0.05, -0.005, 0.01])
    np.testing.assert_allclose(limit_step(np.array([0.01, 0.02]), 0.05), [0.01, 0.02])


def test_broyden_updated_jacobians_go_into_the_memory():
    plant = AnalyticPlant(("a0", "a1"), ("s0", "s1"), lambda a: np.array([np.tanh(2 * a[0]) + 0.2 * a[1],
                                                                             0.3 * a[0] + a[1] ** 2]),
                          np.array([0.2, 0.2]))
    skill = FunnelSkill("b", ("s0", "s1"), ("a0", "a1"), np.array([0.75, 0.6]), threshold=1e-3, broyden=True)
    controller, memory = run(plant, skill)
    assert controller.status is Status.SUCCESS, controller.reason
    assert controller.jacobians_updated > 0
    assert len(memory) == controller.jacobians_probed + controller.jacobians_updated


def test_non_finite_readings_end_the_skill_and_nothing_non_finite_is_stored(tmp_path):
    class Breaking(AnalyticPlant):
        def read(self):
            return np.full(2, np.nan) if self.time_s > 2.5 else super().read()

    plant = Breaking(("a0", "a1"), ("s0", "s1"), lambda a: a.copy(), np.array([0.2, 0.2]))
    skill = FunnelSkill("nan", ("s0", "s1"), ("a0", "a1"), np.array([0.9, 0.1]), threshold=1e-6, max_step=0.01)
    controller, memory = run(plant, skill)
    assert controller.status is Status.FAILURE and "non-finite readings" in controller.reason
    assert np.all(np.isfinite(plant.actuation()))
    memory.save(tmp_path / "m.npz")
    FunnelMemory.load(tmp_path / "m.npz")  # loads: nothing non-finite went in
    with pytest.raises(ValueError, match="finite"):
        memory.add(np.zeros(2), np.zeros(2), np.full((2, 2), np.inf))


def test_the_free_models_own_derivative_is_subtracted_in_closed_loop():
    """f_free is steep and of the opposite sign to the contact's effect: without the ∂f/∂a
    subtraction every step would go the wrong way."""
    C = np.array([[0.6, 0.1], [0.1, 0.5]])  # what contact adds: ∂Δs/∂a

    def free(a):
        return np.array([-2.0 * a[0] + 0.5 * a[0] ** 2, -1.5 * np.sin(a[1])])

    def free_jacobian(a):
        return np.diag([-2.0 + a[0], -1.5 * np.cos(a[1])])

    plant = AnalyticPlant(("a0", "a1"), ("s0", "s1"), lambda a: free(a) + C @ a, np.array([0.3, 0.3]),
                          free=free, free_jacobian=free_jacobian)
    target = C @ np.array([0.6, 0.55])  # a target in Δs = s − f(a) = C·a
    skill = FunnelSkill("free", ("s0", "s1"), ("a0", "a1"), target, threshold=1e-3)
    controller, memory = run(plant, skill, free=plant.free_model())
    assert controller.status is Status.SUCCESS, controller.reason
    np.testing.assert_allclose(memory.J[0], C, atol=0.05)  # ∂s/∂a − ∂f/∂a, not ∂s/∂a
    np.testing.assert_allclose(plant.actuation(), [0.6, 0.55], atol=0.01)


def test_calibration_is_cached_by_fingerprint_and_a_stale_cache_is_remade_with_a_word(tmp_path):
    from funnels.calibration import calibrate

    group = FreeGroup(("a0",), ("s0",))
    calls = []

    def sample(groups):
        calls.append(groups)
        return [(g, np.array([x]), np.array([np.tanh(x)])) for g in groups for x in np.linspace(0, 1, 9)]

    said: list[str] = []
    args = (("a0",), ("s0",), [group], sample, lambda g: 9)
    calibrate(*args, "hand-A", tmp_path, False, say=said.append)
    calibrate(*args, "hand-A", tmp_path, False, say=said.append)
    assert len(calls) == 1 and "none cached" in said[0]  # the second came from the cache
    # no terminal: one line a stage (a bar only on a terminal)
    assert said[1].startswith("calibration 1/2: sampled a0 (9 poses") and said[2].startswith("calibration 2/2: fitted")
    assert len(said) == 3
    calibrate(*args, "hand-B", tmp_path, False, say=said.append)
    assert len(calls) == 2 and "made for another hand or code" in said[3]


def test_the_hands_calibration_fingerprint_covers_its_code_grid_settle_time_and_network(monkeypatch):
    import dataclasses

    import hand.free_motion as free_motion
    from hand.spec import DEFAULT_HAND

    base = free_motion.calibration_fingerprint(DEFAULT_HAND)
    assert base == free_motion.calibration_fingerprint(DEFAULT_HAND)
    changed = dataclasses.replace(DEFAULT_HAND, integration=dataclasses.replace(
        DEFAULT_HAND.integration, physics_hz=DEFAULT_HAND.integration.physics_hz * 2))
    assert free_motion.calibration_fingerprint(changed) != base
    for name, value in (("FREE_SETTLE_S", 0.9), ("FREE_MLP_HIDDEN", (6, 3)), ("FREE_LEVELS", {1: 9, 2: 9}),
                        ("FREE_MOTION_SOURCES", ("spec.py",))):
        with monkeypatch.context() as m:
            m.setattr(free_motion, name, value)
            assert free_motion.calibration_fingerprint(DEFAULT_HAND) != base, name


def test_the_empirical_normaliser_spans_calibration_and_demonstration_and_names_its_fallbacks():
    calibration = (np.array([0.0, -0.2, 0.001]), np.array([1.0, 0.4, 0.0012]))
    demonstration = [np.array([0.5, 0.6, 0.0011]), np.array([1.3, 0.1, 0.0011])]
    nominal = np.array([1.0, 0.5, 0.04])
    normaliser, fallback = Normaliser.empirical(calibration, demonstration, nominal)
    np.testing.assert_allclose(normaliser.lo[:2], [0.0, -0.2])
    np.testing.assert_allclose(normaliser.hi[:2], [1.3, 0.6])  # the demonstration went past free motion
    assert fallback.tolist() == [False, False, True]  # free motion and the demo hardly moved the third
    np.testing.assert_allclose(normaliser.span[2], 0.04)
    np.testing.assert_allclose((normaliser.lo[2] + normaliser.hi[2]) / 2, 0.0011)


def test_a_new_funnels_memory_keeps_its_normaliser_and_what_fell_back(tmp_path):
    plant = linear_plant(np.eye(2))
    normaliser, fallback = Normaliser.empirical((np.zeros(2), np.array([1.0, 1e-4])), [], np.ones(2))
    memory = FunnelMemory(plant.sensors, plant.actuators, normaliser,
                          normaliser_fallback=[s for s, f in zip(plant.sensors, fallback, strict=True) if f])
    memory.save(tmp_path / "m.npz")
    loaded = FunnelMemory.load(tmp_path / "m.npz")
    assert loaded.normaliser_fallback == ["s1"]
    np.testing.assert_allclose(loaded.normaliser.span, normaliser.span)


def test_a_reused_jacobian_that_only_rounds_the_error_down_is_followed_by_a_probe():
    """A stored Jacobian whose actuator is now disabled changes nothing but the last digits of the
    error; the funnel must probe, not try the memory's next nearest (v2's disabled-swing case)."""
    J = np.array([[1.0, 0.5], [0.2, 1.0]])
    plant = linear_plant(J, start=np.array([0.3, 0.3]))
    plant.disable("a0")
    normaliser = Normaliser(np.zeros(2), np.ones(2))
    memory = FunnelMemory(plant.sensors, plant.actuators, normaliser)
    s0 = plant.read()
    for k in range(5):  # only the disabled actuator's column: its steps move nothing
        memory.add(s0 + 0.01 * k, s0 + 0.01 * k, np.array([[1.0 + 0.01 * k, 0.0], [0.2, 0.0]]))
    skill = FunnelSkill("stuck", ("s0", "s1"), ("a0", "a1"), J @ np.array([0.0, 0.6]), threshold=1e-3)
    controller, _ = run(plant, skill, memory=memory, normaliser=normaliser)
    assert controller.status is Status.SUCCESS, controller.reason
    assert controller.jacobians_reused == 1 and controller.jacobians_probed == 1


def _rewrite_npz(path: Path, change) -> None:
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    change(arrays)
    np.savez(path, **arrays)


CRAFTED_MEMORIES = {
    "a string version": lambda a: a.update(version=np.array("1")),
    "NaN bounds": lambda a: a["lo"].__setitem__(0, np.nan),
    "hi below lo": lambda a: a.update(hi=a["lo"] - 1.0),
    "a Jacobian of the wrong shape": lambda a: a.update(J=a["J"][:, :, :1]),
    "sensors as a matrix": lambda a: a.update(sensors=np.array([["x", "y"], ["z", "w"]])),
    "a target of the wrong length": lambda a: a.update({"target_names": np.array(["reach"]),
                                                        "target:reach": np.zeros(2)}),
    "numbers for skill names": lambda a: a.update(skill=np.arange(len(a["skill"]))),
    "a missing array": lambda a: a.pop("ds"),
    "a number for a demonstration": lambda a: a.update({"demonstration_names": np.array(["reach"]),
                                                        "demonstration:reach": np.array(3.0)}),
    "a demonstration that is not JSON": lambda a: a.update({"demonstration_names": np.array(["reach"]),
                                                            "demonstration:reach": np.array("{push_n: 1")}),
    "a demonstration without its scene": lambda a: a.update({"demonstration_names": np.array(["reach"]),
                                                             "demonstration:reach": np.array('{"demo": null}')}),
}


@pytest.mark.parametrize("craft", CRAFTED_MEMORIES, ids=lambda k: k.replace(" ", "-"))
def test_a_crafted_memory_file_exits_2_before_the_run_naming_the_file_and_the_fix(craft, tmp_path, capsys):
    from funnels.cli import main

    sequence = tmp_path / "linear_demo.yaml"
    sequence.write_text((Path(__file__).parents[1] / "sequences" / "linear_demo.yaml").read_text())
    assert main(["run", str(sequence), "--no-live"]) == 0
    memory = tmp_path / "memories" / "linear_demo.reach.npz"
    _rewrite_npz(memory, CRAFTED_MEMORIES[craft])
    capsys.readouterr()
    report = tmp_path / "r.json"
    assert main(["run", str(sequence), "--no-live", "--report", str(report)]) == 2
    err = capsys.readouterr().err
    assert str(memory) in err and "delete it, or run with --fresh" in err, err
    assert not report.exists() and not list(tmp_path.rglob("*.tmp"))


def test_a_memory_archive_that_would_unpack_past_the_bound_is_refused_unread(tmp_path, monkeypatch, capsys):
    """A compressed .npz can declare gigabytes in a few kB (a zip bomb): its declared size is checked first."""
    import funnels.deformation as deformation
    from funnels.cli import main

    sequence = tmp_path / "linear_demo.yaml"
    sequence.write_text((Path(__file__).parents[1] / "sequences" / "linear_demo.yaml").read_text())
    assert main(["run", str(sequence), "--no-live"]) == 0
    memory = tmp_path / "memories" / "linear_demo.reach.npz"
    capsys.readouterr()
    monkeypatch.setattr(deformation, "MAX_NPZ_BYTES", 100)  # the real memory is a few kB: past this small bound
    assert main(["run", str(sequence), "--no-live"]) == 2
    err = capsys.readouterr().err
    assert f"{memory}: unpacks to" in err and "delete it, or run with --fresh" in err, err


CRAFTED_MODELS = {
    "a string version": lambda a: a.update(version=np.array("1")),
    "a NaN weight": lambda a: a["g0_w0"].__setitem__((0, 0), np.nan),
    "a first layer of the wrong width": lambda a: a.update(g0_w0=np.zeros((5, 3))),
    "a zero standard deviation": lambda a: a.update(g0_x_std=np.zeros_like(a["g0_x_std"])),
    "a text group count": lambda a: a.update(n_groups=np.array("one")),
    "a group naming another sensor": lambda a: a.update(g0_sensors=np.array(["elsewhere"])),
}


@pytest.mark.parametrize("craft", CRAFTED_MODELS, ids=lambda k: k.replace(" ", "-"))
def test_a_crafted_calibration_is_refused_naming_the_file_and_an_old_format_is_remade(craft, tmp_path):
    from funnels.calibration import cache_path, calibrate

    calls = []

    def sample(groups):
        calls.append(groups)
        return [(g, np.array([x]), np.array([np.tanh(x)])) for g in groups for x in np.linspace(0, 1, 9)]

    args = (("a0",), ("s0",), [FreeGroup(("a0",), ("s0",))], sample, lambda g: 9, "hand-A", tmp_path, False)
    model, _ = calibrate(*args, say=lambda line: None)
    path = cache_path(tmp_path, "hand-A")
    _rewrite_npz(path, CRAFTED_MODELS[craft])
    with pytest.raises(ModelFileError, match="delete it and the next run calibrates again") as refused:
        calibrate(*args, say=lambda line: None)
    assert str(path) in str(refused.value) and len(calls) == 1
    _rewrite_npz(path, lambda a: a.update(version=np.array(0)))  # an older format: a cache entry, made again
    again, _ = calibrate(*args, say=lambda line: None)
    assert len(calls) == 2
    np.testing.assert_allclose(again.predict(np.array([0.5])), model.predict(np.array([0.5])))


class RipplingPlant(AnalyticPlant):
    """s0 = min(a0, 0.5): a target at 0.7 cannot be reached. Its reading carries a sawtooth ripple of
    2e-4 with a period of three control ticks, so the error circles the plateau: down, down, up."""

    def __init__(self):
        super().__init__(("a0",), ("s0",), lambda a: np.array([min(a[0], 0.5)]), np.array([0.3]))

    def read(self):
        tick = round(self.time_s / 0.2)
        return super().read() + 2e-4 * (tick % 3)


def test_an_error_circling_a_plateau_is_no_progress_and_the_skill_fails_within_its_budget():
    """Compared tick to tick, down-down-up is "falling" two ticks in three: with a patience of 2 such a skill
    stepped until its tick limit (the 5.5 cm shift on hand v3: 770 ticks at error 0.0197 against 0.018).
    Progress is a fall of PROGRESS_GAIN below the last progress, so it runs through its Jacobians and says so."""
    skill = FunnelSkill("plateau", ("s0",), ("a0",), np.array([0.7]), threshold=0.01, patience=2, max_ticks=400)
    controller, _ = run(RipplingPlant(), skill, max_ticks=400)
    assert controller.status is Status.FAILURE
    assert "no progress after 5 Jacobians" in controller.reason, controller.reason
    assert controller.ticks < 200
    assert sum(ev.kind == "switch" for ev in controller.events) == 5  # the fifth stall finds the budget spent
