"""`funnels view`: one self-contained page per run log, checked as data and in a real browser.

The browser tests drive headless Chromium with its driver (Debian's `chromium` and `chromium-driver`, which
`.ci/run` installs) through selenium; where either is absent they skip, saying which. At each tested tick the
page's `data-status` of every node must equal what `funnels inspect --tick` prints, and the slider must move
the fragment and the statuses with it.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from browsing import console_errors, inspected, page_statuses
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image

from funnels.cli import main
from funnels.tree.status import LOG_FORMAT, SYMBOLS, RunLog

ROOT = Path(__file__).resolve().parents[1]


def _run(tmp_path: Path, sequence: str, *extra: str, cache: Path | None = None) -> Path:
    shutil.copy(ROOT / "sequences" / sequence, tmp_path / sequence)
    log = tmp_path / "run.jsonl"
    cached = ["--cache", str(cache)] if cache else []
    main(["run", str(tmp_path / sequence), "--no-live", "--fresh", "--log", str(log), *cached, *extra])
    return log


@pytest.fixture
def linear_log(tmp_path) -> Path:
    """The linear demo, seed 3: a fallback whose first funnel fails, a condition, a timeout: every kind of node."""
    return _run(tmp_path, "linear_demo.yaml", "--seed", "3")


def _embedded(page: str) -> dict:
    found = re.search(r'<script type="application/json" id="run-data">(.*?)</script>', page, re.S)
    assert found, "the page holds its data"
    return json.loads(found.group(1).replace("<\\/", "</"))


# ------------------------------------------------------------------------------ the page as data
def test_the_page_holds_every_ticks_statuses_and_references_no_network(linear_log, capsys):
    assert main(["view", str(linear_log)]) == 0
    out = json.loads(capsys.readouterr().out)
    page = Path(out["html"]).read_text()
    assert "http://" not in page and "https://" not in page
    data = _embedded(page)
    log = RunLog.read(linear_log)
    assert [t["tick"] for t in data["ticks"]] == [t["tick"] for t in log.ticks]
    ids = [n["id"] for n in log.nodes]
    for shown, record in zip(data["ticks"], log.ticks, strict=True):
        by_id = {n["id"]: n["status"] for n in record["nodes"]}
        assert [data["statuses"][s] for s in shown["status"]] == [by_id[i] for i in ids]
    assert {f["name"] for f in data["funnels"]} == {"impossible", "reach"}
    assert out["bytes"] == len(page.encode()) < 5_000_000


def test_each_probe_reuse_and_refinement_is_marked_on_the_funnel_it_happened_in(linear_log):
    assert main(["view", str(linear_log)]) == 0
    data = _embedded(linear_log.with_suffix(".html").read_text())
    log = RunLog.read(linear_log)
    for funnel in data["funnels"]:
        logged = [(r["tick"], e["kind"]) for r in log.ticks for e in r["events"] if e["skill"] == funnel["name"]]
        assert [(e["tick"], e["kind"]) for e in funnel["events"]] == logged
    for skill in log.end["summary"]["skills"]:  # as many marks as the report counts
        if skill["kind"] == "funnel":
            funnel = next(f for f in data["funnels"] if f["name"] == skill["name"])
            assert sum(e["kind"] == "probed" for e in funnel["events"]) == skill["jacobians_probed"]
            assert sum(e["kind"] == "reused" for e in funnel["events"]) == skill["jacobians_reused"]


def test_the_summary_shows_each_skills_outcome_and_jacobians(linear_log):
    assert main(["view", str(linear_log)]) == 0
    page = linear_log.with_suffix(".html").read_text()
    report = json.loads((linear_log.parent / "run.jsonl").read_text().splitlines()[-1])["summary"]
    for skill in report["skills"]:
        assert f"<td>{skill['name']}</td>" in page
        if skill["kind"] == "funnel":
            assert f"{skill['jacobians_probed']} probed, {skill['jacobians_reused']} reused" in page


def test_the_log_records_its_format_and_the_runs_summary(linear_log):
    lines = [json.loads(line) for line in linear_log.read_text().splitlines()]
    assert lines[0]["format"] == LOG_FORMAT
    assert lines[-1]["record"] == "end" and lines[-1]["summary"]["skills"]


# ------------------------------------------------------------------------------ bad logs and frames
def _rewrite(log: Path, edit) -> Path:
    lines = log.read_text().splitlines(keepends=True)
    out = log.with_name("damaged.jsonl")
    out.write_text("".join(edit(lines)))
    return out


def _without_format(lines: list[str]) -> list[str]:
    tree = json.loads(lines[0])
    del tree["format"]
    return [json.dumps(tree) + "\n", *lines[1:]]


def _swap_ticks(lines: list[str]) -> list[str]:
    return [lines[0], lines[2], lines[1], *lines[3:]]


def _cut_mid_line(lines: list[str]) -> list[str]:
    return [*lines[:5], lines[5][: len(lines[5]) // 2] + "\n", *lines[6:]]


def _unknown_node(lines: list[str]) -> list[str]:
    tick = json.loads(lines[3])
    tick["nodes"][0]["id"] = "9.9"
    return [*lines[:3], json.dumps(tick) + "\n", *lines[4:]]


def _short_actuation(lines: list[str]) -> list[str]:
    tick = json.loads(lines[1])
    tick["actuation"] = tick["actuation"][:-1]
    return [lines[0], json.dumps(tick) + "\n", *lines[2:]]


def _newer_format(lines: list[str]) -> list[str]:
    tree = json.loads(lines[0])
    tree["format"] = LOG_FORMAT + 1
    return [json.dumps(tree) + "\n", *lines[1:]]


@pytest.mark.parametrize(("edit", "line", "words"), [
    (_without_format, 1, "format 1, written by an older funnels"),
    (_newer_format, 1, f"format {LOG_FORMAT + 1}, newer"),
    (_swap_ticks, 3, "ticks only go forward"),
    (_cut_mid_line, 6, "not a JSON record"),
    (_unknown_node, 4, "not in the tree record"),
    (_short_actuation, 2, "1 actuation values for the tree record's 2 actuators"),
    (lambda lines: [lines[1], *lines], 1, "before the tree record"),
    (lambda lines: [*lines, lines[1]], None, "after the end record"),
    (lambda lines: [b"\xff\xfe junk\n".decode("latin-1"), *lines], 1, "not a JSON record"),
])
def test_an_old_or_damaged_log_exits_2_naming_its_line_and_writes_no_page(linear_log, capsys, edit, line, words):
    damaged = _rewrite(linear_log, edit)
    line = line or len(damaged.read_text().splitlines())
    capsys.readouterr()
    assert main(["view", str(damaged), "--out", str(damaged.with_suffix(".html"))]) == 2
    err = capsys.readouterr().err
    assert f"{damaged}:{line}:" in err and words in err and "Traceback" not in err
    assert not damaged.with_suffix(".html").exists()
    assert not list(damaged.parent.glob(".*.tmp"))


def test_a_run_that_never_ticked_has_nothing_to_replay(tmp_path, capsys):
    log = tmp_path / "empty.jsonl"
    log.write_text(json.dumps({"record": "tree", "format": LOG_FORMAT, "sequence": "s", "seed": 0, "nodes": []})
                   + "\n" + json.dumps({"record": "end", "status": "FAILURE", "reason": "plant fault", "ticks": 0})
                   + "\n")
    assert main(["view", str(log)]) == 2
    assert "nothing to replay" in capsys.readouterr().err
    assert not log.with_suffix(".html").exists()


def test_the_default_page_never_replaces_a_users_file(linear_log, capsys):
    theirs = linear_log.with_suffix(".html")
    theirs.write_text("<p>my notes</p>")
    assert main(["view", str(linear_log)]) == 2
    assert "not a replay page this program wrote" in capsys.readouterr().err
    assert theirs.read_text() == "<p>my notes</p>"
    theirs.unlink()
    assert main(["view", str(linear_log)]) == 0
    assert main(["view", str(linear_log)]) == 0  # a page of ours is replaced


def test_frames_of_another_run_or_no_gif_exit_2(linear_log, tmp_path, capsys):
    other = tmp_path / "other.gif"
    frames = [Image.fromarray(np.full((8, 8, 3), i * 40, np.uint8)) for i in range(3)]
    frames[0].save(other, save_all=True, append_images=frames[1:])
    assert main(["view", str(linear_log), "--frames", str(other)]) == 2
    assert "3 frames, but the log's run recorded" in capsys.readouterr().err
    assert main(["view", str(linear_log), "--frames", str(tmp_path / "missing.gif")]) == 2
    assert "no such file" in capsys.readouterr().err
    (tmp_path / "text.gif").write_text("not a picture")
    assert main(["view", str(linear_log), "--frames", str(tmp_path / "text.gif")]) == 2
    assert "not a readable GIF" in capsys.readouterr().err
    assert not linear_log.with_suffix(".html").exists()


# ------------------------------------------------------------------------------ in a real browser
def _check_in_browser(browser, log: Path, ticks: list[int], capsys) -> None:
    """At each tick, opened by its fragment, every node's status is `inspect`'s; then the slider, moved by
    the keyboard, takes the fragment and the statuses to the next tick."""
    from selenium.webdriver.common.keys import Keys

    page = log.with_suffix(".html")
    assert main(["view", str(log)]) == 0
    nodes = [n["name"] for n in RunLog.read(log).nodes]
    for tick in ticks:
        browser.get(f"{page.as_uri()}#tick={tick}")
        assert [e.get_attribute("data-node") for e in browser.find_elements("css selector", "#tree .node")] == nodes
        assert page_statuses(browser) == inspected(log, tick, capsys), f"tick {tick}"
        assert f"tick {tick} of" in browser.find_element("id", "where").text
    browser.get(f"{page.as_uri()}#tick={ticks[0]}")
    slider = browser.find_element("id", "slider")
    slider.send_keys(Keys.ARROW_RIGHT)
    slider.send_keys(Keys.ARROW_RIGHT)
    moved = ticks[0] + 2
    assert browser.execute_script("return location.hash") == f"#tick={moved}"
    assert page_statuses(browser) == inspected(log, moved, capsys)
    assert console_errors(browser) == []


def test_the_linear_demo_replays_in_chromium_as_inspect_shows_it(linear_log, browser, capsys):
    log = RunLog.read(linear_log)
    last = log.ticks[-1]["tick"]
    fallback_fails = next(t["tick"] for t in log.ticks if any(n["id"] == "0.0.0" and n["status"] == "FAILURE"
                                                               for n in t["nodes"]))
    _check_in_browser(browser, linear_log, [5, fallback_fails, last - 3], capsys)


def test_the_shift_replays_in_chromium_with_its_frames(tmp_path, browser, capsys, calibration_cache):
    log = _run(tmp_path, "shift.yaml", "--record", str(tmp_path / "run.gif"), cache=calibration_cache)
    run = RunLog.read(log)  # the cube's motion the page draws over the run ends where the report says it did
    moved, delta = run.ticks[-1]["measure"], run.end["summary"]["skills"][0]["object_delta"]
    assert moved["object_x_mm"] == pytest.approx(1000 * delta["translation_m"][0], abs=0.01)
    assert moved["object_turn_deg"] == pytest.approx(delta["yaw_deg"], abs=0.01) and moved["object_x_mm"] > 5
    _check_in_browser(browser, log, [1, 12, RunLog.read(log).ticks[-1]["tick"]], capsys)
    frame = browser.find_element("id", "frame")
    assert frame.get_attribute("src").startswith("data:image/png;base64,")
    assert int(frame.get_attribute("data-tick")) == 3  # the slider's tick, whose frame the run kept
    shot = tmp_path / "view.png"
    browser.save_screenshot(str(shot))
    picture = np.asarray(Image.open(shot).convert("L"), float)
    assert picture.shape[1] >= 1000 and picture.std() > 10  # a page drawn, not a blank one


@pytest.mark.parametrize("sequence", ["table_sliding.yaml", "cube_reconfiguration.yaml"])
def test_the_table_and_cube_runs_replay_in_chromium_within_their_size(tmp_path, browser, capsys, calibration_cache,
                                                                      sequence):
    """The acceptance's other two logs: pages under 5 MB (under 20 MB with every frame), no console error, and
    at the start, the middle and the end the statuses `inspect` prints."""
    log = _run(tmp_path, sequence, "--record", str(tmp_path / "run.gif"), cache=calibration_cache)
    last = RunLog.read(log).ticks[-1]["tick"]
    _check_in_browser(browser, log, [2, last // 2, last], capsys)
    with_frames = log.with_suffix(".html").stat().st_size
    assert main(["view", str(log), "--no-frames", "--out", str(tmp_path / "bare.html")]) == 0
    bare = (tmp_path / "bare.html").stat().st_size
    assert bare < 5_000_000 and bare < with_frames < 20_000_000


def test_the_readers_statuses_are_the_views():
    from funnels.tree.log_records import STATUSES

    assert set(STATUSES) == set(SYMBOLS["unicode"]) == set(SYMBOLS["ascii"])


def _has(container: object, key: object) -> bool:
    if isinstance(container, dict):
        return key in container
    return isinstance(container, list) and isinstance(key, int) and key < len(container)


def _drop_or_spoil(record: dict, path: list, spoil: bool) -> bool:
    """Removes the field at `path` (a list's item, or with `spoil` any field, is replaced by text instead);
    False if the record has no such field."""
    for key in path[:-1]:
        if not _has(record, key):
            return False
        record = record[key]
    last = path[-1]
    if not _has(record, last):
        return False
    if spoil or isinstance(record, list):
        record[last] = "spoilt"
    else:
        del record[last]
    return True


FIELDS = [["tick"], ["time_s"], ["nodes"], ["nodes", 0], ["nodes", 0, "status"], ["nodes", 0, "message"],
          ["actuation"], ["actuation", 0], ["events"], ["events", 0, "kind"], ["error"], ["deformation"],
          ["target"], ["threshold"], ["jacobians"], ["exits", 0, "error"], ["exits", 0, "deformation"],
          ["summary", "skills", 0, "name"], ["summary", "skills", 0, "jacobians_probed"],
          ["summary", "skills", 0, "object_delta"], ["summary", "sim_time_s"], ["summary", "skills"],
          ["frames", "ticks"], ["status"], ["reason"], ["nodes", 0, "depth"], ["nodes", 0, "name"], ["funnels"],
          ["actuators"], ["format"], ["events", 0, "detail"], ["actuators", 0], ["funnels", "reach", "actuators"],
          ["exits", 0, "target"], ["measure"]]


@pytest.mark.parametrize("command", ["view", "plot", "inspect"])
def test_any_field_removed_or_spoilt_is_refused_by_line_or_still_replays(linear_log, capsys, command):
    """Held-out damage: every field of the tree, a tick with a funnel, a tick with an exit and the end, removed
    or replaced by text. Each log either still replays (exit 0, a page or a plot) or exits 2 naming the file,
    and never raises; `inspect` reads what `view` and `plot` read."""
    lines = linear_log.read_text().splitlines()
    records = [json.loads(line) for line in lines]
    chosen = [0, next(i for i, r in enumerate(records) if "exits" in r),
              next(i for i, r in enumerate(records) if r.get("events")), len(records) - 1]
    tried = 0
    for index in chosen:
        for path in FIELDS:
            for spoil in (False, True):
                damaged = [json.loads(line) for line in lines]
                if not _drop_or_spoil(damaged[index], path, spoil):
                    continue
                tried += 1
                log = linear_log.with_name("damaged.jsonl")
                log.write_text("".join(json.dumps(r) + "\n" for r in damaged))
                page = log.with_suffix(".html" if command == "view" else ".png")
                page.unlink(missing_ok=True)
                capsys.readouterr()
                out = [] if command == "inspect" else ["--out", str(page)]
                code = main([command, str(log), *out])
                err = capsys.readouterr().err
                assert code in (0, 2), (index, path, spoil)
                assert code == 0 or str(log) in err, (index, path, spoil, err)
                if command != "inspect":
                    assert page.exists() == (code == 0), (index, path, spoil)
    assert tried > 60


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cuts=st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 40), st.sampled_from(["", "x", "\n", "{", "\"",
                                                                                         "0", "-1", "null", "[]"])),
                     min_size=1, max_size=4))
def test_a_log_damaged_anywhere_still_replays_or_exits_2_naming_it(golden_log, tmp_path_factory, capsys, cuts):
    """Held-out damage of any kind (bytes cut out or replaced anywhere): `view` writes a page or exits 2 naming
    the file, and never raises."""
    text = golden_log
    for at, length, put in cuts:
        at %= len(text)
        text = text[:at] + put + text[at + length:]
    folder = tmp_path_factory.mktemp("damaged")
    log = folder / "run.jsonl"
    log.write_text(text)
    capsys.readouterr()
    code = main(["view", str(log), "--no-frames"])
    err = capsys.readouterr().err
    assert code in (0, 2) and (code == 0 or str(log) in err), err
    assert (folder / "run.html").exists() == (code == 0)


@pytest.fixture(scope="module")
def golden_log() -> str:
    return (ROOT / "tests" / "data" / "golden" / "linear_demo.jsonl").read_text()


def test_a_log_holding_nan_and_infinity_replays_in_chromium_without_an_error(linear_log, browser, capsys):
    """Python's json writes NaN and Infinity, JSON has neither: the page holds them as null and draws around them."""
    lines = [json.loads(line) for line in linear_log.read_text().splitlines()]
    with_error = next(i for i, r in enumerate(lines) if "error" in r)
    lines[with_error]["error"] = float("nan")
    lines[with_error + 1]["actuation"][0] = float("inf")
    lines[with_error + 2]["time_s"] = float("inf")
    log = linear_log.with_name("odd.jsonl")
    log.write_text("".join(json.dumps(r) + "\n" for r in lines))
    assert main(["view", str(log)]) == 0
    tick = lines[with_error]["tick"]
    browser.get(f"{log.with_suffix('.html').as_uri()}#tick={tick}")
    assert page_statuses(browser) == inspected(log, tick, capsys)
    assert "error — / threshold" in browser.find_element("id", "funnel-now").text
    assert console_errors(browser) == []
