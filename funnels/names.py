"""Help with names a user typed: what both the control core and the plant packages use in their errors."""

from __future__ import annotations

import difflib
from typing import Any


def did_you_mean(name: str, known: Any) -> str:
    """' (did you mean 'x'?)' for the closest known name, or nothing when none is close."""
    close = difflib.get_close_matches(str(name), [str(k) for k in known], n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""
