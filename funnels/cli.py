"""The `funnels` command (DESIGN.md): validate, show, schema, demo, run, scene, experiment, inspect, plot, view.

Exit status: 0 success, 1 a run that failed, 2 bad input (every error listed, nothing run),
130 interrupted. Only this module prints for the user; the library returns values or raises.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

from funnels.deformation import ModelFileError
from funnels.files import ForeignFileError, atomic_write, atomic_write_text
from funnels.interrupt import Sigint
from funnels.plant import PlantFault
from funnels.tree.build import describe_tree
from funnels.tree.loader import SequenceError, load_sequence
from funnels.tree.status import RunLog, render_tree, tick_view

EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
# funnels.experiments.EXPERIMENTS and the two that run otherwise (a test holds them equal); named
# here so that `--help` and an unknown name's error list them all without importing the experiments
SET_HELP = "override a field by dotted path, e.g. scene.cube_width_m=0.05 (repeatable)"
EXPERIMENT_NAMES = ("object-size", "inclination", "disabled", "table-sliding", "robustness", "estimators")


def _load(args: argparse.Namespace, file: str | None = None):
    return load_sequence(file or args.file, getattr(args, "set", None) or ())


def cmd_validate(args: argparse.Namespace) -> int:
    errors: list[str] = []
    for file in args.files:
        try:
            load_sequence(file, args.set or ())
            print(f"{file}: ok")
        except SequenceError as error:
            errors += error.errors
    if errors:
        print("\n".join(errors), file=sys.stderr)
        return EXIT_BAD_INPUT
    return EXIT_OK


def cmd_schema(args: argparse.Namespace) -> int:
    from funnels.task import registered_tasks
    from funnels.tree.schema import json_schema

    print(json.dumps(json_schema([t.scene_model for t in registered_tasks().values()]), indent=2))
    return EXIT_OK


def to_dot(name: str, nodes: list[dict]) -> str:
    shapes = {"sequence": "box", "fallback": "octagon", "retry": "diamond", "timeout": "diamond"}
    lines = [f'digraph "{name}" {{', '  rankdir=TB; node [fontname="Helvetica", fontsize=11];']
    stack: list[str] = []
    for node in nodes:
        shape = "parallelogram" if node["kind"].startswith("parallel") else shapes.get(node["kind"], "ellipse")
        label = f"{node['name']}\\n[{node['kind']}]"
        lines.append(f'  "{node["id"]}" [label="{label}", shape={shape}];')
        del stack[node["depth"]:]
        if stack:
            lines.append(f'  "{stack[-1]}" -> "{node["id"]}";')
        stack.append(node["id"])
    lines.append("}")
    return "\n".join(lines) + "\n"


def cmd_show(args: argparse.Namespace) -> int:
    sequence = _load(args)
    nodes = describe_tree(sequence)
    if args.format in ("unicode", "ascii"):
        text = render_tree(nodes, None, args.format) + "\n"
        if args.out:
            atomic_write_text(args.out, text)
        else:
            print(text, end="")
        return EXIT_OK
    dot = to_dot(sequence.name, nodes)
    if args.format == "dot":
        if args.out:
            atomic_write_text(args.out, dot)
        else:
            print(dot, end="")
        return EXIT_OK
    if shutil.which("dot") is None:
        print("funnels show: --format svg/png needs Graphviz's `dot` on PATH (apt-get install graphviz)",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    out = Path(args.out or Path(args.file).with_suffix(f".{args.format}").name)
    rendered = subprocess.run(["dot", f"-T{args.format}"], input=dot.encode(), capture_output=True, check=True)
    atomic_write(out, lambda f: f.write(rendered.stdout))
    print(out)
    return EXIT_OK


def _options(args: argparse.Namespace, **extra):
    from funnels.tree.executor import RunOptions

    return RunOptions(seed=args.seed, cache_dir=args.cache, **extra)


def cmd_demo(args: argparse.Namespace) -> int:
    from funnels.tree.executor import prepare_memories, refuse_foreign_memory
    from funnels.tree.rig import build_rig
    from funnels.tree.schema import FunnelSpec

    sequence = _load(args)
    spec = sequence.skills.get(args.skill)
    if not isinstance(spec, FunnelSpec) or spec.demo is None:
        print(f"{args.file}: skills.{args.skill}: not a funnel skill with a demo", file=sys.stderr)
        return EXIT_BAD_INPUT
    refuse_foreign_memory(sequence, spec.target_from or args.skill)  # before the calibration's minutes
    try:
        rig = build_rig(sequence, args.seed, args.cache)
    except PlantFault as fault:
        print(f"funnels demo: plant fault while forming the scene: {fault.reason}; nothing stored", file=sys.stderr)
        return EXIT_FAILURE
    try:
        memories, _ = prepare_memories(sequence, rig, _options(args, fresh=True), only={args.skill})
        path = sequence.memory_path(args.skill)
        memory = memories[args.skill]
        if path.exists():  # keep the funnel already learnt; replace only the target
            from funnels.memory import FunnelMemory

            stored = FunnelMemory.load(path, tuple(rig.plant.sensors), tuple(rig.plant.actuators), rig.fingerprint)
            stored.targets[args.skill] = memory.targets[args.skill]
            stored.demo_starts[args.skill] = memory.demo_starts[args.skill]
            stored.demonstrations[args.skill] = memory.demonstrations[args.skill]
            memory = stored
        memory.save(path)
        print(f"demonstration target of {args.skill} stored in {path}")
    except PlantFault as fault:
        print(f"funnels demo: plant fault: {fault.reason}; nothing stored", file=sys.stderr)
        return EXIT_FAILURE
    finally:
        rig.close()
    return EXIT_OK


def cmd_run(args: argparse.Namespace) -> int:
    from funnels.tree.build import skills_the_tree_uses
    from funnels.tree.executor import refuse_foreign_memory, run_sequence
    from funnels.tree.schema import FunnelSpec

    sequence = _load(args)
    for name in sorted(skills_the_tree_uses(sequence)):  # a user's file where a memory goes: refused before any work
        if isinstance(sequence.skills[name], FunnelSpec):
            refuse_foreign_memory(sequence, name)
    if args.record is not None and not sequence.task.can_render:
        print(f"{args.file}: scene.task: --record needs frames, and the {sequence.task.name} task cannot render",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    server = None
    if args.serve is not None:  # bound before any work: a port in use, or not loopback, is bad input
        from funnels.serve import LiveRun, LiveServer, ServeAddressError, parse_address

        try:
            server = LiveServer(LiveRun(), *parse_address(args.serve)).start()
        except ServeAddressError as error:
            print(f"funnels run: {error}", file=sys.stderr)
            return EXIT_BAD_INPUT
        except OSError as error:  # the port is in use, or not ours to bind
            print(f"funnels run: --serve {args.serve}: {error}", file=sys.stderr)
            return EXIT_BAD_INPUT
        print(f"funnels run: the run, live, at {server.url} (until it ends)", file=sys.stderr, flush=True)
    try:
        with Sigint() as sigint:  # Ctrl-C: a clean stop at the next tick; at once before the tree runs
            options = _options(args, log=args.log, report=args.report, live=not args.no_live, fresh=args.fresh,
                               frozen=args.frozen, record=args.record, should_stop=sigint.requested,
                               defer_interrupts=sigint.deferring, on_record=server.live.add if server else None)
            report = run_sequence(sequence, options)
    finally:
        if server is not None:
            server.close()
    summary = {k: report[k] for k in ("sequence", "status", "reason", "ticks", "sim_time_s", "wall_time_s")}
    if "verdict" in report:  # the file's expectations of the object: the run's outcome
        summary["verdict"] = {k: report["verdict"][k] for k in ("status", "reason")}
    print(json.dumps(summary))
    if report["status"] == "INTERRUPTED":
        return EXIT_INTERRUPTED
    outcome = report.get("verdict", report)["status"]
    return EXIT_OK if outcome == "SUCCESS" else EXIT_FAILURE


def cmd_scene(args: argparse.Namespace) -> int:
    from funnels.images import save_png
    from funnels.tree.rig import build_rig

    sequence = _load(args)
    rig = build_rig(sequence, args.seed, args.cache, show_progress=False)
    try:
        summary: dict = {"task": sequence.task.name, "scene": sequence.head.scene.model_dump(mode="json")}
        if args.png is not None:
            if rig.frame is None:
                print(f"{args.file}: scene.task: the {sequence.task.name} task cannot render", file=sys.stderr)
                return EXIT_BAD_INPUT
            save_png(rig.frame(args.width, args.height), args.png)
            summary["png"] = str(args.png)
        start = rig.plant.actuation()  # the grasp's, which the scene may choose by width (a narrow pinch)
        summary["actuation"] = {name: round(float(v), 4) for name, v in zip(rig.plant.actuators, start, strict=True)
                                if v != 0.0}
        if rig.object_pose is not None:
            position, _ = rig.object_pose()
            summary["object_position_palm_m"] = [round(float(v), 5) for v in position]
            if args.hold_s > 0:
                summary.update(_hold(rig, args.hold_s, sequence.head.control.rate_hz))
        if rig.true_contacts is not None:
            summary["contacts_n"] = {k: round(v, 3) for k, v in sorted(rig.true_contacts().items())}
        print(json.dumps(summary))
    finally:
        rig.close()
    return EXIT_OK


HELD_DRIFT_M = 0.003  # a grasp holds when the object moves less than this while the actuation is held


def _hold(rig, seconds: float, rate_hz: float) -> dict:
    """Holds the actuation for `seconds` in control periods; how far the object went, and whether it stayed."""
    import numpy as np

    start, _ = rig.object_pose()
    fault = None
    for _ in range(max(1, round(seconds * rate_hz))):
        try:
            rig.plant.advance(1.0 / rate_hz)
        except PlantFault as error:
            fault = error.reason
            break
    end, _ = rig.object_pose()
    drift = float(np.linalg.norm(end - start))
    out = {"hold_s": seconds, "held": fault is None and drift < HELD_DRIFT_M, "drift_m": round(drift, 5)}
    if fault:
        out["fault"] = fault
    return out


def cmd_experiment(args: argparse.Namespace) -> int:
    import os

    from rich.progress import Progress

    from funnels.experiments import check_overrides, chosen, run_experiment, run_table_sliding, the_funnel, variations
    from funnels.tree.schema import FunnelSpec

    if args.cluster is not None:
        if args.name in ("table-sliding", "estimators"):
            print(f"funnels experiment {args.name}: --cluster is not taken (use --workers)", file=sys.stderr)
            return EXIT_BAD_INPUT
        try:
            import ray  # noqa: F401
        except ImportError:
            print("funnels experiment: --cluster needs Ray: pip install 'funnels[cluster]'", file=sys.stderr)
            return EXIT_BAD_INPUT
    if args.over is not None and args.name != "estimators":
        print(f"funnels experiment {args.name}: --over is taken by estimators only", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.only and (args.name in ("table-sliding", "robustness") or (args.name == "estimators" and not args.over)):
        print(f"funnels experiment {args.name}: --only is not taken (it names a variation of object-size, "
              "inclination or disabled)", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.name == "table-sliding":
        overrides = tuple(args.set or ())
        load_sequence(args.file, overrides)  # bad input, overrides included, exits 2 before anything runs
        baseline = args.baseline or Path(args.file).with_name(Path(args.file).stem + "_open_loop.yaml")
        load_sequence(baseline, overrides)
        out = args.out or Path("experiments") / args.name
        try:
            rows = run_table_sliding(Path(args.file), Path(baseline), out, args.workers or os.cpu_count() or 1,
                                     args.seed, args.cache, overrides)
        except ValueError as error:
            print(f"funnels experiment table-sliding: {error}", file=sys.stderr)
            return EXIT_BAD_INPUT
        print(json.dumps({"experiment": args.name, "runs": [
            {k: r[k] for k in ("sequence", "object", "status")} for r in rows],
            "csv": str(out / "table-sliding.csv"), "plot": str(out / "table-sliding.png")}))
        return EXIT_OK
    if args.name == "robustness":
        from funnels.experiments import run_robustness, runs_succeeded

        _load(args)  # bad input, overrides included, exits 2 before anything runs
        out = args.out or Path("experiments") / args.name
        with Progress(disable=not sys.stderr.isatty()) as bar:
            task = bar.add_task("robustness", total=args.seeds)
            rows = run_robustness(Path(args.file), out, args.seeds, args.workers or os.cpu_count() or 1, args.cache,
                                  progress=lambda done, total: bar.update(task, completed=done, total=total),
                                  overrides=tuple(args.set or ()), first_seed=args.seed, cluster=args.cluster)
        succeeded = runs_succeeded(rows)
        print(json.dumps({"experiment": "robustness", "succeeded": succeeded, "variations": args.seeds,
                          "seeds": args.seeds, "runs_succeeded": succeeded,  # the older names, kept
                          "csv": str(out / "robustness.csv"), "table": str(out / "robustness.md")}))
        return EXIT_OK
    if args.name == "estimators":
        from funnels.estimators import run_estimators

        sequence = _load(args)  # bad input, overrides included, exits 2 before anything runs
        if not any(isinstance(s, FunnelSpec) for s in sequence.skills.values()):
            print(f"funnels experiment estimators: {args.file} has no funnel skill to estimate Jacobians for",
                  file=sys.stderr)
            return EXIT_BAD_INPUT
        out = args.out or Path("experiments") / args.name
        try:
            rows = run_estimators(Path(args.file), out, args.workers or os.cpu_count() or 1, args.seeds, args.cache,
                                  tuple(args.set or ()), args.over, tuple(args.only or ()))
        except ValueError as error:  # --over the task has no sweep for, --only no variation of it, not one funnel
            print(f"funnels experiment estimators: {error}", file=sys.stderr)
            return EXIT_BAD_INPUT
        print(json.dumps({"experiment": "estimators", "runs": len(rows),
                          "succeeded": {e: sum(r["status"] == "SUCCESS" for r in rows if r["estimator"] == e)
                                        for e in dict.fromkeys(r["estimator"] for r in rows)},
                          "csv": str(out / "estimators.csv"), "table": str(out / "estimators.md")}))
        return EXIT_OK
    _load(args)  # bad input, overrides included, exits 2 before anything runs
    overrides = tuple(args.set or ())
    only = tuple(args.only or ())
    try:
        check_overrides(args.name, Path(args.file), overrides)
        the_funnel(Path(args.file), overrides)
        chosen(variations(args.name, Path(args.file), overrides), only)
    except ValueError as error:
        print(f"funnels experiment {args.name}: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    out = args.out or Path("experiments") / args.name
    workers = args.workers or os.cpu_count() or 1
    with Progress(disable=not sys.stderr.isatty()) as bar:
        task = bar.add_task(f"{args.name}", total=None)
        rows = run_experiment(args.name, Path(args.file), out, workers, args.seed, args.cache,
                              progress=lambda done, total: bar.update(task, completed=done, total=total),
                              overrides=overrides, cluster=args.cluster, only=only)
    ok = sum(r["status"] == "SUCCESS" for r in rows)
    print(json.dumps({"experiment": args.name, "succeeded": ok, "variations": len(rows),
                      "csv": str(out / f"{args.name}.csv"), "plot": str(out / f"{args.name}.png")}))
    return EXIT_OK


def _read_log(args: argparse.Namespace) -> RunLog | None:
    """The run log the command names, or None once the reason it cannot be read is printed."""
    try:
        return RunLog.read(args.log)
    except (OSError, ValueError) as error:
        print(f"funnels {args.command}: {error}", file=sys.stderr)
        return None


def cmd_inspect(args: argparse.Namespace) -> int:
    log = _read_log(args)
    if log is None:
        return EXIT_BAD_INPUT
    if args.tick is not None:
        try:
            states = log.states_at(args.tick)
        except KeyError:
            last = log.ticks[-1]["tick"] if log.ticks else 0
            print(f"{args.log}: no tick {args.tick} (the run has ticks 1..{last})", file=sys.stderr)
            return EXIT_BAD_INPUT
        record = next(t for t in log.ticks if t["tick"] == args.tick)
        print(tick_view(args.tick, log.nodes, states, record))
        return EXIT_OK
    print(summarise(log))
    return EXIT_OK


def cmd_plot(args: argparse.Namespace) -> int:
    from funnels.plotting import plot_run

    def draw(log: RunLog, out: Path) -> dict:
        try:
            return {"png": str(out), "funnels": plot_run(log, out, args.width, named=args.out is not None)}
        except ValueError as error:
            raise _Unreadable(f"{args.log}: {error}") from None
        except (KeyError, IndexError, TypeError) as error:  # records each well formed, that do not fit together
            raise _Unreadable(f"{args.log}: its records do not fit together as funnels writes them "
                              f"({type(error).__name__}: {error})") from None

    return _from_log(args, ".png", draw)


def cmd_view(args: argparse.Namespace) -> int:
    from funnels.replay import ReplayError, frames_path, load_frames, write_replay

    def page(log: RunLog, out: Path) -> dict:
        try:
            gif = None if args.no_frames else frames_path(log, args.log, args.frames)
            frames = load_frames(gif, log) if gif is not None else []
            size = write_replay(log, out, frames, named=args.out is not None, log_name=str(args.log))
        except ReplayError as error:
            raise _Unreadable(str(error)) from None
        return {"html": str(out), "bytes": size, "ticks": len(log.ticks), "frames": len(frames)}

    return _from_log(args, ".html", page)


class _Unreadable(Exception):
    """What a command that draws a log cannot draw, and why (the file, and its line where known)."""


def _from_log(args: argparse.Namespace, suffix: str, make: Callable[[RunLog, Path], dict]) -> int:
    """`plot` and `view`: read the log, make its output (default: the log's name with `suffix`), print what was
    made as one JSON line; a log that cannot be read or drawn is bad input, named, exit 2."""
    log = _read_log(args)
    if log is None:
        return EXIT_BAD_INPUT
    try:
        made = make(log, args.out or args.log.with_suffix(suffix))
    except _Unreadable as error:
        print(f"funnels {args.command}: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(json.dumps(made))
    return EXIT_OK


def summarise(log: RunLog) -> str:
    lines = [f"ticks: {len(log.ticks)}"]
    if log.end:
        lines.append(f"status: {log.end['status']} ({log.end['reason']})")
    leaves = [n for n in log.nodes if n["kind"] in ("funnel", "open_loop", "condition")]
    for node in leaves:
        history = [s for t in log.ticks for s in t["nodes"] if s["id"] == node["id"]]
        # a leaf's ticks are those it ran, the one it finished on included (what its own message counts);
        # a finished leaf keeps its status on later ticks until its parent resets it
        ran, previous = 0, None
        for state in history:
            status = state["status"]
            if status == "RUNNING" or (status in ("SUCCESS", "FAILURE") and previous != status):
                ran += 1
            previous = status
        seen = [s for s in history if s["status"] != "INVALID"]  # INVALID: reset by its parent afterwards
        if not seen:
            lines.append(f"  {node['name']:<16} [{node['kind']}] never ran")
            continue
        last = f"last: {seen[-1]['status']} {seen[-1]['message']}"
        if history[-1]["status"] == "RUNNING" and log.end:  # it was running when the run stopped: say why
            last = f"stopped while RUNNING ({seen[-1]['message']}): {log.end['status']}, {log.end['reason']}"
        lines.append(f"  {node['name']:<16} [{node['kind']}] ran {ran} ticks; {last}")
    kinds = [e["kind"] for t in log.ticks for e in t["events"]]
    lines.append(f"jacobian events: {kinds.count('probed')} probed, {kinds.count('reused')} reused, "
                 f"{kinds.count('updated')} updated")
    return "\n".join(lines)


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("funnels")
    except PackageNotFoundError:
        return "(not installed)"


def _counting(least: int):
    """An argparse type: a whole number of at least `least` (a seed, workers, pixels)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if value < least:
            raise argparse.ArgumentTypeError(f"{value} is less than {least}")
        return value
    return parse


def _seconds(text: str) -> float:
    """An argparse type: a finite duration of zero or more seconds."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not math.isfinite(value) or value < 0.0:
        raise argparse.ArgumentTypeError(f"{text} is not a finite duration of zero or more seconds")
    return value


def _file_to_write(text: str) -> Path:
    """An argparse type: a file the command may write (missing folders are made), checked before any work."""
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a folder; give a file's path")
    parent = next((p for p in path.parents if p.exists()), None)
    if parent is not None and not parent.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: {parent} is a file, not a folder")
    return path


def _folder_to_write(text: str) -> Path:
    """An argparse type: a folder the command may write into (made if missing)."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a file; give a folder")
    return path


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="funnels", description="Feedback funnels for a soft hand.")
    parser.add_argument("--version", action="version", version=f"funnels {_version()}")
    sub = parser.add_subparsers(dest="command", required=True)

    def with_common(p: argparse.ArgumentParser, sets: bool = True) -> argparse.ArgumentParser:
        if sets:
            p.add_argument("--set", action="append", metavar="KEY=VALUE", help=SET_HELP)
        p.add_argument("--seed", type=_counting(0), default=0, help="what it changes is the task's (docs/sequences.md)")
        p.add_argument("--cache", type=Path, default=None, help="calibration cache folder (default "
                                                                 "$FUNNELS_CACHE or ~/.cache/funnels)")
        return p

    p = sub.add_parser("validate", help="check sequence files; exit 2 with every error")
    p.add_argument("files", nargs="+", help="sequence files (YAML)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help=SET_HELP)
    p.set_defaults(run=cmd_validate)
    p = sub.add_parser("schema", help="print the JSON Schema of a sequence file")
    p.set_defaults(run=cmd_schema)
    p = sub.add_parser("show", help="draw the tree")
    p.add_argument("file", help="a sequence file")
    p.add_argument("--format", choices=("unicode", "ascii", "dot", "svg", "png"), default="unicode",
                   help="unicode/ascii text, Graphviz dot, or svg/png drawn by Graphviz")
    p.add_argument("--out", type=_file_to_write, help="write here instead of stdout (svg/png: default FILE's name)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help=SET_HELP)
    p.set_defaults(run=cmd_show)
    p = with_common(sub.add_parser("demo", help="record a skill's demonstration target into its memory"))
    p.add_argument("file", help="a sequence file")
    p.add_argument("skill", help="a funnel skill with a demo")
    p.set_defaults(run=cmd_demo)
    p = with_common(sub.add_parser("run", help="run the tree"))
    p.add_argument("file", help="a sequence file")
    p.add_argument("--report", type=_file_to_write, help="the run's report (JSON), written atomically at the end")
    p.add_argument("--log", type=_file_to_write,
                   help="every tick's tree and readings (JSON Lines), for inspect and plot")
    p.add_argument("--fresh", action="store_true", help="ignore stored memories")
    p.add_argument("--frozen", action="store_true", help="never write memories")
    p.add_argument("--no-live", action="store_true", help="plain progress lines instead of the live tree")
    p.add_argument("--record", type=_file_to_write, metavar="OUT.gif", help="a GIF of the run (tasks that render)")
    p.add_argument("--serve", metavar="HOST:PORT", default=None, help="serve `funnels view`'s page live while the "
                                                                      "run goes on, on loopback (127.0.0.1:8765)")
    p.set_defaults(run=cmd_run)
    p = with_common(sub.add_parser("scene", help="the sequence's scene at its start: a PNG, and whether it holds"))
    p.add_argument("file", help="a sequence file")
    p.add_argument("--png", type=_file_to_write, help="render the start to this PNG")
    p.add_argument("--hold-s", type=_seconds, default=0.0, help="then hold the actuation this long and report "
                                                              "the object's drift (held, drift_m, contacts_n)")
    p.add_argument("--width", type=_counting(16), default=640, help="PNG pixels")
    p.add_argument("--height", type=_counting(16), default=480, help="PNG pixels")
    p.set_defaults(run=cmd_scene)
    p = with_common(sub.add_parser("experiment", help="the paper's generalisation experiments"))
    p.add_argument("name", choices=EXPERIMENT_NAMES, metavar="NAME", help=" | ".join(EXPERIMENT_NAMES))
    p.add_argument("file", help="a sequence with one funnel skill, e.g. sequences/shift.yaml "
                                "(robustness: any cube sequence)")
    p.add_argument("--seeds", type=_counting(1), default=10, help="robustness, estimators: starts "
                   "(seeds other than 0 perturbed ±3 mm, ±5° where the task says how)")
    p.add_argument("--workers", type=_counting(1), default=None, help="processes (default: the cores); with "
                                                                  "--cluster local, Ray's CPUs")
    p.add_argument("--cluster", metavar="ADDRESS", default=None,
                   help="run the jobs as Ray tasks: auto, ray://HOST:10001, or local (a Ray instance on this "
                        "machine for the run); pip install 'funnels[cluster]'")
    p.add_argument("--out", type=_folder_to_write, default=None, help="output folder (default experiments/NAME)")
    p.add_argument("--only", action="append", metavar="VARIATION", default=None,
                   help="object-size, inclination, disabled: run only this variation (repeatable; e.g. 2.8, 270, "
                        "'thumb.scaffold.2 + little.distal'); the skill is still learnt first")
    p.add_argument("--over", choices=("object-size", "inclination", "disabled"), default=None,
                   help="estimators: run each estimator in each variation of this experiment (with --only: those)")
    p.add_argument("--baseline", type=Path, default=None,
                   help="table-sliding: the sequence without feedback (default FILE's *_open_loop.yaml)")
    p.set_defaults(run=cmd_experiment)
    p = sub.add_parser("inspect", help="a run log's summary, or the tree at one tick")
    p.add_argument("log", type=Path, help="a log written by `funnels run --log`")
    p.add_argument("--tick", type=_counting(0), help="draw the tree as it was at this tick")
    p.set_defaults(run=cmd_inspect)
    p = sub.add_parser("plot", help="draw a run log: error, Δs against target and actuation, a row per funnel")
    p.add_argument("log", type=Path, help="a log written by `funnels run --log`")
    p.add_argument("--out", type=_file_to_write, help="the PNG (default: the log's name with .png)")
    p.add_argument("--width", type=_counting(200), default=1400, help="pixels")
    p.set_defaults(run=cmd_plot)
    p = sub.add_parser("view", help="replay a run log in a browser: one self-contained HTML page")
    p.add_argument("log", type=Path, help="a log written by `funnels run --log`")
    p.add_argument("--out", type=_file_to_write, help="the page (default: the log's name with .html)")
    frames = p.add_mutually_exclusive_group()
    frames.add_argument("--frames", type=Path, metavar="GIF", help="the run's frames (default: the GIF the log "
                                                                    "names, when the run was recorded)")
    frames.add_argument("--no-frames", action="store_true", help="leave the frames out")
    p.set_defaults(run=cmd_view)
    return parser


def _overwritten_input(args: argparse.Namespace) -> str | None:
    """An output argument that names the command's own input file (`--report shift.yaml`), or None."""
    inputs = [getattr(args, "file", None), *(getattr(args, "files", None) or [])]
    outputs = ["--report", "--record", "--png", "--out"] + (["--log"] if args.command == "run" else [])
    if args.command in ("inspect", "plot", "view"):
        inputs += [args.log, getattr(args, "frames", None)]
    given = {Path(p).resolve() for p in inputs if p is not None}
    for option in outputs:
        path = getattr(args, option.removeprefix("--"), None)
        if path is not None and Path(path).resolve() in given:
            return f"{option} {path} is the command's own input; give another path"
    return None


def _cache_is_a_file(args: argparse.Namespace) -> str | None:
    """The calibration cache (`--cache`, else $FUNNELS_CACHE or the default) when it is a file, or None."""
    if not hasattr(args, "cache"):
        return None
    from funnels.calibration import default_cache_dir

    cache = args.cache or default_cache_dir()
    if not cache.exists() or cache.is_dir():
        return None
    origin = "--cache" if args.cache else "$FUNNELS_CACHE" if "FUNNELS_CACHE" in os.environ else "the cache"
    return f"{origin} {cache} is a file; the calibration cache is a folder"


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    # paths that no run could use are refused before any work (a calibration alone is minutes of it)
    if (refused := _overwritten_input(args) or _cache_is_a_file(args)) is not None:
        print(f"funnels {args.command}: {refused}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        with Sigint():  # outside a run's tick loop a Ctrl-C ends the command at once (run: see cmd_run)
            return args.run(args)
    except KeyboardInterrupt:
        print(f"funnels {args.command}: interrupted (SIGINT); nothing half-written is left", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SequenceError as error:
        print(error, file=sys.stderr)
        return EXIT_BAD_INPUT
    except (ModelFileError, ForeignFileError) as error:
        print(f"funnels: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
