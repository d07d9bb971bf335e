"""Teach mode in the service: the teaching sessions, who may write, and the learners' models.

:class:`TeachService` holds the :class:`~langboot.experiments.teach.Teacher` over the
server's store (``langboot serve --database URL``) and decides who may teach:

* with ``--token TOKEN`` every write (``POST``/``DELETE`` under ``/api/teach``) needs the
  header ``Authorization: Bearer TOKEN``; reading needs nothing;
* without a token, a server bound to this machine only (127.0.0.1, ::1, localhost)
  lets anyone on it teach, and a server bound beyond it is read-only.

Every new model version of a learner is served under ``teach:NAME``
(:data:`~langboot.service.registry.TEACH_PREFIX`), so the instruct and act routes
work on it unchanged.
"""

from __future__ import annotations

import hmac
from typing import Annotated, Any

from fastapi import Depends, Request

from langboot.service.errors import ApiError
from langboot.service.registry import TEACH_PREFIX, ModelRegistry, ServedModel

#: Addresses that reach this machine only.
LOCAL_HOSTS = frozenset({"127.0.0.1", "::1", "localhost"})


def model_name(learner: str) -> str:
    """The registry name of a learner's model."""
    return f"{TEACH_PREFIX}{learner}"


class TeachService:
    """The teaching sessions of one app, and its write policy (module docstring).

    Parameters
    ----------
    teacher : Teacher
    registry : ModelRegistry
        Where the learners' models are served.
    token : str or None
    local_only : bool
        The server is bound to this machine only.
    authors_root : path or None
        The authors' data folder learners may start from (``langboot serve --data``).
    """

    def __init__(self, teacher, registry: ModelRegistry, *, token: str | None = None, local_only: bool = True,
                 authors_root: Any = None) -> None:
        self.teacher = teacher
        self.registry = registry
        self.token = token or None
        self.local_only = local_only
        self.authors_root = authors_root
        teacher.on_model = self.serve_model
        self.pending = 0

    @property
    def policy(self) -> str:
        """``"token"`` (writes need the token), ``"open"`` (local, no token) or ``"read-only"``."""
        if self.token is not None:
            return "token"
        return "open" if self.local_only else "read-only"

    def may_write(self, authorization: str | None) -> bool:
        """Whether a request with this ``Authorization`` header may teach."""
        policy = self.policy
        if policy == "open":
            return True
        if policy == "read-only" or not authorization:
            return False
        scheme, _, given = authorization.partition(" ")
        assert self.token is not None
        return scheme.lower() == "bearer" and hmac.compare_digest(given.strip().encode(), self.token.encode())

    def serve_model(self, learner: str, model) -> None:
        """Serve ``model`` as ``teach:LEARNER`` (drop it when None)."""
        name = model_name(learner)
        if model is None:
            self.registry.remove(name)
            return
        self.registry.put(ServedModel(name, model, f"learner {learner}: taught with {model.n_examples_} "
                                                   "descriptions in teach mode"))

    def serve_all(self) -> None:
        """Serve every learner's current model (at start-up)."""
        for learner in self.teacher.store.learners():
            self.teacher.model(learner.name)


async def get_teach(request: Request) -> TeachService:
    """The app's :class:`TeachService`.

    Raises
    ------
    ApiError
        503 when the app has no teaching store.
    """
    teach: TeachService | None = getattr(request.app.state, "teach", None)
    if teach is None:
        raise ApiError(503, "teach_unavailable", "this service has no teaching store (langboot serve "
                       "--database URL; it needs the teach extra: pip install 'langboot[teach]')")
    return teach


TeachDep = Annotated[TeachService, Depends(get_teach)]


async def teach_writer(request: Request, teach: TeachDep) -> TeachService:
    """The :class:`TeachService`, for a request that changes what is taught.

    Raises
    ------
    ApiError
        401 without the right token, 403 on a read-only server.
    """
    if not teach.may_write(request.headers.get("authorization")):
        if teach.policy == "read-only":
            raise ApiError(403, "read_only", "this server is bound beyond this machine without --token: "
                           "teaching is read-only (start it with --token TOKEN and send "
                           "'Authorization: Bearer TOKEN')")
        raise ApiError(401, "token_required", "teaching on this server needs its token: send the header "
                       "'Authorization: Bearer TOKEN'")
    return teach


TeachWriterDep = Annotated[TeachService, Depends(teach_writer)]

__all__ = ["LOCAL_HOSTS", "TeachDep", "TeachService", "TeachWriterDep", "get_teach", "model_name", "teach_writer"]
