"""Limits of the web service, checked before any work starts.

Every request is bounded before langboot computes anything for it:

=====================  =========  ========================================================
limit                  default    what happens beyond it
=====================  =========  ========================================================
``max_body_bytes``     4 MiB      413, before the body is read (from ``Content-Length``,
                                  or as soon as a streamed body passes the limit)
``max_json_bytes``     64 KiB     413 for JSON requests (only audio uploads need more)
``max_audio_seconds``  15 s       422, from the WAV header, before the audio is decoded
``max_objects``        20         422 (objects on the table of one request)
``max_instruction``    300 chars  422 (a typed instruction)
``max_random_objects`` 12         422 (objects of a random scene)
``max_pending_audio``  32         503 with ``Retry-After`` (recordings waiting for the
                                  recognizer), instead of an ever longer queue
``max_pending_act``    4          503 with ``Retry-After`` (actions waiting for the physics
                                  world, a few seconds each)
``max_stream_block``   64 KiB     a streamed recording's block of samples
``_bytes``                        (``.../speech/stream``): error 413, connection closed
=====================  =========  ========================================================

A 15 s, 48 kHz, 16-bit mono WAV (what a browser records) is 1.4 MB, well inside
``max_body_bytes``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class ServiceLimits:
    """Bounds on one request (see the module docstring)."""

    max_body_bytes: int = 4 * 1024 * 1024
    max_json_bytes: int = 64 * 1024
    max_audio_seconds: float = 15.0
    max_objects: int = 20
    max_instruction: int = 300
    max_random_objects: int = 12
    max_pending_audio: int = 32
    max_pending_act: int = 4
    max_stream_block_bytes: int = 64 * 1024

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if isinstance(value, bool) or not isinstance(value, int | float) or value <= 0:
                raise ValueError(f"the parameter {name} of ServiceLimits must be a positive number; got {value!r}")
        if self.max_json_bytes > self.max_body_bytes:
            raise ValueError("the parameter max_json_bytes of ServiceLimits must not exceed max_body_bytes")
