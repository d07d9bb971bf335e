"""The simulated robot world: objects, actions, effects, sensors and instructions.

A user without the robot or the authors' data can still run the whole method on data
the project makes itself: :func:`simulate` runs manipulation experiments under the
documented rules (:mod:`langboot.world.rules`), optionally with the continuous
descriptors the robot's vision would give (:mod:`langboot.world.sensors`);
:func:`make_instructions` gives instructions whose ground truth follows from the rules.
"""

from langboot.data.descriptors import Descriptors, read_descriptors, write_descriptors
from langboot.data.lexicon import CONCEPTS, effect_concept, is_usual
from langboot.world.instructions import (
    BUILTIN_INSTRUCTIONS,
    ground_truth,
    is_impossible,
    make_instructions,
)
from langboot.world.rules import (
    DEFAULT_OBJECTS,
    EVENT_PROBABILITIES,
    EVENTS,
    WorldObject,
    WorldRules,
)
from langboot.world.sensors import SensorModel
from langboot.world.simulator import Simulation, simulate

__all__ = [
    "BUILTIN_INSTRUCTIONS", "CONCEPTS", "DEFAULT_OBJECTS", "EVENTS", "EVENT_PROBABILITIES",
    "Descriptors", "SensorModel", "Simulation", "WorldObject", "WorldRules", "effect_concept",
    "ground_truth", "is_impossible", "is_usual", "make_instructions", "read_descriptors",
    "simulate", "write_descriptors",
]
