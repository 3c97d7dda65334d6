"""Ctrl-C for a command: a clean stop at the next tick while the tree runs, at once elsewhere.

Inside `deferring()` (the tick loop) the first SIGINT only sets a flag, which the executor reads
before each tick, so no funnel is left half-updated and the memories it saves are whole. Anywhere
else (calibration, a demonstration, an experiment's pool) a SIGINT raises KeyboardInterrupt at
once, and the command ends with status 130. A second SIGINT always raises at once.
"""

from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType, TracebackType
from typing import Any


class Sigint:
    """Installs the handler for a command's lifetime: `with Sigint() as sigint: ...`."""

    def __init__(self) -> None:
        self.count = 0
        self._deferring = False
        self._previous: Any = None  # what was installed before: a handler, SIG_DFL (0) or SIG_IGN

    def __enter__(self) -> Sigint:
        self._previous = signal.signal(signal.SIGINT, self.handle)
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 traceback: TracebackType | None) -> None:
        signal.signal(signal.SIGINT, signal.default_int_handler if self._previous is None else self._previous)

    def handle(self, signum: int, frame: FrameType | None) -> None:
        self.count += 1
        if self._deferring and self.count == 1:
            return
        raise KeyboardInterrupt

    def requested(self) -> bool:
        return self.count > 0

    @contextmanager
    def deferring(self) -> Iterator[None]:
        """While inside, the first SIGINT is a request, read with `requested()`; a second raises."""
        self._deferring = True
        try:
            yield
        finally:
            self._deferring = False
