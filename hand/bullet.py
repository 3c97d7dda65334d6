"""The one place PyBullet is imported, and its DIRECT clients made, without a word on stdout.

The CLI's stdout carries its JSON results (`funnels scene … | jq`). Bullet's C library prints its
build time when imported and `argv[0]=` when a client connects, past Python's `sys.stdout`; so
file descriptor 1 itself points at /dev/null for those two moments.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def stdout_silenced() -> Iterator[None]:
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "wb") as devnull:
            os.dup2(devnull.fileno(), 1)
            yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


with stdout_silenced():
    import pybullet as pb
    import pybullet_data
    from pybullet_utils.bullet_client import BulletClient


def direct_client() -> BulletClient:
    """A PyBullet client in DIRECT mode (no display here; TinyRenderer renders headless)."""
    with stdout_silenced():
        return BulletClient(connection_mode=pb.DIRECT)


__all__ = ["BulletClient", "direct_client", "pb", "pybullet_data", "stdout_silenced"]
