"""Headless Chromium under selenium, for `funnels view`'s pages: the browser tests and the docs' screenshot.

Selenium is a test dependency (`pip install -e '.[test]'`), the browser Debian's `chromium` with its
`chromium-driver`; nothing of the product needs either. Chromium is started as this machine's closed network
needs it: without the background-networking flags it tries hosts it cannot reach at every start.
"""

from __future__ import annotations

import shutil
from typing import Any

FLAGS = ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync")


class BrowserMissing(RuntimeError):
    """Selenium, Chromium or its driver is not installed; the message says which and how to install it."""


def headless_chromium(width: int = 1400, height: int = 1000) -> Any:
    """A selenium driver of headless Chromium that keeps the page's console log (`get_log("browser")`)."""
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        raise BrowserMissing("selenium is not installed (pip install -e '.[test]')") from None
    chromium, driver = shutil.which("chromium"), shutil.which("chromedriver")
    if not chromium or not driver:
        raise BrowserMissing("headless Chromium needs Debian's chromium and chromium-driver "
                             "(apt-get install chromium chromium-driver; .ci/run installs them)")
    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for flag in (*FLAGS, f"--window-size={width},{height}"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(driver), options=options)  # the driver given: no download
