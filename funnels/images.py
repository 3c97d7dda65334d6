"""Frames to files: PNG and animated GIF, written atomically (a half-written picture never replaces a good one)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from funnels.files import atomic_write


def save_png(image: np.ndarray, path: str | Path) -> None:
    atomic_write(path, lambda f: Image.fromarray(image).save(f, format="PNG"))


def save_gif(frames: list[np.ndarray], path: str | Path, fps: float = 10.0) -> None:
    """An animated GIF; a shared adaptive palette keeps it small."""
    if not frames:
        raise ValueError("no frames to write")
    images = [Image.fromarray(f).quantize(colors=64, method=Image.Quantize.MEDIANCUT) for f in frames]
    atomic_write(path, lambda f: images[0].save(f, format="GIF", save_all=True, append_images=images[1:],
                                                duration=round(1000 / fps), loop=0, optimize=True))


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
