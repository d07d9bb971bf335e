"""The objects of the physics world: spheres and cubes in four colours and three sizes.

Every object is made of a material named by its colour (our own choice, so that
colour, shape and size each change how an object behaves, as real objects do):

========  ==============  =======  ========  =================================
colour    material        density  friction  rolling friction (spheres)
========  ==============  =======  ========  =================================
yellow    painted wood      650     0.55      0.00010 m
green1    rubber            900     0.90      0.00025 m
green2    hard plastic      400     0.40      0.00006 m
blue      foam              250     0.70      0.00018 m
========  ==============  =======  ========  =================================

Sizes (sphere diameter / cube side): small 40 / 31 mm, medium 60 / 45 mm, big
100 / 75 mm. A cube seen from the robot's head shows two faces, so these cubes look
as big as the spheres of their size. The robot's fingers open to 66 mm: big objects
do not fit its hand. Masses follow from density and volume (a small plastic cube
weighs 12 g, a big rubber ball 470 g). Each experiment perturbs the mass and the friction of its object
by a few percent (seeded): no two experiments are quite alike.
"""

from __future__ import annotations

import colorsys
import math
from dataclasses import dataclass
from types import MappingProxyType

from langboot.errors import UnknownValueError
from langboot.world.physics.errors import UnknownObjectError
from langboot.world.rules import COLORS, SHAPES, SIZES, WorldObject

__all__ = ["ALL_OBJECTS", "COLORS", "EXTENT", "HUE", "MATERIAL", "SHAPES", "SHAPE_NOUN", "SIZES", "PhysicalObject"]

#: Hue of each colour's paint (degrees): close to the symbolic world's, each in the middle of
#: a bin of the 16-bin hue histogram (a hue on a bin edge splits its objects in two clusters).
HUE = MappingProxyType({"yellow": 56.0, "green1": 101.0, "green2": 146.0, "blue": 214.0})
#: colour -> (density kg/m^3, sliding friction, rolling friction m)
MATERIAL = MappingProxyType({
    "yellow": (650.0, 0.55, 0.00010),
    "green1": (900.0, 0.90, 0.00025),
    "green2": (400.0, 0.40, 0.00006),
    "blue": (250.0, 0.70, 0.00018),
})
#: Sphere diameters and cube sides (metres).
EXTENT = MappingProxyType({
    "circle": {"small": 0.040, "medium": 0.060, "big": 0.100},
    "box": {"small": 0.031, "medium": 0.045, "big": 0.075},
})
#: What each shape is called in words (for object names such as "small yellow ball").
SHAPE_NOUN = MappingProxyType({"circle": "ball", "box": "box"})


@dataclass(frozen=True)
class PhysicalObject(WorldObject):
    """A kind of object on the table (colour, shape, size), with its physical properties.

    A :class:`~langboot.world.rules.WorldObject` (the same three features, checked the
    same way) that also knows its size in metres, its mass and its material.

    Parameters
    ----------
    color, shape, size : str
        Values of the paper's Color, Shape and Size nodes.
    """

    @property
    def extent(self) -> float:
        """Diameter (sphere) or side (cube), metres."""
        return EXTENT[self.shape][self.size]

    @property
    def half_height(self) -> float:
        """Half the object's extent (its resting height above the table)."""
        return self.extent / 2

    @property
    def volume(self) -> float:
        """Volume of the ball or cube."""
        e = self.extent
        return math.pi * e**3 / 6 if self.shape == "circle" else e**3

    @property
    def mass(self) -> float:
        """Nominal mass, kg."""
        return MATERIAL[self.color][0] * self.volume

    @property
    def friction(self) -> float:
        """Sliding friction of its material (by colour)."""
        return MATERIAL[self.color][1]

    @property
    def rolling_friction(self) -> float:
        """Rolling friction of its material (by colour)."""
        return MATERIAL[self.color][2]

    @property
    def rgba(self) -> tuple[float, float, float, float]:
        """Display colour (RGBA in 0..1)."""
        r, g, b = colorsys.hsv_to_rgb(HUE[self.color] / 360.0, 0.85, 0.85)
        return (r, g, b, 1.0)

    def __str__(self) -> str:
        return f"{self.size} {self.color} {SHAPE_NOUN[self.shape]}"

    @classmethod
    def parse(cls, text: str) -> PhysicalObject:
        """An object from words such as ``"small yellow ball"`` or ``"green2 big box"``.

        Words may come in any order; ``ball``/``sphere``/``circle`` and
        ``box``/``cube``/``square`` name the shapes.

        Raises
        ------
        UnknownObjectError
            Naming the word that is not understood, or the feature that is missing.
        """
        shape_words = {"ball": "circle", "sphere": "circle", "circle": "circle",
                       "box": "box", "cube": "box", "square": "box"}
        found: dict[str, str] = {}
        for w in text.lower().replace(",", " ").split():
            if w in COLORS:
                found["color"] = w
            elif w in SIZES:
                found["size"] = w
            elif w in shape_words:
                found["shape"] = shape_words[w]
            else:
                raise UnknownObjectError(
                    str(UnknownValueError("word", w, list(COLORS) + list(SIZES) + list(shape_words),
                                          context=f"in object {text!r}"))
                )
        missing = [k for k in ("color", "shape", "size") if k not in found]
        if missing:
            raise UnknownObjectError(
                f"the object {text!r} does not name its {' and '.join(missing)} (e.g. 'small yellow ball'; "
                f"colours: {', '.join(COLORS)}; sizes: {', '.join(SIZES)}; shapes: ball, box)"
            )
        return cls(found["color"], found["shape"], found["size"])


#: Every kind of object: 4 colours x 2 shapes x 3 sizes.
ALL_OBJECTS: tuple[PhysicalObject, ...] = tuple(
    PhysicalObject(c, s, z) for c in COLORS for s in SHAPES for z in SIZES
)
