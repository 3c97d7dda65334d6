"""Shared fixtures: one free-motion calibration of the simulated hand per test session."""

import os
from pathlib import Path

# pytest-xdist runs a worker on every core and each calibrates the hand once. OpenBLAS's own
# threads then spin against the other worker's: two calibrations at once took 55 s each instead of
# 16 s alone, the fit 41 s instead of 5 s. Set here, before numpy loads in the workers (they inherit
# it); the fitted model is bit-identical with one thread.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import pytest


@pytest.fixture(scope="session")
def calibration_cache(tmp_path_factory) -> Path:
    from hand.free_motion import calibrate_hand

    cache = tmp_path_factory.mktemp("calibration")
    calibrate_hand(cache_dir=cache, show_progress=False)
    return cache


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """A test that calibrates the simulated hand (it asks for `calibration_cache`) runs physics: it is `sim`,
    as is every test of a module marked so. `pytest -m "not sim"` runs the rest, the unit tests, in seconds."""
    for item in items:
        if "calibration_cache" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.sim)


@pytest.fixture
def browser():
    """Headless Chromium, or a skip saying what is missing; in CI (`.ci/run` installs it) a failure instead."""
    from funnels.browser import BrowserMissing, headless_chromium

    try:
        driver = headless_chromium()
    except BrowserMissing as missing:
        if os.environ.get("CI"):
            pytest.fail(f"CI must run the browser tests: {missing}")
        pytest.skip(str(missing))
    yield driver
    driver.quit()
