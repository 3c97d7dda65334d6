"""`funnels view`'s cost: the page's size and the time to write it, for the run logs given.

    funnels run sequences/cube_reconfiguration.yaml --no-live --log out/cube.jsonl --record out/cube.gif
    python benchmarks/replay.py out/cube.jsonl [more logs]

Each log is replayed with its frames (when it names a GIF) and without: a JSON line each.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from funnels.replay import frames_path, load_frames, write_replay
from funnels.tree.status import RunLog


def measure(log_path: Path, with_frames: bool, out: Path) -> dict[str, object]:
    start = time.perf_counter()
    log = RunLog.read(log_path)
    gif = frames_path(log, log_path, None) if with_frames else None
    frames = load_frames(gif, log) if gif is not None else []
    size = write_replay(log, out, frames, log_name=str(log_path))
    return {"log": str(log_path), "ticks": len(log.ticks), "frames": len(frames), "bytes": size,
            "seconds": round(time.perf_counter() - start, 3)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("logs", type=Path, nargs="+", help="logs written by `funnels run --log`")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        for log in args.logs:
            for with_frames in (True, False):
                print(json.dumps(measure(log, with_frames, Path(folder) / "page.html")))


if __name__ == "__main__":
    main()
