"""Errors of the physics world (all :class:`~langboot.errors.LangbootError`)."""

from __future__ import annotations

from langboot.errors import LangbootError

#: How to get working headless rendering, said whenever rendering fails.
EGL_HINT = (
    "headless rendering needs EGL: install the Debian packages libegl1 libegl-mesa0 libgl1-mesa-dri libgles2 "
    "(apt-get install ...) and run with MUJOCO_GL=egl (langboot sets it when unset); MUJOCO_GL=osmesa "
    "(package libosmesa6) is a slower fallback. Without a camera, physics experiments still run and give "
    "the world's true categories, the hand's trajectory and the touch sensors' contact durations "
    "(camera=False / --no-camera), but no colour, shape, size or object-motion descriptors, no perception "
    "and no video"
)


class PhysicsUnavailableError(LangbootError, ImportError):
    """The physics extra (mujoco, ...) is not installed."""

    def __init__(self, missing: str) -> None:
        super().__init__(
            f"the physics world needs {missing}, which is not installed; install it with "
            f"pip install 'langboot[physics]'"
        )


class SceneError(LangbootError, ValueError):
    """A scene cannot be built: an MJCF file that fails to load, no objects, a bad placement."""


class UnknownObjectError(LangbootError, ValueError):
    """An object description that names no known object."""


class RenderingUnavailableError(LangbootError, RuntimeError):
    """The camera cannot render here (no working OpenGL: EGL or OSMesa)."""

    def __init__(self, detail: str) -> None:
        super().__init__(f"the robot's camera cannot render here ({detail}); {EGL_HINT}")
