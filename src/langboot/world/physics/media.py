"""Stills and animations of the physics world (PNG, GIF, MP4), written atomically.

Encoding is imageio's (GIF through Pillow, MP4 through imageio-ffmpeg when installed).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from langboot._io import write_bytes_atomic
from langboot.world.physics.errors import PhysicsUnavailableError


def _imageio():
    try:
        import imageio.v3 as iio
    except ImportError:
        raise PhysicsUnavailableError("the imageio package") from None
    return iio


def write_still(image: np.ndarray, path: str | Path) -> Path:
    """Write one (h, w, 3) uint8 image as PNG (or JPEG by the file's suffix)."""
    iio = _imageio()
    path = Path(path)
    buf = io.BytesIO()
    iio.imwrite(buf, np.asarray(image, dtype=np.uint8), extension=path.suffix or ".png")
    write_bytes_atomic(path, buf.getvalue())
    return path


def write_animation(frames: np.ndarray, path: str | Path, *, frame_dt: float) -> Path:
    """Write frames of shape (n, h, w, 3) as a GIF or an MP4 (by the file's suffix).

    ``frame_dt`` is the simulated time between frames: the animation plays in real time.
    """
    iio = _imageio()
    path = Path(path)
    frames = np.asarray(frames, dtype=np.uint8)
    if frames.ndim != 4 or frames.shape[0] == 0:
        raise ValueError(f"the parameter frames of write_animation must have shape (n, h, w, 3); got {frames.shape}")
    suffix = path.suffix.lower()
    buf = io.BytesIO()
    if suffix == ".gif":
        iio.imwrite(buf, frames, extension=".gif", duration=int(round(1000 * frame_dt)), loop=0)
    elif suffix in (".mp4", ".m4v", ".mov"):
        try:
            iio.imwrite(buf, frames, extension=suffix, fps=max(1.0, 1.0 / frame_dt), codec="libx264",
                        macro_block_size=8)
        except Exception as exc:  # imageio-ffmpeg missing or no encoder
            raise PhysicsUnavailableError(f"an MP4 encoder (imageio-ffmpeg: {exc}); a .gif works without it") from None
    else:
        raise ValueError(f"the video file must end in .gif or .mp4; got {path.name!r}")
    write_bytes_atomic(path, buf.getvalue())
    return path
