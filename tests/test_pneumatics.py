"""Chamber physics without PyBullet: gas law, torques, the free equilibrium, the valves."""

import numpy as np
import pytest

from hand.model import build_hand
from hand.pneumatics import RT, AirMassValves
from hand.spec import DEFAULT_HAND, P_ATM_PA


@pytest.fixture(scope="module")
def model():
    return build_hand(DEFAULT_HAND)


def _independent_chambers(layout):
    """Chambers none of whose joints another chamber also drives (abduction bellows share)."""
    shared = np.abs(layout.incidence).sum(axis=0) > 1
    return np.abs(layout.incidence[:, shared]).sum(axis=1) == 0


def test_largest_air_mass_reaches_250_kpa_in_free_equilibrium(model):
    layout, k = model.layout, model.stiffness
    m_max = layout.max_air_mass(250e3, k)
    theta = layout.free_joint_angles(m_max, k)
    gauge = layout.pressure(m_max, theta) - P_ATM_PA
    exact = _independent_chambers(layout)
    assert exact.sum() == 13  # 8 finger chambers, thumb tip, 3 scaffold bellows, palm
    np.testing.assert_allclose(gauge[exact], 250e3, rtol=1e-9)


def test_free_equilibrium_balances_springs(model):
    layout, k = model.layout, model.stiffness
    m = layout.vented_air_mass() + 0.4 * (layout.max_air_mass(250e3, k) - layout.vented_air_mass())
    theta = layout.free_joint_angles(m, k)
    residual = layout.joint_torques(m, theta) - k * theta
    joints = np.abs(layout.incidence[_independent_chambers(layout)]).sum(axis=0) > 0
    assert np.abs(residual[joints]).max() < 1e-10


def test_pressure_follows_gas_law_and_rises_when_squeezed(model):
    layout = model.layout
    m = layout.vented_air_mass() * 3
    theta = np.zeros(layout.incidence.shape[1])
    np.testing.assert_allclose(layout.pressure(m, theta), m * RT / layout.rest_volume_m3)
    bent_back = theta - 0.2 * np.abs(layout.incidence[0])
    assert layout.pressure(m, bent_back)[0] > layout.pressure(m, theta)[0]


def test_vented_chamber_pushes_nothing(model):
    layout = model.layout
    theta = np.zeros(layout.incidence.shape[1])
    np.testing.assert_allclose(layout.joint_torques(layout.vented_air_mass(), theta), 0.0, atol=1e-15)


def test_valves_fill_at_bounded_rate_and_disabled_stay_vented():
    valves = AirMassValves(np.array([1.0, 1.0]), np.array([3.0, 3.0]), full_fill_time_s=0.5)
    valves.disable(1)
    valves.command(np.array([1.0, 1.0]))
    valves.step(0.1)
    np.testing.assert_allclose(valves.air_mass_kg, [1.4, 1.0])
    for _ in range(10):
        valves.step(0.1)
    np.testing.assert_allclose(valves.actuation(), [1.0, 0.0])


def test_a_jerk_limited_valve_starts_and_ends_its_flow_gently_and_lands_on_the_command():
    """`flow_ramp_s`: the flow builds up over that long and dies down before the target, never past it."""
    plain = AirMassValves(np.array([1.0]), np.array([2.0]), full_fill_time_s=0.1)
    smooth = AirMassValves(np.array([1.0]), np.array([2.0]), full_fill_time_s=0.1, flow_ramp_s=0.05)
    dt, path = 1.0 / 360.0, {"plain": [], "smooth": []}
    for valves, name in ((plain, "plain"), (smooth, "smooth")):
        valves.command(np.array([0.2]))
        for _ in range(round(0.3 / dt)):
            valves.step(dt)
            path[name].append(float(valves.actuation()[0]))
    plain_path, smooth_path = np.array(path["plain"]), np.array(path["smooth"])
    assert plain_path[0] == pytest.approx(10.0 * dt)  # full rate from the first step
    assert smooth_path[0] < 0.1 * plain_path[0]  # the smooth one starts its flow from nothing
    assert np.all(np.diff(smooth_path) >= -1e-12) and smooth_path.max() <= 0.2 + 1e-12  # no overshoot
    assert smooth_path[-1] == pytest.approx(0.2, abs=1e-9) and plain_path[-1] == pytest.approx(0.2)
    reached = [int(np.argmax(p >= 0.2 - 1e-9)) for p in (plain_path, smooth_path)]
    assert reached[1] > reached[0]  # gentler, so later: 0.2 in 20 ms at full rate, about 63 ms here
    assert np.all(np.diff(smooth_path, 2)[:5] > 0)  # the flow is still building up
