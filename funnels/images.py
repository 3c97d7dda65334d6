"""Frames to files: PNG and animated GIF, written atomically (a half-written picture never replaces a good one),
each tagged as ours (`funnels.files.SOFTWARE`) so that a later write knows it may replace it."""

from __future__ import annotations

from pathlib import Path
from typing import TypeVar

import numpy as np
from PIL import Image, ImageDraw, ImageFont, PngImagePlugin

from funnels.files import SOFTWARE, atomic_write

T = TypeVar("T")


def png_tag() -> PngImagePlugin.PngInfo:
    info = PngImagePlugin.PngInfo()
    info.add_text("Software", SOFTWARE)
    return info


MAX_FRAMES = 150  # a recorded run keeps at most this many frames: every k-th tick's, from the first


def kept_frames(items: list[T]) -> list[T]:
    """Of one item a tick (frames, or their ticks), those a recorded run keeps: every k-th, at most MAX_FRAMES."""
    return items[:: max(1, len(items) // MAX_FRAMES)]


def save_png(image: np.ndarray, path: str | Path) -> None:
    """A PNG at `path`, a file the user named: replaced whatever it held."""
    atomic_write(path, lambda f: Image.fromarray(image).save(f, format="PNG", pnginfo=png_tag()))


def save_gif(frames: list[np.ndarray], path: str | Path, fps: float = 10.0) -> None:
    """An animated GIF; a shared adaptive palette keeps it small."""
    if not frames:
        raise ValueError("no frames to write")
    images = [Image.fromarray(f).quantize(colors=64, method=Image.Quantize.MEDIANCUT) for f in frames]
    atomic_write(path, lambda f: images[0].save(f, format="GIF", save_all=True, append_images=images[1:],
                                                duration=round(1000 / fps), loop=0, optimize=True,
                                                comment=SOFTWARE.encode()))


def annotate(image: np.ndarray, text: str, size_px: int = 15) -> np.ndarray:
    """The frame with `text` on a dark band across its top: what a recorded run's viewer needs to
    read each frame (the tick, the active skill, its error against its threshold)."""
    picture = Image.fromarray(image).convert("RGB")
    draw = ImageDraw.Draw(picture)
    font = ImageFont.load_default(size=size_px)
    band = size_px + 8
    draw.rectangle([0, 0, picture.width, band], fill=(20, 20, 20))
    draw.text((6, 3), text, fill=(255, 255, 255), font=font)
    return np.asarray(picture)
