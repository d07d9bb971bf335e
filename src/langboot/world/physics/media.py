"""Stills and animations of the physics world (PNG, GIF, MP4), written atomically.

Stills are encoded by imageio, MP4 by imageio-ffmpeg (when installed), GIF by Pillow
frame by frame (:func:`gif_bytes`): one palette for the whole clip, so a pixel that keeps
its colour keeps its palette entry (a palette per frame re-quantizes the shading of
smooth surfaces differently in each frame and makes them flicker), and every frame
shown for its share of the simulated time (Pillow's own animation writer merges
identical consecutive frames into one frame of summed duration).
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


def still_bytes(image: np.ndarray, extension: str = ".png") -> bytes:
    """Encode one (h, w, 3) uint8 image (PNG, or JPEG with ``extension=".jpg"``)."""
    buf = io.BytesIO()
    _imageio().imwrite(buf, np.asarray(image, dtype=np.uint8), extension=extension)
    return buf.getvalue()


def write_still(image: np.ndarray, path: str | Path) -> Path:
    """Write one (h, w, 3) uint8 image as PNG (or JPEG by the file's suffix)."""
    path = Path(path)
    write_bytes_atomic(path, still_bytes(image, path.suffix or ".png"), tag="image")
    return path


#: The shortest frame delay GIF viewers honour (shorter delays are played at 100 ms).
GIF_MIN_DELAY = 0.02


def gif_durations(n_frames: int, frame_dt: float) -> list[int]:
    """Display time of each GIF frame in milliseconds (multiples of 10: GIF counts delays
    in hundredths of a second), frame ``i`` starting at ``i * frame_dt`` rounded to the
    hundredth, so the clip follows the simulated time and frames are even whenever
    ``frame_dt`` is a multiple of 10 ms."""
    starts = [round(100 * i * frame_dt) for i in range(n_frames + 1)]
    return [10 * (b - a) for a, b in zip(starts, starts[1:], strict=False)]


def gif_bytes(frames: np.ndarray, *, frame_dt: float, loop: int = 0) -> bytes:
    """Encode frames of shape (n, h, w, 3) uint8 as an animated GIF (see the module docstring).

    Parameters
    ----------
    frames : ndarray of shape (n, h, w, 3)
    frame_dt : float
        Simulated seconds between frames, at least :data:`GIF_MIN_DELAY`.
    loop : int
        Times the clip repeats (0: forever).
    """
    try:
        from PIL import GifImagePlugin, Image
    except ImportError:
        raise PhysicsUnavailableError("the pillow package") from None
    if not frame_dt >= GIF_MIN_DELAY:
        raise ValueError(f"the parameter frame_dt of gif_bytes must be at least {GIF_MIN_DELAY} s (GIF viewers "
                         f"slow shorter frames down to 0.1 s); got {frame_dt!r}: keep every k-th frame")
    n = len(frames)
    # The palette: median cut over up to 16 frames spread over the clip, stacked.
    sample = frames[np.unique(np.linspace(0, n - 1, min(n, 16)).round().astype(int))]
    palette = Image.fromarray(np.ascontiguousarray(sample.reshape(-1, *frames.shape[2:]))).quantize(
        256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    images = [Image.fromarray(np.ascontiguousarray(f)).quantize(palette=palette, dither=Image.Dither.NONE)
              for f in frames]
    durations = gif_durations(n, frame_dt)
    header, _ = GifImagePlugin.getheader(images[0], info={"loop": loop, "duration": durations[0]})
    parts = list(header)
    for img, ms in zip(images, durations, strict=True):
        # disposal 1: each frame is drawn over the last; every frame covers the whole canvas.
        parts.extend(GifImagePlugin.getdata(img, duration=ms, disposal=1))
    parts.append(b";")
    return b"".join(parts)


def write_animation(frames: np.ndarray, path: str | Path, *, frame_dt: float) -> Path:
    """Write frames of shape (n, h, w, 3) as a GIF or an MP4 (by the file's suffix).

    ``frame_dt`` is the simulated time between frames: the animation plays in real time,
    each frame for the same time (a GIF: :func:`gif_bytes`).
    """
    iio = _imageio()
    path = Path(path)
    frames = np.asarray(frames, dtype=np.uint8)
    if frames.ndim != 4 or frames.shape[0] == 0 or frames.shape[3] != 3:
        raise ValueError(f"the parameter frames of write_animation must have shape (n, h, w, 3); got {frames.shape}")
    suffix = path.suffix.lower()
    if suffix == ".gif":
        data = gif_bytes(frames, frame_dt=frame_dt)
    elif suffix in (".mp4", ".m4v", ".mov"):
        buf = io.BytesIO()
        try:
            iio.imwrite(buf, frames, extension=suffix, fps=max(1.0, 1.0 / frame_dt), codec="libx264",
                        macro_block_size=8)
        except Exception as exc:  # imageio-ffmpeg missing or no encoder
            raise PhysicsUnavailableError(f"an MP4 encoder (imageio-ffmpeg: {exc}); a .gif works without it") from None
        data = buf.getvalue()
    else:
        raise ValueError(f"the video file must end in .gif or .mp4; got {path.name!r}")
    write_bytes_atomic(path, data, tag="video")
    return path
