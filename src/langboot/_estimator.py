"""scikit-learn's estimator protocol, for estimators of the core (which has no scikit-learn).

scikit-learn is an optional dependency (the ``perception`` and ``report`` extras):
importing ``sklearn.base`` loads ``scipy.sparse`` and most of ``sklearn.utils``, which
would multiply the start-up time of every command that touches the model. The core's
estimators (:class:`~langboot.bn.model.WordAffordanceModel`) therefore implement the
protocol that scikit-learn's tools rely on, with scikit-learn's semantics:

- hyperparameters are the keyword arguments of ``__init__``, stored unchanged under
  their own names; :meth:`get_params` reads them back from the signature (``deep=True``
  also lists ``name__sub`` parameters of nested estimators), :meth:`set_params` sets
  them (nested ones too) and returns ``self``;
- learned state lives in attributes ending in ``_``; ``__sklearn_is_fitted__`` tells
  :func:`sklearn.utils.validation.check_is_fitted` whether ``fit`` ran;
- ``__sklearn_tags__`` (called only by scikit-learn, so it may import it) gives the
  default tags of :class:`sklearn.base.BaseEstimator`.

So :func:`sklearn.base.clone` and the parameter checks of
:mod:`sklearn.utils.estimator_checks` work on them (``tests/bn/test_estimator.py``).
Estimators that need scikit-learn anyway (:class:`~langboot.perception.XMeans`)
inherit :class:`sklearn.base.BaseEstimator` itself.
"""

from __future__ import annotations

import inspect
from typing import Any

from langboot.errors import UnknownValueError


class EstimatorParams:
    """``get_params``/``set_params``/``repr``/fitted-ness as in :class:`sklearn.base.BaseEstimator`."""

    @classmethod
    def _get_param_names(cls) -> list[str]:
        init = cls.__init__
        if init is object.__init__:
            return []
        params = inspect.signature(init).parameters.values()
        for p in params:
            if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
                raise TypeError(f"{cls.__name__}.__init__ must name every hyperparameter (no *args or **kwargs)")
        return sorted(p.name for p in params if p.name != "self")

    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """The hyperparameters, as given to the constructor or :meth:`set_params`.

        Parameters
        ----------
        deep : bool
            Also list the parameters of nested estimators as ``name__param``.
        """
        out: dict[str, Any] = {}
        for name in self._get_param_names():
            value = getattr(self, name)
            if deep and hasattr(value, "get_params") and not isinstance(value, type):
                out.update((f"{name}__{k}", v) for k, v in value.get_params(deep=True).items())
            out[name] = value
        return out

    def set_params(self, **params: Any) -> EstimatorParams:
        """Set hyperparameters (``name`` or nested ``name__param``); returns ``self``.

        Raises
        ------
        UnknownValueError
            If a name is not a parameter (with a close-match suggestion).
        """
        valid = self.get_params(deep=True)
        nested: dict[str, dict[str, Any]] = {}
        for key, value in params.items():
            name, sep, sub = key.partition("__")
            if name not in valid:
                raise UnknownValueError("parameter", name, self._get_param_names(),
                                        context=f"of {type(self).__name__}")
            if sep:
                nested.setdefault(name, {})[sub] = value
            else:
                setattr(self, name, value)
                valid[name] = value
        for name, sub_params in nested.items():
            valid[name].set_params(**sub_params)
        return self

    def __sklearn_is_fitted__(self) -> bool:
        return any(k.endswith("_") and not k.startswith("__") for k in vars(self))

    def __sklearn_tags__(self):  # noqa: ANN204 - sklearn.utils.Tags, imported only when sklearn asks
        from sklearn.utils import Tags, TargetTags

        return Tags(estimator_type=None, target_tags=TargetTags(required=False))

    def __repr__(self) -> str:
        # Like scikit-learn: only the parameters that differ from their defaults.
        sig = inspect.signature(type(self).__init__).parameters
        shown = []
        for name in self._get_param_names():
            value = getattr(self, name)
            default = sig[name].default
            try:
                same = bool(value == default) and type(value) is type(default)
            except (TypeError, ValueError):  # e.g. arrays: show them
                same = False
            if not same:
                shown.append(f"{name}={value!r}")
        return f"{type(self).__name__}({', '.join(shown)})"
