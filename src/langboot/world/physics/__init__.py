"""An embodied robot: a MuJoCo tabletop where actions really happen, not a table of rules.

The scene (``scene.xml``, our own design) is a table and a robot with a head camera and
a two-finger hand; spheres and cubes in the paper's four colours and three sizes lie
on the table (:mod:`.objects`), each with its own mass and friction. The actions are
controllers (:mod:`.controllers`) whose effects emerge from the simulated contacts;
:class:`~.world.PhysicsWorld` executes them and records the robot's senses
(:class:`~.world.Episode`), :mod:`.outcome` says what really happened.

This package needs the ``physics`` extra (``pip install 'langboot[physics]'``); the
names below import without it, and using the world without it raises
:class:`~.errors.PhysicsUnavailableError`.
"""

from langboot.world.physics.errors import (
    PhysicsUnavailableError,
    RenderingUnavailableError,
    SceneError,
    UnknownObjectError,
)
from langboot.world.physics.objects import ALL_OBJECTS, PhysicalObject

__all__ = ["ALL_OBJECTS", "PhysicalObject", "PhysicsUnavailableError", "RenderingUnavailableError", "SceneError",
           "UnknownObjectError"]
