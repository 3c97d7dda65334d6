"""The one place PyBullet is imported, and its DIRECT clients made, without a word on stdout.

The CLI's stdout carries its JSON results (`funnels scene … | jq`) and its stderr the user's
progress and errors. Bullet's C library prints its build time (to stderr) when imported and
`argv[0]=` (to stdout) when a client connects, past Python's `sys.stdout`; so those file
descriptors themselves point at /dev/null for those two moments.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def stdout_silenced(fds: tuple[int, ...] = (1,)) -> Iterator[None]:
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(fd) for fd in fds]
    try:
        with open(os.devnull, "wb") as devnull:
            for fd in fds:
                os.dup2(devnull.fileno(), fd)
            yield
    finally:
        for fd, copy in zip(fds, saved, strict=True):
            os.dup2(copy, fd)
            os.close(copy)


with stdout_silenced((1, 2)):
    import pybullet as pb
    import pybullet_data
    from pybullet_utils.bullet_client import BulletClient


def direct_client() -> BulletClient:
    """A PyBullet client in DIRECT mode (no display here; TinyRenderer renders headless)."""
    with stdout_silenced():
        return BulletClient(connection_mode=pb.DIRECT)


__all__ = ["BulletClient", "direct_client", "pb", "pybullet_data", "stdout_silenced"]
