"""Model files: the JSON model file (writer and reader) and a model's BIF export and import.

:class:`~langboot.bn.model.WordAffordanceModel` keeps ``save``/``load``/``to_dict``/
``from_dict``/``to_bif``/``write_bif``/``from_bif`` as thin methods that call the
functions here. The BIF grammar itself (the constraint nodes, the parser) is
:mod:`langboot.bn.bif`; this module adds what makes a BIF file a *model*: its
hyperparameters and training facts as ``langboot_*`` network properties.

**The model file** (``"format": "langboot-model"``) is JSON, never pickled or evaluated:

- ``format_version``: :data:`FORMAT_VERSION` is written; every version of
  :data:`READABLE_VERSIONS` is read (see CHANGELOG.md's file-format table);
- ``settings``: the hyperparameters ``fit`` used, one key per parameter (priors as
  ``{"kind", "strength"}``). Version 1 named the structure score ``score``; version 2
  names it ``structure_score``, as the estimator does (``score`` is scikit-learn's
  method name);
- ``training``: ``n_examples`` and ``word_confidences``;
- ``schema``, ``structure``, ``cpts``: the network (:meth:`BayesNet.to_dict`);
- ``refusal`` (optional): the refusal calibration
  (:meth:`~langboot.bn.refusal.RefusalCalibration.to_dict`).

Every hyperparameter read from a file, JSON or BIF, is checked against the estimator's
one constraint table (``WordAffordanceModel._parameter_constraints``, see
:mod:`langboot._param_validation`), so the errors have the estimator's format plus the
file and field: ``m.json: settings.max_fan_in: the parameter max_fan_in of
WordAffordanceModel must be an int in the range [0, inf); got -1 instead``.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import langboot
from langboot._io import read_input_json, write_text_atomic
from langboot.bn.network import BayesNet
from langboot.bn.priors import Prior
from langboot.errors import DataFormatError, InvalidParameterError, LimitExceededError, ModelFormatError

if TYPE_CHECKING:
    from langboot.bn.model import WordAffordanceModel

FORMAT = "langboot-model"
#: The model file version written.
FORMAT_VERSION = 2
#: The versions read.
READABLE_VERSIONS = (1, 2)
#: Settings keys that differ from the parameter's name, per format version.
_SETTINGS_KEYS: Mapping[int, Mapping[str, str]] = {1: {"structure_score": "score"}}
#: Settings that older files may lack: the constructor's default is used.
_OPTIONAL_SETTINGS = ("ess", "non_stochastic")
#: Older names of BIF properties (without the ``langboot_`` prefix), still read.
_BIF_OLD_NAMES: Mapping[str, tuple[str, ...]] = {"structure_score": ("score",)}


def _prior_notation(p: Prior) -> str:
    """A prior in :meth:`Prior.parse`'s notation (``ml``, ``bdeu:1.0``)."""
    return "ml" if p.kind == "ml" else f"{p.kind}:{p.strength!r}"


def _bool_text(text: str) -> bool:
    if text not in ("True", "False"):
        raise ValueError(text)
    return text == "True"


#: How each JSON settings value becomes a parameter value (identity when absent).
_JSON_DECODERS: Mapping[str, Callable[[Any], Any]] = {
    "affordance_prior": Prior.from_dict,
    "word_prior": Prior.from_dict,
}
#: How each BIF property text becomes a parameter value (identity when absent).
_BIF_DECODERS: Mapping[str, Callable[[str], Any]] = {
    "with_affordances": _bool_text,
    "max_fan_in": int,
    "ess": float,
    "non_stochastic": str.split,
}


def settings_to_json(settings: Mapping[str, Any]) -> dict:
    """Validated parameters (``settings_``) as JSON values: the ``settings`` of a model file."""
    out = {}
    for key, value in settings.items():
        if isinstance(value, Prior):
            value = value.to_dict()
        elif isinstance(value, tuple):
            value = list(value)
        out[key] = value
    return out


def _decode(
    cls: type[WordAffordanceModel], name: str, value: Any, decoders: Mapping[str, Callable[[Any], Any]],
    *, explain: bool,
) -> Any:
    """One stored value as a parameter value; a value that cannot be decoded is an invalid parameter.

    With ``explain``, the decoder's message is the reason shown: it helps for near misses
    (``strength of Prior must be a finite number > 0``); for plain text (``int("abc")``)
    the constraint says it all.
    """
    decoder = decoders.get(name)
    if decoder is None:
        return value
    try:
        return decoder(value)
    except (TypeError, ValueError, KeyError, AttributeError, OverflowError) as exc:
        reason = str(exc)[:200] if explain else ""
        allowed = [str(c) for c in cls._parameter_constraints[name]]
        raise InvalidParameterError(cls.__name__, name, allowed, value, reason) from None


def settings_from_json(
    cls: type[WordAffordanceModel], settings: Mapping, version: int = FORMAT_VERSION
) -> dict[str, Any]:
    """The validated parameters stored in a model file's ``settings`` (of ``version``).

    Raises
    ------
    ModelFormatError
        Naming the field (``settings.max_fan_in: the parameter max_fan_in of ...``).
    """
    keys = {name: _SETTINGS_KEYS.get(version, {}).get(name, name) for name in cls._parameter_constraints}
    params: dict[str, Any] = {}
    try:
        for name, key in keys.items():
            if key in settings:
                params[name] = _decode(cls, name, settings[key], _JSON_DECODERS, explain=True)
            elif name not in _OPTIONAL_SETTINGS:
                raise ModelFormatError(f"settings.{key} is missing")
        return cls(**params)._validated_params()
    except InvalidParameterError as exc:
        raise ModelFormatError(f"settings.{keys[exc.parameter]}: {exc}") from None


def model_to_dict(model: WordAffordanceModel) -> dict:
    """A fitted model as the JSON values of a model file (its settings are the ones ``fit`` used)."""
    model._check_fitted()
    d = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "langboot_version": langboot.__version__,
        "settings": settings_to_json(model.settings_),
        "training": {
            "n_examples": model.n_examples_,
            "word_confidences": model.trained_on_confidences_,
        },
    }
    d.update(model.network_.to_dict())
    refusal = getattr(model, "refusal_", None)
    if refusal is not None:
        d["refusal"] = refusal.to_dict()
    return d


def _check_version(d: Any) -> int:
    if not isinstance(d, Mapping) or d.get("format") != FORMAT:
        raise ModelFormatError(f'not a langboot model (missing "format": "{FORMAT}")')
    version = d.get("format_version")
    if type(version) is not int or version not in READABLE_VERSIONS:
        raise ModelFormatError(
            f"unsupported model format_version {str(version)[:40]} "
            f"(this langboot reads {', '.join(map(str, READABLE_VERSIONS))})"
        )
    return version


def model_from_dict(cls: type[WordAffordanceModel], d: Mapping) -> WordAffordanceModel:
    """The model of :func:`model_to_dict` (a model file's content), checked.

    Raises
    ------
    ModelFormatError
        If it is not a langboot model, has a ``format_version`` this langboot does not
        read, or any field is invalid (named in the message).
    LimitExceededError
        For a network over a :mod:`langboot.limits` limit.
    """
    version = _check_version(d)
    try:
        for key, kind in (("settings", Mapping), ("training", Mapping), ("schema", list),
                          ("structure", Mapping), ("cpts", Mapping)):
            if not isinstance(d.get(key), kind):
                what = "an object" if kind is Mapping else "a list"
                got = "missing" if key not in d else f"a {type(d[key]).__name__}"
                raise ModelFormatError(f"{key!r} must be {what}; got {got}")
        params = settings_from_json(cls, d["settings"], version)
        net = BayesNet.from_dict(d)
        n = d["training"]["n_examples"]
        if isinstance(n, bool) or not isinstance(n, int) or n < 0:
            raise ModelFormatError(f"training.n_examples must be a non-negative integer; got {str(n)[:40]}")
        model = cls(**params)
        model._set_network(net, n, params, bool(d["training"].get("word_confidences", False)))
        if d.get("refusal") is not None:
            from langboot.bn.refusal import RefusalCalibration

            model.refusal_ = RefusalCalibration.from_dict(d["refusal"], net)
    except (ModelFormatError, LimitExceededError):
        raise
    except KeyError as exc:
        raise ModelFormatError(f"invalid model file: missing key {exc}") from None
    except (TypeError, ValueError, OverflowError, AttributeError, RecursionError) as exc:
        raise ModelFormatError(f"invalid model file: {str(exc)[:300]}") from None
    return model


def save_model(model: WordAffordanceModel, path: str | Path) -> None:
    """Write a fitted model as a JSON model file (atomically)."""
    write_text_atomic(path, json.dumps(model_to_dict(model), indent=1) + "\n")


def load_model(cls: type[WordAffordanceModel], path: str | Path) -> WordAffordanceModel:
    """Read a model file written by :func:`save_model` (JSON; never unpickled or evaluated).

    Raises
    ------
    ModelFormatError
        For a missing, non-regular, non-JSON or invalid file (the file named in the message).
    LimitExceededError
        For a file, nesting depth or network over a :mod:`langboot.limits` limit.
    """
    path = Path(path)
    # Regular file, size limit, valid JSON, nesting depth: the one hardened reader.
    d = read_input_json(path, what="model file", error=ModelFormatError)
    try:
        return model_from_dict(cls, d)
    except ModelFormatError as exc:
        raise ModelFormatError(f"{path}: {exc}") from None
    except LimitExceededError as exc:
        raise exc.at(path) from None


# -- BIF ---------------------------------------------------------------------------------


def bif_properties(model: WordAffordanceModel) -> dict[str, str]:
    """The ``langboot_*`` network properties of a fitted model's BIF export.

    One per hyperparameter (priors in :meth:`Prior.parse`'s notation, node lists
    space-separated), then ``langboot_n_examples`` and ``langboot_word_confidences``.
    """
    model._check_fitted()
    props = {}
    for key, value in model.settings_.items():
        if isinstance(value, Prior):
            value = _prior_notation(value)
        elif isinstance(value, tuple):
            value = " ".join(value)
        props[f"langboot_{key}"] = str(value)
    props["langboot_n_examples"] = str(model.n_examples_)
    props["langboot_word_confidences"] = str(model.trained_on_confidences_)
    return props


def model_to_bif(model: WordAffordanceModel, name: str = "langboot") -> str:
    """A fitted model as BIF text: the network (:func:`langboot.bn.bif.to_bif`) and :func:`bif_properties`."""
    from langboot.bn.bif import to_bif

    return to_bif(model.network_, name, properties=bif_properties(model))


def write_model_bif(model: WordAffordanceModel, path: str | Path, name: str = "langboot") -> None:
    """Write :func:`model_to_bif` to ``path`` (atomically)."""
    write_text_atomic(path, model_to_bif(model, name))


def model_from_bif(cls: type[WordAffordanceModel], path: str | Path) -> WordAffordanceModel:
    """A fitted model from a BIF file (:func:`langboot.bn.bif.read_bif`).

    The settings, number of examples and confidence flag come from the ``langboot_*``
    properties of :func:`bif_properties` (``langboot_score``, the structure score's name
    before ``langboot_structure_score``, is read too); a file from another tool has none,
    and gets the constructor's defaults as settings and ``n_examples_ = 0``.

    Raises
    ------
    DataFormatError
        Malformed file (with file and line) or invalid langboot property (naming it).
    """
    from langboot.bn.bif import langboot_settings, read_bif

    doc = read_bif(path)
    props = {k[len("langboot_"):]: v for k, v in doc.properties.items() if k.startswith("langboot_")}
    model = cls()
    prop_of: dict[str, str] = {}
    try:
        for name in cls._parameter_constraints:
            key = next((k for k in (name, *_BIF_OLD_NAMES.get(name, ())) if k in props), None)
            if key is not None:
                prop_of[name] = key
                setattr(model, name, _decode(cls, name, props[key], _BIF_DECODERS, explain=False))
        settings = model._validated_params()
    except InvalidParameterError as exc:
        key = prop_of.get(exc.parameter, exc.parameter)
        raise DataFormatError(f"BIF: invalid langboot property langboot_{key}: {exc}", path=path) from None
    # The rest of the properties, and the network itself (affordance nodes, the named
    # non-stochastic nodes), are checked with the grammar.
    _, n_examples, on_confidences = langboot_settings(doc, path)
    model._set_network(doc.network, n_examples, settings, on_confidences)
    return model
