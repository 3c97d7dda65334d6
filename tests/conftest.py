"""Shared fixtures: one free-motion calibration of the simulated hand per test session."""

from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def calibration_cache(tmp_path_factory) -> Path:
    from hand.scenes import calibrate_hand

    cache = tmp_path_factory.mktemp("calibration")
    calibrate_hand(cache_dir=cache, show_progress=False)
    return cache
