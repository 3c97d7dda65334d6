"""The README and docs speak to users about what is here now: their example runs, their commands exist."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def test_the_readme_python_example_runs_as_written(capsys):
    block = re.search(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    assert block, "the README has a Python example"
    exec(compile(block.group(1), "README.md", "exec"), {})
    assert capsys.readouterr().out.startswith("error ")  # the funnel's reason: it reached its threshold


def test_the_quick_start_is_two_lines_the_main_job_then_the_tests():
    block = re.search(r"## Quick start\n\n```sh\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    lines = block.group(1).strip().splitlines()
    assert len(lines) == 2
    assert "funnels run sequences/cube_reconfiguration.yaml --no-live" in lines[0]
    assert lines[1].endswith("pytest")
    ci = (ROOT / ".ci" / "run").read_text()
    assert lines[1].split("&& ", 1)[1] in ci  # CI runs the README's own test command


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.name)
def test_every_script_and_subcommand_a_doc_names_exists(doc):
    from funnels.cli import build_parser

    text = doc.read_text()
    scripts = set(re.findall(r"python (?:-m )?((?:scripts|benchmarks)/[\w/]+\.py|hand\.\w+)", text))
    for script in scripts:
        path = ROOT / (script.replace(".", "/") + ".py" if script.startswith("hand.") else script)
        assert path.exists(), f"{doc.name} names {script}"
    subcommands = set(build_parser()._subparsers._group_actions[0].choices)  # type: ignore[union-attr]
    named = set(re.findall(r"`funnels (\w[\w-]*)", text)) | set(re.findall(r"^funnels (\w[\w-]*)", text, re.M))
    assert named <= subcommands, f"{doc.name}: {sorted(named - subcommands)} are no subcommand"


def test_the_readme_and_the_product_docs_tell_no_history():
    """Issue numbers, session numbers and numbered steps of past work belong in git and design-notes.md."""
    for doc in DOCS:
        if doc.name == "design-notes.md":
            continue
        found = re.findall(r"\b(?:issue|session|item) \d+", doc.read_text(), re.I)
        assert not found, f"{doc.name}: {found[:5]}"
