"""The physics world in the service (when the ``physics`` extra is installed).

:class:`PhysicsSceneRenderer` puts the objects on the simulated table and returns the
robot's head-camera picture (PNG), the chosen object marked; :class:`PhysicsActor`
follows an instruction in the physics world (:func:`langboot.experiments.act.act`:
choose with the model, execute in MuJoCo, check the effect) and returns the animation
of the executed action (GIF) and whether the requested effect really happened.

Both share one :class:`~langboot.world.physics.world.PhysicsWorld` (:class:`SharedWorld`),
used from one thread of its own (a MuJoCo world is not thread-safe, and its EGL context
belongs to one thread); callers wait in the thread pool, never on the event loop: a
picture takes about half a second, an executed action a few seconds.
"""

from __future__ import annotations

import contextvars
import threading
from collections import OrderedDict
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

from langboot.errors import ExternalToolError
from langboot.service.scene import SceneImage, SvgSceneRenderer
from langboot.tasks.objects import TableObject

PHYSICS_INSTALL = "pip install 'langboot[physics]'"
T = TypeVar("T")
#: The marker drawn above the chosen object (RGB).
MARK = np.array([255, 127, 14], dtype=np.uint8)


def physics_available() -> bool:
    """Whether the physics world imports here (MuJoCo, imageio)."""
    try:
        import imageio.v3  # noqa: F401

        from langboot.world.physics.scene import import_mujoco

        import_mujoco()
    except ImportError:  # including the physics package's PhysicsUnavailableError
        return False
    return True


class SharedWorld:
    """One physics world with a camera, used from one thread of its own.

    An EGL context belongs to the thread that made it current: the world is made, and
    every picture and action runs, on a single dedicated thread (one at a time, in
    order). :meth:`run` blocks the caller until its turn is done.
    """

    def __init__(self) -> None:
        self._executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="langboot-physics")
        self._world = None

    def _get(self):
        if self._world is None:
            from langboot.world.physics.errors import RenderingUnavailableError
            from langboot.world.physics.world import PhysicsWorld

            try:
                self._world = PhysicsWorld(camera=True)
            except (ImportError, RenderingUnavailableError) as exc:
                raise ExternalToolError(f"the physics world cannot start: {exc}") from None
        return self._world

    def run(self, fn: Callable[..., T], *args: Any) -> T:
        """``fn(world, *args)`` on the world's thread, under the caller's context (its limits included)."""
        context = contextvars.copy_context()
        return self._executor.submit(context.run, lambda: fn(self._get(), *args)).result()

    def start(self) -> None:
        """Make the world now (compiling the scene, opening the GL context)."""
        self.run(lambda world: None)

    def close(self) -> None:
        """Close the world on its own thread, then stop that thread.

        Its GL contexts are current on that thread: left to the garbage collector, they
        would be freed later from another thread, where EGL refuses them (EGL_BAD_ACCESS)
        and the failed release can spoil the rendering of other worlds in the process.
        """
        world, self._world = self._world, None
        if world is not None:
            try:
                self._executor.submit(world.close).result()
            except RuntimeError:  # the thread was already stopped
                pass
        self._executor.shutdown(wait=True, cancel_futures=True)


def physical_table(objects: Sequence[TableObject]) -> list:
    """The objects as the physics world's objects.

    Raises
    ------
    ValueError
        If the table repeats a kind of object (the world has one of each), has more
        objects than the table's slots, or names a value the world does not have.
    """
    from langboot.experiments.act import TABLE_SLOTS
    from langboot.world.physics.objects import PhysicalObject

    table = [PhysicalObject(o.value("Color"), o.value("Shape"), o.value("Size")) for o in objects]
    if len(set(table)) != len(table):
        raise ValueError("the physics world has one object of each kind, and this table repeats one")
    if len(table) > len(TABLE_SLOTS):
        raise ValueError(f"at most {len(TABLE_SLOTS)} objects fit on the physics table; got {len(table)}")
    return table


class PhysicsSceneRenderer:
    """The robot's camera picture of the table; the SVG drawing for a table the world cannot set.

    Pictures are cached by table and marked object (the world is deterministic for a
    given table: the objects are placed without noise); the text that goes with a
    picture (which action on which object) is written for every request, never cached,
    so a caption always names the action asked about.
    """

    name = "physics"

    def __init__(self, world: SharedWorld | None = None, *, cache_size: int = 64) -> None:
        self.world = world or SharedWorld()
        self._svg = SvgSceneRenderer()
        self._cache: OrderedDict[tuple, bytes] = OrderedDict()
        self._lock = threading.Lock()
        self._cache_size = cache_size

    def render(self, objects: Sequence[TableObject], values: Mapping[str, Sequence[str]], *,
               highlight: int | None = None, action: str | None = None) -> SceneImage:
        """The scene drawn by the physics camera (the SVG drawing when the table does not fit the world)."""
        svg = self._svg.render(objects, values, highlight=highlight, action=action)
        try:
            table = physical_table(objects)
        except ValueError as exc:
            return SceneImage(svg.media_type, svg.data, f"{svg.alt} (Drawn: {exc}.)")
        alt = f"The robot's camera view. {svg.alt}"
        key = (tuple(objects), highlight)  # the picture: the action only changes the words
        with self._lock:
            if key in self._cache:
                self._cache.move_to_end(key)
                return SceneImage("image/png", self._cache[key], alt)
        from langboot.world.physics.media import still_bytes

        png = still_bytes(self.world.run(self._picture, table, highlight))
        with self._lock:
            self._cache[key] = png
            if len(self._cache) > self._cache_size:
                self._cache.popitem(last=False)
        return SceneImage("image/png", png, alt)

    def close(self) -> None:
        """Release the physics world."""
        self.world.close()

    @staticmethod
    def _picture(world, table: list, highlight: int | None) -> np.ndarray:
        from langboot.experiments.act import placements

        places = placements(table)
        # No noise in the picture: the same table always looks the same.
        world.reset(places, np.random.default_rng(0))
        image = world.render()
        if highlight is not None:
            top = world.object_position(table[highlight]) + np.array([0.0, 0.0, 2.2 * table[highlight].extent])
            col, row = world.project(top, image.shape[:2])[0]
            _triangle(image, int(round(col)), int(round(row)))
        return image


def _triangle(image: np.ndarray, col: int, row: int, size: int = 9) -> None:
    """Draw a downward triangle whose tip is at (col, row), clipped to the image."""
    h, w = image.shape[:2]
    for k in range(size):
        r = row - k
        if 0 <= r < h:
            image[r, max(0, col - k):min(w, col + k + 1)] = MARK


@dataclass(frozen=True)
class Executed:
    """What happened when the robot followed an instruction in the physics world."""

    result: Any  # langboot.experiments.act.ActResult (imported with the physics extra only)
    animation: bytes | None
    frames: int


class PhysicsActor:
    """Follows instructions in the physics world (:func:`langboot.experiments.act.act`)."""

    def __init__(self, world: SharedWorld | None = None, *, frame_step: int = 2) -> None:
        self.world = world or SharedWorld()
        self.frame_step = frame_step

    def close(self) -> None:
        """Release the physics world."""
        self.world.close()

    def act(self, model, objects: Sequence[TableObject], instruction: str, *, seed: int) -> Executed:
        """Choose, execute and check; the animation keeps every ``frame_step``-th frame."""
        from langboot.experiments.act import act

        table = physical_table(objects)
        result = self.world.run(lambda world: act(model, table, instruction, world=world, seed=seed, video=True))
        video = result.video
        if video is None or len(video) == 0:
            return Executed(result, None, 0)
        frames = video[:: self.frame_step]
        from langboot.world.physics.media import gif_bytes

        clip = gif_bytes(np.asarray(frames, dtype=np.uint8), frame_dt=result.video_dt * self.frame_step)
        return Executed(result, clip, len(frames))
