"""Ctrl-C everywhere: before the tree runs (calibration, a demonstration), in an experiment's pool.

Each ends the command within a second with status 130, a report saying INTERRUPTED where a run was
asked for one, and nothing half-written. (The tick loop's clean stop is tested in test_tree.py.)
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from funnels.interrupt import Sigint

ROOT = Path(__file__).resolve().parents[1]


def _as_a_shell_starts_it() -> None:
    """In the child before exec: SIGINT at its default and unblocked, as a terminal's shell starts a
    command. The test process may have inherited or set another disposition (pytest-xdist's workers
    ignore SIGINT), and an ignored SIGINT stays ignored across exec: Python then never raises
    KeyboardInterrupt, and the test would measure the test runner, not the command."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def _start(args: list[str], cwd: Path, **env: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "funnels.cli", *args], cwd=cwd, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env={**os.environ, "PYTHONPATH": str(ROOT), **env}, preexec_fn=_as_a_shell_starts_it)


def _interrupt_after(process: subprocess.Popen, stream, words: str) -> float:
    """Waits for a line with `words` on `stream`, sends SIGINT; the seconds until the process ended."""
    for line in stream:
        if words in line:
            break
    else:
        pytest.fail(f"the command ended before printing {words!r}")
    time.sleep(0.3)  # well inside that stage
    process.send_signal(signal.SIGINT)
    sent = time.perf_counter()
    process.wait(timeout=30)
    return time.perf_counter() - sent


def test_ctrl_c_during_calibration_ends_the_run_at_once_with_an_interrupted_report(tmp_path):
    report = tmp_path / "r.json"
    process = _start(["run", str(ROOT / "sequences" / "shift.yaml"), "--no-live", "--report", str(report),
                      "--frozen"], tmp_path, FUNNELS_CACHE=str(tmp_path / "empty-cache"))
    took = _interrupt_after(process, process.stderr, "calibrating the free-motion model")
    assert process.returncode == 130 and took < 1.0, took
    result = json.loads(report.read_text())
    assert result["status"] == "INTERRUPTED" and "calibration" in result["reason"]
    assert not list((tmp_path / "empty-cache").glob("*.npz"))  # no half-made calibration is cached
    assert not list(tmp_path.rglob("*.tmp"))


def test_ctrl_c_during_a_demonstration_ends_the_run_at_once_and_stores_nothing(tmp_path, calibration_cache):
    report, memory = tmp_path / "r.json", tmp_path / "shift.npz"
    process = _start(["run", str(ROOT / "sequences" / "shift.yaml"), "--no-live", "--report", str(report),
                      "--fresh", "--set", f"skills.shift.memory={memory}"], tmp_path,
                     FUNNELS_CACHE=str(calibration_cache))
    took = _interrupt_after(process, process.stdout, "recording the demonstration of shift")
    assert process.returncode == 130 and took < 1.0, took
    result = json.loads(report.read_text())
    assert result["status"] == "INTERRUPTED" and "demonstration" in result["reason"]
    assert not memory.exists() and not list(tmp_path.rglob("*.tmp"))


@pytest.mark.parametrize("after_s", [0.05, 2.0])  # while the spawned workers still import; once they sleep
def test_ctrl_c_in_an_experiments_pool_ends_it_at_once_with_no_process_left(tmp_path, after_s):
    """As a terminal sends it: SIGINT to the whole process group, workers included."""
    script = ("import time; from funnels.experiments import map_jobs; print('pool', flush=True); "
              "map_jobs(time.sleep, [30.0] * 4, 2)")
    process = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True,
                               start_new_session=True, env={**os.environ, "PYTHONPATH": str(ROOT)},
                               preexec_fn=_as_a_shell_starts_it)
    assert process.stdout is not None and process.stdout.readline().strip() == "pool"
    time.sleep(after_s)
    os.killpg(process.pid, signal.SIGINT)
    sent = time.perf_counter()
    process.wait(timeout=30)
    assert time.perf_counter() - sent < 1.0 and process.returncode != 0
    time.sleep(0.2)
    assert _alive_in_group(process.pid) == []  # no worker (nor resource tracker) runs on


def _alive_in_group(group: int) -> list[str]:
    """Processes of a process group that still run (zombies, dead but not yet reaped, do not count)."""
    alive = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue  # ended while we looked
        if int(fields[2]) == group and fields[0] != "Z":
            alive.append(stat.parent.name)
    return alive


def test_inside_the_tick_loop_the_first_sigint_is_a_request_and_the_second_raises():
    with Sigint() as sigint:
        with sigint.deferring():
            os.kill(os.getpid(), signal.SIGINT)
            assert sigint.requested()
            with pytest.raises(KeyboardInterrupt):
                os.kill(os.getpid(), signal.SIGINT)
        with pytest.raises(KeyboardInterrupt):  # outside the loop the first one raises at once
            Sigint().handle(signal.SIGINT, None)
