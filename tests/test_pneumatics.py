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
