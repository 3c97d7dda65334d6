"""What the browser tests read of a `funnels view` page, and what they compare it with: `funnels inspect`."""

from __future__ import annotations

from pathlib import Path

from funnels.cli import main
from funnels.tree.status import SYMBOLS, RunLog

STATUS_OF_SYMBOL = {symbol: status for status, symbol in SYMBOLS["unicode"].items()}


def inspected(log: Path, tick: int, capsys) -> list[str]:
    """Every node's status at `tick` as `funnels inspect --tick` prints it, in the tree's order."""
    capsys.readouterr()
    assert main(["inspect", str(log), "--tick", str(tick)]) == 0
    lines = capsys.readouterr().out.splitlines()[1:1 + len(RunLog.read(log).nodes)]
    return [STATUS_OF_SYMBOL[line.split()[0]] for line in lines]


def page_statuses(browser) -> list[str]:
    """Every node's `data-status` on the page, in the tree's order."""
    return [e.get_attribute("data-status") for e in browser.find_elements("css selector", "#tree .node")]


def console_errors(browser) -> list[str]:
    return [entry["message"] for entry in browser.get_log("browser") if entry["level"] == "SEVERE"]
