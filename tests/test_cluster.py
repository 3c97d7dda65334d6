"""The sweeps on Ray (`--cluster`): the same CSV as the local pool, retries, and failures as rows."""

from pathlib import Path

import pytest

from funnels.cli import main
from funnels.cluster import JobError, map_on_ray, pack, unpack

# the `cluster` extra, which the README's test line and .ci/run install; without it these tests cannot run
ray = pytest.importorskip("ray", reason="Ray is not installed: pip install -e '.[cluster]' runs these tests")

ROOT = Path(__file__).resolve().parents[1]


def test_inclination_on_a_local_ray_instance_gives_the_local_pools_csv_byte_for_byte(calibration_cache, tmp_path,
                                                                                   capsys):
    shift = str(ROOT / "sequences" / "shift.yaml")
    common = ["--cache", str(calibration_cache), "--set", f"skills.shift.memory={tmp_path}/m.npz"]
    common += ["--only", "90", "--only", "270"]  # one that succeeds, one that probes 5 Jacobians and fails
    assert main(["experiment", "inclination", shift, "--workers", "2", "--out", str(tmp_path / "pool"), *common]) == 0
    assert main(["experiment", "inclination", shift, "--cluster", "local", "--workers", "2",
                 "--out", str(tmp_path / "ray"), *common]) == 0
    pool, on_ray = ((tmp_path / d / "inclination.csv").read_bytes() for d in ("pool", "ray"))
    assert on_ray == pool and pool.count(b"\n") == 3  # a header and the two inclinations
    assert [line.split(b",")[0] for line in pool.splitlines()[1:]] == ["90°".encode(), "270°".encode()]
    assert not ray.is_initialized()  # `local` stopped the instance it started


def test_a_task_that_raises_is_retried_once_then_reported_as_an_error_and_the_rest_go_on(tmp_path):
    marks = tmp_path / "attempts"
    marks.mkdir()

    def worker(job):  # pickled by value: a Ray worker runs it as written here
        name, path = job
        attempt = len(list(Path(path).glob(f"{name}-*"))) + 1
        (Path(path) / f"{name}-{attempt}").touch()
        if name == "always" or (name == "once" and attempt == 1):
            raise RuntimeError(f"{name} broke on attempt {attempt}")
        return name.upper()

    jobs = [(name, str(marks)) for name in ("fine", "once", "always", "last")]
    results = map_on_ray(worker, jobs, "local", shipped=(), cpus=2)
    assert results[0] == "FINE" and results[1] == "ONCE" and results[3] == "LAST"  # in order; the rest went on
    assert isinstance(results[2], JobError) and "always broke on attempt 2" in results[2].reason
    attempts = sorted(p.name for p in marks.iterdir())
    assert attempts == ["always-1", "always-2", "fine-1", "last-1", "once-1", "once-2"]  # retried exactly once


def test_shipped_files_arrive_where_the_jobs_name_them(tmp_path):
    cache = tmp_path / "cache"
    cache.mkdir()
    (cache / "free-motion-abc.npz").write_bytes(b"model")
    (cache / "notes.txt").write_text("not shipped")
    memory = tmp_path / "memory.npz"
    memory.write_bytes(b"funnel")
    local = unpack(pack([cache, memory, None]))
    assert Path(local[str(cache)], "free-motion-abc.npz").read_bytes() == b"model"
    assert not Path(local[str(cache)], "notes.txt").exists()
    assert Path(local[str(memory)]).read_bytes() == b"funnel" and local[str(memory)] != str(memory)
    assert unpack(pack([cache, memory])) == local  # written once per process
