"""The same experiment jobs as Ray tasks (`funnels experiment … --cluster ADDRESS`).

What moves where: every node runs the same code and has the sequence files (install the project
on each, as on this machine). The files the jobs read that a run made here, the calibration (the
free-motion model) and the funnel learnt in the base scene, go through Ray's object store once:
`ray.put` here, and each worker process writes them into a folder of its own the first time it
needs them, then points the job at that folder. A job is seeded from its variation, never from
the worker it lands on, so the CSV is byte-identical to the local pool's.

A task that raises is retried once; one that fails again becomes a `JobError` (its reason) and the
sweep goes on. Ray is optional (`pip install 'funnels[cluster]'`); it is imported here only.
"""

from __future__ import annotations

import hashlib
import logging
import os
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

RETRIES = 1  # a failed task is run once more before it is reported


@dataclass(frozen=True)
class JobError:
    """A job that failed on every attempt: the row it should have given becomes an ERROR with this."""

    reason: str


Payload = dict[str, tuple[bool, dict[str, bytes]]]  # path as the jobs name it → (is a folder, its files)


def pack(paths: Sequence[Path | str | None]) -> Payload:
    """The files to ship, by the path the jobs name them with: a file's bytes, or a folder's .npz files
    (a calibration cache)."""
    payload: Payload = {}
    for path in paths:
        if path is None:
            continue
        path = Path(path)
        if path.is_dir():
            payload[str(path)] = (True, {p.name: p.read_bytes() for p in sorted(path.glob("*.npz"))})
        elif path.is_file():
            payload[str(path)] = (False, {path.name: path.read_bytes()})
    return payload


_unpacked: dict[str, dict[str, str]] = {}  # per worker process: the payload's digest → where it was written


def unpack(payload: Payload) -> dict[str, str]:
    """Writes the shipped files into this process's own folder once; original path → local path."""
    digest = hashlib.sha256()
    for original, (_, files) in sorted(payload.items()):
        digest.update(original.encode())
        for name, data in sorted(files.items()):
            digest.update(name.encode() + hashlib.sha256(data).digest())
    key = digest.hexdigest()
    if key not in _unpacked:
        root = Path(tempfile.mkdtemp(prefix="funnels-shipped-"))
        local: dict[str, str] = {}
        for k, (original, (is_folder, files)) in enumerate(sorted(payload.items())):
            folder = root / str(k)
            folder.mkdir()
            for name, data in files.items():
                (folder / name).write_bytes(data)
            local[original] = str(folder if is_folder else folder / next(iter(files)))
        _unpacked[key] = local
    return _unpacked[key]


def localise(job: Any, local: dict[str, str]) -> Any:
    """The job with every path it names that was shipped replaced by where it now lies."""
    if isinstance(job, str):
        return local.get(job, job)
    if isinstance(job, tuple):
        return tuple(localise(part, local) for part in job)
    return job


def _on_node(worker: Callable[[Any], Any], job: Any, payload: Payload) -> Any:
    return worker(localise(job, unpack(payload)))


def start(address: str, cpus: int | None = None) -> bool:
    """Connects to Ray at `address` (`auto`, `ray://host:10001`), or with `local` starts an instance on
    this machine (`cpus` CPUs, no dashboard). Returns whether this call connected, so the caller must
    disconnect (`ray.shutdown`, which for `local` also stops the instance); False when already connected."""
    import ray

    if ray.is_initialized():
        return False
    quiet = {"include_dashboard": False, "log_to_driver": False, "logging_level": logging.ERROR}
    if address == "local":
        ray.init(num_cpus=cpus or os.cpu_count() or 1, **quiet)
        return True
    ray.init(address=address, log_to_driver=False, logging_level=logging.ERROR)
    return True


def map_on_ray(worker: Callable[[Any], Any], jobs: list[Any], address: str, shipped: Sequence[Path | str | None],
               progress: Callable[[int, int], None] | None = None, cpus: int | None = None) -> list[Any]:
    """`worker` over `jobs` as Ray tasks, results in job order; a job that failed twice is a JobError."""
    import ray

    started = start(address, cpus)
    try:
        payload = ray.put(pack(shipped))  # once, whatever the number of tasks
        task = ray.remote(num_cpus=1, max_retries=RETRIES, retry_exceptions=True)(_on_node)
        futures = [task.remote(worker, job, payload) for job in jobs]
        index = {future: k for k, future in enumerate(futures)}
        results: list[Any] = [None] * len(jobs)
        pending, done = list(futures), 0
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for future in ready:
                try:
                    results[index[future]] = ray.get(future)
                except ray.exceptions.RayError as error:
                    cause = getattr(error, "cause", None) or error
                    results[index[future]] = JobError(f"failed {RETRIES + 1} times: {type(cause).__name__}: "
                                                      f"{str(cause).strip().splitlines()[-1]}")
                done += 1
                if progress:
                    progress(done, len(jobs))
        return results
    finally:
        if started:
            ray.shutdown()
