"""Writing files safely: atomically (a reader never sees half a file, and a failed write leaves the old one
intact), and never over a file that is not ours.

A user's file in the place where the program would write (their notes where a skill's `memory:` points, a
CSV of their own in an experiment's output folder) is refused, not replaced: `ForeignFileError`, exit 2,
nothing written. A file is ours when its content says so (`Recogniser`): an archive of our kind, a text
that starts as ours does, a picture tagged with `SOFTWARE`. A file the user named on the command line as
an output (`--report`, `--log`, `--record`, `--out FILE`) is theirs to have replaced: those writers pass
no recogniser.
"""

from __future__ import annotations

import os
import tempfile
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

SOFTWARE = "funnels"  # the tag our PNGs (tEXt "Software") and GIFs (comment) carry
Recogniser = Callable[[Path], bool]


class ForeignFileError(Exception):
    """A file is where the program would write, and it is not one the program wrote."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def refuse_foreign(path: str | Path, ours: Recogniser, what: str, elsewhere: str = "") -> None:
    """Raises ForeignFileError if `path` exists and `ours` does not recognise it as a `what` of ours.
    `elsewhere` says how to write it elsewhere (the field or option that names the path)."""
    path = Path(path)
    if not path.exists() and not path.is_symlink():
        return
    if path.is_file() and ours(path):
        return
    kind = "a folder" if path.is_dir() else f"not a {what} this program wrote"
    where = elsewhere or f"write the {what} elsewhere"
    raise ForeignFileError(f"{path}: is {kind}: it is left as it is. Move it away, or {where}")


def atomic_write(path: str | Path, write: Callable[[BinaryIO], None], ours: Recogniser | None = None,
                 what: str = "file") -> None:
    """Calls `write` on a temporary file beside `path`, then renames it over `path`. With `ours`, a file
    already at `path` is replaced only if `ours` recognises it (else ForeignFileError, nothing written)."""
    path = Path(path)
    if ours is not None:
        refuse_foreign(path, ours, what)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
        os.chmod(tmp, 0o666 & ~_umask())  # as an ordinary open() would have made it
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def atomic_write_text(path: str | Path, text: str, ours: Recogniser | None = None, what: str = "file") -> None:
    atomic_write(path, lambda f: f.write(text.encode()), ours, what)


# ------------------------------------------------------------------------------ recognisers
def starts_with(prefix: str) -> Recogniser:
    """Ours if the file begins with `prefix` (a CSV's header line, a table's first words)."""
    head = prefix.encode()

    def recognise(path: Path) -> bool:
        with open(path, "rb") as f:
            return f.read(len(head)) == head

    return recognise


def npz_of_kind(kind: str) -> Recogniser:
    """Ours if the file is a NumPy archive whose `kind` array names `kind`, in any format version."""

    def recognise(path: Path) -> bool:
        try:
            with zipfile.ZipFile(path) as archive:
                if "kind.npy" not in archive.namelist():
                    return False
            import numpy as np

            with np.load(path, allow_pickle=False) as data:
                return data["kind"].shape == () and str(data["kind"]) == kind
        except Exception:  # not a zip, not an npz, a damaged member: not recognisably ours
            return False

    return recognise


def picture_of_ours(path: Path) -> bool:
    """Ours if the file is a PNG or GIF tagged with SOFTWARE (as `funnels.images` and our plots write them)."""
    from PIL import Image

    try:
        with Image.open(path) as image:
            tag = image.info.get("Software") or image.info.get("comment") or b""
    except Exception:
        return False
    return (tag.decode(errors="replace") if isinstance(tag, bytes) else str(tag)) == SOFTWARE
