"""`funnels run --serve`: the replay page served live on loopback while the run goes on, following the log."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest
from browsing import console_errors, inspected, page_statuses

from funnels.cli import main
from funnels.serve import LiveRun, LiveServer, ServeAddressError, parse_address

ROOT = Path(__file__).resolve().parents[1]
GOLDEN_LOG = ROOT / "tests" / "data" / "golden" / "linear_demo.jsonl"  # a whole run's records, in order


def _records() -> list[dict]:
    return [json.loads(line) for line in GOLDEN_LOG.read_text().splitlines()]


def _get(url: str) -> str:
    with urllib.request.urlopen(url, timeout=10) as response:
        return response.read().decode()


@pytest.fixture
def served():
    live = LiveRun()
    server = LiveServer(live, "127.0.0.1", 0).start()
    yield live, server
    server.close(linger_s=0.0)


def test_serve_takes_a_loopback_host_and_port_only_ipv6_included():
    assert parse_address("127.0.0.1:8765") == ("127.0.0.1", 8765)
    assert parse_address("[::1]:9000") == ("::1", 9000)
    for bad in ("0.0.0.0:8765", "192.168.1.5:80", "example.org:80", "127.0.0.1", "127.0.0.1:http", "localhost:70000"):
        with pytest.raises(ServeAddressError):
            parse_address(bad)
    server = LiveServer(LiveRun(), "::1", 0).start()
    try:
        assert server.url.startswith("http://[::1]:") and "<!DOCTYPE html>" in _get(server.url)
    finally:
        server.close(linger_s=0.0)


def test_the_live_page_and_its_data_follow_the_records_as_they_come(served):
    live, server = served
    records = _records()
    page = _get(server.url)  # before the run has written anything: a page that waits
    assert "http://" not in page and "https://" not in page and '"live":true' in page
    for record in records[:11]:  # the tree and ten ticks
        live.add(record)
    data = json.loads(_get(server.url + "data.json"))
    assert [t["tick"] for t in data["ticks"]] == list(range(1, 11)) and data["summary_html"] == ""
    assert [n["name"] for n in data["nodes"]] == [n["name"] for n in records[0]["nodes"]]
    for record in records[11:]:
        live.add(record)
    data = json.loads(_get(server.url + "data.json"))
    assert len(data["ticks"]) == len(records) - 2 and data["end"]["status"] == "SUCCESS"
    assert "trajectory done" in data["summary_html"]


def test_the_event_stream_says_tick_while_records_come_and_end_when_the_run_ends(served):
    live, server = served
    records = _records()
    live.add(records[0])
    with urllib.request.urlopen(server.url + "events", timeout=10) as stream:
        assert stream.readline() == b"event: tick\n"
        for record in records[1:]:
            live.add(record)
        lines = [stream.readline() for _ in range(40)]
    assert b"event: end\n" in lines


def test_a_served_page_in_chromium_follows_the_run_to_its_end_with_inspects_statuses(served, browser, capsys):
    live, server = served
    records = _records()
    live.add(records[0])
    browser.get(server.url)
    for record in records[1:41]:  # forty ticks, a few at a time
        live.add(record)
        time.sleep(0.01)
    _wait_for(browser, "tick 40 of 40")
    assert page_statuses(browser) == inspected(GOLDEN_LOG, 40, capsys)
    for record in records[41:]:
        live.add(record)
    last = records[-2]["tick"]
    _wait_for(browser, f"tick {last} of {last}")
    assert page_statuses(browser) == inspected(GOLDEN_LOG, last, capsys)
    _wait_for(browser, "trajectory done", element="summary")
    assert browser.execute_script("return location.hash") == f"#tick={last}"
    assert console_errors(browser) == []


def _wait_for(browser, text: str, element: str = "where", timeout_s: float = 10.0) -> None:
    deadline = time.monotonic() + timeout_s
    while text not in (shown := browser.find_element("id", element).text):
        assert time.monotonic() < deadline, f"the page never showed {text!r}: {shown}"
        time.sleep(0.05)


def test_run_serve_refuses_other_hosts_and_a_port_in_use_before_any_work(tmp_path, capsys, served):
    _, server = served
    sequence = ROOT / "sequences" / "linear_demo.yaml"
    assert main(["run", str(sequence), "--no-live", "--serve", "0.0.0.0:8765", "--frozen"]) == 2
    assert "loopback interface only" in capsys.readouterr().err
    port = server.server.server_address[1]
    assert main(["run", str(sequence), "--no-live", "--serve", f"127.0.0.1:{port}", "--frozen"]) == 2
    assert f"--serve 127.0.0.1:{port}" in capsys.readouterr().err


def test_run_serve_serves_the_run_and_its_end_from_the_command_line(tmp_path):
    sequence = tmp_path / "linear_demo.yaml"
    sequence.write_text((ROOT / "sequences" / "linear_demo.yaml").read_text())
    process = subprocess.Popen([sys.executable, "-m", "funnels.cli", "run", str(sequence), "--no-live", "--seed",
                                "3", "--serve", "127.0.0.1:0"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, cwd=tmp_path)
    assert process.stderr is not None
    url = re.search(r"http://127\.0\.0\.1:\d+/", process.stderr.readline()).group(0)
    deadline = time.monotonic() + 20
    while True:  # the linear demo runs in milliseconds: the server lingers after its end for the last fetch
        data = json.loads(_get(url + "data.json"))
        if data["end"] or time.monotonic() > deadline:
            break
        time.sleep(0.05)
    assert data["end"]["status"] == "SUCCESS" and len(data["ticks"]) == data["end"]["ticks"]
    assert process.wait(timeout=20) == 0
