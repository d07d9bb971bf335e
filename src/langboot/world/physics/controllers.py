"""The robot's three actions as controllers: grasp, tap and touch.

Each action is a plan of :class:`Waypoint` segments for the hand (moved at a speed
along straight lines by the hand's position actuators) and the fingers (position
actuators that squeeze with a limited force). The robot plans from its *estimate* of
where the object is and how tall it is; every parameter that can vary is drawn with
seeded noise (:func:`sample_parameters`): approach point, heights, speeds, timing and
grip force. Nothing about an outcome is decided here: whether a grasp holds, a tap
makes a ball roll or a touch leaves the object still follows from the contacts and
friction MuJoCo simulates.

Grasp: open the fingers, go above the object, descend around it, close (squeezing with
the grip force), lift at a speed, hold. A big object does not fit between the open
fingers: they land on it. A grasp off centre, too high on a small ball or with too
little force lets the object slip and fall.

Tap: close the fingers, go beside the object at its middle height, strike sideways
(+x) at a speed with some follow-through, stop, withdraw and watch.

Touch: close the fingers, go above the object, descend slowly until the touch sensors
feel it, keep a light contact for a while, withdraw upwards.

Only the segments marked ``act`` are observed (the paper's robot measured effects
while acting, not while reaching).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

ACTIONS: tuple[str, ...] = ("grasp", "tap", "touch")

#: Finger joint positions (the right finger's; the left mirrors it).
FINGERS_OPEN = 0.039
FINGERS_CLOSED = 0.008
FINGER_HALF_THICKNESS = 0.006
FINGER_HALF_HEIGHT = 0.06
#: Lowest hand height: keeps the fingertips 4 mm above the table.
HAND_Z_MIN = FINGER_HALF_HEIGHT + 0.004


@dataclass(frozen=True)
class Waypoint:
    """Move the hand to ``target`` (world xyz) at ``speed`` with the fingers going to ``fingers``.

    ``hold`` seconds are spent at the target afterwards. With ``until_touch`` the move
    stops as soon as the touch sensors feel more than that force (N) and the hand then
    keeps its position pressed by ``press`` metres. ``act`` marks observed segments.
    """

    target: tuple[float, float, float]
    speed: float
    fingers: float
    hold: float = 0.0
    act: bool = False
    until_touch: float | None = None
    press: float = 0.0
    name: str = ""
    #: "linear": constant speed (a strike); "smooth": minimum-jerk start and stop.
    profile: str = "smooth"


#: Nominal value and standard deviation of each action parameter (our own choices).
PARAMETERS: Mapping[str, Mapping[str, tuple[float, float]]] = MappingProxyType({
    "grasp": MappingProxyType({
        "offset_x": (0.0, 0.003), "offset_y": (0.0, 0.003),  # approach point error, m
        "height": (0.0, 0.004),       # grasp height relative to the object's middle, m
        "close_time": (0.35, 0.05),   # s
        "grip_force": (1.3, 0.6),     # N per finger
        "lift_speed": (0.30, 0.06),   # m/s
        "lift_height": (0.12, 0.01),  # m
        "hold_time": (0.7, 0.1),      # s
    }),
    "tap": MappingProxyType({
        "offset_y": (0.0, 0.008),
        "height": (0.0, 0.004),
        "speed": (0.45, 0.12),        # strike speed, m/s
        "follow_through": (0.03, 0.01),
        "watch_time": (0.9, 0.1),
    }),
    "touch": MappingProxyType({
        "offset_x": (0.0, 0.005), "offset_y": (0.0, 0.005),
        "speed": (0.06, 0.015),       # descent speed, m/s
        "threshold": (0.3, 0.05),     # touch force that stops the descent, N
        "press": (0.002, 0.0005),     # m
        "hold_time": (1.1, 0.15),     # s
    }),
})

#: Lower bounds that keep a drawn parameter physical.
_MIN = {"close_time": 0.1, "grip_force": 0.3, "lift_speed": 0.05, "lift_height": 0.05, "hold_time": 0.2,
        "speed": 0.02, "follow_through": 0.0, "watch_time": 0.3, "threshold": 0.05, "press": 0.0}


def sample_parameters(action: str, rng: np.random.Generator, *, noise: float = 1.0) -> dict[str, float]:
    """Draw the parameters of one execution of ``action`` (normal around the nominal values).

    ``noise`` scales every standard deviation (0: the nominal action).
    """
    if action not in PARAMETERS:
        raise ValueError(f"the parameter action must be one of {', '.join(ACTIONS)}; got {action!r} instead")
    out = {}
    for name, (mean, sd) in PARAMETERS[action].items():
        v = float(mean + noise * sd * rng.standard_normal())
        out[name] = max(v, _MIN.get(name, -np.inf))
    return out


def parameters_at(action: str, deviations) -> dict[str, float]:
    """The parameters of ``action`` ``deviations`` standard deviations from their nominal
    values (in :data:`PARAMETERS` order; extra entries are ignored), kept physical by the
    same lower bounds as :func:`sample_parameters`.

    Examples
    --------
    >>> round(parameters_at("tap", [0, 0, 1, 0, 0])["speed"], 3)  # 0.45 m/s + 1 x 0.12
    0.57
    >>> parameters_at("tap", [0, 0, -9, 0, 0])["speed"]  # never slower than 0.02 m/s
    0.02
    """
    if action not in PARAMETERS:
        raise ValueError(f"the parameter action must be one of {', '.join(ACTIONS)}; got {action!r} instead")
    z = [float(v) for v in deviations]
    names = PARAMETERS[action]
    if len(z) < len(names):
        raise ValueError(f"the parameter deviations of parameters_at must have at least {len(names)} entries for "
                         f"{action} ({', '.join(names)}); got {len(z)}")
    return {name: max(mean + sd * z[i], _MIN.get(name, -np.inf)) for i, (name, (mean, sd)) in enumerate(names.items())}


def plan(action: str, position: np.ndarray, half_height: float, half_width: float,
         params: Mapping[str, float], home: np.ndarray) -> list[Waypoint]:
    """The waypoints of ``action`` on an object believed at ``position`` (x, y on the table).

    Parameters
    ----------
    position : ndarray of shape (2,)
        Estimated object centre on the table.
    half_height, half_width : float
        Estimated half height and half width of the object (m).
    params : mapping
        From :func:`sample_parameters`.
    home : ndarray of shape (3,)
        The hand's home position, where every action ends.
    """
    x, y = float(position[0]), float(position[1])
    top = 2 * half_height
    if action == "grasp":
        gx, gy = x + params["offset_x"], y + params["offset_y"]
        gz = max(half_height + params["height"], HAND_Z_MIN)
        above = top + FINGER_HALF_HEIGHT + 0.05
        lift = gz + params["lift_height"]
        return [
            Waypoint((gx, gy, max(above, gz + 0.05)), 0.8, FINGERS_OPEN, name="reach"),
            Waypoint((gx, gy, gz), 0.2, FINGERS_OPEN, hold=0.05, name="descend"),
            Waypoint((gx, gy, gz), 1.0, FINGERS_CLOSED, hold=params["close_time"], act=True, name="close"),
            Waypoint((gx, gy, lift), params["lift_speed"], FINGERS_CLOSED, hold=params["hold_time"], act=True,
                     name="lift"),
        ]
    if action == "tap":
        face = FINGERS_CLOSED + FINGER_HALF_THICKNESS  # the right finger's outer face, from the hand centre
        gy = y + params["offset_y"]
        gz = max(half_height + params["height"], HAND_Z_MIN)
        start_x = x - half_width - face - 0.05
        end_x = x - half_width - face + params["follow_through"]
        return [
            Waypoint((start_x, gy, top + FINGER_HALF_HEIGHT + 0.05), 0.8, FINGERS_CLOSED, name="reach"),
            Waypoint((start_x, gy, gz), 0.2, FINGERS_CLOSED, hold=0.1, name="descend"),
            Waypoint((end_x, gy, gz), params["speed"], FINGERS_CLOSED, hold=0.05, act=True, name="strike",
                     profile="linear"),
            Waypoint((start_x, gy, gz), 0.2, FINGERS_CLOSED, hold=params["watch_time"], act=True, name="withdraw"),
        ]
    if action == "touch":
        tx, ty = x + params["offset_x"], y + params["offset_y"]
        start_z = top + FINGER_HALF_HEIGHT + 0.03
        deepest = max(top + FINGER_HALF_HEIGHT - 0.015, HAND_Z_MIN)
        return [
            Waypoint((tx, ty, start_z + 0.03), 0.8, FINGERS_CLOSED, name="reach"),
            Waypoint((tx, ty, start_z), 0.2, FINGERS_CLOSED, hold=0.05, name="descend"),
            Waypoint((tx, ty, deepest), params["speed"], FINGERS_CLOSED, hold=params["hold_time"], act=True,
                     until_touch=params["threshold"], press=params["press"], name="touch", profile="linear"),
            Waypoint((tx, ty, start_z + 0.03), 0.12, FINGERS_CLOSED, hold=0.1, act=True, name="withdraw"),
        ]
    raise ValueError(f"the parameter action must be one of {', '.join(ACTIONS)}; got {action!r} instead")
