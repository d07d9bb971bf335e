"""What really happened in an episode, from the simulator's true state.

Perception never reads this: it is the world's truth, used to describe experiments
(people say what they saw happen), to measure how well perception's clusters match
(adjusted Rand index) and to tell whether a requested effect happened.

Events (from the object's true trajectory and the finger contacts):

=======  ======  ==========================================================================
event    action  definition
=======  ======  ==========================================================================
lift     grasp   the object ends at least 5 cm above where it was: held by friction
drop     grasp   it rose at least 5 mm but did not stay up: it slipped and fell
miss     grasp   it never rose 5 mm (a big object that does not fit the hand, a bad approach,
                 a grip too weak to lift it at all)
roll     tap     a ball travelled at least 3 cm
slide    tap     a cube travelled at least 3 cm
stay     tap     the object travelled less than 3 cm
rest     touch   the object travelled less than 1 cm
moved    touch   a touch that pushed the object 1 cm or more
=======  ======  ==========================================================================

The true effect categories (the paper's ObjVel, ObjHandVel, HandVel, Contact) come from
the same state with these thresholds (our own, in physical units): object and relative
speeds are mean speeds over the observed part of the action (m/s): slow below
:data:`SLOW`, fast from :data:`FAST`; the hand is fast from :data:`HAND_FAST`; contact is
long from :data:`LONG_CONTACT` seconds of finger-object contact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from langboot.world.physics.world import Episode

SLOW = 0.02
FAST = 0.15
HAND_FAST = 0.06
LONG_CONTACT = 0.8

#: The effect concept (words of the describer) of each event.
EVENT_CONCEPT = {"lift": "rises", "drop": "falls", "miss": "still", "roll": "rolls", "slide": "slides",
                 "stay": "still", "rest": "still", "moved": None}


@dataclass(frozen=True)
class Outcome:
    """The truth of one episode.

    Attributes
    ----------
    event : str
        See the module docstring.
    concept : str
        What a person watching would say happened (still, rises, falls, rolls, slides).
    travel : float
        Horizontal distance the object's centre moved (m).
    rise, end_rise : float
        Highest and final height of the object's centre above its start (m).
    object_speed, relative_speed, hand_speed : float
        Mean speeds over the observed frames (m/s).
    contact : float
        Seconds a finger touched the object.
    readings : dict
        True values of ObjVel, ObjHandVel, HandVel and Contact.
    """

    event: str
    concept: str
    travel: float
    rise: float
    end_rise: float
    object_speed: float
    relative_speed: float
    hand_speed: float
    contact: float
    readings: dict


def _mean_speed(track: np.ndarray, dt: float) -> float:
    if len(track) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(track, axis=0), axis=1).sum() / (dt * (len(track) - 1)))


def outcome(episode: Episode) -> Outcome:
    """The truth of ``episode`` (see the module docstring)."""
    p = episode.true_object_pos
    start = episode.true_start_pos
    travel = float(np.linalg.norm(p[-1, :2] - start[:2])) if len(p) else 0.0
    rise = float(p[:, 2].max() - start[2]) if len(p) else 0.0
    end_rise = float(p[-1, 2] - start[2]) if len(p) else 0.0
    dt = episode.frame_dt
    obj_v = _mean_speed(p, dt)
    rel_v = _mean_speed(p - episode.hand_pos, dt)
    hand_v = _mean_speed(episode.hand_pos, dt)
    contact = float(episode.true_contact.sum() * episode.touch_dt)
    a = episode.action
    if a == "grasp":
        event = "lift" if end_rise >= 0.05 else "drop" if rise >= 0.005 else "miss"
    elif a == "tap":
        event = ("roll" if episode.target.shape == "circle" else "slide") if travel >= 0.03 else "stay"
    else:
        event = "rest" if travel < 0.01 else "moved"
    concept = EVENT_CONCEPT[event]
    if concept is None:  # a touch that pushed the object: it rolled or slid a little
        concept = "rolls" if episode.target.shape == "circle" else "slides"

    def speed(v: float) -> str:
        return "slow" if v < SLOW else "fast" if v >= FAST else "medium"

    readings = {
        "ObjVel": speed(obj_v),
        "ObjHandVel": speed(rel_v),
        "HandVel": "fast" if hand_v >= HAND_FAST else "slow",
        "Contact": "long" if contact >= LONG_CONTACT else "short",
    }
    return Outcome(event, concept, travel, rise, end_rise, obj_v, rel_v, hand_v, contact, readings)
